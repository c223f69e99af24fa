"""Time ``uvms_pin.outputs.plots.write_figures`` (the three PNGs of Figs 5-9 of one run), split into
its phases, for the working tree beside the committed version (``git show HEAD:...``).

The result drawn is the scheme-2 case study (configs/paper_scheme2.yaml, 20 s, two planes;
``--quick``: 4 s).  Two measurements, both with the two implementations side by side:

* cold: one fresh Python process per sample, as ``uvms-pin run`` writes the figures once
  per run: the import of what the implementation imports (matplotlib), then the first
  ``write_figures``.  Rounds alternate the two implementations (HEAD first, then the
  working tree, round after round), so that a burst of load on this shared machine hits
  both alike;
* warm: in this process, ``write_figures`` again and again (``common.interleaved``;
  the garbage collector off while timing, the previous call's garbage collected before
  each, untimed).

Each call is split into phases by timing wrappers around matplotlib's methods (exclusive
times, a phase nested in another is not counted twice): ``build`` (figure, axes and
artists: everything not below), ``layout`` (``Figure.tight_layout``), ``draw``
(``FigureCanvasAgg.draw``: rendering, ticks and text), ``encode`` (``image.imsave``: the
PNG) and ``savefig other`` (the rest of ``Figure.savefig``: for HEAD, mostly the extra
draw without rendering that ``print_figure`` makes when the figure has a layout engine,
which ``tight_layout`` leaves set).

Usage::

    python benchmarks/bench_figures.py               # 7 cold rounds, 7 warm rounds
    python benchmarks/bench_figures.py --rounds 11
    python benchmarks/bench_figures.py --quick       # 4 s run, 1 round each (smoke test)
"""

from __future__ import annotations

import argparse
import functools
import gc
import importlib.util
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType

from common import ROOT, Stats, header, interleaved, markdown_table, ratio

PHASES = ("build", "layout", "draw", "encode", "savefig other")
IMPLS = ("HEAD", "working tree")


class PhaseTimer:
    """Exclusive seconds per phase, accumulated by the wrappers :meth:`patched` installs."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = defaultdict(float)
        self._stack: list[float] = []

    def wrap(self, name: str, fn):
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            self._stack.append(0.0)
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - t0
                self.totals[name] += elapsed - self._stack.pop()
                if self._stack:
                    self._stack[-1] += elapsed
        return timed

    @contextmanager
    def patched(self):
        """Wrap Figure.tight_layout, Figure.savefig, FigureCanvasAgg.draw, image.imsave."""
        import matplotlib.image
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        targets = [(Figure, "tight_layout", "layout"), (Figure, "savefig", "savefig other"),
                   (FigureCanvasAgg, "draw", "draw"), (matplotlib.image, "imsave", "encode")]
        saved = [(owner, attr, getattr(owner, attr)) for owner, attr, _ in targets]
        for owner, attr, name in targets:
            setattr(owner, attr, self.wrap(name, getattr(owner, attr)))
        try:
            yield self
        finally:
            for owner, attr, original in saved:
                setattr(owner, attr, original)

    def split(self, total: float) -> dict[str, float]:
        """The phases of a call that took ``total`` seconds (build: the remainder)."""
        out = {name: self.totals.get(name, 0.0) for name in PHASES if name != "build"}
        out["build"] = total - sum(out.values())
        return out


def head_source() -> str | None:
    """uvms_pin/outputs/plots.py as committed (HEAD), or None without git."""
    proc = subprocess.run(["git", "show", "HEAD:uvms_pin/outputs/plots.py"], cwd=ROOT,
                          capture_output=True, text=True, check=False)
    return proc.stdout if proc.returncode == 0 else None


def load_impl(impl: str, head_file: Path):
    """The plots module of ``impl``: HEAD's loaded as uvms_pin.outputs._plots_head (its relative
    imports resolve in the installed package), or the working tree's uvms_pin.outputs.plots."""
    if impl == "working tree":
        import uvms_pin.outputs.plots

        return uvms_pin.outputs.plots
    name = "uvms_pin.outputs._plots_head"
    spec = importlib.util.spec_from_file_location(name, head_file)
    module: ModuleType = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def import_matplotlib(impl: str) -> None:
    """What each implementation imports on its first call."""
    if impl == "HEAD":
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot
    else:
        import matplotlib.backends.backend_agg
        import matplotlib.figure


def child(impl: str, result_file: Path, head_file: Path, out: Path) -> None:
    """One cold sample (in a fresh process): import, then the first write_figures."""
    from uvms_pin.sim.results import load_result

    result = load_result(result_file)
    module = load_impl(impl, head_file)
    t0 = time.perf_counter()
    import_matplotlib(impl)
    t_import = time.perf_counter() - t0
    timer = PhaseTimer()
    with timer.patched():
        t0 = time.perf_counter()
        module.write_figures(result, out, "paper_scheme2")
        total = time.perf_counter() - t0
    print(json.dumps({"import": t_import, "first call": total, **timer.split(total)}))


def cold_samples(rounds: int, result_file: Path, head_file: Path, tmp: Path
                 ) -> dict[str, list[dict[str, float]]]:
    samples: dict[str, list[dict[str, float]]] = {impl: [] for impl in IMPLS}
    for _ in range(rounds):
        for impl in IMPLS:
            out = tmp / f"cold_{impl.replace(' ', '_')}"
            out.mkdir(exist_ok=True)
            proc = subprocess.run([sys.executable, __file__, "--child", impl, str(result_file),
                                   str(head_file), str(out)], cwd=ROOT, capture_output=True,
                                  text=True, check=True)
            samples[impl].append(json.loads(proc.stdout.strip().splitlines()[-1]))
    return samples


def png_sizes(folder: Path, names: list[str]) -> str:
    from PIL import Image

    parts = []
    for name in names:
        with Image.open(folder / name) as im:
            parts.append(f"{im.width}x{im.height} px, {(folder / name).stat().st_size // 1024} kB")
    return "; ".join(parts)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 s run, one round each")
    parser.add_argument("--rounds", type=int, default=7, help="cold and warm rounds")
    parser.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        impl, result_file, head_file, out = args.child
        child(impl, Path(result_file), Path(head_file), Path(out))
        return 0
    rounds = 1 if args.quick else args.rounds
    source = head_source()
    if source is None:
        print("git show HEAD:uvms_pin/outputs/plots.py failed: no baseline to compare.",
              file=sys.stderr)
        return 1

    from uvms_pin.runner import build_simulator

    with tempfile.TemporaryDirectory(prefix="bench_figures_") as tmp_name:
        tmp = Path(tmp_name)
        head_file = tmp / "plots_head.py"
        head_file.write_text(source)
        result = build_simulator(ROOT / "configs" / "paper_scheme2.yaml").run(
            duration=4.0 if args.quick else None)
        result_file = result.save(tmp / "result.npz")

        cold = cold_samples(rounds, result_file, head_file, tmp)

        modules = {impl: load_impl(impl, head_file) for impl in IMPLS}
        folders = {impl: tmp / f"warm_{k}" for k, impl in enumerate(IMPLS)}
        warm_split: dict[str, list[dict[str, float]]] = {impl: [] for impl in IMPLS}

        def case(impl: str):
            def call() -> None:
                timer = PhaseTimer()
                with timer.patched():
                    t0 = time.perf_counter()
                    modules[impl].write_figures(result, folders[impl], "paper_scheme2")
                    total = time.perf_counter() - t0
                warm_split[impl].append(timer.split(total))
            return call

        for folder in folders.values():
            folder.mkdir()
        # the garbage of the previous call collected before each (untimed)
        warm = interleaved({impl: case(impl) for impl in IMPLS}, number=1, repeat=rounds,
                           warmup=1, setup=dict.fromkeys(IMPLS, gc.collect))
        warm_split = {impl: splits[1:] for impl, splits in warm_split.items()}  # no warm-up
        names = modules["working tree"].write_figures(result, folders["working tree"],
                                                     "paper_scheme2")
        sizes = {impl: png_sizes(folders[impl], names) for impl in IMPLS}

    print(header("uvms_pin.outputs.plots.write_figures: the three figures of a scheme-2 run",
                 rounds, 1))
    print(f"\nresult: {result.t.size} samples ({result.t[-1]:.0f} s), planes "
          f"{', '.join(result.meta['planes'])}. Times in ms, median (min-max); "
          "ratio = HEAD / working tree, round by round (> 1: faster now).\n")
    rows = []
    for key, label in (("import", "cold: import matplotlib"),
                       ("first call", "cold: first write_figures")):
        per = {impl: [s[key] for s in cold[impl]] for impl in IMPLS}
        rows.append([label, *(Stats.of(per[impl]).ms() for impl in IMPLS),
                     ratio(per["HEAD"], per["working tree"]).x()])
    per = {impl: [s["import"] + s["first call"] for s in cold[impl]] for impl in IMPLS}
    rows.append(["cold: import + first call", *(Stats.of(per[impl]).ms() for impl in IMPLS),
                 ratio(per["HEAD"], per["working tree"]).x()])
    rows.append(["warm: write_figures", *(Stats.of(warm[impl]).ms() for impl in IMPLS),
                 ratio(warm["HEAD"], warm["working tree"]).x()])
    print(markdown_table(["", *IMPLS, "ratio"], rows))

    print("\nSplit of one call (ms, median over the rounds):\n")
    rows = []
    for phase in PHASES:
        cold_ms = [statistics.median(s[phase] for s in cold[impl]) * 1e3 for impl in IMPLS]
        warm_ms = [statistics.median(s[phase] for s in warm_split[impl]) * 1e3
                   for impl in IMPLS]
        rows.append([phase, *(f"{v:.0f}" for v in cold_ms), *(f"{v:.0f}" for v in warm_ms)])
    print(markdown_table(["phase", *(f"cold {i}" for i in IMPLS),
                          *(f"warm {i}" for i in IMPLS)], rows))
    print("\nPNGs (force/errors; configuration; inputs):\n")
    print(markdown_table(["", "files"], [[impl, sizes[impl]] for impl in IMPLS]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
