"""Force control schemes 1 and 2 (eq. 13, 14) and loss of contact (eq. 31), unit level."""

from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest

import uvms_pin
from uvms_pin.control.base import make_force_scheme
from uvms_pin.errors import ConfigError
from uvms_pin.runner import build_simulator
from uvms_pin.sim.measurement import Measurement

from ..conftest import CONFIGS

F_D = np.array([0.0, 0.0, 200.0])


def _measurement(system, force, t=0.0):
    state = system.initial_state()
    return Measurement(t, state.q_pin.copy(), state.v.copy(), np.asarray(force, dtype=float))


def test_scheme1_is_eq13_with_compensation(paper_system, rng):
    scheme = make_force_scheme(paper_system, "scheme1", {})
    scheme.reset(paper_system.initial_state())
    J = rng.normal(size=(3, paper_system.nv))
    x_dot = np.array([0.01, -0.02, 0.03])
    dt = 0.005
    f1, f2 = np.array([1.0, -2.0, 150.0]), np.array([0.5, 1.0, 180.0])
    scheme.compute(_measurement(paper_system, f1), J, x_dot, F_D, dt)
    out = scheme.compute(_measurement(paper_system, f2), J, x_dot, F_D, dt)
    integral = ((F_D - f1) + (F_D - f2)) * dt
    f_dot = 1e4 * np.array([0.0, 0.0, x_dot[2]])  # k_e n n^T x_dot, n = z
    u_F = f2 + 1.2 * (F_D - f2) - 0.1 * f_dot + 1.25 * integral
    np.testing.assert_allclose(out.tau_F, J.T @ u_F, rtol=1e-12)
    np.testing.assert_array_equal(out.zeta_F, 0.0)


def test_scheme2_is_eq14_with_compensation(paper_system, rng):
    scheme = make_force_scheme(paper_system, "scheme2", {"k_dim": [0.5, 0.2, 2.0]})
    scheme.reset(paper_system.initial_state())
    J = rng.normal(size=(3, paper_system.nv))
    x_dot = np.array([0.0, 0.0, -0.01])
    f = np.array([3.0, 0.0, 170.0])
    out = scheme.compute(_measurement(paper_system, f), J, x_dot, F_D, 0.005)
    f_dot = 1e4 * np.array([0.0, 0.0, x_dot[2]])
    u = 4e-4 * (F_D - f) - 1e-5 * f_dot + 4.8e-4 * (F_D - f) * 0.005
    K_dim = np.r_[[0.5] * 3, [0.2] * 3, [2.0] * 3]
    np.testing.assert_allclose(out.zeta_F, K_dim * (J.T @ u), rtol=1e-12)
    np.testing.assert_allclose(out.tau_F, J.T @ f, rtol=1e-12)  # +J^T f compensation


def test_integrator_resets_out_of_contact_with_hysteresis(paper_system):
    scheme = make_force_scheme(paper_system, "scheme1", {"contact_on": 2.0,
                                                        "contact_off": 0.5})
    scheme.reset(paper_system.initial_state())
    J = np.zeros((3, paper_system.nv))
    x_dot = np.zeros(3)

    def step(fz):
        scheme.compute(_measurement(paper_system, [0, 0, fz]), J, x_dot, F_D, 0.005)
        return scheme.in_contact, scheme.integral[2]

    assert step(0.0) == (False, 0.0)          # no contact: no integration
    assert step(1.0) == (False, 0.0)          # below contact_on
    in_contact, integral = step(100.0)
    assert in_contact and integral == pytest.approx(100.0 * 0.005)
    in_contact, integral = step(1.0)          # between the thresholds: still in contact
    assert in_contact and integral > 0.5
    in_contact, integral = step(0.1)          # lost: eq. 31 resets the integrator
    assert not in_contact and integral == 0.0
    assert scheme.resets == 1


def test_bad_force_params(paper_system):
    with pytest.raises(ConfigError, match="contact_off <= contact_on"):
        make_force_scheme(paper_system, "scheme1", {"contact_on": 0.1, "contact_off": 1.0})
    with pytest.raises(ConfigError, match=r"unknown key 'k_fpp'.*'k_fp'"):
        make_force_scheme(paper_system, "scheme2", {"k_fpp": 1.0})
    with pytest.raises(ConfigError, match=r"unknown force scheme 'scheme3'.*scheme1"):
        make_force_scheme(paper_system, "scheme3", {})


def test_k_dim_not_proportional_to_the_inverse_ik_weights_warns():
    """Eq. 14 with eq. 15's weighted inverse drifts unless K_dim = c W^-1 (issue 14); the
    shipped scheme-2 config chooses K_dim = 3 W^-1 and builds without a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        build_simulator(CONFIGS / "paper_scheme2.yaml")
    cfg = copy.deepcopy(dict(uvms_pin.load_config(CONFIGS / "paper_scheme2.yaml").raw))
    cfg["control"]["force_scheme"]["params"]["k_dim"] = [1.0, 1.0, 1.0]
    system = uvms_pin.load_system(uvms_pin.load_config(cfg, base_dir=CONFIGS))
    with pytest.warns(UserWarning, match=r"K_dim \[1.0\] is not proportional to the inverse "
                                         r"of the IK weights W \[1.0, 10.0\]"):
        build_simulator(system)
