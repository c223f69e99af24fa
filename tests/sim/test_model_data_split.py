"""Model/Data split down to the dynamics (issue 26, points 3 and 4): System holds models
only, its queries are safe from two threads at once, the DynamicsModel is built once per
System, and the hydrodynamic terms are a typed, frozen dataclass."""

from __future__ import annotations

import dataclasses
import sys
import threading

import numpy as np
import pytest
import yaml

import uvms_pin
from uvms_pin.errors import ConfigError
from uvms_pin.model.hydro_params import TERMS, HydroTerms
from uvms_pin.physics import dynamics as dynamics_mod
from uvms_pin.physics.hydrodynamics import HydroModel
from uvms_pin.sim.simulator import Simulator

from ..conftest import CONFIGS, load_quiet

#: a floor in reach (contact forces) and the free surface (submerged fractions)
SYSTEMS = ("bluerov2_alpha5_push.yaml", "bravo7_on_falcon.yaml")


@pytest.fixture(scope="module", params=SYSTEMS)
def system(request) -> uvms_pin.System:
    return load_quiet(CONFIGS / request.param)


def _states(system, n: int, seed: int) -> list[uvms_pin.State]:
    """States near the floor (z 1.5..3 m) and across the surface (z -0.5..1 m)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        z = rng.uniform(1.5, 3.0) if k % 2 else rng.uniform(-0.5, 1.0)
        eta = np.concatenate([rng.uniform(-1, 1, 2), [z], rng.uniform(-0.6, 0.6, 3)])
        q = rng.uniform(-1.0, 1.0, system.n_joints)
        v = rng.normal(0, 0.5, system.nv)
        out.append(system.state(eta, q, v[:6], v[6:]))
    return out


def _queries(system, state, tau) -> dict[str, np.ndarray]:
    ee = system.end_effector_frame
    return {
        "mass_matrix": system.mass_matrix(state),
        "bias_forces": system.bias_forces(state),
        "restoring_forces": system.restoring_forces(state),
        "forward_dynamics": system.forward_dynamics(state, tau, tip_force=[1.0, -2.0, 3.0]),
        "frame_placement": system.frame_placement(state, ee).homogeneous,
        "end_effector_position": system.end_effector_position(state),
        "end_effector_jacobian": system.end_effector_jacobian(state),
        "end_effector_jacobian_w": system.end_effector_jacobian_w(state),
        "contact_forces": system.contact_forces(state),
        "submerged_fractions": system.submerged_fractions(state),
    }


def test_queries_from_two_threads_are_bitwise_the_single_threaded_ones(system):
    states = _states(system, 8, seed=26)
    tau = np.linspace(-20.0, 20.0, system.nv)
    expected = [_queries(system, s, tau) for s in states]
    # the states reach what each system is here for: the floor, or the surface
    if system.hydro.free_surface:
        assert any(e["submerged_fractions"].min() < 1.0 for e in expected)
    else:
        assert any(np.any(e["contact_forces"]) for e in expected)
    failures: list[str] = []
    barrier = threading.Barrier(2)

    def worker(order: list[int]) -> None:
        barrier.wait()
        for _ in range(15):
            for i in order:
                got = _queries(system, states[i], tau)
                for name, want in expected[i].items():
                    if not np.array_equal(got[name], want):
                        failures.append(f"state {i}: {name}")

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)          # switch threads as often as possible
    try:
        threads = [threading.Thread(target=worker, args=(order,)) for order in
                   (list(range(len(states))), list(reversed(range(len(states)))))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert not failures, failures[:10]


def test_system_keeps_no_scratch(system):
    for name in ("_scratch", "_kinematics_data", "_outputs"):
        assert not hasattr(system, name)


def test_queries_take_a_data_and_refuse_another_systems(system, paper_system):
    state = _states(system, 1, seed=3)[0]
    dyn = system.new_dynamics()
    assert np.array_equal(system.mass_matrix(state, data=dyn), system.mass_matrix(state))
    data = system.model.createData()
    assert np.array_equal(system.end_effector_jacobian(state, data=data),
                          system.end_effector_jacobian(state))
    with pytest.raises(ValueError, match="another system"):
        system.mass_matrix(state, data=paper_system.new_dynamics())


def test_dynamics_model_is_built_once_per_system(system, monkeypatch):
    built = []
    init = dynamics_mod.DynamicsModel.__init__

    def counting(self, *args, **kwargs):
        built.append(self)
        init(self, *args, **kwargs)

    monkeypatch.setattr(dynamics_mod.DynamicsModel, "__init__", counting)
    dm = system.dynamics_model
    runs = [Simulator(system).start() for _ in range(2)]
    workspaces = [r.data.integrator.dynamics.workspace for r in runs]
    state = system.initial_state()
    system.mass_matrix(state)
    system.forward_dynamics(state, np.zeros(system.nv))
    assert built == []                              # no run or query rebuilt it
    assert all(w.dmodel is dm for w in workspaces)
    assert workspaces[0] is not workspaces[1]
    assert workspaces[0].data is not workspaces[1].data
    for name in ("MA_blk", "X_dual", "MA_joints"):
        assert getattr(workspaces[0], name) is getattr(dm, name)
        assert not getattr(dm, name).flags.writeable
    assert workspaces[0].hdata.L_buoyancy is workspaces[1].hdata.L_buoyancy \
        is dm.buoyancy_lever
    assert not dm.buoyancy_lever.flags.writeable


def test_a_standalone_dynamics_matches_one_on_the_shared_model(paper_system, rng):
    from uvms_pin.physics.dynamics import Dynamics

    from ..conftest import random_state

    s = paper_system
    own = Dynamics(s.model, s.hydro, s.contacts, tip_frame=s.end_effector_frame)
    shared = s.dynamics_model.create_data()
    assert own.dmodel is not s.dynamics_model
    for _ in range(3):
        st = random_state(s, rng, speed=1.0, max_angle=0.5)
        tau = rng.normal(0, 10, s.nv)
        a = own.evaluate(st.q_pin, st.v, tau, np.array([0.1, 0.2, 0.0])).copy()
        b = shared.evaluate(st.q_pin, st.v, tau, np.array([0.1, 0.2, 0.0]))
        assert np.array_equal(a, b)


# ----------------------------------------------------------------------------- terms
def test_terms_are_a_frozen_dataclass_and_effective_is_gone(paper_system):
    terms = paper_system.hydro.terms
    assert isinstance(terms, HydroTerms)
    assert tuple(f.name for f in dataclasses.fields(HydroTerms)) == TERMS
    with pytest.raises(dataclasses.FrozenInstanceError):
        terms.buoyancy = False
    assert not hasattr(HydroModel, "effective")


def test_terms_that_act_through_the_added_mass():
    assert HydroTerms().added_coriolis and HydroTerms().added_current
    off = HydroTerms(added_mass=False)
    assert not off.added_coriolis and not off.added_current
    assert off.added_mass_coriolis and off.current       # the switches as configured
    assert not HydroTerms(added_mass_coriolis=False).added_coriolis
    assert not HydroTerms(current=False).added_current


def test_a_mapping_of_terms_is_checked():
    assert HydroTerms.from_mapping({"weight": False}) == HydroTerms(weight=False)
    with pytest.raises(ConfigError, match="Did you mean 'buoyancy'"):
        HydroTerms.from_mapping({"bouyancy": False})
    with pytest.raises(ConfigError, match="Did you mean 'buoyancy'"):
        HydroModel([], np.zeros(0, dtype=int), 1025.0, 9.81, {"bouyancy": False})


def test_a_misspelt_term_in_a_config_is_a_config_error():
    cfg = yaml.safe_load((CONFIGS / "paper_case_study.yaml").read_text())
    cfg["system"].setdefault("hydrodynamics", {}).setdefault("terms", {})["bouyancy"] = False
    with pytest.raises(ConfigError, match=r"system\.hydrodynamics\.terms\.bouyancy.*"
                                          r"Did you mean 'buoyancy'"):
        uvms_pin.load_system(cfg, base_dir=CONFIGS)


def test_a_term_switched_off_in_a_config_reaches_the_model():
    cfg = yaml.safe_load((CONFIGS / "paper_case_study.yaml").read_text())
    cfg["system"].setdefault("hydrodynamics", {}).setdefault("terms", {})["buoyancy"] = False
    system = load_quiet_dict(cfg)
    assert system.hydro.terms == HydroTerms(buoyancy=False)
    assert not system.dynamics_model.buoyancy_lever.any()   # no buoyancy lever


def load_quiet_dict(cfg):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return uvms_pin.load_system(cfg, base_dir=CONFIGS)
