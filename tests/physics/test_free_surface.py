"""The free surface z = 0 (NED): buoyancy, added mass and damping times the submerged
fraction of each body's bounding box (docs/physics.md, "Free surface")."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import uvms_pin
from uvms_pin.config import SimulationConfig
from uvms_pin.sim.simulator import Simulator

from ..bodies import body_config, body_urdf

RHO, G = 1025.0, 9.81
BOX = (1.0, 1.0, 0.5)                     # [m], height h = 0.5 m
H = BOX[2]
V = BOX[0] * BOX[1] * BOX[2]              # 0.25 m^3
F_EQ = 0.6                                # Archimedes: rho g V f = m g
MASS = RHO * V * F_EQ                     # 153.75 kg
HYDRO = {"volume": V, "center_of_buoyancy": [0, 0, 0],
         "added_mass": [100, 100, 150, 10, 10, 10],
         "linear_damping": [800] * 6, "quadratic_damping": [200] * 6}


def _buoyant_box(tmp_path, free_surface=True, mass=MASS, **system):
    urdf = body_urdf(tmp_path / "box.urdf", mass, (0, 0, 0.1), (20, 20, 25, 0, 0, 0),
                     box=BOX)
    cfg = body_config(urdf, dict(HYDRO), **system)
    cfg["system"]["hydrodynamics"]["free_surface"] = free_surface
    return cfg


def test_positively_buoyant_box_floats_at_archimedes_draft(tmp_path):
    system = uvms_pin.load_system(_buoyant_box(tmp_path))
    state = system.state(np.array([0, 0, 2.0, 0, 0, 0]))   # released at 2 m depth
    sim = Simulator(system, config=SimulationConfig(dt=1e-3, duration=40.0))
    result = sim.run(state)
    z = result.eta[:, 2]
    # bounding-box model: the bottom is f h below the surface, the centre at f h - h/2
    z_eq = F_EQ * H - H / 2
    assert abs(z[-1] - z_eq) < 1e-3, (z[-1], z_eq)
    assert np.abs(result.v[-1]).max() < 1e-3
    # it never rises more than its own height above the surface (not even its bottom)
    assert z.min() > -H / 2
    assert (z + H / 2).min() > -H


def test_fully_submerged_is_bitwise_unchanged(tmp_path):
    """A fraction of 1 leaves every number as without the surface."""
    on = uvms_pin.load_system(_buoyant_box(tmp_path, True))
    off = uvms_pin.load_system(_buoyant_box(tmp_path, False))
    rng = np.random.default_rng(3)
    for depth in (0.25, 0.26, 3.0, 50.0):
        eta = np.concatenate([[rng.normal(), rng.normal(), depth], [0.0, 0.0, 0.3]])
        if depth < 1:
            eta[3:] = 0.0  # upright: the box's top at exactly z = depth - h/2 >= 0
        state = on.state(eta, nu=rng.normal(0, 0.5, 6))
        tau = rng.normal(0, 50, 6)
        a = on.forward_dynamics(state, tau)
        b = off.forward_dynamics(state, tau)
        assert np.array_equal(a, b)


def test_partial_fraction_scales_every_term(tmp_path):
    """At the surface, M = M_RB + f M_A and every hydrodynamic wrench is times f."""
    on = uvms_pin.load_system(_buoyant_box(tmp_path, True, mass=100.0))
    off = uvms_pin.load_system(_buoyant_box(tmp_path, False, mass=100.0))
    state = on.state(np.array([0, 0, 0.05, 0, 0, 0]), nu=np.array([0.2, -0.1, 0.3,
                                                                 0.1, 0.05, -0.2]))
    f = (0.05 + H / 2) / H
    M_on, M_off = on.mass_matrix(state), off.mass_matrix(state)
    M_A = np.diag(HYDRO["added_mass"]).astype(float)
    np.testing.assert_allclose(M_on, M_off - (1 - f) * M_A, rtol=1e-12, atol=1e-9)
    # hydrodynamic bias: rnea with the weight only, plus f times the rest
    dyn_on, dyn_off = on.new_dynamics(), off.new_dynamics()
    q, v = state.q_pin, state.v
    hydro_off = dyn_off.bias_forces(q, v, None)
    hydro_on = dyn_on.bias_forces(q, v, None)
    assert dyn_on.fraction[0] == pytest.approx(f, rel=1e-12)
    weight_only = uvms_pin.load_system(_buoyant_box(tmp_path, False, mass=100.0,
                                                    hydrodynamics={
                                                        "estimate_missing": False,
                                                        "links": {"body": {"volume": 0.0}}}))
    rigid = weight_only.new_dynamics().bias_forces(q, v, None)
    np.testing.assert_allclose(hydro_on - rigid, f * (hydro_off - rigid), rtol=1e-10,
                               atol=1e-9)


def test_partial_added_mass_on_shared_joints_is_each_body_times_its_fraction():
    """The Falcon carrying the Bravo 7 at the surface (16 bodies on 7 joints, links merged
    into their joints): M - M_RB = sum_b f_b J_b^T M_A,b J_b, with J_b from Pinocchio's
    getFrameJacobian and f_b the bodies' fractions at that q, some of them partial."""
    import pinocchio as pin

    from uvms_pin.errors import UrdfRepairWarning

    from ..conftest import ROOT

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UrdfRepairWarning)
        system = uvms_pin.load_system(ROOT / "configs" / "bravo7_on_falcon.yaml")
    dyn = system.new_dynamics()
    start = system.initial_state()
    for depth in (0.2, 0.5):
        eta = start.eta.copy()
        eta[2] = depth
        q = system.state(eta, start.q).q_pin
        M = dyn.mass_matrix(q)
        fractions = dyn.fraction.copy()
        assert dyn.partial and np.any((fractions > 0.0) & (fractions < 1.0))
        J_b = [pin.getFrameJacobian(dyn.model, dyn.data, f, pin.LOCAL) for f in dyn.frame_ids]
        added = sum(f * J.T @ M_A @ J
                    for f, J, M_A in zip(fractions, J_b, system.hydro.M_A, strict=True))
        rigid = pin.crba(dyn.model, dyn.model.createData(), q)
        rigid = np.triu(rigid) + np.triu(rigid, 1).T
        np.testing.assert_allclose(M - rigid, added, rtol=0, atol=1e-12 * np.abs(added).max())


def test_tilted_box_fraction_uses_vertical_extent(tmp_path):
    system = uvms_pin.load_system(_buoyant_box(tmp_path))
    dyn = system.new_dynamics()
    roll = np.radians(30.0)
    state = system.state(np.array([0, 0, 0.1, roll, 0, 0]))
    dyn.mass_matrix(state.q_pin)
    h = 0.5 * BOX[1] * abs(np.sin(roll)) + 0.5 * BOX[2] * abs(np.cos(roll))
    assert dyn.fraction[0] == pytest.approx((0.1 + h) / (2 * h), rel=1e-12)


@pytest.mark.parametrize("free_surface", [True, False])
def test_leaving_the_water_warns_once(tmp_path, free_surface):
    # surface off: buoyancy lifts it for ever; on: a thrust of 3000 N up throws it out
    open_loop = {"vehicle_wrench": [0, 0, -3000.0, 0, 0, 0], "stop": 2.0} if free_surface \
        else None
    cfg = _buoyant_box(tmp_path, free_surface)
    cfg["name"] = "leaves_the_water"
    if open_loop is not None:
        cfg["open_loop"] = open_loop
    system = uvms_pin.load_system(cfg)
    sim = Simulator(system, config=SimulationConfig(dt=1e-3, duration=6.0))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = sim.run(system.state(np.array([0, 0, 1.0, 0, 0, 0])))
    out = [w for w in caught if "out of the water" in str(w.message)]
    assert len(out) == 1, [str(w.message) for w in caught]
    assert issubclass(out[0].category, UserWarning)
    message = str(out[0].message)
    assert "leaves_the_water" in message and "t = " in message
    assert ("free_surface is off" in message) == (not free_surface)
    assert result.eta[:, 2].min() < -H / 2


def test_staying_in_the_water_does_not_warn(tmp_path):
    system = uvms_pin.load_system(_buoyant_box(tmp_path))
    sim = Simulator(system, config=SimulationConfig(dt=1e-3, duration=3.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim.run(system.state(np.array([0, 0, 0.5, 0, 0, 0])))
