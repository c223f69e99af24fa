"""The meshcat scene of a UVMS and its run: the robot's visual geometry, the contact planes,
the contact force and thrust arrows and the end-effector path, placed in NED under one root
rotated by R_x(pi); and the run's samples (finite, thinned) that animate it."""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..errors import UvmsError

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


FORCE_COLOR = 0xD81B7A      # magenta


THRUST_COLOR = 0x1FB5E0     # cyan


PATH_COLOR = 0x2ECC40       # green


PLANE_COLOR = 0x9FB8C8      # grey-blue


PLANE_OPACITY = 0.3


PLANE_THICKNESS = 0.02      # [m]


ROOT = "uvms_ned"           # meshcat node holding the whole NED scene


_Y = np.array([0.0, 1.0, 0.0])


def import_meshcat():
    """meshcat, imported on first use (its server module warns about a pyzmq API)."""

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


@dataclass
class ReplayScene:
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
            for arrow, t_cfg, u in zip(self.thrust_arrows, thruster_frames(self.system),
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


def thruster_frames(system: System) -> tuple:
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


def load_scene(vis: meshcat.Visualizer, system: System, result: Result | None,
                q0: np.ndarray, force_scale: float, thrust_scale: float) -> ReplayScene:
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
    scene = ReplayScene(system, robot, center, radius, force_scale=force_scale,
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
        for t_cfg in thruster_frames(system):
            arrow = _Arrow(f"{ROOT}/thrusters/{t_cfg.name}", 0.02, 0.12, THRUST_COLOR,
                           on_top=True)
            arrow.load(vis)
            scene.thrust_arrows.append(arrow)
    return scene


