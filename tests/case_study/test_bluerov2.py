"""The BlueROV2 Heavy (urdf/bluerov2_heavy.urdf + configs/bluerov2_heavy.yaml) against its
source, von Benzon et al. (2022, J. Mar. Sci. Eng. 10(12) 1898, Table A1): terminal surge
and heave speeds at full thrust, the roll free decay, and the T200s' asymmetric limits.

Every prediction below is computed here from the published numbers (hard-coded, not read
from the package), and the thruster allocation is rebuilt by hand from the config's
positions and directions, so that a wrong number or a wrong term in the package shows.
"""

from __future__ import annotations

import copy
import itertools
import math

import numpy as np
import pytest
import yaml

import uvms_pin
from uvms_pin.analysis.metrics import summarize
from uvms_pin.config import SimulationConfig
from uvms_pin.physics import kinematics as kin
from uvms_pin.sim.simulator import Controller, Simulator

from ..conftest import CONFIGS

CONFIG = CONFIGS / "bluerov2_heavy.yaml"

# ----------------------------------------------------------------- the paper (Table A1)
MASS, RHO, G, VOLUME, BG = 13.5, 1000.0, 9.82, 0.0134, 0.01     # BG: CB 1 cm above CG
INERTIA = (0.26, 0.23, 0.37)
ADDED = (6.36, 7.12, 18.68, 0.189, 0.135, 0.222)                # X_udot ... N_rdot
LINEAR = (13.7, 0.0, 33.0, 0.0, 0.8, 0.0)                       # X_u ... N_r
QUADRATIC = (141.0, 217.0, 190.0, 1.19, 0.47, 1.5)              # X_uu ... N_rr
# T200 at 16 V [N]: Blue Robotics' table (urdf/thrusters/t200_2019-09.csv) at 1900 and
# 1100 us, 5.245035 and 4.069476 kgf (g0 = 9.80665)
F_FWD, F_REV = 5.245035 * 9.80665, 4.069476 * 9.80665
WEIGHT, BUOYANCY = MASS * G, RHO * G * VOLUME                   # 132.57 N, 131.59 N
HORIZONTAL, VERTICAL = slice(0, 4), slice(4, 8)                 # t1..t4, t5..t8


def _raw(**hydro) -> dict:
    """The shipped config's mapping without its open loop, level, vehicle hydrodynamics
    edited."""
    raw = copy.deepcopy(dict(uvms_pin.load_config(CONFIG).raw))
    raw.pop("open_loop")
    raw["initial_state"]["attitude_deg"] = [0.0, 0.0, 0.0]
    raw["system"]["hydrodynamics"]["links"]["vehicle"].update(hydro)
    return raw


def _load(raw: dict) -> uvms_pin.System:
    return uvms_pin.load_system(uvms_pin.load_config(raw, base_dir=CONFIGS))


@pytest.fixture(scope="module")
def rov() -> uvms_pin.System:
    return _load(_raw())


def _hand_allocation() -> np.ndarray:
    """B (6, 8), column [d; r x d], from the config file's thruster places (read by yaml)."""
    thrusters = yaml.safe_load(CONFIG.read_text())["system"]["actuators"]["thrusters"]
    cols = []
    for t in thrusters:
        d = np.array(t["direction"], float) / np.linalg.norm(t["direction"])
        cols.append(np.r_[d, np.cross(t["position"], d)])
    return np.array(cols).T


def _max_surge_force(B: np.ndarray) -> tuple[float, np.ndarray]:
    """The LP max X s.t. Y = N = 0, -F_REV <= u_i <= F_FWD, over the horizontal four.

    The verticals produce no X, Y or N, so the horizontals alone set X, Y, N; the verticals
    cancel the horizontals' K and M afterwards (checked by the caller).  Four unknowns, two
    equality rows: every vertex has two thrusters at a bound; enumerate them all.
    """
    A = B[[1, 5], HORIZONTAL]                      # Y, N rows
    c = B[0, HORIZONTAL]                           # X row
    bounds = (-F_REV, F_FWD)
    best, best_u = -math.inf, None
    for fixed in itertools.combinations(range(4), 2):
        free = [i for i in range(4) if i not in fixed]
        for values in itertools.product(bounds, repeat=2):
            u = np.zeros(4)
            u[list(fixed)] = values
            u[free] = np.linalg.solve(A[:, free], -A[:, list(fixed)] @ np.array(values))
            if np.all(u >= -F_REV - 1e-9) and np.all(u <= F_FWD + 1e-9) and c @ u > best:
                best, best_u = float(c @ u), u
    return best, best_u


def _terminal_speed(linear: float, quadratic: float, force: float) -> float:
    """The root u > 0 of linear u + quadratic u^2 = force."""
    return 2.0 * force / (linear + math.sqrt(linear ** 2 + 4.0 * quadratic * force))


class AttitudeHold(Controller):
    """Body wrench: a fixed force on one axis; PD on roll, pitch, yaw and depth (or damping
    on u, v) on the others, so that the thrusters not pushing hold the vehicle level."""

    def __init__(self, surge: float | None = None, heave: float | None = None) -> None:
        self.surge, self.heave = surge, heave

    def reset(self, state, period) -> None:
        self.z_ref = float(state.q_pin[2])

    def __call__(self, m) -> np.ndarray:
        eta = kin.pin_q_to_paper(m.q_pin)[0]
        u, v, w, p, q, r = m.v[:6]
        X = -50.0 * u if self.surge is None else self.surge
        Z = (-200.0 * (eta[2] - self.z_ref) - 100.0 * w) if self.heave is None else self.heave
        return np.array([X, -50.0 * v, Z, -40.0 * eta[3] - 10.0 * p,
                         -40.0 * eta[4] - 10.0 * q, -20.0 * eta[5] - 10.0 * r])


def test_the_model_holds_the_published_numbers(rov):
    """Mass matrix M_RB + M_A (CG at the body origin: diagonal), hydrodynamics, limits."""
    M = rov.mass_matrix(rov.state([0, 0, 2.0, 0, 0, 0]))
    rigid = np.r_[[MASS] * 3, INERTIA]
    np.testing.assert_allclose(M, np.diag(rigid + np.array(ADDED)), atol=1e-12)
    hydro = rov.hydro
    assert (hydro.rho, hydro.g) == (RHO, G)
    np.testing.assert_allclose(hydro.buoyancy, [BUOYANCY], rtol=1e-14)
    np.testing.assert_allclose(hydro.r_b[0], [0, 0, -BG])
    np.testing.assert_allclose(hydro.D_l[0], np.diag(LINEAR))
    np.testing.assert_allclose(hydro.d_q[0], QUADRATIC)
    thrusters = rov.config.system.actuators.thrusters
    assert [(t.model, t.voltage) for t in thrusters] == [("t200", 16.0)] * 8
    actuators = uvms_pin.sim.simulator.Simulator(rov).start().data.actuators
    np.testing.assert_allclose(actuators.max_thrust, [F_FWD] * 8, rtol=1e-12)
    np.testing.assert_allclose(actuators.max_reverse_thrust, [F_REV] * 8, rtol=1e-12)


def test_terminal_surge_speed_at_full_forward_thrust(rov):
    """Attitude, depth and heading held by the verticals and the yaw PD; the horizontals at
    the largest pure-surge force F_max.  Then X_u u + X_uu u^2 = F_max.

    Tolerance: at the steady state the simulated velocity is the exact equilibrium of the
    body-frame equations (Verlet's fixed point is the ODE's), and the terms left out of the
    scalar balance vanish with the attitude and the cross velocities: (W - B) sin(theta) and
    the Coriolis terms m (w q - v r) are < 1e-4 N at the measured theta < 0.1 deg, v, w, q,
    r < 1e-6, and the transient decays with tau = (m + X_udot)/(X_u + 2 X_uu u) = 0.07 s
    (thrust lag 0.1 s) to nothing in 7 s.  So the measured speed should agree to ~1e-5; we
    ask 1e-3, tighter than the 1 % the issue asks and far below the >= 5 % any single wrong
    input makes (no X_u: +5 %; both limits 51.5 N: +6 %; both 40.2 N: -7 %).

    Why the yaw PD and an exact command rather than "1000 N": at X = 1000 N the QP spends
    nothing on yaw (X's residual dominates the least squares), and with no linear sway or
    yaw damping the Munk moment (Y_vdot - X_udot) u v makes straight-line motion unstable:
    with no yaw control it settles into a turn (r = -0.26 rad/s, v = 0.15 m/s) that costs
    0.3 % of u.
    """
    B = _hand_allocation()
    f_max, u_h = _max_surge_force(B)
    # the by-hand vertex: the front pair (facing backwards, as Blue Robotics mounts them) in
    # reverse at -F_REV, the aft pair (facing forwards) at F_FWD, Y = 0 exactly and a
    # yaw residual of 1.6e-3 N m (the thrusters' places are not exactly symmetric) which
    # the LP removes by easing two thrusters by ~4e-3 N
    vertex = np.r_[-F_REV, -F_REV, F_FWD, F_FWD, 0, 0, 0, 0]
    residual = B @ vertex
    assert abs(residual[1]) < 1e-12 and abs(residual[5]) < 2e-3
    assert f_max == pytest.approx(math.sqrt(2) * (F_FWD + F_REV), rel=1e-4)
    np.testing.assert_allclose(u_h, vertex[HORIZONTAL], atol=0.01)
    # the verticals can cancel the horizontals' pitch moment (0.085 m below G) and roll
    need = -(B[[2, 3, 4], HORIZONTAL] @ u_h)
    u_v = np.linalg.pinv(B[[2, 3, 4], VERTICAL]) @ need
    assert np.all(np.abs(u_v) < F_REV)

    result = uvms_pin.simulate(rov, AttitudeHold(surge=f_max), duration=10.0)
    late = result.t >= 7.0
    assert np.degrees(np.abs(result.eta[:, 3:6])).max() < 2.0
    u_sim = result.nu[late, 0].mean()
    u_pred = _terminal_speed(LINEAR[0], QUADRATIC[0], f_max)         # 0.9117 m/s
    assert u_sim == pytest.approx(u_pred, rel=1e-3), (u_sim, u_pred)
    assert np.ptp(result.nu[late, 0]) < 1e-6 * u_pred                # settled
    # the horizontals at their limits (to the LP's 4e-3 N trim), as the config states them
    limits = result.meta["thrust_limits"]
    assert limits == {"forward": [F_FWD] * 8, "reverse": [F_REV] * 8}
    np.testing.assert_allclose(result.thrust[-1, HORIZONTAL], vertex[HORIZONTAL], atol=0.01)


@pytest.mark.parametrize("direction", ["down", "up"])
def test_terminal_heave_speed_at_full_vertical_thrust(rov, direction):
    """The four verticals face +z (down, as ArduSub drives them): diving (+z) runs them at
    +F_FWD, rising at -F_REV.  In the body z balance the net weight W - B = 0.98 N helps the
    dive and hinders the rise: Z_w w + Z_ww w^2 = 4 F_FWD + (W - B) (down, 0.9605 m/s) or
    4 F_REV - (W - B) (up, 0.8344 m/s).

    The verticals all at one limit leave a 0.02 N m pitch and 0.01 N m roll residual (their
    places are not exactly symmetric), which the horizontals can hardly counter (their
    moments come with X or Y) and the vehicle takes with a tilt of up to 1 deg against its
    B BG = 1.3 N m/rad; the body-z force stays 4 x the limit.  (A strictly pure heave, those
    moments trimmed away, would be 0.1 % weaker.)  Tolerance 1e-3, as for surge: the steady
    state is the exact equilibrium; 1 - cos(1 deg) = 1.5e-4 of the 1 N net weight and the
    cross terms (u, v, p, q < 2e-3) change w by < 1e-5 (measured 1e-7, 5e-7).
    """
    sign = 1.0 if direction == "down" else -1.0
    start = rov.state([0, 0, 2.0 if direction == "down" else 20.0, 0, 0, 0])
    result = uvms_pin.simulate(rov, AttitudeHold(heave=1000.0 * sign), initial_state=start,
                               duration=10.0)
    late = result.t >= 7.0
    assert np.degrees(np.abs(result.eta[:, 3:6])).max() < 2.0
    force = 4 * (F_FWD if sign > 0 else F_REV) + sign * (WEIGHT - BUOYANCY)
    w_pred = sign * _terminal_speed(LINEAR[2], QUADRATIC[2], force)
    w_sim = result.nu[late, 2].mean()
    assert w_sim == pytest.approx(w_pred, rel=1e-3), (w_sim, w_pred)
    np.testing.assert_allclose(result.thrust[-1, VERTICAL],
                               [sign * (F_FWD if sign > 0 else F_REV)] * 4, rtol=1e-9)


# ----------------------------------------------------------------------------- roll decay

def _sway_heave_roll(volume: float, phi0: float, duration: float, h: float,
                     coupled: bool = True) -> np.ndarray:
    """phi(t) of Fossen's body-frame equations restricted to (v, w, p), CG at the origin,
    diagonal M_A, from rest at roll phi0: classical RK4 at step h, every step.

        (m + Y_vdot) v' = (m + Z_wdot) p w - Y_vv |v| v + (W - B) sin(phi)
        (m + Z_wdot) w' = -(m + Y_vdot) p v - Z_w w - Z_ww |w| w + (W - B) cos(phi)
        (I_x + K_pdot) p' = -(Z_wdot - Y_vdot) v w - K_pp |p| p - B BG sin(phi)

    (rigid-body Coriolis m w x v, added-mass Coriolis and Munk moment -nu x M_A nu).
    ``coupled=False`` keeps only the roll row (the scalar ODE, v = w = 0).
    """
    my, mz, J = MASS + ADDED[1], MASS + ADDED[2], INERTIA[0] + ADDED[3]
    net, bbg = MASS * G - RHO * G * volume, RHO * G * volume * BG
    k = 1.0 if coupled else 0.0

    def f(x):
        phi, v, w, p = x
        s = math.sin(phi)
        return np.array([p,
                         k * (mz * p * w - QUADRATIC[1] * abs(v) * v + net * s) / my,
                         k * (-my * p * v - LINEAR[2] * w - QUADRATIC[2] * abs(w) * w
                              + net * math.cos(phi)) / mz,
                         (-(ADDED[2] - ADDED[1]) * v * w - QUADRATIC[3] * abs(p) * p
                          - bbg * s) / J])

    n = round(duration / h)
    out = np.empty(n + 1)
    x = np.array([phi0, 0.0, 0.0, 0.0])
    out[0] = phi0
    for i in range(n):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[i + 1] = x[0]
    return out


def _peaks_and_crossings(t: np.ndarray, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|extrema| (parabola through the 3 samples around each; the release phi[0] first)
    and zero-crossing times (linear interpolation) of a uniformly sampled decay."""
    h = t[1] - t[0]
    i = np.flatnonzero((phi[1:-1] - phi[:-2]) * (phi[2:] - phi[1:-1]) < 0) + 1
    y0, y1, y2 = phi[i - 1], phi[i], phi[i + 1]
    s = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    peaks = np.r_[abs(phi[0]), np.abs(y1 - 0.25 * (y0 - y2) * s)]
    z = np.flatnonzero(np.sign(phi[1:]) != np.sign(phi[:-1]))
    crossings = t[z] - phi[z] * h / (phi[z + 1] - phi[z])
    return peaks, crossings


#: release roll [rad], physics step, run length.  The averaging below neglects terms of
#: relative order eps = K_pp A0 / J = 0.093 at 2 deg; integrating the scalar ODE by RK4
#: shows they enter the decrement as ~0.1 eps^2 (0.03, 0.1, 0.2 % at 1, 2, 3 deg release),
#: so 2 deg leaves 30 times margin under 3 % while the decay stays large (A: 2 -> 1 deg in
#: 4 periods).  The period's corrections: A0^2/16 = 8e-5 (sin phi) and the damping's
#: O(eps^2), measured 1.4e-4 in all.
PHI0, DT, DURATION = math.radians(2.0), 0.005, 15.0


def _roll_run(system: uvms_pin.System) -> tuple[np.ndarray, np.ndarray]:
    """A free decay from PHI0 at rest, 2 m deep, no thrust, recorded at the step."""
    sim = Simulator(system, config=SimulationConfig(dt=DT, duration=DURATION,
                                                     record_rate_hz=1 / DT,
                                                     control_rate_hz=1 / DT))
    result = sim.run(system.state([0, 0, 2.0, PHI0, 0, 0]))
    return result.t, result.eta[:, 3]


def _roll_predictions(volume: float) -> tuple[float, float]:
    """(period [s], decrement of 1/A per full period [1/rad]) by first-order averaging of
    J phi'' + K_pp |phi'| phi' + B BG phi = 0: with phi = A cos(w t), the energy lost per
    period is K_pp A^3 w^2 (8/3), so dA = -(8/3) K_pp A^2 / J, i.e. 1/A grows by
    (8/3) K_pp / J each period (K_p = 0: no linear part); T = 2 pi sqrt(J / (B BG))."""
    J = INERTIA[0] + ADDED[3]
    return 2 * math.pi * math.sqrt(J / (RHO * G * volume * BG)), 8 / 3 * QUADRATIC[3] / J


def test_roll_free_decay_at_neutral_buoyancy_matches_averaging():
    """With W = B (V = m / rho) the roll is decoupled (v = w = 0 for ever) and the published
    J = I_x + K_pdot = 0.449 kg m^2, B BG = 1.33 N m and K_pp = 1.19 give the period
    (3.652 s) and the quadratic decay (1/A + 7.07 /rad per period), each within 3 %.

    The full run must also follow the scalar ODE integrated by RK4 (h = 2.5 ms, error
    ~(w h)^4 ~ 1e-10) to 0.1 % of PHI0: Verlet's phase error after 15 s is ~ w t (w dt)^2
    / 24 = 8e-5 rad of phase, 3e-6 rad of angle (measured 1.5e-6); any wrong term (e.g.
    linear instead of quadratic roll damping) moves phi by percent of PHI0."""
    volume = MASS / RHO
    t, phi = _roll_run(_load(_raw(volume=volume)))
    ode = _sway_heave_roll(volume, PHI0, DURATION, DT / 2, coupled=False)[::2]
    assert np.abs(phi - ode).max() < 1e-3 * PHI0
    period, decrement = _roll_predictions(volume)
    peaks, crossings = _peaks_and_crossings(t, phi)
    assert len(peaks) >= 8 and len(crossings) >= 7
    measured_period = np.mean(crossings[2:] - crossings[:-2])
    measured_decrement = np.mean(1 / peaks[2:] - 1 / peaks[:-2])     # same-sign peaks
    assert measured_period == pytest.approx(period, rel=0.03)
    assert measured_decrement == pytest.approx(decrement, rel=0.03)


def test_roll_free_decay_as_shipped_sinking_slowly(rov):
    """As shipped W - B = 0.98 N: the vehicle sinks at w = 0.026 m/s, and the roll then
    couples to sway through the added mass: (m + Z_wdot) p w drives v, the net weight's
    body-y part (W - B) sin(phi) too, and the Munk moment (Z_wdot - Y_vdot) v w acts back
    on the roll.  That moment is ~W_s^2 x 10 kg = 0.008 N m/rad, 0.6 % of B BG: the period
    stays within 3 % of 2 pi sqrt(J / (B BG)) (measured -0.4 %).  But the roll damping
    moment itself is tiny (K_pp p^2 ~ 4e-3 N m), so the coupling changes the per-period
    decrement by 7-14 % and the averaging formula does not apply; the run must instead
    follow the (v, w, p) equations integrated by RK4 (tolerance as in the neutral test),
    and it must be distinguishably off the uncoupled scalar ODE (the coupling is there)."""
    t, phi = _roll_run(rov)
    period, _ = _roll_predictions(VOLUME)
    _, crossings = _peaks_and_crossings(t, phi)
    assert np.mean(crossings[2:] - crossings[:-2]) == pytest.approx(period, rel=0.03)
    coupled = _sway_heave_roll(VOLUME, PHI0, DURATION, DT / 2)[::2]
    assert np.abs(phi - coupled).max() < 1e-3 * PHI0
    scalar = _sway_heave_roll(VOLUME, PHI0, DURATION, DT / 2, coupled=False)[::2]
    assert np.abs(phi - scalar).max() > 1e-2 * PHI0


# ------------------------------------------------------------------ asymmetric limits

def test_pseudoinverse_saturation_scales_to_the_reverse_limit(tmp_path):
    """Pseudoinverse allocation of a 1000 N surge from t = 1 s: B^+ w runs the front pair in
    reverse (they face backwards) as hard as the aft pair runs forward, so the whole vector
    is scaled until the reverse-running thrusters sit at -40.2 N, and the forward ones stop
    at ~40.2 N, not at their 51.5 N.  The records flag the saturation from the first
    saturated command."""
    (tmp_path / "pinv.yaml").write_text(yaml.safe_dump({
        "extends": str(CONFIG), "name": "bluerov2_pinv",
        "system": {"actuators": {"allocation": "pseudoinverse"}},
        "initial_state": {"attitude_deg": [0.0, 0.0, 0.0]},
        "open_loop": {"vehicle_wrench": [1000.0, 0.0, 0.0, 0.0, 0.0, 0.0], "start": 1.0},
        "simulation": {"duration": 3.0}}))
    system = uvms_pin.load_system(tmp_path / "pinv.yaml")
    result = uvms_pin.simulate(system)
    # by hand: B^+ w, then divided by the largest u_i / limit_i (direction by direction)
    B = _hand_allocation()
    wrench = np.array([1000.0, 0, 0, 0, 0, 0])
    u = np.linalg.pinv(B) @ wrench
    ratio = np.max(np.where(u >= 0, u / F_FWD, -u / F_REV))
    assert ratio > 1
    expected = u / ratio
    assert expected.min() == pytest.approx(-F_REV) and expected.max() < F_FWD - 10
    # 2 s after the step: the 0.1 s lag has decayed by e^-20
    np.testing.assert_allclose(result.thrust[-1], expected, atol=1e-6)
    assert result.thrust[-1].min() == pytest.approx(-F_REV, abs=1e-6)
    on = result.t >= 1.0 - 1e-9
    assert np.all(result.thrust_saturated[on] == 1) and np.all(result.thrust_saturated[~on] == 0)
    summary = summarize(result)
    # counted step by step: the 400 steps of 5 ms from t = 1 s to the end
    assert summary["thruster_saturation_time_s"] == pytest.approx(2.0, abs=1e-12)
    assert summary["thruster_saturation_fraction"] == pytest.approx(2.0 / 3.0, abs=1e-12)
    # the QP reaches the full surge force the pseudoinverse's scaling gives away
    f_max, _ = _max_surge_force(B)
    assert (B @ expected)[0] < 0.9 * f_max


def test_saturation_time_is_counted_step_by_step(tmp_path):
    """A saturating surge command from t = 1.005 s, between two 10 Hz records, to 3 s: 399
    steps of 5 ms, 1.995 s.  The records, which sample the flag each 0.1 s, would say 2.0 s
    (or 1.9); the summary reports the step count."""
    (tmp_path / "late.yaml").write_text(yaml.safe_dump({
        "extends": str(CONFIG), "name": "bluerov2_late_saturation",
        "system": {"actuators": {"allocation": "pseudoinverse"}},
        "initial_state": {"attitude_deg": [0.0, 0.0, 0.0]},
        "open_loop": {"vehicle_wrench": [1000.0, 0.0, 0.0, 0.0, 0.0, 0.0], "start": 1.005},
        "simulation": {"duration": 3.0, "record_rate_hz": 10.0}}))
    result = uvms_pin.simulate(uvms_pin.load_system(tmp_path / "late.yaml"))
    period = result.t[1] - result.t[0]
    assert period == pytest.approx(0.1)
    sampled = float(result.thrust_saturated.sum()) * period
    summary = summarize(result)
    assert summary["thruster_saturation_time_s"] == pytest.approx(1.995, abs=1e-12)
    assert abs(sampled - 1.995) > 1e-3          # what the records alone could not tell
    assert summary["thruster_saturation_fraction"] == pytest.approx(1.995 / 3.0, abs=1e-12)


@pytest.mark.parametrize("surge, saturated", [(400.0, True), (40.0, False)])
def test_qp_allocation_reports_saturation(tmp_path, surge, saturated):
    """Under QP allocation a command beyond capacity is answered by the nearest reachable
    wrench, every thrust within its limit (so no limit ratio exceeds 1): it is saturated all
    the same, since B u is not the command.  400 N of surge (capacity ~130 N): saturated at
    every step, fraction 1.0; 40 N: reachable, never saturated."""
    (tmp_path / "qp.yaml").write_text(yaml.safe_dump({
        "extends": str(CONFIG), "name": "bluerov2_qp_saturation",
        "system": {"actuators": {"allocation": "qp"}},
        "initial_state": {"attitude_deg": [0.0, 0.0, 0.0]},
        "open_loop": {"vehicle_wrench": [surge, 0.0, 0.0, 0.0, 0.0, 0.0], "start": 0.0},
        "simulation": {"duration": 1.0}}))
    result = uvms_pin.simulate(uvms_pin.load_system(tmp_path / "qp.yaml"))
    B = _hand_allocation()
    f_max, _ = _max_surge_force(B)
    assert (surge > f_max) is saturated
    summary = summarize(result)
    assert summary["thruster_saturation_fraction"] == (1.0 if saturated else 0.0)
    assert np.all(result.thrust_saturated == (1.0 if saturated else 0.0))
    assert np.all(result.thrust <= F_FWD + 1e-9) and np.all(result.thrust >= -F_REV - 1e-9)
