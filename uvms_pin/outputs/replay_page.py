"""A run as one self-contained HTML file: meshcat's viewer (three.js) inlined, the scene
embedded as meshcat commands and the animation's keyframes as typed arrays, written
atomically; also shown inline in a notebook."""

from __future__ import annotations

import base64
import contextlib
import html
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import UvmsError
from .fault_marks import fault_spans, faults_text
from .meshcat_scene import (
    FORCE_SCALE,
    THRUST_SCALE,
    ReplayScene,
    import_meshcat,
    load_scene,
    thruster_frames,
)
from .replay_samples import MAX_FRAMES, check_result, finite_samples, frame_samples

if TYPE_CHECKING:
    import meshcat

    from ..sim.results import Result
    from ..sim.system import System


class _StaticWindow:
    """A meshcat window that records the scene in-process instead of talking to a server.

    It keeps the scene tree exactly as meshcat's ZMQ server does (latest object, transform,
    properties and animation per node), so that ``meshcat.Visualizer(window=...)`` and
    Pinocchio's ``MeshcatVisualizer`` drive it unchanged, and :meth:`get_scene` (hence
    ``Visualizer.static_html()``) returns a standalone HTML page like the server's static
    export, with three differences: nothing needs a server or a port; floats are packed in
    single precision (half the size; the animation's are Float32Arrays already); commands
    are decoded synchronously, in order, so the page is complete once its scripts have run.
    """

    web_url = None

    def __init__(self, title: str = "uvms_pin", caption: str = "") -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.title = title
        self.caption = caption

    def send(self, command: Any) -> None:
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        packed = umsgpack.packb(data, force_float_precision="single")
        kind = data["type"]
        path = [p for p in data.get("path", "").split("/") if p]
        node = find_node(self.tree, path)
        if kind == "set_transform":
            node.transform = packed
        elif kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        elif kind == "delete":
            if path:
                find_node(self.tree, path[:-1]).pop(path[-1], None)
            else:
                self.tree = SceneTree()
        else:
            raise UvmsError(f"the offline meshcat window cannot handle {kind!r} commands; "
                            "use uvms_pin.outputs.viz.view() for a live viewer.")

    def commands(self) -> list[bytes]:
        """The scene as packed meshcat commands; animations last (they refer to nodes)."""
        from meshcat.servers.tree import walk

        out: list[bytes] = []
        animations: list[bytes] = []
        for node in walk(self.tree):
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            if node.animation is not None:
                animations.append(node.animation)
        return out + animations

    def get_scene(self) -> str:
        """Standalone HTML: meshcat's viewer inlined, the scene as embedded commands."""
        return static_page(self.commands(), self.title, self.caption)

    def open(self) -> None:
        raise UvmsError("an offline replay has no server to open; write it with "
                        "write_replay_html() and open the file.")

    def get_image(self) -> None:
        raise UvmsError("an offline replay cannot capture images; open the HTML file.")


def meshcat_viewer_js() -> str:
    """meshcat's bundled viewer (three.js included), ``viewer/dist/main.min.js``."""
    meshcat = import_meshcat()

    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    if not path.is_file():
        raise UvmsError(f"meshcat's viewer script is missing: {path}. Reinstall meshcat "
                        "(pip install --force-reinstall 'meshcat>=0.3.2').")
    return path.read_text(encoding="utf-8")


def static_page(commands: Sequence[bytes], title: str = "uvms_pin", caption: str = "") -> str:
    """An HTML page that shows meshcat ``commands`` (packed) with no network and no server."""
    viewer_js = meshcat_viewer_js().replace("</script", "<\\/script")
    encoded = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in commands)
    caption_div = (f'<div id="uvms-caption">{html.escape(caption)}</div>' if caption else "")
    return f"""<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{html.escape(title)}</title>
<style>
  body {{ margin: 0; }}
  #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
  #uvms-caption {{ position: absolute; left: 8px; bottom: 8px; max-width: 60vw;
    font: 12px/1.4 sans-serif; color: #fff; background: rgba(0, 0, 0, 0.45);
    padding: 4px 8px; border-radius: 4px; pointer-events: none; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{caption_div}
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var commands = [
{encoded}
  ];
  for (var i = 0; i < commands.length; i++) {{
    var text = atob(commands[i]);
    var bytes = new Uint8Array(text.length);
    for (var j = 0; j < text.length; j++) {{ bytes[j] = text.charCodeAt(j); }}
    viewer.handle_command_bytearray(bytes);
  }}
}})();
</script>
</body>
</html>
"""


#: msgpack extension type of a little-endian Float32Array: meshcat's viewer (msgpack-lite)
#: decodes it to a typed array, as it does for meshcat-python's packed numpy geometry.
_EXT_FLOAT32 = 0x17


class _Command:
    """A meshcat command given as its lowered dict (``window.send`` calls ``lower()``)."""

    __slots__ = ("data",)

    def __init__(self, data: dict) -> None:
        self.data = data

    def lower(self) -> dict:
        return self.data


def _float32_ext(values: np.ndarray) -> Any:
    """``values`` (any shape, row-major) as a msgpack Float32Array extension."""
    import umsgpack

    return umsgpack.Ext(_EXT_FLOAT32, np.ascontiguousarray(values, dtype="<f4").tobytes())


def _animation_command(clips: Sequence[tuple[str, Sequence[tuple]]], rate: float,
                       n_frames: int, loop: bool) -> dict:
    """A ``set_animation`` command whose tracks are typed arrays.

    meshcat's own ``Animation.lower()`` writes each track as ``keys``, a list of
    ``{"time": frame, "value": [...]}`` maps; three.js's ``KeyframeTrack.parse`` flattens
    those into ``times`` and ``values`` arrays, and it takes ``times``/``values`` as they
    are when a track has them.  So each track here is ``times`` (the frame numbers, as in
    ``keys``; the clip's ``fps`` scales them to seconds) and ``values`` (the keyframes'
    values, row after row) as Float32Arrays, the precision three.js keeps them in.  Boolean
    tracks stay lists of booleans (three.js keeps those in plain arrays).
    """
    times = _float32_ext(np.arange(n_frames, dtype=np.float32))
    animations = []
    for path, tracks in clips:
        lowered = []
        for name, jstype, values in tracks:
            values = np.asarray(values)
            if len(values) != n_frames:
                raise UvmsError(f"track {path}.{name} has {len(values)} keyframes, "
                                f"expected {n_frames}.")
            encoded = ([bool(v) for v in values] if values.dtype == bool
                       else _float32_ext(values))
            lowered.append({"name": f".{name}", "type": jstype, "times": times,
                            "values": encoded})
        animations.append({"path": path,
                           "clip": {"fps": rate, "name": "default", "tracks": lowered}})
    return {"type": "set_animation", "animations": animations,
            "options": {"play": True, "repetitions": math.inf if loop else 1}, "path": ""}


def animate(vis: meshcat.Visualizer, scene: ReplayScene, result: Result, fps: float,
             max_frames: int, loop: bool) -> tuple[int, float]:
    """Record the run as a meshcat animation on ``vis``; returns (keyframes, rate)."""
    samples, rate = frame_samples(result.t, fps, max_frames)
    clips, arrows = scene.keyframes(result, samples)
    vis.window.send(_Command(_animation_command(clips, rate, len(samples), loop)))
    # the scene before the animation starts: the first keyframe
    scene.robot.display(result.q_pin[samples[0]])
    for arrow, poses in arrows:
        arrow.set_live(vis, poses, 0)
    return len(samples), rate


def _caption(system: System, result: Result, force_scale: float, thrust_scale: float) -> str:
    span = float(result.t[-1] - result.t[0]) if len(result.t) else 0.0
    name = system.config.name or "run"
    parts = [f"uvms_pin replay: {name}, {span:.1f} s (NED, z down; grid = sea surface)"]
    if system.contacts.n:
        parts.append(f"contact force: magenta, 1 m per {1.0 / force_scale:.0f} N")
    if thruster_frames(system):
        parts.append(f"thrust: cyan, 1 m per {1.0 / thrust_scale:.0f} N")
    parts.append("end-effector path: green")
    faults = faults_text(fault_spans(result))
    if faults:
        parts.append(f"faults: {faults} (a thruster's arrow is what it delivers)")
    return "; ".join(parts) + ". Controls: Open Controls > Animations."


def replay_html(system: System, result: Result, *, fps: float = 30.0,
                max_frames: int = MAX_FRAMES, force_scale: float = FORCE_SCALE,
                thrust_scale: float = THRUST_SCALE, loop: bool = False) -> str:
    """The replay of ``result`` as a standalone HTML string (see :func:`write_replay_html`)."""
    meshcat = import_meshcat()

    check_result(system, result)
    result = finite_samples(result, f"the run {system.config.name or ''}".strip())
    window = _StaticWindow(title=f"uvms_pin replay: {system.config.name or 'run'}",
                           caption=_caption(system, result, force_scale, thrust_scale))
    vis = meshcat.Visualizer(window=window)
    scene = load_scene(vis, system, result, result.q_pin[0], force_scale, thrust_scale)
    animate(vis, scene, result, fps, max_frames, loop)
    return vis.static_html()


def write_replay_html(system: System, result: Result, path: str | Path, *,
                      fps: float = 30.0, max_frames: int = MAX_FRAMES,
                      force_scale: float = FORCE_SCALE, thrust_scale: float = THRUST_SCALE,
                      loop: bool = False) -> Path:
    """Write a self-contained HTML replay of a run: open it in a browser, offline.

    The page inlines meshcat's viewer (three.js) and embeds the scene; it needs no
    network and no server.  The animation plays once in real time (``loop`` repeats it);
    Open Controls > Animations has play, pause, reset, a time slider and a speed factor.

    Args:
        system: the system that ran (its geometry, planes and thrusters are drawn).
        result: the run, as returned by the simulator or :func:`uvms_pin.load_result`.
        path: the HTML file to write; written atomically (temporary file, then rename), so
            a failed write leaves the previous file, or no file, and no temporary file.
        fps: keyframes per simulated second.
        max_frames: at most this many keyframes (the rate drops for long runs; the browser
            interpolates between keyframes).
        force_scale: contact-force arrow length per newton [m/N].
        thrust_scale: thrust arrow length per newton [m/N].
        loop: repeat the animation.

    Returns:
        The written path.

    Raises:
        UvmsError: a result that does not match the system, or bad ``fps``/``max_frames``.
    """
    text = replay_html(system, result, fps=fps, max_frames=max_frames,
                       force_scale=force_scale, thrust_scale=thrust_scale, loop=loop)
    return _write_atomic(Path(path), text.encode("utf-8"))


def notebook_replay(system: System, result: Result, *, height: int = 480, **kwargs: Any):
    """The replay in a notebook cell, with no server (an ``IPython.display.HTML`` iframe).

    Keyword arguments go to :func:`replay_html`.  Make it the last expression of a cell.
    """
    from IPython.display import HTML

    page = replay_html(system, result, **kwargs)
    srcdoc = page.replace("&", "&amp;").replace('"', "&quot;")
    return HTML(f'<div style="width: 100%; height: {int(height)}px"><iframe '
                f'srcdoc="{srcdoc}" style="width: 100%; height: 100%; border: none">'
                '</iframe></div>')


def check_html_out(result: Path, out: Path) -> None:
    """Refuse an HTML output that would destroy the input or another result.

    Raises:
        OutputError: ``out`` is the result itself, an .npz, or a folder.
    """
    from ..errors import OutputError

    same = out.resolve() == result.resolve()
    with contextlib.suppress(OSError):
        same = same or (out.exists() and out.samefile(result))
    if same:
        raise OutputError(f"--out {out} is the result file being viewed; it would be "
                          f"overwritten with HTML: give an .html path, e.g. "
                          f"{result.with_suffix('.html')}.")
    if out.suffix.lower() == ".npz":
        raise OutputError(f"--out {out} is an .npz (a results file); the replay is HTML: "
                          f"give an .html path, e.g. {out.with_suffix('.html')}.")
    if out.is_dir():
        raise OutputError(f"--out {out} is a folder; give the HTML file to write, e.g. "
                          f"{out / result.with_suffix('.html').name}.")


def _write_atomic(path: Path, data: bytes) -> Path:
    """Write ``data`` beside ``path`` and rename it into place (mode 0644)."""
    from ..sim.results import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return path
