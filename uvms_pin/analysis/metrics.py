"""Summary metrics of a run: the numbers behind the paper's Figs 5-9.

Every key carries its unit (``_m``, ``_s``, ``_n``, ``_deg``, ``_mm_s``; a fraction or a
count has none).  :func:`upgrade_summary` reads a summary written before that.

All forces are the *true* contact forces (eq. 11), not the sensor's reading.  "Steady
state" is the window [t_end - 2 s, t_end] (the issue's [18, 20] s for 20 s runs); the
vehicle's speed is averaged over the last 5 s, so that a slow drift (mm/s) shows.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.results import Result

#: hysteresis on the contact force magnitude when counting losses of contact [N]
CONTACT_HYSTERESIS = 1.0

#: summary keys before every key carried its unit: old name -> (new name, factor), the
#: new value being the old one times the factor (``contacts.*.peak_N`` is ``peak_n``)
LEGACY_SUMMARY_KEYS: dict[str, tuple[str, float]] = {
    "steady_force_error_N": ("steady_force_error_n", 1.0),
    "steady_force_error_max_N": ("steady_force_error_max_n", 1.0),
    "peak_force_N": ("peak_force_n", 1.0),
    "peak_force_per_axis_N": ("peak_force_per_axis_n", 1.0),
    "steady_force_N": ("steady_force_n", 1.0),
    "peak_N": ("peak_n", 1.0),
    "vehicle_displacement_end": ("vehicle_displacement_end_m", 1.0),
    "steady_vehicle_speed": ("steady_vehicle_speed_mm_s", 1e3),
}


def upgrade_summary(summary: dict) -> dict:
    """A summary (summary.json) with its pre-unit keys renamed (``LEGACY_SUMMARY_KEYS``)
    and their values converted, so that an old file reads like a new one."""
    out = {}
    for key, value in summary.items():
        if key == "contacts" and isinstance(value, dict):
            value = {name: upgrade_summary(c) if isinstance(c, dict) else c
                     for name, c in value.items()}
        new, factor = LEGACY_SUMMARY_KEYS.get(key, (key, 1.0))
        if factor != 1.0 and isinstance(value, (int, float)):
            value = value * factor
        out.setdefault(new, value)
    return out


def contact_events(force_norm: np.ndarray, t: np.ndarray,
                   hysteresis: float = CONTACT_HYSTERESIS) -> tuple[float | None, int, int]:
    """(first contact time, losses, re-contacts) of one plane, with hysteresis.

    Contact starts when |f| rises above ``hysteresis`` and ends when it falls below
    ``hysteresis / 2``, so chatter around the threshold is not counted twice.
    """
    on, off = hysteresis, 0.5 * hysteresis
    in_contact = False
    first = None
    losses = recontacts = 0
    for k in range(force_norm.size):
        if not in_contact and force_norm[k] > on:
            in_contact = True
            if first is None:
                first = float(t[k])
            else:
                recontacts += 1
        elif in_contact and force_norm[k] < off:
            in_contact = False
            losses += 1
    return first, losses, recontacts


def settling_time(signal: np.ndarray, target: float, band: float, t: np.ndarray) -> float | None:
    """First time after which |signal - target| <= band for good (None if never)."""
    outside = np.abs(signal - target) > band
    if not outside.any():
        return float(t[0])
    last = int(np.flatnonzero(outside)[-1])
    return float(t[last + 1]) if last + 1 < t.size else None


def sign_flip_fraction(tau: np.ndarray, t: np.ndarray, t_from: float = 0.5) -> np.ndarray:
    """Per channel: the fraction of successive non-zero differences that flip sign.

    A chattering (sign-like) input flips at almost every sample; a smooth one rarely.
    """
    x = tau[t >= t_from]
    d = np.diff(x, axis=0)
    out = np.zeros(tau.shape[1])
    if x.shape[0] < 3:
        return out  # too short to flip: a run that ends before t_from + 2 samples
    for ch in range(x.shape[1]):
        nz = d[:, ch][np.abs(d[:, ch]) > 1e-9 * max(1.0, np.abs(x[:, ch]).max())]
        if nz.size > 1:
            out[ch] = np.mean(np.sign(nz[1:]) != np.sign(nz[:-1]))
    return out


def summarize(result: Result, steady_window: float = 2.0,
              force_band: float = 2.0, speed_window: float = 5.0) -> dict:
    """The run's key numbers (see module docstring), JSON-serialisable."""
    t = result.t
    f = result.f_contact
    steady = t >= t[-1] - steady_window
    summary: dict = {"duration_s": float(t[-1])}
    f_des = result.arrays.get("f_des")
    if f_des is not None:
        err = f[steady] - f_des[steady]
        summary["steady_force_error_n"] = dict(zip("xyz", err.mean(axis=0).tolist(),
                                                   strict=True))
        summary["steady_force_error_max_n"] = dict(zip("xyz", np.abs(err).max(axis=0).tolist(),
                                                       strict=True))
        axis = int(np.argmax(np.abs(f_des[-1])))
        summary["force_axis"] = "xyz"[axis]
        summary["force_settling_time_s"] = settling_time(f[:, axis], float(f_des[-1, axis]),
                                                         force_band, t)
    summary["peak_force_n"] = float(np.linalg.norm(f, axis=1).max())
    summary["peak_force_per_axis_n"] = dict(zip("xyz", np.abs(f).max(axis=0).tolist(),
                                                strict=True))
    summary["steady_force_n"] = dict(zip("xyz", f[steady].mean(axis=0).tolist(), strict=True))
    planes = result.meta.get("planes", [])
    pen = result.arrays.get("penetration")
    summary["max_penetration_m"] = float(pen.max()) if pen is not None and pen.size else 0.0
    contacts = {}
    for i, name in enumerate(planes):
        norm = np.linalg.norm(result.f_planes[:, i], axis=1)
        first, losses, recontacts = contact_events(norm, t)
        contacts[name] = {"first_contact_s": first, "losses": losses,
                          "recontacts": recontacts, "peak_n": float(norm.max())}
    summary["contacts"] = contacts
    x_ref = result.arrays.get("x_ee_ref")
    if x_ref is not None:
        motion_axes = [k for k in range(3) if f_des is None or abs(f_des[-1, k]) < 1e-12]
        err = x_ref - result.x_ee
        summary["final_motion_error_m"] = {"xyz"[k]: float(err[-1, k]) for k in motion_axes}
        summary["steady_motion_error_m"] = {"xyz"[k]: float(err[steady, k].mean())
                                            for k in motion_axes}
        summary["rms_motion_error_m"] = {"xyz"[k]: float(np.sqrt(np.mean(err[:, k] ** 2)))
                                         for k in motion_axes}
    eta = result.eta
    displacement = np.linalg.norm(eta[:, :3] - eta[0, :3], axis=1)
    summary["vehicle_max_displacement_m"] = float(displacement.max())
    # [m] |eta_1(t_end) - eta_1(0)|; below the maximum when the vehicle came back
    summary["vehicle_displacement_end_m"] = float(displacement[-1])
    summary["vehicle_recovery_m"] = float(displacement.max() - displacement[-1])
    # [mm/s] mean |nu_1| over the last speed_window: ~0 when the vehicle settled
    recent = t >= t[-1] - speed_window
    summary["steady_vehicle_speed_mm_s"] = 1e3 * float(np.linalg.norm(
        result.nu[recent, :3], axis=1).mean())
    summary["final_roll_deg"] = math.degrees(eta[-1, 3])
    summary["final_pitch_deg"] = math.degrees(eta[-1, 4])
    summary["roll_enters_range_s"] = settling_time(np.degrees(eta[:, 3]), 0.0, 10.0, t)
    if result.q.shape[1] >= 2:
        summary["min_abs_q2_deg"] = float(np.degrees(np.abs(result.q[:, 1]).min()))
    flips = sign_flip_fraction(result.tau, t)
    summary["tau_sign_flip_fraction_max"] = float(flips.max())
    saturated = result.arrays.get("thrust_saturated")
    if saturated is not None and result.meta.get("thrusters"):
        # [s] time with the thrust vector scaled down to the thrusters' limits, counted by
        # the run step by step; a result without that count: the flag sampled at the
        # record instants, each sample standing for one record period
        meta = result.meta
        if "thruster_saturation_time_s" in meta:
            summary["thruster_saturation_time_s"] = float(meta["thruster_saturation_time_s"])
            summary["thruster_saturation_fraction"] = float(
                meta["thruster_saturation_fraction"])
        else:
            period = float(t[1] - t[0]) if t.size > 1 else 0.0
            summary["thruster_saturation_time_s"] = float(saturated.sum() * period)
            summary["thruster_saturation_fraction"] = float(saturated.mean())
    summary["real_time_factor"] = float(result.meta.get("real_time_factor", float("nan")))
    return summary
