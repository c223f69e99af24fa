"""The main job's own cost (issue 14): what ``uvms-pin run configs/paper_scheme2.yaml`` spends
on the simulation and on writing its outputs, with the replay before and after side by side.

    python benchmarks/bench_outputs.py                  # 5 rounds (about 1 minute here)
    python benchmarks/bench_outputs.py --rounds 9 --baseline HEAD~1
    python benchmarks/bench_outputs.py --quick          # 1 round, 2 s simulated (smoke test)

Two measurements, each side by side:

* **cold, as ``uvms-pin run`` pays it.** Each round starts one fresh Python process per
  replay implementation (this checkout's ``uvms_pin/outputs/viz.py``, and the baseline's, by default
  ``git show HEAD:uvms_pin/outputs/viz.py`` loaded into a temporary module), in alternating order.
  Each process times, in the order the run writes them: the setup (``import uvms_pin`` and
  ``build_simulator``), the simulation (``Simulator.run``), ``results.npz``, the figures
  (``uvms_pin.outputs.plots.write_figures``), the summary (``summarize`` and ``summary.json``) and
  the replay (``write_replay_html``).  Each stage's first call is what is timed, imports
  included (matplotlib for the figures, meshcat and pinocchio.visualize for the replay), as
  in the run.  Medians over the rounds, with min and max.
* **warm, in one process.** The two replay implementations on the same result, interleaved
  (``benchmarks.common.interleaved``), and a check that the two pages decode to the same
  scene and the same animation (same frames, same poses).

Target: writing the outputs (figures + summary + replay) costs at most the simulation.
The replay's share is taken as a third of that budget (figures, summary and replay alike).
"""

from __future__ import annotations

import argparse
import base64
import json
import re
import subprocess
import sys
import tempfile
import types
from pathlib import Path

import numpy as np
from common import ROOT, Stats, interleaved, markdown_table, versions_line

CONFIG = "configs/paper_scheme2.yaml"
STAGES = ("setup", "simulation", "results.npz", "figures", "summary", "replay")
OUTPUTS = ("figures", "summary", "replay")

#: One cold run in a fresh process: argv[1] is a JSON object with ``viz`` (None for this
#: checkout's, else the path of a viz.py source to use instead), ``duration`` and ``out``.
PROBE = r"""
import json, sys, time
t0 = time.perf_counter()
args = json.loads(sys.argv[1])
import uvms_pin
from uvms_pin.runner import build_simulator
sim = build_simulator(args["config"])
times = {"setup": time.perf_counter() - t0}

def stage(name, fn):
    t = time.perf_counter()
    out = fn()
    times[name] = time.perf_counter() - t
    return out

result = stage("simulation", lambda: sim.run(duration=args["duration"]))
from pathlib import Path
out = Path(args["out"])
stage("results.npz", lambda: result.save(out / "results.npz"))

def figures():
    from uvms_pin.outputs.plots import write_figures
    return write_figures(result, out, sim.system.config.name)

def summary():
    from uvms_pin.analysis.metrics import summarize
    from uvms_pin.sim.results import write_atomic_text
    write_atomic_text(out / "summary.json", json.dumps(summarize(result), indent=2) + "\n")

def replay():
    if args["viz"] is None:
        from uvms_pin.outputs.viz import write_replay_html
    else:
        import types
        mod = types.ModuleType("uvms_pin.outputs._viz_baseline")
        mod.__package__ = "uvms_pin.outputs"
        sys.modules[mod.__name__] = mod
        source = Path(args["viz"]).read_text(encoding="utf-8")
        exec(compile(source, args["viz"], "exec"), mod.__dict__)
        write_replay_html = mod.write_replay_html
    write_replay_html(sim.system, result, out / "replay.html")

stage("figures", figures)
stage("summary", summary)
stage("replay", replay)
times["replay_bytes"] = (out / "replay.html").stat().st_size
print(json.dumps(times))
"""


def baseline_source(rev: str) -> str:
    """``uvms_pin/outputs/viz.py`` at git revision ``rev``."""
    return subprocess.run(["git", "show", f"{rev}:uvms_pin/outputs/viz.py"], cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout


def load_module(source: str, name: str) -> types.ModuleType:
    """``source`` (a version of uvms_pin/outputs/viz.py) as a module of the uvms_pin package."""
    mod = types.ModuleType(f"uvms_pin.outputs.{name}")
    mod.__package__ = "uvms_pin.outputs"
    sys.modules[mod.__name__] = mod
    exec(compile(source, f"<{name}>", "exec"), mod.__dict__)
    return mod


def cold_run(viz_path: Path | None, duration: float | None, folder: Path) -> dict:
    """One fresh process: the run's stages, timed (see :data:`PROBE`)."""
    folder.mkdir(parents=True, exist_ok=True)
    args = {"config": CONFIG, "viz": None if viz_path is None else str(viz_path),
            "duration": duration, "out": str(folder)}
    proc = subprocess.run([sys.executable, "-c", PROBE, json.dumps(args)], cwd=ROOT,
                          capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"cold run failed:\n{proc.stderr[-4000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ----------------------------------------------------------------------------- decoding


def page_commands(page: str) -> list[dict]:
    """The meshcat commands a replay page embeds, decoded."""
    import umsgpack

    body = page.split("var commands = [", 1)[1].split("];", 1)[0]
    return [umsgpack.unpackb(base64.b64decode(s))
            for s in re.findall(r'"([A-Za-z0-9+/=]+)"', body)]


def track_arrays(track: dict) -> tuple[np.ndarray, np.ndarray]:
    """(times in frames, values one row per keyframe) of a track, either encoding: meshcat's
    ``keys`` list, or ``times``/``values`` typed arrays (msgpack extension 0x17)."""
    import umsgpack

    if "keys" in track:
        times = np.array([k["time"] for k in track["keys"]], dtype=np.float32)
        values = np.array([k["value"] for k in track["keys"]])
    else:
        def array(x):
            if isinstance(x, umsgpack.Ext):
                return np.frombuffer(x.data, dtype="<f4")
            return np.asarray(x)
        times, values = array(track["times"]), array(track["values"])
    if values.dtype != bool:
        values = values.astype(np.float32)
    return times, values.reshape(len(times), -1)


def compare_pages(old: str, new: str) -> dict:
    """How the two pages' scenes and animations differ (uuids aside)."""
    a, b = page_commands(old), page_commands(new)

    def scrub(x):
        if isinstance(x, dict):
            return {k: scrub(v) for k, v in x.items() if k not in ("uuid", "geometry",
                                                                   "material")}
        if isinstance(x, list):
            return [scrub(v) for v in x]
        return x

    static_a = [scrub(c) for c in a if c["type"] != "set_animation"]
    static_b = [scrub(c) for c in b if c["type"] != "set_animation"]
    (anim_a,) = [c for c in a if c["type"] == "set_animation"]
    (anim_b,) = [c for c in b if c["type"] == "set_animation"]
    same_layout = ([x["path"] for x in anim_a["animations"]] ==
                   [x["path"] for x in anim_b["animations"]])
    worst, tracks, frames, exact = 0.0, 0, 0, True
    for x, y in zip(anim_a["animations"], anim_b["animations"], strict=True):
        same_layout &= x["clip"]["fps"] == y["clip"]["fps"]
        names_x = [(t["name"], t["type"]) for t in x["clip"]["tracks"]]
        same_layout &= names_x == [(t["name"], t["type"]) for t in y["clip"]["tracks"]]
        for tx, ty in zip(x["clip"]["tracks"], y["clip"]["tracks"], strict=True):
            (ta, va), (tb, vb) = track_arrays(tx), track_arrays(ty)
            same_layout &= bool(np.array_equal(ta, tb)) and va.shape == vb.shape
            tracks += 1
            frames = max(frames, len(ta))
            if va.dtype == bool or vb.dtype == bool:
                exact &= bool(np.array_equal(va, vb))
            else:
                exact &= bool(np.array_equal(va, vb))
                worst = max(worst, float(np.max(np.abs(va.astype(float) - vb))))
    return {"static_commands_equal": static_a == static_b, "layout_equal": same_layout,
            "tracks": tracks, "frames": frames, "bit_identical": exact,
            "max_abs_diff": worst, "options_equal": anim_a["options"] == anim_b["options"]}


# ----------------------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="cold rounds (and warm rounds)")
    parser.add_argument("--baseline", default="HEAD",
                        help="git revision whose uvms_pin/outputs/viz.py is the old replay (HEAD)")
    parser.add_argument("--quick", action="store_true",
                        help="1 round, 2 s simulated: a smoke test, the numbers mean nothing")
    args = parser.parse_args(argv)
    rounds = 1 if args.quick else args.rounds
    duration = 2.0 if args.quick else None

    old_source = baseline_source(args.baseline)
    here = (ROOT / "uvms_pin" / "outputs" / "viz.py").read_text(encoding="utf-8")
    print(f"# The main job's own cost: {CONFIG}\n\n{versions_line()}.\n"
          f"Old replay: uvms_pin/outputs/viz.py at {args.baseline}; new: this checkout's."
          + ("\nNOTE: the baseline's viz.py is this checkout's: pass --baseline REV, the "
             "commit before the change." if old_source == here else ""))

    with tempfile.TemporaryDirectory(prefix="bench_outputs.") as tmp:
        tmp = Path(tmp)
        old_path = tmp / "viz_baseline.py"
        old_path.write_text(old_source, encoding="utf-8")

        # cold: one fresh process per implementation per round, alternating order
        cold: dict[str, list[dict]] = {"old": [], "new": []}
        for k in range(rounds):
            order = [("new", None), ("old", old_path)]
            if k % 2:
                order.reverse()
            for name, path in order:
                cold[name].append(cold_run(path, duration, tmp / f"{name}{k}"))
            print(f"round {k + 1}/{rounds}: replay {cold['old'][-1]['replay']:.3f} s -> "
                  f"{cold['new'][-1]['replay']:.3f} s", flush=True)

        def stats(name: str, key: str) -> Stats:
            return Stats.of([r[key] for r in cold[name]])

        def outputs(name: str) -> list[float]:
            return [sum(r[s] for s in OUTPUTS) for r in cold[name]]

        rows = []
        for s in STAGES:
            rows.append([s, f"{stats('old', s).median:.3f} ({stats('old', s).min:.3f}-"
                            f"{stats('old', s).max:.3f})",
                         f"{stats('new', s).median:.3f} ({stats('new', s).min:.3f}-"
                         f"{stats('new', s).max:.3f})"])
        for name, label in (("outputs", "outputs: figures + summary + replay"),
                            ("total", "total (all stages)")):
            vals = {}
            for impl in ("old", "new"):
                v = (outputs(impl) if name == "outputs"
                     else [sum(r[s] for s in STAGES) for r in cold[impl]])
                st = Stats.of(v)
                vals[impl] = f"{st.median:.3f} ({st.min:.3f}-{st.max:.3f})"
            rows.append([label, vals["old"], vals["new"]])
        print(f"\n## Cold: one fresh process per run, {rounds} rounds [s], median (min-max)\n")
        print(markdown_table(["stage", "old replay (baseline)", "new replay (this checkout)"],
                             rows))

        sim_new = [r["simulation"] for r in cold["new"]]
        ratio_out = Stats.of([o / s for o, s in zip(outputs("new"), sim_new, strict=True)])
        ratio_old = Stats.of([o / r["simulation"]
                              for o, r in zip(outputs("old"), cold["old"], strict=True)])
        ratio_replay = Stats.of([r["replay"] / r["simulation"] for r in cold["new"]])
        ratio_replay_old = Stats.of([r["replay"] / r["simulation"] for r in cold["old"]])
        speedup = Stats.of([o["replay"] / n["replay"]
                            for o, n in zip(cold["old"], cold["new"], strict=True)])
        size_old, size_new = cold["old"][-1]["replay_bytes"], cold["new"][-1]["replay_bytes"]
        print(f"\noutputs / simulation: {ratio_old.x()} with the old replay, {ratio_out.x()} "
              f"with the new (target <= 1: {'met' if ratio_out.median <= 1 else 'NOT met'})")
        print(f"replay / simulation: {ratio_replay_old.x()} -> {ratio_replay.x()} (its share, "
              f"a third of the budget, <= 0.33: "
              f"{'met' if ratio_replay.median <= 1 / 3 else 'NOT met'}); replay "
              f"{speedup.x(1)} times faster (cold, round by round)")
        print(f"replay.html: {size_old / 1e6:.2f} MB -> {size_new / 1e6:.2f} MB")

        # warm: both implementations in this process, on one result
        import uvms_pin  # noqa: F401
        from uvms_pin.outputs import viz as new_viz
        from uvms_pin.runner import build_simulator

        old_viz = load_module(old_source, "_viz_baseline")
        sim = build_simulator(ROOT / CONFIG)
        result = sim.run(duration=duration)
        system = sim.system
        pages = {"old": old_viz.replay_html(system, result),
                 "new": new_viz.replay_html(system, result)}
        samples = interleaved(
            {"old": lambda: old_viz.write_replay_html(system, result, tmp / "old.html"),
             "new": lambda: new_viz.write_replay_html(system, result, tmp / "new.html")},
            number=1, repeat=rounds, warmup=1)
        warm = {k: Stats.of(v) for k, v in samples.items()}
        warm_speedup = Stats.of([a / b for a, b in zip(samples["old"], samples["new"],
                                                       strict=True)])
        print(f"\n## Warm: write_replay_html in one process, {rounds} rounds [ms]\n")
        print(markdown_table(["replay", "median (min-max)"],
                             [["old (baseline)", warm["old"].ms()],
                              ["new (this checkout)", warm["new"].ms()],
                              ["old / new", warm_speedup.x(1)]]))
        same = compare_pages(pages["old"], pages["new"])
        print(f"\nold and new pages decoded: other commands equal "
              f"{same['static_commands_equal']}; animation layout (paths, tracks, fps, "
              f"times) equal {same['layout_equal']}; {same['tracks']} tracks x "
              f"{same['frames']} keyframes, values bit-identical {same['bit_identical']} "
              f"(max |difference| {same['max_abs_diff']:.3g}); options equal "
              f"{same['options_equal']}")
        ok = same["static_commands_equal"] and same["layout_equal"] and same["options_equal"]
        if not ok or same["max_abs_diff"] > 1e-5:
            print("FAILED: the new replay does not show what the old one showed")
            return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
