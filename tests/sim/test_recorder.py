"""Recording: every record holds the values of its instant, whatever the telemetry returns."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_pin.errors import UvmsError
from uvms_pin.sim.recorder import Channels, TelemetryChannels


def test_channels_split_back_into_named_arrays():
    ch = Channels({"a": (2,), "b": (2, 3), "empty": (0,), "c": (1,)}, n=3)
    for k in range(3):
        ch.write(k, (np.full(2, k), np.arange(6.0) + 10 * k, np.zeros(0), np.array([-k])))
    out = ch.arrays(2)
    assert out["a"].shape == (2, 2) and out["b"].shape == (2, 2, 3)
    assert out["empty"].shape == (2, 0)
    np.testing.assert_array_equal(out["b"][1], np.arange(6.0).reshape(2, 3) + 10)
    np.testing.assert_array_equal(out["c"][:, 0], [0, -1])
    assert out["b"].flags.c_contiguous


@pytest.mark.parametrize("kind", ["own buffers", "fresh arrays", "strided view",
                                  "same strided view", "ints"])
def test_telemetry_records_the_value_of_each_instant(kind):
    """Buffers updated in place (the fast path), fresh arrays, a non-contiguous view (its
    flat copy would go stale) and integer arrays must all record the current value."""
    buffer = np.zeros((2, 3))
    own = {"x": buffer, "n": np.zeros(1)}
    same_view = {"x": buffer.T, "n": np.zeros(1)}
    ch = None
    for k in range(4):
        buffer[:] = k
        buffer[1, 2] = -k
        if kind == "own buffers":
            signals = own
            own["n"][0] = k
        elif kind == "fresh arrays":
            signals = {"x": buffer.copy(), "n": np.array([k])}
        elif kind == "strided view":
            signals = {"x": buffer.T, "n": np.array([float(k)])}
        elif kind == "same strided view":
            signals = same_view
            same_view["n"][0] = k
        else:
            signals = {"x": buffer.astype(int), "n": np.array([k])}
        ch = ch or TelemetryChannels(signals, 4)
        ch.record(k, signals)
    out = ch.arrays(4)
    for k in range(4):
        expected = np.full((2, 3), float(k))
        expected[1, 2] = -k
        np.testing.assert_array_equal(out["x"][k], expected.T if "strided" in kind
                                      else expected)
        assert out["n"][k, 0] == k


def test_telemetry_that_changes_shape_or_names_is_refused():
    ch = TelemetryChannels({"x": np.zeros(3)}, 2)
    ch.record(0, {"x": np.zeros(3)})
    with pytest.raises(UvmsError, match=r"'x' changed size from 3 to 4"):
        ch.record(1, {"x": np.zeros(4)})
    with pytest.raises(UvmsError, match=r"new \['y'\]"):
        ch.record(1, {"x": np.zeros(3), "y": np.zeros(1)})
