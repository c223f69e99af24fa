"""Meshcat views of a UVMS and self-contained HTML replays of a run.

Three ways to look at a system or a :class:`~uvms_pin.sim.results.Result`:

* :func:`write_replay_html` writes one HTML file that plays the run as an animation in any
  browser, with no network and no server: meshcat's viewer (three.js) is inlined and the
  scene is embedded as meshcat commands, the animation's keyframes as typed arrays (see
  :func:`_animation_command`);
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

import base64
import contextlib
import html
import math
import warnings
import webbrowser
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..errors import ResultFileError, UvmsError

if TYPE_CHECKING:
    import meshcat

    from ..sim.results import Result
    from ..sim.system import System

#: Rotation from NED (z down) to meshcat's world (z up): R_x(pi).
R_NED_TO_VIEWER = np.diag([1.0, -1.0, -1.0])
#: Contact-force arrow length per newton [m/N] (1 m per 200 N).
FORCE_SCALE = 1.0 / 200.0
#: Thrust arrow length per newton [m/N] (1 m per 500 N).
THRUST_SCALE = 1.0 / 500.0
#: Default cap on animation keyframes of a replay (30 s at 30 frames per second).
MAX_FRAMES = 900

FORCE_COLOR = 0xD81B7A      # magenta
THRUST_COLOR = 0x1FB5E0     # cyan
PATH_COLOR = 0x2ECC40       # green
PLANE_COLOR = 0x9FB8C8      # grey-blue
PLANE_OPACITY = 0.3
PLANE_THICKNESS = 0.02      # [m]
ROOT = "uvms_ned"           # meshcat node holding the whole NED scene
_Y = np.array([0.0, 1.0, 0.0])


def _import_meshcat():
    """meshcat, imported on first use (its server module warns about a pyzmq API)."""
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", category=DeprecationWarning, module="zmq")
            warnings.filterwarnings("ignore", category=DeprecationWarning,
                                    message=".*zmq.eventloop.ioloop.*")
            import meshcat
            import meshcat.servers.zmqserver
    except ImportError as exc:
        raise UvmsError(f"visualisation needs meshcat: pip install 'uvms-pin[viz]' ({exc}).") \
            from exc
    return meshcat


def _pinocchio_meshcat_visualizer() -> type:
    """pinocchio's ``MeshcatVisualizer`` class.

    ``pinocchio.visualize`` also loads its Viser viewer, which imports trimesh (with scipy
    and networkx: about half a second) before it finds that viser is not installed.  When
    viser is missing that import is of no use, so it is skipped: ``trimesh`` reads as not
    installed while ``pinocchio.visualize`` loads, and nothing else changes (the Viser
    viewer needs viser either way).
    """
    import importlib.util
    import sys

    blocked = ("pinocchio.visualize" not in sys.modules and "trimesh" not in sys.modules
               and importlib.util.find_spec("viser") is None)
    if blocked:
        sys.modules["trimesh"] = None
    try:
        from pinocchio.visualize import MeshcatVisualizer
    finally:
        if blocked and sys.modules.get("trimesh", False) is None:
            del sys.modules["trimesh"]
    return MeshcatVisualizer


# ----------------------------------------------------------------------------- offline window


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
    meshcat = _import_meshcat()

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


# ----------------------------------------------------------------------------- arrows


@dataclass
class _Arrow:
    """An arrow node: a root (position, orientation), a shaft scaled along y, a cone head."""

    path: str
    radius: float
    head_length: float
    color: int
    on_top: bool = False     # drawn through other bodies (thrusters sit inside the hull)

    def load(self, vis: meshcat.Visualizer) -> None:
        import meshcat.geometry as mg

        if self.on_top:
            material = mg.MeshLambertMaterial(color=self.color, opacity=0.95,
                                              transparent=True, depthTest=False)
        else:
            material = mg.MeshLambertMaterial(color=self.color)
        h = self.head_length
        vis[f"{self.path}/shaft/body"].set_object(mg.Cylinder(1.0, self.radius), material)
        vis[f"{self.path}/shaft/body"].set_transform(_translation([0.0, 0.5, 0.0]))
        vis[f"{self.path}/head/body"].set_object(
            mg.Cylinder(h, radiusTop=0.0, radiusBottom=2.2 * self.radius), material)
        vis[f"{self.path}/head/body"].set_transform(_translation([0.0, 0.5 * h, 0.0]))
        vis[self.path].set_property("visible", False)

    def poses(self, origins: np.ndarray, vectors: np.ndarray, scale: float
              ) -> dict[str, np.ndarray]:
        """Keyframe values, one row per keyframe, of an arrow from each of ``origins``
        (N, 3) along the matching row of ``vectors`` (N, 3) times ``scale``."""
        origins = np.asarray(origins, dtype=float)
        vectors = np.asarray(vectors, dtype=float)
        norm = np.linalg.norm(vectors, axis=1)
        length = norm * scale
        visible = length > 1e-3
        u = np.where(visible[:, None], vectors / np.where(visible, norm, 1.0)[:, None], _Y)
        h = self.head_length
        shaft = np.maximum(length - h, 1e-4)
        head = np.where(visible, np.minimum(1.0, length / h), 1.0)
        ones, zeros = np.ones_like(shaft), np.zeros_like(shaft)
        return {"position": origins, "quaternion": _quaternions_from_y(u),
                "shaft": np.column_stack([ones, shaft, ones]),
                "head_position": np.column_stack([zeros, shaft, zeros]),
                "head_scale": np.column_stack([head, head, head]), "visible": visible}

    def tracks(self, poses: Mapping[str, np.ndarray]) -> list[tuple[str, list[tuple]]]:
        """The arrow's animation: (node path, [(property, three.js type, values)])."""
        return [(self.path, [("position", "vector3", poses["position"]),
                             ("quaternion", "quaternion", poses["quaternion"]),
                             ("visible", "boolean", poses["visible"])]),
                (f"{self.path}/shaft", [("scale", "vector3", poses["shaft"])]),
                (f"{self.path}/head", [("position", "vector3", poses["head_position"]),
                                       ("scale", "vector3", poses["head_scale"])])]

    def set_live(self, vis: meshcat.Visualizer, poses: Mapping[str, np.ndarray],
                 k: int = 0) -> None:
        """Place the arrow in a live viewer at keyframe ``k`` of ``poses``."""
        x, y, z, w = (float(v) for v in poses["quaternion"][k])
        T = pin.SE3(pin.Quaternion(w, x, y, z).matrix(),
                    np.array(poses["position"][k], dtype=float))
        vis[self.path].set_transform(T.homogeneous)
        vis[f"{self.path}/shaft"].set_transform(np.diag([*poses["shaft"][k], 1.0]))
        head = np.diag([*poses["head_scale"][k], 1.0])
        head[:3, 3] = poses["head_position"][k]
        vis[f"{self.path}/head"].set_transform(head)
        vis[self.path].set_property("visible", bool(poses["visible"][k]))


def _quaternions_from_y(u: np.ndarray) -> np.ndarray:
    """Quaternions (x y z w, as three.js) rotating +y onto each row of ``u`` (N, 3, unit):
    Eigen's ``setFromTwoVectors`` (``pin.Quaternion.FromTwoVectors(_Y, u)``) row by row."""
    v1 = u / np.linalg.norm(u, axis=1, keepdims=True)
    c = v1[:, 1]                                       # y . v1
    opposite = c < -1.0 + 1e-12                        # Eigen's special case: any axis
    s = np.sqrt(np.where(opposite, 2.0, (1.0 + c) * 2.0))
    invs = 1.0 / s
    quat = np.column_stack([v1[:, 2] * invs, np.zeros_like(c), -v1[:, 0] * invs, 0.5 * s])
    for k in np.flatnonzero(opposite):
        quat[k] = pin.Quaternion.FromTwoVectors(_Y, u[k]).coeffs()
    return quat


def _quaternions_from_matrices(R: np.ndarray) -> np.ndarray:
    """Quaternions (x y z w) of rotation matrices ``R`` (..., 3, 3), possibly scaled: what
    meshcat's ``animation.js_quaternion`` (``transformations.quaternion_from_matrix``, the
    eigenvector method) gives for each matrix, with w >= 0."""
    m = R
    K = np.zeros((*R.shape[:-2], 4, 4))
    K[..., 0, 0] = m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2]
    K[..., 1, 0] = m[..., 0, 1] + m[..., 1, 0]
    K[..., 1, 1] = m[..., 1, 1] - m[..., 0, 0] - m[..., 2, 2]
    K[..., 2, 0] = m[..., 0, 2] + m[..., 2, 0]
    K[..., 2, 1] = m[..., 1, 2] + m[..., 2, 1]
    K[..., 2, 2] = m[..., 2, 2] - m[..., 0, 0] - m[..., 1, 1]
    K[..., 3, 0] = m[..., 2, 1] - m[..., 1, 2]
    K[..., 3, 1] = m[..., 0, 2] - m[..., 2, 0]
    K[..., 3, 2] = m[..., 1, 0] - m[..., 0, 1]
    K[..., 3, 3] = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    K /= 3.0
    w, V = np.linalg.eigh(K)                           # K's lower triangle, as meshcat
    q = np.take_along_axis(V, np.argmax(w, axis=-1)[..., None, None], axis=-1)[..., 0]
    return np.where(q[..., 3:] < 0.0, -q, q)           # rows of K: x y z w


def _translation(p: Sequence[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


# ----------------------------------------------------------------------------- scene


@dataclass
class _Scene:
    """What was loaded into a viewer, and how to place it at one sample of a run."""

    system: System
    robot: Any                                   # pinocchio MeshcatVisualizer
    center: np.ndarray                           # NED point at the viewer's origin
    radius: float                                # half size of the scene [m]
    force_frames: list[int] = field(default_factory=list)
    force_planes: list[list[int]] = field(default_factory=list)
    force_arrows: list[_Arrow] = field(default_factory=list)
    thrust_arrows: list[_Arrow] = field(default_factory=list)
    force_scale: float = FORCE_SCALE
    thrust_scale: float = THRUST_SCALE

    def keyframes(self, result: Result, samples: np.ndarray
                  ) -> tuple[list[tuple[str, list[tuple]]], list[tuple[_Arrow, dict]]]:
        """The animation at ``samples`` of ``result``, and every arrow's poses there.

        Returns ``(clips, arrows)``: clips are (node path, [(property, three.js type,
        values)]) with one row of values per sample, in the order meshcat's ``Animation``
        records them (robot visuals, then force arrows, then thrusters); arrows are
        (arrow, poses) for :meth:`_Arrow.set_live`.  One kinematics pass per sample; the
        rest is done on whole arrays.
        """
        robot = self.robot
        model, gmodel = robot.model, robot.visual_model
        data, gdata = model.createData(), gmodel.createData()
        visuals = list(gmodel.geometryObjects)
        gids = [gmodel.getGeometryId(g.name) for g in visuals]
        q = np.asarray(result.q_pin, dtype=float)
        n = len(samples)
        oMg = np.empty((n, len(visuals), 4, 4))
        body = np.empty((n, 4, 4))
        contact = np.empty((n, len(self.force_frames), 3))
        for k, i in enumerate(samples):
            pin.forwardKinematics(model, data, q[i])
            pin.updateGeometryPlacements(model, data, gmodel, gdata)
            for j, gid in enumerate(gids):
                oMg[k, j] = gdata.oMg[gid].homogeneous
            body[k] = data.oMi[1].homogeneous
            for j, fid in enumerate(self.force_frames):
                contact[k, j] = pin.updateFramePlacement(model, data, fid).translation

        # the visuals as pinocchio's MeshcatVisualizer.updatePlacements places them
        clips: list[tuple[str, list[tuple]]] = []
        for j, visual in enumerate(visuals):
            T = oMg[:, j]
            geom = visual.geometry
            if type(geom).__name__ in ("Plane", "Halfspace"):     # coal's, shifted by d n
                T[:, :3, 3] += T[:, :3, :3] @ (geom.d * np.asarray(geom.n, dtype=float))
            T[:, :, :3] *= np.asarray(visual.meshScale, dtype=float).reshape(3)
            node = robot.viewer[robot.getViewerNodeName(visual, pin.GeometryType.VISUAL)]
            quat = _quaternions_from_matrices(T[:, :3, :3])
            clips.append((node.path.lower(), [("position", "vector3", T[:, :3, 3]),
                                              ("quaternion", "quaternion", quat)]))

        arrows: list[tuple[_Arrow, dict]] = []
        f_planes = result.arrays.get("f_planes")
        for j, (arrow, planes) in enumerate(zip(self.force_arrows, self.force_planes,
                                                strict=True)):
            if f_planes is not None and f_planes.ndim == 3 and f_planes.shape[1] > 0:
                f = f_planes[samples][:, planes].sum(axis=1)
            else:
                f = np.asarray(result.f_contact, dtype=float)[samples]
            arrows.append((arrow, arrow.poses(contact[:, j], f, self.force_scale)))
        thrust = result.arrays.get("thrust")
        if thrust is not None and thrust.shape[1:] == (len(self.thrust_arrows),):
            R, p = body[:, :3, :3], body[:, :3, 3]
            for arrow, t_cfg, u in zip(self.thrust_arrows, _thrusters(self.system),
                                       np.asarray(thrust, dtype=float)[samples].T,
                                       strict=True):
                d = np.asarray(t_cfg.direction, dtype=float)
                d = d / np.linalg.norm(d)
                origin = R @ np.asarray(t_cfg.position, dtype=float) + p
                arrows.append((arrow, arrow.poses(origin, (R @ d) * u[:, None],
                                                  self.thrust_scale)))
        for arrow, poses in arrows:
            clips.extend((robot.viewer[path].path.lower(), tracks)
                         for path, tracks in arrow.tracks(poses))
        return clips, arrows


def _thrusters(system: System) -> tuple:
    return tuple(system.config.system.actuators.thrusters)


def _extent(system: System, qs: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (NED) and half diagonal of the box holding every body over the samples."""
    model = system.model
    data = model.createData()
    points = []
    for q in qs:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        points.extend(f.translation for f in list(data.oMf)[1:])   # not the universe
    points = np.array(points)
    lo, hi = points.min(axis=0), points.max(axis=0)
    return 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo)) + 1.0


#: Camera directions from the scene's centre (NED), in order of preference: starboard side,
#: a little ahead or behind, above; then port side; then from above.
_CAMERA_DIRECTIONS = np.array([[0.3, 0.9, -0.3], [-0.3, 0.9, -0.3], [0.3, -0.9, -0.3],
                               [-0.3, -0.9, -0.3], [-0.9, 0.3, -0.3], [0.0, 0.3, -0.95]])


def _camera_offset(system: System, center: np.ndarray, distance: float) -> np.ndarray:
    """Camera position relative to ``center`` (NED): the first preferred direction that
    keeps it on the free side of every contact plane (never looking through a wall)."""
    contacts = system.contacts
    for direction in _CAMERA_DIRECTIONS:
        offset = distance * direction / np.linalg.norm(direction)
        depth = contacts.normals @ (center + offset) - np.sum(contacts.normals *
                                                              contacts.points, axis=1)
        if np.all(depth < 0.0):
            return offset
    return distance * _CAMERA_DIRECTIONS[0] / np.linalg.norm(_CAMERA_DIRECTIONS[0])


def _root_transform(center: np.ndarray) -> np.ndarray:
    """NED -> viewer: rotate by R_x(pi) and put ``center`` at the viewer's origin."""
    T = np.eye(4)
    T[:3, :3] = R_NED_TO_VIEWER
    T[:3, 3] = -R_NED_TO_VIEWER @ center
    return T


def _load_scene(vis: meshcat.Visualizer, system: System, result: Result | None,
                q0: np.ndarray, force_scale: float, thrust_scale: float) -> _Scene:
    """Load robot, planes, path and arrows into ``vis`` and set the camera."""
    import meshcat.geometry as mg

    MeshcatVisualizer = _pinocchio_meshcat_visualizer()
    samples = result.q_pin[:: max(1, len(result.q_pin) // 200)] if result is not None else [q0]
    center, radius = _extent(system, np.atleast_2d(samples))
    root = _root_transform(center)
    vis[ROOT].set_transform(root)
    # meshcat's grid is the sea surface and its axes the NED axes
    vis["/Grid"].set_transform(root)
    vis["/Axes"].set_transform(root)
    # the camera looks at the centre; "rotated" is y-up: world (x, y, z) is (x, z, -y) there
    cam_world = R_NED_TO_VIEWER @ _camera_offset(system, center, max(3.0, 1.7 * radius))
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(cam_world[0]), float(cam_world[2]), float(-cam_world[1])])

    geom = system.uvms.build_geometry("visual")
    robot = MeshcatVisualizer(system.model, None, geom)
    robot.initViewer(viewer=vis)
    robot.loadViewerModel(rootNodeName=f"{ROOT}/robot")
    robot.display(q0)
    scene = _Scene(system, robot, center, radius, force_scale=force_scale,
                   thrust_scale=thrust_scale)

    contacts = system.contacts
    for name, point, normal in zip(contacts.names, contacts.points, contacts.normals,
                                   strict=True):
        # a slab whose face is the plane, centred below (beside) the scene's centre
        foot = center - normal * float(normal @ (center - point))
        placement = pin.SE3(pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]),
                                                          normal).matrix(),
                            foot + 0.5 * PLANE_THICKNESS * normal)
        side = 2.0 * radius + 2.0
        vis[f"{ROOT}/planes/{name}"].set_object(
            mg.Box([side, side, PLANE_THICKNESS]),
            mg.MeshLambertMaterial(color=PLANE_COLOR, opacity=PLANE_OPACITY,
                                   transparent=True, depthWrite=False))
        vis[f"{ROOT}/planes/{name}"].set_transform(placement.homogeneous)

    if result is not None:
        path = np.asarray(result.x_ee, dtype=float)
        if len(path) > 1:
            vis[f"{ROOT}/ee_path"].set_object(
                mg.Line(mg.PointsGeometry(path.T.astype(np.float32)),
                        mg.LineBasicMaterial(color=PATH_COLOR, linewidth=2)))
        by_frame: dict[int, list[int]] = {}
        for k, fid in enumerate(contacts.frame_ids):
            by_frame.setdefault(int(fid), []).append(k)
        for fid, planes in by_frame.items():
            arrow = _Arrow(f"{ROOT}/forces/{system.model.frames[fid].name}", 0.025, 0.15,
                           FORCE_COLOR)
            arrow.load(vis)
            scene.force_frames.append(fid)
            scene.force_planes.append(planes)
            scene.force_arrows.append(arrow)
        for t_cfg in _thrusters(system):
            arrow = _Arrow(f"{ROOT}/thrusters/{t_cfg.name}", 0.02, 0.12, THRUST_COLOR,
                           on_top=True)
            arrow.load(vis)
            scene.thrust_arrows.append(arrow)
    return scene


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


def _check_result(system: System, result: Result) -> None:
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


def _animate(vis: meshcat.Visualizer, scene: _Scene, result: Result, fps: float,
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
    if _thrusters(system):
        parts.append(f"thrust: cyan, 1 m per {1.0 / thrust_scale:.0f} N")
    parts.append("end-effector path: green")
    return "; ".join(parts) + ". Controls: Open Controls > Animations."


# ----------------------------------------------------------------------------- public API


def replay_html(system: System, result: Result, *, fps: float = 30.0,
                max_frames: int = MAX_FRAMES, force_scale: float = FORCE_SCALE,
                thrust_scale: float = THRUST_SCALE, loop: bool = False) -> str:
    """The replay of ``result`` as a standalone HTML string (see :func:`write_replay_html`)."""
    meshcat = _import_meshcat()

    _check_result(system, result)
    result = finite_samples(result, f"the run {system.config.name or ''}".strip())
    window = _StaticWindow(title=f"uvms_pin replay: {system.config.name or 'run'}",
                           caption=_caption(system, result, force_scale, thrust_scale))
    vis = meshcat.Visualizer(window=window)
    scene = _load_scene(vis, system, result, result.q_pin[0], force_scale, thrust_scale)
    _animate(vis, scene, result, fps, max_frames, loop)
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
    meshcat = _import_meshcat()

    vis = meshcat.Visualizer(zmq_url=zmq_url)
    if result is not None:
        _check_result(system, result)
        result = finite_samples(result, f"the run {system.config.name or ''}".strip())
        scene = _load_scene(vis, system, result, result.q_pin[0], force_scale, thrust_scale)
        _animate(vis, scene, result, fps, max_frames, loop=False)
    else:
        _load_scene(vis, system, None, system.initial_state().q_pin, force_scale,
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
    _check_html_out(path, out)
    system, result = load_run(path, config)
    written = write_replay_html(system, result, out, **kwargs)
    if open:
        webbrowser.open(written.resolve().as_uri(), new=2)
    return written


def _check_html_out(result: Path, out: Path) -> None:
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
