"""The samples of a run that a replay draws: the finite ones (a diverged run's tail cut, and
said), thinned to at most MAX_FRAMES frames."""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

import numpy as np

from ..errors import UvmsError

if TYPE_CHECKING:
    from ..sim.results import Result
    from ..sim.system import System


#: Default cap on animation keyframes of a replay (30 s at 30 frames per second).
MAX_FRAMES = 900


#: the per-sample arrays a replay draws: a sample with a NaN or Inf in one is skipped
_DRAWN = ("t", "q_pin", "f_contact", "f_planes", "thrust")


def finite_samples(result: Result, label: str, error: type[UvmsError] = UvmsError
                   ) -> Result:
    """``result`` without the samples that hold a NaN or Inf in what a replay draws (time,
    configuration, contact forces, thrusts), with a warning naming ``label``, how many were
    skipped and when; ``result`` itself when every sample is finite.

    Raises:
        error: no sample is finite: nothing to replay.
    """
    from ..sim.results import Result

    t = np.asarray(result.t)
    n = len(t)
    keep = np.ones(n, dtype=bool)
    bad_channels = []
    for name in _DRAWN:
        values = result.arrays.get(name)
        if values is None or values.shape[:1] != (n,) or values.dtype.kind not in "fiu":
            continue
        finite = np.isfinite(values.reshape(n, -1)).all(axis=1)
        if not finite.all():
            bad_channels.append(name)
            keep &= finite
    if keep.all():
        return result
    if not keep.any():
        raise error(f"{label}: every one of its {n} samples holds NaN or Inf (in "
                    f"{', '.join(bad_channels)}), so there is nothing to replay; the run "
                    "diverged or the file was written by something else: run it again.")
    times = t[~keep][np.isfinite(t[~keep])]
    first, last = (float(times.min()), float(times.max())) if times.size else (0.0, 0.0)
    span = ("at times that are NaN" if not times.size else f"t = {first:.4g} s"
            if first == last else f"t = {first:.4g} to {last:.4g} s")
    warnings.warn(f"{label}: {int((~keep).sum())} of {n} samples hold NaN or Inf (in "
                  f"{', '.join(bad_channels)}; {span}); the replay skips them and shows the "
                  f"other {int(keep.sum())}.", UserWarning, stacklevel=2)
    arrays = {name: (values[keep] if getattr(values, "shape", ())[:1] == (n,) else values)
              for name, values in result.arrays.items()}
    return Result(arrays, result.config, result.meta)


def check_result(system: System, result: Result) -> None:
    q = np.asarray(result.q_pin)
    if q.ndim != 2 or q.shape[1] != system.model.nq or len(q) == 0:
        raise UvmsError(f"result.q_pin has shape {q.shape}; this system expects "
                        f"(N >= 1, {system.model.nq}). Is it a run of this system?")
    if len(result.t) != len(q):
        raise UvmsError(f"result.t has {len(result.t)} samples but q_pin has {len(q)}.")


def frame_samples(t: np.ndarray, fps: float, max_frames: int) -> tuple[np.ndarray, float]:
    """Sample indices of a replay's keyframes and the keyframe rate.

    Keyframes are ``1/rate`` seconds of simulated time apart, so the replay plays in real
    time; the rate is ``fps`` unless that would make more than ``max_frames`` keyframes.
    Each keyframe shows the recorded sample nearest its time.
    """
    if fps <= 0 or max_frames < 1:
        raise UvmsError(f"expected fps > 0 and max_frames >= 1, got {fps} and {max_frames}.")
    t = np.asarray(t, dtype=float)
    span = float(t[-1] - t[0]) if len(t) else 0.0
    if span <= 0.0 or max_frames == 1:
        return np.array([0]), float(fps)
    rate = min(float(fps), (max_frames - 1) / span)
    times = t[0] + np.arange(math.floor(span * rate + 1e-9) + 1) / rate
    idx = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    nearer_left = (times - t[idx - 1]) <= (t[idx] - times)
    return np.where(nearer_left, idx - 1, idx), rate
