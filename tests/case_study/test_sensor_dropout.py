"""A force-sensor dropout of 0.5 s during a push (issue 28): the reading holds, the
measurement says it is not valid, the force integral of scheme 1 and of scheme 2 stays
frozen through it (no wind-up), and the BlueROV2's push is back within 0.5 N of its 10 N
within 2 s of the sensor's return, and stays there to the end of the run."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from uvms_pin.runner import build_simulator

from ..conftest import CONFIGS

#: (config, dropout start [s]): the push of the BlueROV2 (scheme 2) and the paper's scheme 1,
#: each in contact and still converging then
RUNS = {"scheme2": ("bluerov2_alpha5_push.yaml", 12.0), "scheme1": ("paper_scheme1.yaml", 10.0)}
DROPOUT = 0.5          # [s]


def _run(tmp_path, config: str, start: float):
    raw = {"extends": str(CONFIGS / config), "name": f"dropout_{config}",
           "faults": [{"component": "force_sensor", "kind": "dropout", "start": start,
                       "end": start + DROPOUT}]}
    path = tmp_path / "dropout.yaml"
    path.write_text(yaml.safe_dump(raw))
    return build_simulator(path).run()


@pytest.mark.parametrize("scheme", sorted(RUNS))
def test_no_integral_winds_up_in_a_dropout(tmp_path, scheme):
    config, start = RUNS[scheme]
    result = _run(tmp_path, config, start)
    t, valid = result.t, result.arrays["force_valid"][:, 0]
    out = (t >= start) & (t < start + DROPOUT)
    assert np.all(valid[out] == 0.0) and np.all(valid[~out] == 1.0)
    held = result.f_measured[out]
    assert np.all(held == held[0])                 # the last reading, held
    integral = result.arrays["force_force_integral"][out]
    assert np.all(integral == integral[0])         # frozen: nothing integrated
    assert not np.all(result.arrays["force_force_integral"][t >= start + DROPOUT]
                      == integral[0])             # and it integrates again after


def test_the_push_comes_back_to_its_force_after_a_dropout(tmp_path):
    config, start = RUNS["scheme2"]
    result = _run(tmp_path, config, start)
    back = result.t >= start + DROPOUT + 2.0
    error = np.abs(result.f_contact[back, 2] - 10.0)
    assert float(error.max()) <= 0.5, float(error.max())
