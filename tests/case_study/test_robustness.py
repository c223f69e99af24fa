"""Robustness of the schemes (Sections 3.5, 3.6) and the role of the tertiary task."""

from __future__ import annotations

import numpy as np
import pytest

import uvms_pin
from uvms_pin.analysis.metrics import contact_events
from uvms_pin.config import deep_merge
from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS


def _run(config_name: str, override: dict, duration: float | None = None):
    raw = deep_merge(uvms_pin.load_config(CONFIGS / config_name).raw, override)
    raw["system"]["vehicle"] = {"urdf": str(CONFIGS.parent / "urdf" / "uvms_paper.urdf")}
    if duration is not None:
        raw = deep_merge(raw, {"simulation": {"duration": duration}})
    return build_simulator(raw).run()


def test_force_outside_the_range_of_K_drifts():
    """f_d not parallel to n: no reaction along x, so the end-effector drifts (Sec. 3.5)."""
    result = _run("paper_scheme1.yaml", {"control": {"mission": {"force": [40.0, 0.0, 200.0]}}},
                  duration=12.0)
    drift = np.abs(result.x_ee[:, 0] - result.x_ee[0, 0]).max()
    assert drift > 0.10
    # the reachable component is still controlled
    assert abs(result.f_contact[-1, 2] - 200.0) < 10.0


def test_unexpected_wall_with_scheme1_and_sliding_mode():
    wall = {"name": "wall", "point": [2.25, 0.0, 0.0], "normal": [-1.0, 0.0, 0.0],
            "stiffness": 1.0e4}
    floor = {"name": "floor", "point": [0.0, 0.0, 1.0], "normal": [0.0, 0.0, 1.0],
             "stiffness": 1.0e4}
    result = _run("paper_scheme1.yaml", {"system": {"contacts": [floor, wall]}})
    steady = result.t >= 18.0
    assert np.abs(result.f_contact[:, 0]).max() > 2.0     # the wall was hit
    assert np.abs(result.f_contact[steady, 0]).max() < 5.0
    assert np.abs(result.f_contact[steady, 2] - 200.0).max() < 2.0


def _recontact_peak(reset: bool) -> tuple[float, int]:
    floor = {"name": "floor", "point": [0.0, 0.0, 1.0], "normal": [0.0, 0.0, 1.0],
             "stiffness": 1.0e4, "move_time": 8.0, "move_offset": [0.0, 0.0, 0.04]}
    result = _run("paper_scheme1.yaml", {
        "system": {"contacts": [floor]},
        "control": {"force_scheme": {"params": {"reset_integrator": reset}}}}, duration=14.0)
    norm = np.linalg.norm(result.f_contact, axis=1)
    _, losses, recontacts = contact_events(norm, result.t)
    after = result.t > 8.0
    assert losses >= 1 and recontacts >= 1                # the step really breaks contact
    resets = int(np.sum(np.diff(result.force_in_contact[:, 0]) < 0))
    return float(norm[after].max()), resets


def test_loss_of_contact_uses_the_integrator_reset():
    with_reset, resets = _recontact_peak(True)
    without_reset, _ = _recontact_peak(False)
    assert resets >= 1
    assert with_reset < 1.25 * 200.0
    assert with_reset < without_reset - 10.0


@pytest.mark.parametrize("target_x", [4.2])
def test_tertiary_task_keeps_manipulability(target_x):
    base = uvms_pin.load_config(CONFIGS / "paper_scheme1.yaml").raw
    two_levels = list(base["control"]["ik"]["levels"])[:2]
    common = {"control": {"mission": {"position": [target_x, 0.0, 1.0]}}}
    with_task = _run("paper_scheme1.yaml", common, duration=12.0)
    without = _run("paper_scheme1.yaml", deep_merge(common, {
        "control": {"ik": {"levels": two_levels}}}), duration=12.0)
    q2_with = np.degrees(np.abs(with_task.q[:, 1])).min()
    q2_without = np.degrees(np.abs(without.q[:, 1])).min()
    assert q2_with > q2_without + 5.0


def test_another_arm_does_force_control():
    """The Reach Bravo 7 on the paper's box: scheme 1 with inertia-scaled sliding mode."""
    result = build_simulator(CONFIGS / "bravo7_on_paper_box.yaml").run()
    first, losses, _ = contact_events(np.linalg.norm(result.f_contact, axis=1), result.t)
    assert first is not None and losses == 0
    fz = result.f_contact[result.t >= 8.0, 2]
    assert np.abs(fz - 20.0).max() < 2.0
