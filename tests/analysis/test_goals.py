"""Goals (issue 23, section 4-5): each judged against a hand-built record, the CLI's
PASS/FAIL lines and exit code 3, the primary task's one target, and `key: null`."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

import uvms_pin
import uvms_pin.analysis.metrics
import uvms_pin.config.shipped
import uvms_pin.runner
from uvms_pin.analysis.goals import EXIT_GOALS_FAILED, evaluate_goals, run_warnings
from uvms_pin.cli import main
from uvms_pin.config.goal_schema import (
    AttitudeWithinGoal,
    ForceGoal,
    GoalsConfig,
    SettlesGoal,
    StationGoal,
    TrackingGoal,
)
from uvms_pin.errors import ConfigError
from uvms_pin.sim.results import Result

from ..conftest import CONFIGS


def _record(n: int = 101, duration: float = 10.0) -> Result:
    """A still vehicle at [0, 0, 2], the end effector on its reference, no force."""
    t = np.linspace(0.0, duration, n)
    eta = np.zeros((n, 6))
    eta[:, 2] = 2.0
    arrays = {"t": t, "eta": eta, "nu": np.zeros((n, 6)), "f_contact": np.zeros((n, 3)),
              "x_ee": np.zeros((n, 3)), "x_ee_ref": np.zeros((n, 3))}
    return Result(arrays)


def _one(goals: GoalsConfig, result: Result, **kw):
    (outcome,) = evaluate_goals(goals, result, **kw)
    return outcome


def test_force_goal_is_the_largest_vector_error_over_the_window():
    """f = 10 N down plus 0.3 N along x during the last 2 s but one sample of 0.5 N: the
    off-axis component counts (|f - f_t|), and only inside the window."""
    r = _record()
    r.f_contact[:, 2] = 10.0
    r.f_contact[r.t >= 8.0, 0] = 0.3
    r.f_contact[10, 0] = 5.0                      # t = 1 s: outside the window
    goal = GoalsConfig(force=ForceGoal(target_n=10.0, tolerance_n=0.2, window_s=2.0))
    out = _one(goal, r, mission_force=(0.0, 0.0, 25.0))   # only f_d's direction matters
    assert out.measured == pytest.approx(0.3) and not out.passed
    r.f_contact[r.t >= 8.0, 0] = 0.1
    assert _one(goal, r, mission_force=(0.0, 0.0, 25.0)).passed


def test_station_goal_position_and_geodesic_attitude():
    """A 3 cm excursion at t = 4 s and a yaw of 2 deg with a roll of 2 deg: the attitude is
    the angle of R_0^T R, not the largest Euler angle (about 2.83 deg)."""
    r = _record()
    r.eta[40, 0] = 0.03
    r.eta[50, 3] = math.radians(2.0)
    r.eta[50, 5] = math.radians(2.0)
    goals = GoalsConfig(station=StationGoal(position_m=0.05, attitude_deg=2.5))
    pos, att = evaluate_goals(goals, r)
    assert pos.measured == pytest.approx(0.03) and pos.passed
    R = uvms_pin.physics.kinematics.euler_to_rotation(np.radians([2.0, 0.0, 2.0]))
    angle = math.degrees(math.acos((np.trace(R) - 1) / 2))
    assert att.measured == pytest.approx(angle, rel=1e-9) and angle > 2.8 and not att.passed
    # the excursion is before a 5 s window; a given target moves the station
    late = GoalsConfig(station=StationGoal(position_m=0.01, window_s=5.0))
    assert _one(late, r).passed
    moved = GoalsConfig(station=StationGoal(position_m=0.01, target_position_m=(0, 0, 2.5)))
    assert _one(moved, r).measured == pytest.approx(math.hypot(0.5, 0.03))


def test_tracking_settles_attitude_and_saturation_goals():
    r = _record()
    r.x_ee[:, 0] = 0.04                           # an x error (a wall), none in y
    r.nu[r.t >= 5.0, 0] = 2e-3                    # 2 mm/s from 5 s
    r.eta[:, 3] = math.radians(12.0)
    r.eta[r.t >= 3.0, 3] = math.radians(9.0)
    tracking = GoalsConfig(tracking=TrackingGoal(position_m=0.005, axes="y"))
    assert _one(tracking, r).passed
    assert not _one(GoalsConfig(tracking=TrackingGoal(position_m=0.005)), r).passed
    settles = _one(GoalsConfig(settles=SettlesGoal(speed_mm_s=1.0, after_s=5.0)), r)
    assert settles.measured == pytest.approx(2.0) and not settles.passed
    attitude = GoalsConfig(attitude_within=AttitudeWithinGoal(limit_deg=10.0, after_s=3.0))
    assert _one(attitude, r).measured == pytest.approx(9.0)
    early = GoalsConfig(attitude_within=AttitudeWithinGoal(limit_deg=10.0, after_s=0.0))
    assert not _one(early, r).passed
    sat = GoalsConfig(max_saturation_fraction=0.2)
    assert _one(sat, r, saturation_fraction=0.25).measured == pytest.approx(25.0)
    assert not _one(sat, r, saturation_fraction=0.25).passed
    assert _one(sat, r, saturation_fraction=0.0).passed


def test_run_warnings_whatever_the_goals():
    r = _record()
    assert run_warnings(r, 0.0, controlled=True) == []
    r.eta[30, 4] = math.radians(-53.0)
    r.nu[r.t >= 5.0, 0] = 0.014
    texts = run_warnings(r, 0.93, controlled=True)
    assert len(texts) == 3
    assert "93 %" in texts[0] and "pitch reached -53.0 deg" in texts[1] and "14.0 mm/s" in texts[2]
    # an open-loop run is not expected to stand still
    assert len(run_warnings(r, 0.0, controlled=False)) == 1


def _hover(tmp_path, name: str, **extra) -> str:
    data = {"extends": str(CONFIGS / "bluerov2_alpha5_hover.yaml"), "name": name,
            "simulation": {"duration": 2.0}, "goals": None}
    data.update(extra)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_run_prints_pass_and_fail_and_exits_3(tmp_path, capsys):
    """A goal the hover cannot meet (at rest below 1e-6 mm/s after 1 s) fails: a FAIL
    line, summary.json's goal record, exit 3; the results are written all the same."""
    config = _hover(tmp_path, "hover_strict", goals={
        "station": {"position_m": 0.05, "attitude_deg": 3.0},
        "settles": {"speed_mm_s": 1.0e-6, "after_s": 1.0},
        "max_saturation_fraction": None})
    out = tmp_path / "out"
    code = main(["run", config, "--out", str(out), "--quiet"])
    text = capsys.readouterr()
    assert code == EXIT_GOALS_FAILED
    assert "FAIL settles" in text.out and "PASS station position" not in text.out
    assert "goals missed by hover_strict (exit 3)" in text.err
    summary = json.loads((out / "summary.json").read_text())
    records = {g["name"]: g for g in summary["goals"]}
    assert set(records) == {"station position", "station attitude", "settles"}
    assert records["station position"]["passed"] and not records["settles"]["passed"]
    assert records["settles"]["target"] == 1.0e-6
    assert (out / "results.npz").is_file()
    passing = _hover(tmp_path, "hover_ok", goals={"settles": None})   # the rest inherited
    assert main(["run", passing, "--out", str(tmp_path / "ok")]) == 0
    assert "PASS station position" in capsys.readouterr().out


def test_open_loop_runs_write_figures_and_summary(tmp_path):
    """An open-loop run writes the figures that apply and a summary (no goals given)."""
    written = uvms_pin.runner.run_config(
        _hover(tmp_path, "hover_open", control=None,
               open_loop={"vehicle_wrench": [0.0] * 6}), tmp_path / "ol", progress=False)
    names = {p.name for p in written}
    assert {"results.npz", "summary.json"} <= names and any(n.endswith(".png") for n in names)
    assert json.loads((tmp_path / "ol" / "summary.json").read_text())["goals"] == []


def test_an_ik_target_and_a_mission_position_for_one_task_is_an_error(tmp_path):
    """The hover's first level targets [0, 0, 2]; a child that moves the level's target but
    inherits the mission position names both; `position: null` takes the level's."""
    levels = uvms_pin.load_config(CONFIGS / "bluerov2_alpha5_hover.yaml").raw["control"][
        "ik"]["levels"]
    moved = [dict(levels[0], params=dict(levels[0]["params"], target=[0.0, 0.0, 3.0])),
             *levels[1:]]
    config = _hover(tmp_path, "hover_two_targets", control={"ik": {"levels": moved}})
    with pytest.raises(ConfigError) as err:
        uvms_pin.load_config(config)
    assert "control.ik.levels[0].params.target is [0.0, 0.0, 3.0]" in str(err.value)
    assert "control.mission.position is [0.0, 0.0, 2.0]" in str(err.value)
    config = _hover(tmp_path, "hover_level_target",
                    control={"ik": {"levels": moved}, "mission": {"position": None}})
    loop = uvms_pin.runner.build_simulator(config).controller
    np.testing.assert_array_equal(loop.x_desired, [0.0, 0.0, 3.0])


def test_null_deletes_an_inherited_key_and_known_keys_are_the_users(tmp_path):
    """`key: null` under `extends:` deletes the base's key (its default applies); an
    unknown key lists only keys a file may set."""
    cfg = uvms_pin.load_config(_hover(tmp_path, "hover_no_goals", goals=None))
    assert cfg.goals == GoalsConfig()
    cfg = uvms_pin.load_config(_hover(tmp_path, "hover_default_current",
                                      system={"current": None}))
    assert cfg.system.current.velocity == (0.0, 0.0, 0.0)
    with pytest.raises(ConfigError) as err:
        uvms_pin.load_config(_hover(tmp_path, "hover_typo", goal={}))
    message = str(err.value)
    assert "unknown key 'goal'" in message and "'goals'" in message
    for internal in ("raw", "source_file", "base_dir"):
        assert f"'{internal}'" not in message


@pytest.mark.parametrize("name", uvms_pin.config.shipped.shipped_names())
def test_every_shipped_config_declares_its_goals_and_meets_them(name):
    """Each shipped config says what success is (its own `goals:`, or its base's), and a
    run of it meets every goal with no end-of-run warning beyond the ones its physics
    explains (the paper's release pitches 35 deg under the arm's weight)."""
    import warnings

    from uvms_pin.outputs.run_report import RunWarning, judge_run
    from uvms_pin.runner import build_simulator

    path = uvms_pin.config.shipped.shipped_config(name)
    chain = [path]
    while "extends" in (data := yaml.safe_load(chain[-1].read_text())):
        chain.append(chain[-1].parent / data["extends"])
    assert any("goals" in yaml.safe_load(p.read_text()) for p in chain), name
    simulator = build_simulator(path)
    result = simulator.run()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        outcomes = judge_run(simulator.system, result, uvms_pin.analysis.metrics.summarize(result))
    failed = [o.line() for o in outcomes if not o.passed]
    assert not failed, failed
    expected = {"paper_release": 1, "bravo7_on_paper_box": 1}.get(name, 0)
    assert len([w for w in caught if w.category is RunWarning]) == expected, [
        str(w.message) for w in caught]


def test_one_vocabulary_and_a_readable_result():
    """State.q is the joints (as Result.q and System.state(q=)); State.joints warns; a
    Result lists its arrays in dir() and has a one-line repr."""
    system = uvms_pin.load_system(CONFIGS / "paper_case_study.yaml")
    state = system.initial_state()
    np.testing.assert_allclose(np.degrees(state.q), [46.0, -89.0, -44.0])
    with pytest.warns(DeprecationWarning, match="State.q"):
        np.testing.assert_array_equal(state.joints, state.q)
    result = uvms_pin.simulate(system, duration=0.05)
    np.testing.assert_array_equal(result.q[0], state.q)
    assert {"eta", "q", "nu", "f_contact", "save"} <= set(dir(result))
    text = repr(result)
    assert "\n" not in text and len(text) < 160 and "0.05 s" in text, text


def test_summary_keys_carry_units_and_old_names_still_read():
    """Every numeric summary key ends in its unit (or is a count, a fraction, a ratio);
    an old summary upgrades; an old name in a campaign criterion reads, converted."""
    from uvms_pin.analysis.metrics import summarize, upgrade_summary
    from uvms_pin.campaign.criteria import parse_criterion

    system = uvms_pin.load_system(CONFIGS / "paper_case_study.yaml")
    summary = summarize(uvms_pin.simulate(system, duration=0.1))
    unitless = {"force_axis", "contacts", "tau_sign_flip_fraction_max", "real_time_factor",
                "thruster_saturation_fraction", "goals"}
    units = ("_m", "_s", "_n", "_deg", "_mm_s")
    assert all(k.endswith(units) or k in unitless for k in summary), sorted(summary)
    old = {"steady_vehicle_speed": 2e-4, "peak_force_N": 5.0,
           "contacts": {"floor": {"peak_N": 3.0, "losses": 0}}, "vehicle_displacement_end": 0.1}
    new = upgrade_summary(old)
    assert new["steady_vehicle_speed_mm_s"] == pytest.approx(0.2) and new["peak_force_n"] == 5
    assert new["contacts"]["floor"] == {"peak_n": 3.0, "losses": 0}
    assert new["vehicle_displacement_end_m"] == 0.1
    with pytest.warns(DeprecationWarning, match="steady_vehicle_speed_mm_s"):
        criterion = parse_criterion("settles", "steady_vehicle_speed < 5e-4", "c.yaml")
    assert criterion.metrics == ("steady_vehicle_speed_mm_s",)
    assert criterion({"steady_vehicle_speed_mm_s": 0.4})
    assert not criterion({"steady_vehicle_speed_mm_s": 0.6})
    with pytest.warns(DeprecationWarning):
        floor = parse_criterion("peak", "contacts.floor.peak_N < 10", "c.yaml")
    assert floor.metrics == ("contacts.floor.peak_n",)


def test_a_shortened_run_judges_what_it_has(tmp_path, capsys):
    """The hover's goals under a 2 s run: `check` warns that settles (after 20 s) cannot be
    judged; the run judges it failed (NaN, exit 3), the station over the 2 s it has."""
    data = {"extends": str(CONFIGS / "bluerov2_alpha5_hover.yaml"), "name": "hover_short",
            "simulation": {"duration": 2.0}}
    config = tmp_path / "hover_short.yaml"
    config.write_text(yaml.safe_dump(data))
    assert main(["check", str(config)]) == 0
    assert "goals.settles.after_s = 20 s is not before the run's end" in capsys.readouterr().out
    assert main(["run", str(config), "--out", str(tmp_path / "o"), "--quiet"]) == 3
    records = {g["name"]: g for g in json.loads((tmp_path / "o" / "summary.json").read_text())[
        "goals"]}
    assert records["station position"]["passed"]
    assert not records["settles"]["passed"] and math.isnan(records["settles"]["measured"])
