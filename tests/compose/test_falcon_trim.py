"""The README's Falcon example made physical (issue 16, 6): configs/bravo7_on_falcon.yaml.

(a) Trim: W and B from the model's masses and the bodies' displaced volumes agree with the
System's restoring force at rest, |W - B| <= 2 % of W, slightly positive, and the lead is
what makes it so (the same config without ``ballast`` is 21 % positive).
(b) A 30 s run: the vehicle stays fully under the free surface, and its depth drifts less
than the sliding-mode controller's static offset for the residual restoring error.
"""

from __future__ import annotations

import copy
import math
import warnings

import numpy as np
import pinocchio as pin
import pytest

import uvms_pin
from uvms_pin.control.motion import per_dof, restoring_parameters
from uvms_pin.errors import UrdfRepairWarning
from uvms_pin.model.composition import LEAD_DENSITY
from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS

FALCON = CONFIGS / "bravo7_on_falcon.yaml"
TRIM = 0.02                       # the target: |W - B| <= 2 % of W


def _load(config) -> uvms_pin.System:
    """Load with every warning an error but the Falcon URDF's two repaired defects."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", UrdfRepairWarning)
        return uvms_pin.load_system(config)


def test_the_falcon_urdfs_defects_are_reported_as_repairs():
    """example-robot-data's falcon.urdf has a massless link joined to nothing and a fixed
    joint to a missing link: both are dropped, each with a UrdfRepairWarning naming it."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        uvms_pin.load_system(FALCON)
    repairs = [str(w.message) for w in caught if w.category is UrdfRepairWarning]
    assert len(repairs) == 2 and all("falcon.urdf" in m for m in repairs), repairs
    assert any("'top_propeller'" in m for m in repairs)
    assert any("Z_propeller" in m for m in repairs)
    assert all(w.category is UrdfRepairWarning for w in caught), [w.message for w in caught]


def _without_ballast() -> dict:
    raw = copy.deepcopy(dict(uvms_pin.load_config(FALCON).raw))
    del raw["system"]["ballast"]
    return raw


def _weight_and_buoyancy(system) -> tuple[float, float]:
    """W = g sum_b m_b (Pinocchio's inertias) and B = rho g sum_b V_b (the bodies' volumes)."""
    g = system.config.system.gravity
    weight = g * sum(inertia.mass for inertia in system.model.inertias)
    buoyancy = system.hydro.rho * g * sum(body.volume for body in system.hydro.bodies)
    return weight, buoyancy


def _net_heave(system) -> float:
    """W - B from the System's g(q, R) at rest, level, at the start's joints: g is on the
    left of eq. 6 (M zeta_dot + ... + g = tau), so its heave entry is -(W - B) (NED)."""
    start = system.initial_state()
    level = system.state([0.0, 0.0, 10.0, 0.0, 0.0, 0.0], start.q_pin[7:])
    g_rest = system.restoring_forces(level)
    np.testing.assert_allclose(g_rest[:2], 0.0, atol=1e-9)   # no horizontal force when level
    return -float(g_rest[2])


def test_the_lead_trims_the_falcon_to_within_two_percent():
    trimmed, bare = _load(FALCON), _load(_without_ballast())
    w, b = _weight_and_buoyancy(trimmed)
    w0, b0 = _weight_and_buoyancy(bare)
    # two computations of W - B agree: the masses and volumes, and the dynamics' g(q, R)
    assert _net_heave(trimmed) == pytest.approx(w - b, rel=1e-9)
    assert _net_heave(bare) == pytest.approx(w0 - b0, rel=1e-9)
    assert abs(w - b) <= TRIM * w                  # trimmed: within 2 % of neutral
    assert b > w                                   # and slightly positive, as ROVs are
    assert b0 - w0 > TRIM * w0                     # untrimmed it floats: 21 % of W
    # the difference is the lead: each weight adds m g and rho g m / 11340 of buoyancy
    g, rho = trimmed.config.system.gravity, trimmed.hydro.rho
    lead = trimmed.config.system.ballast
    assert lead and all(weight.volume is None for weight in lead)      # all lead
    mass = sum(weight.mass for weight in lead)
    assert w - w0 == pytest.approx(mass * g, rel=1e-12)
    assert b - b0 == pytest.approx(rho * g * mass / LEAD_DENSITY, rel=1e-9)


def test_a_ballast_weight_is_a_link_with_its_mass_inertia_and_buoyancy():
    system = _load(FALCON)
    weight = system.config.system.ballast[0]
    body = next(b for b in system.hydro.bodies if b.link == weight.name)
    volume = weight.mass / LEAD_DENSITY
    assert body.volume == pytest.approx(volume, rel=1e-12)
    np.testing.assert_allclose(body.center_of_buoyancy, 0.0, atol=1e-15)
    placement = system.frame_placement(system.state(np.zeros(6), np.zeros(6)), weight.name)
    np.testing.assert_allclose(placement.translation, weight.xyz, atol=1e-12)
    # merged into the vehicle's body: the solid sphere's 2/5 m r^2 about its centre
    radius = (3.0 * volume / (4.0 * math.pi)) ** (1.0 / 3.0)
    frame = system.model.frames[system.uvms.frame_id(weight.name)]
    inertia = pin.Inertia(weight.mass, np.zeros(3), 0.4 * weight.mass * radius ** 2 * np.eye(3))
    bare_vehicle = _load(_without_ballast()).model.inertias[frame.parentJoint]
    np.testing.assert_allclose(
        system.model.inertias[frame.parentJoint].matrix(),
        (bare_vehicle + frame.placement.act(inertia)).matrix(), atol=1e-9)


def test_the_trimmed_falcon_holds_its_depth_under_water():
    """30 s of station keeping.  The depth bound is the sliding-mode law's static offset.

    tau = K_D s + g_hat + K sat(s / gamma) with s = zeta~ + Lambda e: at rest (zeta = 0,
    reference still) tau = g, so K_D s + K sat = g - g_hat = Delta and e_k = s_k / lambda_k,
    |e_k| <= |Delta_k| / (lambda_k K_D,k) (K sat only stiffens).  g_hat's parameters carry a
    relative error of at most eps (``restoring_error``), so the vehicle's linear entries of
    Delta are at most eps sum_i |W_i - B_i| over the bodies (net weights are forces, whatever
    the attitude; moment parameters add none), and |z - z_0| <= |e_1..3|.  The approach is
    a second-order step response per axis, M e'' + (K_D + D) e' + lambda K_D e = Delta with
    K_D = k_d M: damping ratio >= sqrt(k_d / (4 lambda)), whose overshoot is added.  The IK's
    vehicle_position task then moves the reference to take the offset out.
    """
    system = _load(FALCON)
    simulator = build_simulator(system)
    motion = simulator.controller.motion
    start = system.initial_state()
    eps = motion.params.restoring_error
    net = np.abs(restoring_parameters(system)[:, 0])          # |W_i - B_i| per body [N]
    assert motion.params.gain_scaling == "inertia"          # K_D = k_d diag M(q_0)
    k_d = per_dof(motion.name, "k_d", motion.params.k_d, system.n_joints)[:3]
    lam = per_dof(motion.name, "lambda_s", motion.params.lambda_s, system.n_joints)[:3]
    inertia = np.diag(system.mass_matrix(start))[:3]
    offset = eps * net.sum() / np.min(lam * k_d * inertia)
    zeta = np.min(np.sqrt(k_d / (4.0 * lam)))
    overshoot = math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta ** 2)) if zeta < 1 else 0.0
    bound = offset * (1.0 + overshoot)
    with warnings.catch_warnings():
        warnings.simplefilter("error")                       # no "out of the water" warning
        result = simulator.run()
    assert result.t[-1] == pytest.approx(30.0)
    depth = result.eta[:, 2]
    # fully submerged throughout: below this depth of the free flyer no body can reach z = 0
    deep = system.new_dynamics().surface.deep_depth
    assert np.all(depth > deep), (depth.min(), deep)
    assert np.all(depth > 0.0)
    drift = np.abs(depth - start.q_pin[2])
    assert drift.max() <= bound, (drift.max(), bound)
