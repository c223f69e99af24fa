"""The compiled hydrodynamic kernel against Fossen's (2011) formula written out here with
explicit matrices (skew matrices S(.), C_A(nu_r) of eq. 6.43, R_dot = R S(w)), body by body.

Tolerance: every component of a wrench is a sum of at most ~60 products of numbers of
order 1 to 10 (random parameters and velocities of order 1), so both sides' rounding errors
are a few hundred ulp of the largest term at most, ~1e-13 relative: rtol = atol/scale =
1e-12 holds with margin, while a wrong sign or a missing term changes a component by order
1 (test_a_sign_flip_would_fail checks that each term is that large).
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

from uvms_pin.model.hydro_params import BodyHydro, HydroTerms
from uvms_pin.physics.hydro_kernel import body_wrenches
from uvms_pin.physics.hydrodynamics import HydroData, HydroModel, hydro_wrenches

from ..bodies import random_spd

RTOL = 1e-12
#: the terms body_wrenches switches, in its argument order
TERMS = ("added_mass", "added_coriolis", "linear_damping", "quadratic_damping", "buoyancy",
         "current")


def S(x: np.ndarray) -> np.ndarray:
    """The skew matrix with S(x) y = x x y."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def fossen_wrench(body: dict, on: dict, R: np.ndarray, nu: np.ndarray, a_bias: np.ndarray,
                  v_c: np.ndarray, flip: str | None = None) -> np.ndarray:
    """Fossen 2011, written independently: -M_A nu_r_dot (bias part) - C_A(nu_r) nu_r
    - D_l nu_r - diag(d_q) |nu_r| nu_r + g_buoyancy, link frame.  ``flip``: that term's
    sign wrong (a deliberately broken reference)."""
    M_A = body["M_A"]
    sign = {name: (-1.0 if name == flip else 1.0) for name in TERMS}
    v_c = sign["current"] * v_c
    nu_c = np.concatenate([R.T @ v_c, np.zeros(3)]) if on["current"] else np.zeros(6)
    nu_r = nu - nu_c
    w = np.zeros(6)
    if on["added_mass"]:
        # nu_r_dot at zeta_dot = 0: a_bias - d/dt nu_c, d/dt (R^T v_c) = (R S(w))^T v_c
        R_dot = R @ S(nu[3:])
        nu_c_dot = np.concatenate([R_dot.T @ v_c, np.zeros(3)]) if on["current"] else 0.0
        w -= sign["added_mass"] * M_A @ (a_bias - nu_c_dot)
    if on["added_coriolis"]:
        A11, A12, A21, A22 = M_A[:3, :3], M_A[:3, 3:], M_A[3:, :3], M_A[3:, 3:]
        v, om = nu_r[:3], nu_r[3:]
        top = -S(A11 @ v + A12 @ om)
        C_A = np.block([[np.zeros((3, 3)), top], [top, -S(A21 @ v + A22 @ om)]])  # eq. 6.43
        w -= sign["added_coriolis"] * C_A @ nu_r
    if on["linear_damping"]:
        w -= sign["linear_damping"] * body["D_l"] @ nu_r
    if on["quadratic_damping"]:
        w -= sign["quadratic_damping"] * np.diag(body["d_q"]) @ (np.abs(nu_r) * nu_r)
    if on["buoyancy"]:
        f_B = R.T @ np.array([0.0, 0.0, -body["B"]])        # rho g V up, NED (eq. 4.6)
        w += sign["buoyancy"] * np.concatenate([f_B, S(body["r_b"]) @ f_B])
    return w


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    return pin.exp3(rng.normal(0.0, 2.0, 3))


def random_bodies(rng: np.random.Generator, nb: int) -> list[dict]:
    return [{"M_A": random_spd(rng, 6, 2.0), "D_l": random_spd(rng, 6, 1.0),
             "d_q": rng.uniform(0.1, 2.0, 6), "r_b": rng.normal(0.0, 0.5, 3),
             "B": rng.uniform(1.0, 5.0)} for _ in range(nb)]


def kernel(bodies: list[dict], on: dict, rotations: np.ndarray, rows: np.ndarray,
           nu: np.ndarray, a_bias: np.ndarray, v_c: np.ndarray,
           fraction: np.ndarray) -> np.ndarray:
    def stack(key):
        return np.ascontiguousarray([b[key] for b in bodies], dtype=float)

    out = np.full((len(bodies), 6), np.nan)
    body_wrenches(stack("M_A"), stack("D_l"), stack("d_q"), stack("r_b"), stack("B"),
                  *(on[name] for name in TERMS), rotations, rows, nu, a_bias, v_c,
                  fraction, out)
    return out


#: every term alone, all on, each off, none
SWITCHES = ([{name: name == one for name in TERMS} for one in TERMS]
            + [{name: True for name in TERMS}]
            + [{name: name != off for name in TERMS} for off in TERMS]
            + [{name: False for name in TERMS}])


def _case(rng, nb=4):
    bodies = random_bodies(rng, nb)
    # the rotations of 7 "frames", bodies at rows 5, 0, 3, 6: the kernel must pick them
    rotations = np.array([random_rotation(rng) for _ in range(7)])
    rows = np.array([5, 0, 3, 6][:nb])
    nu, a_bias = rng.normal(0.0, 1.0, (nb, 6)), rng.normal(0.0, 1.0, (nb, 6))
    v_c = rng.normal(0.0, 1.0, 3)
    return bodies, rotations, rows, nu, a_bias, v_c


@pytest.mark.parametrize("on", SWITCHES, ids=lambda on: "+".join(k for k, v in on.items() if v)
                         or "none")
def test_kernel_is_fossens_wrench(on, rng):
    for _ in range(5):
        bodies, rotations, rows, nu, a_bias, v_c = _case(rng)
        fraction = rng.uniform(0.0, 1.0, len(bodies))
        got = kernel(bodies, on, rotations, rows, nu, a_bias, v_c, fraction)
        for b, body in enumerate(bodies):
            ref = fraction[b] * fossen_wrench(body, on, rotations[rows[b]], nu[b],
                                              a_bias[b], v_c)
            scale = max(1.0, np.abs(ref).max())
            np.testing.assert_allclose(got[b], ref, rtol=RTOL, atol=RTOL * scale)


def test_a_sign_flip_would_fail(rng):
    """Each term, alone, moves the wrench by far more than the tolerance: the comparison
    above fails if the kernel had any one sign wrong."""
    on = {name: True for name in TERMS}
    bodies, rotations, rows, nu, a_bias, v_c = _case(rng)
    got = kernel(bodies, on, rotations, rows, nu, a_bias, v_c, np.ones(len(bodies)))
    for name in TERMS:
        for b, body in enumerate(bodies):
            wrong = fossen_wrench(body, on, rotations[rows[b]], nu[b], a_bias[b], v_c,
                                  flip=name)
            assert np.abs(got[b] - wrong).max() > 1e-3 * max(1.0, np.abs(wrong).max()), name
    # still water differs from a current
    off = dict(on, current=False)
    still = kernel(bodies, off, rotations, rows, nu, a_bias, v_c, np.ones(len(bodies)))
    assert np.abs(still - got).max() > 1e-2


def test_still_water_ignores_the_current_velocity(rng):
    on = {name: True for name in TERMS} | {"current": False}
    bodies, rotations, rows, nu, a_bias, v_c = _case(rng)
    ones = np.ones(len(bodies))
    np.testing.assert_array_equal(kernel(bodies, on, rotations, rows, nu, a_bias, v_c, ones),
                                  kernel(bodies, on, rotations, rows, nu, a_bias, 0 * v_c, ones))


def _model(bodies: list[dict], terms: HydroTerms) -> HydroModel:
    rho, g = 1025.0, 9.81
    hydro = [BodyHydro(f"link{i}", b["B"] / (rho * g), b["r_b"], b["M_A"], b["D_l"], b["d_q"])
             for i, b in enumerate(bodies)]
    return HydroModel(hydro, np.arange(len(bodies)), rho, g, terms)


@pytest.mark.parametrize("flags", list(itertools.product((False, True), repeat=3)))
def test_hydro_wrenches_reads_the_model(flags, rng):
    """hydro_wrenches (the HydroData front) with the model's terms, against the formula;
    its buoyancy lever gives the buoyancy term alone."""
    coriolis, current, buoyancy = flags
    terms = HydroTerms(added_mass_coriolis=coriolis, current=current, buoyancy=buoyancy)
    bodies, rotations, rows, nu, a_bias, v_c = _case(rng)
    model = _model(bodies, terms)
    hd = HydroData(model)
    hd.rotations, hd.rotation_rows = rotations, rows
    hd.nu[:], hd.a_bias[:] = nu, a_bias
    out = np.zeros((len(bodies), 6))
    hydro_wrenches(hd, out, v_c)
    on = {"added_mass": True, "added_coriolis": coriolis, "linear_damping": True,
          "quadratic_damping": True, "buoyancy": buoyancy, "current": current}
    for b, body in enumerate(bodies):
        R = rotations[rows[b]]
        ref = fossen_wrench(body, on, R, nu[b], a_bias[b], v_c)
        scale = max(1.0, np.abs(ref).max())
        np.testing.assert_allclose(out[b], ref, rtol=RTOL, atol=RTOL * scale)
        buoyant = fossen_wrench(body, {name: name == "buoyancy" and buoyancy for name in on},
                                R, nu[b], a_bias[b], v_c)
        np.testing.assert_allclose(hd.L_buoyancy[b] @ R.T[:, 2], buoyant, rtol=RTOL,
                                   atol=RTOL * max(1.0, np.abs(buoyant).max()))
    hydro_wrenches(hd, out)                       # still water: as current switched off
    for b, body in enumerate(bodies):
        ref = fossen_wrench(body, on | {"current": False}, rotations[rows[b]], nu[b],
                            a_bias[b], v_c)
        np.testing.assert_allclose(out[b], ref, rtol=RTOL, atol=RTOL * max(1.0, abs(ref).max()))


def test_fraction_scales_each_body(rng):
    on = {name: True for name in TERMS}
    bodies, rotations, rows, nu, a_bias, v_c = _case(rng)
    fraction = np.array([1.0, 0.0, 0.25, 0.5])
    full = kernel(bodies, on, rotations, rows, nu, a_bias, v_c, np.ones(4))
    np.testing.assert_array_equal(kernel(bodies, on, rotations, rows, nu, a_bias, v_c,
                                         fraction), fraction[:, None] * full)
