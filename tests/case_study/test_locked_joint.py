"""A joint of the Alpha 5 seizes during the BlueROV2's push (issue 28).  The elbow
(alpha_axis_c) locks at 1.5 s, before the touch: reported (fault_knowledge: ideal), the IK
fixes it and the other joints and the vehicle still push 10 N within 0.5 N over the last
2 s; not reported (none), the IK keeps asking the locked joint to move, the tip never
reaches the floor, and the force goal says so."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import yaml

from uvms_pin.analysis.goals import evaluate_goals
from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS

START = 1.5            # [s]
JOINT = "alpha_axis_c"


def _run(tmp_path, knowledge: str):
    raw = {"extends": str(CONFIGS / "bluerov2_alpha5_push.yaml"), "name": f"locked_{knowledge}",
           "system": {"actuators": {"fault_knowledge": knowledge}},
           "faults": [{"component": "joint", "name": JOINT, "kind": "locked",
                       "start": START}]}
    path = tmp_path / f"locked_{knowledge}.yaml"
    path.write_text(yaml.safe_dump(raw))
    sim = build_simulator(path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = sim.run()
    return sim, result, [str(w.message) for w in caught]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("locked")
    return {k: _run(tmp, k) for k in ("ideal", "none")}


def test_the_locked_elbow_holds_its_angle_to_the_end(runs):
    for _, result, _ in runs.values():
        j = list(result.meta["joints"]).index(JOINT)
        after = result.t >= START
        assert np.all(result.q[after, j] == result.q[after, j][0])
        assert np.all(result.qdot[after, j] == 0.0)


def test_reported_the_push_holds_ten_newtons(runs):
    _, result, messages = runs["ideal"]
    assert any(f"joint '{JOINT}' is reported locked at t = 1.500 s" in m for m in messages)
    window = result.t >= result.t[-1] - 2.0
    error = np.abs(result.f_contact[window, 2] - 10.0)
    assert float(error.max()) <= 0.5, float(error.max())


def test_not_reported_the_push_fails_and_the_goals_say_so(runs):
    sim, result, messages = runs["none"]
    assert not any("reported locked" in m for m in messages)
    failed = [o.name for o in evaluate_goals(sim.system.config.goals, result) if not o.passed]
    assert any(name.startswith("force") for name in failed), failed
