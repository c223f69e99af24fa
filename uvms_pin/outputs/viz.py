"""Meshcat views of a UVMS and self-contained HTML replays of a run.

Three ways to look at a system or a :class:`~uvms_pin.sim.results.Result`:

* :func:`write_replay_html` writes one HTML file that plays the run as an animation in any
  browser, with no network and no server: meshcat's viewer (three.js) is inlined and the
  scene is embedded as meshcat commands, the animation's keyframes as typed arrays (see
  :mod:`uvms_pin.outputs.replay_page`);
* :func:`view` shows the system (and optionally plays a run) in a live meshcat server, for
  scripts and notebooks;
* :func:`view_result` rebuilds the system of a saved result and writes (and opens) its
  replay; ``uvms-pin view RESULT`` calls it.

The scene: the robot's visual geometry (loaded with
:class:`pinocchio.visualize.MeshcatVisualizer`), each contact plane as a thin translucent
slab, the contact force at its contact frame as a magenta arrow (the force the robot exerts
on the environment, :data:`FORCE_SCALE` metres per newton), the thrusters' thrusts as cyan
arrows (the force on the vehicle, :data:`THRUST_SCALE`), and the end-effector's path as a
green line.  Everything is placed in NED under one root node rotated by R_x(pi), so the
scene is upright in meshcat's z-up world; meshcat's grid is the sea surface (z = 0) and its
axes are the NED axes (blue z points down).

meshcat is imported inside the functions only: ``import uvms_pin`` loads no visualisation.
"""

from __future__ import annotations

import webbrowser
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import ResultFileError, UvmsError
from .meshcat_scene import FORCE_SCALE, THRUST_SCALE, import_meshcat, load_scene
from .replay_page import animate, check_html_out, notebook_replay, replay_html, write_replay_html
from .replay_samples import MAX_FRAMES, check_result, finite_samples

if TYPE_CHECKING:
    import meshcat

    from ..sim.results import Result
    from ..sim.system import System


# ----------------------------------------------------------------------------- offline window


# ----------------------------------------------------------------------------- arrows


# ----------------------------------------------------------------------------- scene


# ----------------------------------------------------------------------------- public API


def view(system: System, result: Result | None = None, *, open: bool = False,
         zmq_url: str | None = None, fps: float = 30.0, max_frames: int = MAX_FRAMES,
         force_scale: float = FORCE_SCALE,
         thrust_scale: float = THRUST_SCALE) -> meshcat.Visualizer:
    """Show the system in a live meshcat viewer; with a result, play the run.

    Starts a meshcat server (or connects to ``zmq_url``, e.g. one started with
    ``meshcat-server``) and prints its URL.  Without a result the system is shown at its
    configured initial state.  In a notebook, end the cell with ``vis.jupyter_cell()``.

    Args:
        open: also open the viewer's URL in the default browser.
        zmq_url: an existing server's ZMQ address; None starts a new server.

    Returns:
        The ``meshcat.Visualizer``; draw more on it, or call ``static_html()`` on it.
    """
    meshcat = import_meshcat()

    vis = meshcat.Visualizer(zmq_url=zmq_url)
    if result is not None:
        check_result(system, result)
        result = finite_samples(result, f"the run {system.config.name or ''}".strip())
        scene = load_scene(vis, system, result, result.q_pin[0], force_scale, thrust_scale)
        animate(vis, scene, result, fps, max_frames, loop=False)
    else:
        load_scene(vis, system, None, system.initial_state().q_pin, force_scale,
                    thrust_scale)
    if open:
        vis.open()
    return vis


def load_run(path: str | Path, config: str | Path | Mapping | None = None
             ) -> tuple[System, Result]:
    """The system and the result of a saved run (``results.npz``).

    Args:
        config: the config to rebuild the system from; default the config stored in the
            result (its relative file paths are taken from the folder of the config file
            it ran, recorded in the result, else from the working directory).

    Raises:
        UvmsError: unreadable result, or a system that cannot be rebuilt (pass ``config``).
    """
    from ..loading.config_loader import load_config
    from ..loading.system_loader import load_system
    from ..sim.results import load_result

    path = Path(path)
    result = load_result(path)
    missing = [name for name in ("t", "q_pin") if name not in result]
    if missing:
        raise ResultFileError(f"{path}: has no array {missing[0]!r}, so it is not the "
                              f"results.npz of a run (it holds {sorted(result.arrays)}).")
    result = finite_samples(result, str(path), ResultFileError)   # NaN samples skipped
    source = config if config is not None else result.config
    if config is None and source and result.meta.get("config_dir"):
        source = load_config(source, base_dir=result.meta["config_dir"])
    if not source:
        raise UvmsError(f"{path}: the result holds no config; pass the config it ran "
                        "(uvms-pin view RESULT --config CONFIG.yaml).")
    try:
        system = load_system(source)
    except UvmsError as exc:
        if config is not None:
            raise
        raise UvmsError(f"{path}: cannot rebuild the system from the config stored in the "
                        f"result ({exc}). Pass the config file it ran: uvms-pin view "
                        f"{path} --config CONFIG.yaml.") from exc
    return system, result


def view_result(path: str | Path, config: str | Path | Mapping | None = None, *,
                html_out: str | Path | None = None, open: bool = True, **kwargs: Any) -> Path:
    """Write the HTML replay of a saved result and open it in the browser.

    Args:
        path: a ``results.npz`` written by :meth:`Result.save`.
        config: see :func:`load_run`.
        html_out: where to write the replay; default beside the result, ``.html`` suffix.
        open: open the replay in the default browser.
        kwargs: passed to :func:`write_replay_html`.

    Returns:
        The written HTML path.

    Raises:
        UvmsError: unreadable result, or a system that cannot be rebuilt (pass ``config``).
    """
    path = Path(path)
    out = Path(html_out) if html_out is not None else path.with_suffix(".html")
    check_html_out(path, out)
    system, result = load_run(path, config)
    written = write_replay_html(system, result, out, **kwargs)
    if open:
        webbrowser.open(written.resolve().as_uri(), new=2)
    return written


#: the views, and the replay writers re-exported as this module's face
__all__ = ["load_run", "notebook_replay", "replay_html", "view", "view_result",
           "write_replay_html"]
