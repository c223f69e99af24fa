"""The paper's two runs, end to end, with the outcomes the paper reports (Section 4).

Forces are judged on the true contact force.  Steady state is [18, 20] s.
"""

from __future__ import annotations

import numpy as np
import pytest

from uvms_pin.analysis.metrics import contact_events, sign_flip_fraction
from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS

STEADY = 18.0


@pytest.fixture(scope="module")
def run1():
    return build_simulator(CONFIGS / "paper_scheme1.yaml").run()


@pytest.fixture(scope="module")
def run2():
    return build_simulator(CONFIGS / "paper_scheme2.yaml").run()


def _steady(result):
    return result.t >= STEADY


def _roll_ok(result):
    roll = np.degrees(result.eta[:, 3])
    assert abs(roll[0]) > 10.0                         # starts outside the range (eq. 35)
    assert np.all(np.abs(roll[result.t >= 3.0]) <= 10.0)


# ------------------------------------------------------------------ scheme 1 (Figs 5-6)

def test_scheme1_force_reaches_200N_by_5s_and_stays(run1):
    fz = run1.f_contact[:, 2]
    after = run1.t >= 5.0
    assert np.all(np.abs(fz[after] - 200.0) <= 2.0)
    assert np.abs(fz[_steady(run1)] - 200.0).max() <= 2.0


def test_scheme1_motion_errors_recovered(run1):
    err = run1.x_ee_ref - run1.x_ee
    assert np.abs(err[0, 0]) > 0.2 and np.abs(err[0, 1]) > 0.4   # a set-point: big at first
    assert np.abs(err[_steady(run1), :2]).max() < 0.01


def test_scheme1_roll_enters_range_by_3s(run1):
    _roll_ok(run1)


def test_scheme1_manipulability_kept(run1):
    assert np.degrees(np.abs(run1.q[:, 1])).min() > 30.0


# ------------------------------------------------------------------ scheme 2 (Figs 7-9)

def test_scheme2_hits_the_wall_at_about_3s(run2):
    wall = run2.meta["planes"].index("wall")
    first, _, _ = contact_events(np.linalg.norm(run2.f_planes[:, wall], axis=1), run2.t)
    assert first is not None and 2.5 <= first <= 3.5
    assert np.abs(run2.f_contact[:, 0]).max() > 2.0            # a transient along x_I


def test_scheme2_steady_forces(run2):
    f = run2.f_contact[_steady(run2)]
    assert np.abs(f[:, 0]).max() < 2.0
    assert np.abs(f[:, 2] - 200.0).max() < 2.0


def test_scheme2_x_error_is_the_wall_offset(run2):
    wall_x = 2.25                      # configs/paper_scheme2.yaml
    offset = 2.21 - wall_x
    err = (run2.x_ee_ref - run2.x_ee)[_steady(run2), 0]
    assert np.abs(err - offset).max() <= 0.005


def test_scheme2_vehicle_moves_about_10cm(run2):
    displacement = np.linalg.norm(run2.eta[:, :3] - run2.eta[0, :3], axis=1).max()
    assert 0.03 <= displacement <= 0.30


def test_scheme2_roll_recovered(run2):
    _roll_ok(run2)


# ------------------------------------------------------------------ both runs

@pytest.mark.parametrize("name", ["run1", "run2"])
def test_floor_contact_never_lost(name, request):
    result = request.getfixturevalue(name)
    floor = result.meta["planes"].index("floor")
    first, losses, _ = contact_events(np.linalg.norm(result.f_planes[:, floor], axis=1),
                                      result.t, hysteresis=1.0)
    assert first is not None and losses == 0


@pytest.mark.parametrize("name", ["run1", "run2"])
def test_inputs_are_smooth(name, request):
    result = request.getfixturevalue(name)
    assert sign_flip_fraction(result.tau, result.t, 0.5).max() < 0.10


@pytest.mark.parametrize("config", ["paper_scheme1_noisy.yaml", "paper_scheme2_noisy.yaml"])
def test_noisy_sensors_keep_the_true_force(config):
    result = build_simulator(CONFIGS / config).run()
    assert result.f_measured[:, 2].std() > 0.5                 # the noise is really there
    fz = result.f_contact[_steady(result), 2]
    assert np.abs(fz - 200.0).max() < 2.0


# ------------------------------------------------------------------ past the window: 60 s

LONG = 60.0
LAST = 55.0        # [55, 60] s: the steady state of a 60 s run


@pytest.fixture(scope="module")
def run1_long():
    return build_simulator(CONFIGS / "paper_scheme1.yaml").run(duration=LONG)


@pytest.fixture(scope="module")
def run2_long():
    return build_simulator(CONFIGS / "paper_scheme2.yaml").run(duration=LONG)


def _displacement(result):
    return np.linalg.norm(result.eta[:, :3] - result.eta[0, :3], axis=1)


def _mean_vehicle_speed(result, t_from: float) -> float:
    """Mean |nu_1| over [t_from, t_end] [m/s]."""
    return float(np.linalg.norm(result.nu[result.t >= t_from, :3], axis=1).mean())


def test_scheme2_vehicle_stops_drifting(run2_long):
    """The paper (Section 4): the vehicle recovers while the arm does the force task; it
    must not move for ever (issue 14: 3.8 mm/s for ever before the fix)."""
    t, d = run2_long.t, _displacement(run2_long)
    at_20 = d[np.searchsorted(t, 20.0)]
    assert np.all(d[t >= 20.0] <= at_20 + 0.001)
    assert d[-1] < d.max()
    assert _mean_vehicle_speed(run2_long, LAST) < 5e-4


def test_scheme2_steady_state_at_60s(run2_long):
    last = run2_long.t >= LAST
    f = run2_long.f_contact[last]
    assert np.abs(f[:, 2] - 200.0).max() <= 0.5
    assert np.abs(f[:, 0]).max() <= 0.5
    offset = 2.21 - 2.25                                       # x_d - wall (paper_scheme2)
    err = (run2_long.x_ee_ref - run2_long.x_ee)[last, 0]
    assert np.abs(err - offset).max() <= 0.005


@pytest.mark.parametrize("name", ["run1_long", "run2_long"])
def test_joints_stay_inside_their_limits(name, request, paper_system):
    result = request.getfixturevalue(name)
    margin = np.radians(5.0)
    lower = paper_system.model.lowerPositionLimit[7:] + margin
    upper = paper_system.model.upperPositionLimit[7:] - margin
    assert np.all((result.q >= lower) & (result.q <= upper))


def test_scheme1_vehicle_settles_and_its_outcomes_hold(run1_long):
    assert _mean_vehicle_speed(run1_long, LAST) < 5e-4
    last = run1_long.t >= LAST
    assert np.abs(run1_long.f_contact[last, 2] - 200.0).max() <= 2.0
    assert np.abs((run1_long.x_ee_ref - run1_long.x_ee)[last, :2]).max() < 0.01
    assert np.all(np.abs(np.degrees(run1_long.eta[run1_long.t >= 3.0, 3])) <= 10.0)
