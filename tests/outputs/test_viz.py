"""Meshcat replays (issue 7): offline HTML, atomic writes, and a real headless browser."""

from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import uvms_pin
from uvms_pin.errors import UvmsError
from uvms_pin.outputs import meshcat_scene, replay_page, replay_samples, viz
from uvms_pin.sim.results import Result
from uvms_pin.sim.simulator import Simulator

from ..conftest import CONFIGS, ROOT

CHROMIUM_INSTALL = "apt-get update && apt-get install -y chromium"
#: URLs allowed in the page: XML namespace names inside three.js, never fetched.
NAMESPACES = {"http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg"}


def contact_config() -> dict:
    """paper_release with a floor and a wall ahead: surging, the tip bumps the wall."""
    cfg = yaml.safe_load((CONFIGS / "paper_release.yaml").read_text())
    cfg["system"]["vehicle"]["urdf"] = str(ROOT / "urdf" / "uvms_paper.urdf")
    cfg["system"]["contacts"] = [
        {"name": "floor", "point": [0.0, 0.0, 11.0], "normal": [0.0, 0.0, 1.0],
         "stiffness": 1.0e4},                       # 1 m below the start (10 m deep)
        {"name": "wall", "point": [2.5, 0.0, 0.0], "normal": [1.0, 0.0, 0.0],
         "stiffness": 1.0e4},
    ]
    cfg["open_loop"] = {"vehicle_wrench": [300.0, 0.0, 0.0, 0.0, 0.0, 0.0]}
    cfg["simulation"]["duration"] = 3.0
    return cfg


@pytest.fixture(scope="module")
def run() -> tuple[uvms_pin.System, Result]:
    system = uvms_pin.load_system(contact_config())
    result = Simulator(system).run(duration=3.0)
    assert np.any(np.linalg.norm(result.f_contact, axis=1) > 0), "scenario lost its contact"
    return system, result


@pytest.fixture(scope="module")
def replay(run, tmp_path_factory) -> Path:
    system, result = run
    return replay_page.write_replay_html(system, result, tmp_path_factory.mktemp("replay") /
                                 "replay.html")


def embedded_commands(page: str) -> list[dict]:
    """Decode the meshcat commands a replay page embeds.

    Animation tracks stored as typed arrays (``times``/``values``) also get meshcat's
    ``keys`` list (``{"time", "value"}`` per keyframe), the two forms three.js's
    ``KeyframeTrack.parse`` reads alike.
    """
    import umsgpack

    body = page.split("var commands = [", 1)[1].split("];", 1)[0]
    commands = [umsgpack.unpackb(base64.b64decode(s))
                for s in re.findall(r'"([A-Za-z0-9+/=]+)"', body)]
    for c in commands:
        for a in c.get("animations", []) if c["type"] == "set_animation" else []:
            for track in a["clip"]["tracks"]:
                if "keys" not in track:
                    times, values = track_arrays(track)
                    track["keys"] = [{"time": t, "value": v}
                                     for t, v in zip(times.tolist(), values.tolist(),
                                                     strict=True)]
    return commands


def track_arrays(track: dict) -> tuple[np.ndarray, np.ndarray]:
    """A decoded track's keyframe times (frames) and values (one row per keyframe), from
    typed arrays (msgpack extension 0x17, little-endian float32) or from ``keys``."""
    import umsgpack

    def array(x) -> np.ndarray:
        if isinstance(x, umsgpack.Ext):
            assert x.type == 0x17, f"{track['name']}: extension type {x.type:#x}"
            return np.frombuffer(x.data, dtype="<f4")
        return np.asarray(x)

    if "times" in track:
        times = array(track["times"])
        values = array(track["values"])
    else:
        times = np.array([k["time"] for k in track["keys"]], dtype=np.float32)
        values = np.array([k["value"] for k in track["keys"]])
    if values.dtype != bool:
        values = values.astype(np.float32)
    values = values.reshape(len(times), -1)
    return times.astype(np.float32), values[:, 0] if values.shape[1] == 1 else values


# ----------------------------------------------------------------------------- content


def test_core_package_imports_no_visualisation() -> None:
    code = ("import sys, uvms_pin, uvms_pin.sim.simulator, uvms_pin.outputs.viz; "
            "bad = [m for m in ('meshcat', 'IPython', 'zmq') if m in sys.modules]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_replay_is_self_contained_and_offline(replay: Path) -> None:
    page = replay.read_text(encoding="utf-8")
    # meshcat's viewer (three.js inside) is inlined, not referenced
    viewer_js = replay_page.meshcat_viewer_js()
    assert viewer_js[:2000].replace("</script", "<\\/script") in page
    assert "new MeshCat.Viewer" in page
    assert not re.search(r"<script[^>]*\bsrc\s*=", page, re.I)
    assert not re.search(r"<link\b", page, re.I)
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", page, re.I)
    assert not re.search(r"@import|url\(\s*['\"]?https?:", page, re.I)
    urls = set(re.findall(r"https?://[^\s\"'<>)\\]+", page))
    assert urls <= NAMESPACES, f"network references in the replay: {urls - NAMESPACES}"


def test_replay_animates_robot_planes_force_and_thrust(run, replay: Path) -> None:
    system, result = run
    commands = embedded_commands(replay.read_text(encoding="utf-8"))
    by_path: dict[str, list[dict]] = {}
    for c in commands:
        by_path.setdefault(c["path"], []).append(c)
    # NED root: R_x(pi) (column-major 4x4 in meshcat's set_transform)
    root = next(c for c in by_path["/meshcat/uvms_ned"] if c["type"] == "set_transform")
    R = np.array(root["matrix"]).reshape(4, 4).T[:3, :3]
    np.testing.assert_allclose(R, np.diag([1.0, -1.0, -1.0]), atol=1e-6)
    for name in system.contacts.names:
        plane = by_path[f"/meshcat/uvms_ned/planes/{name}"][0]
        assert plane["object"]["materials"][0]["transparent"] is True
    # the camera is on the free side of every plane (it never looks through a wall)
    cam = by_path["/Cameras/default/rotated/<object>"][-1]
    a, b, c = cam["value"]                                        # y-up: world (a, -c, b)
    T = np.array(root["matrix"]).reshape(4, 4).T
    cam_ned = T[:3, :3].T @ (np.array([a, -c, b]) - T[:3, 3])
    depth = np.einsum("ij,ij->i", system.contacts.normals, cam_ned - system.contacts.points)
    assert np.all(depth < 0.0), depth
    assert by_path["/meshcat/uvms_ned/ee_path"][0]["object"]["object"]["type"] == "Line"

    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    assert commands[-1] is anim, "the animation must come after the nodes it drives"
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    samples, rate = replay_samples.frame_samples(result.t, 30.0, replay_samples.MAX_FRAMES)
    assert rate == 30.0 and len(samples) == 91                   # 3 s in real time
    geoms = system.uvms.build_geometry("visual").geometryObjects
    for g in geoms:
        clip = clips[f"/meshcat/uvms_ned/robot/visuals/{g.name}"]
        tracks = {t["name"]: t for t in clip["tracks"]}
        assert clip["fps"] == pytest.approx(30.0)
        assert len(tracks[".position"]["keys"]) == len(samples)
        assert len(tracks[".quaternion"]["keys"]) == len(samples)
    for t_cfg in system.config.system.actuators.thrusters:
        assert f"/meshcat/uvms_ned/thrusters/{t_cfg.name}" in clips
    # one force arrow (both planes act on the end effector), visible exactly in contact
    force = clips["/meshcat/uvms_ned/forces/end_effector"]
    visible = next(t for t in force["tracks"] if t["name"] == ".visible")
    shown = np.array([k["value"] for k in visible["keys"]])
    expected = (np.linalg.norm(result.f_contact[samples], axis=1) * meshcat_scene.FORCE_SCALE
                > 1e-3)
    np.testing.assert_array_equal(shown, expected)
    assert shown.any() and not shown.all()
    # its shaft grows with the force: 1 m per 200 N, less the head
    shaft = next(t for t in clips["/meshcat/uvms_ned/forces/end_effector/shaft"]["tracks"]
                 if t["name"] == ".scale")
    k = int(np.argmax(np.linalg.norm(result.f_contact[samples], axis=1)))
    length = np.linalg.norm(result.f_contact[samples[k]]) * meshcat_scene.FORCE_SCALE
    assert shaft["keys"][k]["value"][1] == pytest.approx(max(length - 0.15, 1e-4), rel=1e-5)


def test_frame_samples_play_in_real_time_and_are_capped() -> None:
    t = np.arange(0.0, 20.0 + 1e-9, 0.01)
    idx, rate = replay_samples.frame_samples(t, 30.0, 10_000)
    assert rate == 30.0 and len(idx) == 601
    np.testing.assert_allclose(t[idx], np.arange(601) / 30.0, atol=0.005 + 1e-12)
    idx, rate = replay_samples.frame_samples(t, 30.0, 101)
    assert len(idx) == 101 and rate == pytest.approx(5.0)
    assert replay_samples.frame_samples(t[:1], 30.0, 100)[0].tolist() == [0]
    with pytest.raises(UvmsError, match="fps"):
        replay_samples.frame_samples(t, 0.0, 100)


# ----------------------------------------------------------------------------- encoding


def frame_by_frame_animation(system: uvms_pin.System, result: Result) -> dict:
    """The run's ``set_animation`` command recorded as the replay did before issue 14:
    meshcat's ``Animation``, one ``at_frame`` per keyframe driven by pinocchio's
    ``MeshcatVisualizer.display``, each arrow posed with ``pin.Quaternion.FromTwoVectors``,
    then packed as the offline window packs (msgpack, single-precision floats) and decoded.
    """
    import meshcat
    import pinocchio as pin
    import umsgpack
    from meshcat.animation import Animation
    from meshcat.commands import SetAnimation

    vis = meshcat.Visualizer(window=replay_page._StaticWindow())
    scene = meshcat_scene.load_scene(vis, system, result, result.q_pin[0],
                                     meshcat_scene.FORCE_SCALE, meshcat_scene.THRUST_SCALE)
    samples, rate = replay_samples.frame_samples(result.t, 30.0, replay_samples.MAX_FRAMES)
    y = np.array([0.0, 1.0, 0.0])

    def arrow(frame, a, origin, vector, scale) -> None:
        length = float(np.linalg.norm(vector)) * scale
        visible = length > 1e-3
        u = vector / np.linalg.norm(vector) if visible else y
        quat = pin.Quaternion.FromTwoVectors(y, u).coeffs()
        shaft = max(length - a.head_length, 1e-4)
        head = min(1.0, length / a.head_length) if visible else 1.0
        frame[a.path].set_property("position", "vector3", [float(v) for v in origin])
        frame[a.path].set_property("quaternion", "quaternion", [float(v) for v in quat])
        frame[a.path].set_property("visible", "boolean", visible)
        frame[f"{a.path}/shaft"].set_property("scale", "vector3", [1.0, shaft, 1.0])
        frame[f"{a.path}/head"].set_property("position", "vector3", [0.0, shaft, 0.0])
        frame[f"{a.path}/head"].set_property("scale", "vector3", [head] * 3)

    anim = Animation(default_framerate=rate)
    robot, data = scene.robot, scene.robot.data
    f_planes, thrust = result.arrays["f_planes"], result.arrays["thrust"]
    live = robot.viewer
    try:
        for k, i in enumerate(samples):
            with anim.at_frame(vis, k) as frame:
                robot.viewer = frame
                robot.display(result.q_pin[i])
                pin.updateFramePlacements(robot.model, data)
                for a, fid, planes in zip(scene.force_arrows, scene.force_frames,
                                          scene.force_planes, strict=True):
                    arrow(frame, a, data.oMf[fid].translation, f_planes[i, planes].sum(axis=0),
                          meshcat_scene.FORCE_SCALE)
                body = data.oMi[1]
                for a, t_cfg, u in zip(scene.thrust_arrows,
                                       system.config.system.actuators.thrusters, thrust[i],
                                       strict=True):
                    d = np.asarray(t_cfg.direction, dtype=float)
                    arrow(frame, a, body.act(np.asarray(t_cfg.position, dtype=float)),
                          body.rotation @ (d / np.linalg.norm(d)) * float(u),
                          meshcat_scene.THRUST_SCALE)
    finally:
        robot.viewer = live
    packed = umsgpack.packb(SetAnimation(anim, play=True, repetitions=1).lower(),
                            force_float_precision="single")
    return umsgpack.unpackb(packed)


@pytest.fixture(scope="module")
def reference_animation(run) -> dict:
    return frame_by_frame_animation(*run)


def test_replay_tracks_are_float32_typed_arrays(run, replay: Path) -> None:
    _, result = run
    (anim,) = [c for c in embedded_commands(replay.read_text(encoding="utf-8"))
               if c["type"] == "set_animation"]
    n = len(replay_samples.frame_samples(result.t, 30.0, replay_samples.MAX_FRAMES)[0])
    size = {"vector3": 3, "quaternion": 4}
    for a in anim["animations"]:
        for track in a["clip"]["tracks"]:
            times = track["times"]
            assert times.type == 0x17 and len(times.data) == 4 * n          # Float32Array
            np.testing.assert_array_equal(np.frombuffer(times.data, "<f4"), np.arange(n))
            if track["type"] == "boolean":
                assert [type(v) for v in track["values"]] == [bool] * n
            else:
                assert track["values"].type == 0x17
                assert len(track["values"].data) == 4 * size[track["type"]] * n


def test_replay_poses_equal_the_frame_by_frame_recording(replay: Path,
                                                         reference_animation: dict) -> None:
    """The typed-array animation decodes to the keyframes meshcat's Animation recorded."""
    (anim,) = [c for c in embedded_commands(replay.read_text(encoding="utf-8"))
               if c["type"] == "set_animation"]
    ref = reference_animation
    assert anim["options"] == ref["options"] and anim["path"] == ref["path"]
    assert [a["path"] for a in anim["animations"]] == [a["path"] for a in ref["animations"]]
    for a, b in zip(anim["animations"], ref["animations"], strict=True):
        assert a["clip"]["fps"] == b["clip"]["fps"] and a["clip"]["name"] == b["clip"]["name"]
        names = [(t["name"], t["type"]) for t in a["clip"]["tracks"]]
        assert names == [(t["name"], t["type"]) for t in b["clip"]["tracks"]], a["path"]
        for ta, tb in zip(a["clip"]["tracks"], b["clip"]["tracks"], strict=True):
            (times_a, values_a), (times_b, values_b) = track_arrays(ta), track_arrays(tb)
            np.testing.assert_array_equal(times_a, times_b)
            assert values_a.shape == values_b.shape, (a["path"], ta["name"])
            if values_b.dtype == bool:
                np.testing.assert_array_equal(values_a, values_b)
            else:                              # float32 both; equal up to its last digit
                np.testing.assert_allclose(values_a, values_b, rtol=1e-6, atol=1e-6,
                                           err_msg=f"{a['path']} {ta['name']}")


def test_replay_skips_the_unused_trimesh_import() -> None:
    """pinocchio.visualize's Viser viewer imports trimesh (about 0.5 s) even without viser;
    the replay skips that import then, and leaves trimesh importable."""
    code = ("import importlib.util, sys; from uvms_pin.outputs import meshcat_scene; "
            "meshcat_scene._pinocchio_meshcat_visualizer(); "
            "assert 'pinocchio.visualize' in sys.modules; "
            "viser = importlib.util.find_spec('viser') is not None; "
            "assert viser or 'trimesh' not in sys.modules, 'trimesh imported'; "
            "assert sys.modules.get('trimesh', 1) is not None; "
            "importlib.util.find_spec('trimesh') is None or __import__('trimesh')")
    subprocess.run([sys.executable, "-c", code], check=True)


# ----------------------------------------------------------------------------- writing


def test_write_is_atomic(run, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    system, result = run
    short = Result({k: v[:11] for k, v in result.arrays.items()}, result.config, result.meta)
    target = tmp_path / "out" / "replay.html"
    replay_page.write_replay_html(system, short, target, max_frames=5)
    assert sorted(p.name for p in target.parent.iterdir()) == ["replay.html"]
    assert target.stat().st_mode & 0o777 == 0o644
    before = target.read_bytes()

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr("uvms_pin.sim.results.os.replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        replay_page.write_replay_html(system, result, target)
    with pytest.raises(OSError, match="disk full"):
        replay_page.write_replay_html(system, result, tmp_path / "out" / "other.html")
    monkeypatch.undo()
    assert sorted(p.name for p in target.parent.iterdir()) == ["replay.html"]
    assert target.read_bytes() == before

    # a result of another system fails before anything is written
    bad = Result({"t": result.t, "q_pin": result.q_pin[:, :8]}, {}, {})
    with pytest.raises(UvmsError, match="q_pin"):
        replay_page.write_replay_html(system, bad, tmp_path / "bad.html")
    assert not (tmp_path / "bad.html").exists()


def test_view_result_rebuilds_the_system(run, tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    _, result = run
    short = Result({k: v[:21] for k, v in result.arrays.items()}, result.config, result.meta)
    saved = short.save(tmp_path / "results.npz")
    written = viz.view_result(saved, open=False)                 # config from the result
    assert written == tmp_path / "results.html" and written.stat().st_size > 500_000
    out = viz.view_result(saved, contact_config(), html_out=tmp_path / "x" / "r.html",
                          open=False)
    assert "new MeshCat.Viewer" in out.read_text(encoding="utf-8")

    # a stored config with relative paths cannot be rebuilt elsewhere: say what to do
    relative = dict(contact_config())
    relative["system"] = {**relative["system"], "vehicle": {"urdf": "../urdf/uvms_paper.urdf"}}
    rel = Result(dict(short.arrays), relative, {}).save(tmp_path / "rel.npz")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(UvmsError, match="--config"):
        viz.view_result(rel, open=False)


@pytest.mark.skipif(os.environ.get("UVMS_PIN_TEST_MESHCAT_SERVER") != "1",
                    reason="starts a meshcat server; set UVMS_PIN_TEST_MESHCAT_SERVER=1")
def test_live_view_on_a_meshcat_server(run) -> None:
    system, result = run
    import umsgpack

    vis = viz.view(system, result)
    try:
        page = vis.static_html()              # the server's own static export
        blobs = re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", page)
        commands = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
        paths = {c.get("path") for c in commands}
        assert "/meshcat/uvms_ned" in paths
        assert any(c["type"] == "set_animation" for c in commands)
    finally:
        vis.window.server_proc.kill()
        vis.window.server_proc.wait()


# ----------------------------------------------------------------------------- browser


def chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None


def read_png(path: Path) -> np.ndarray:
    """RGB image as floats in [0, 1], shape (h, w, 3)."""
    import matplotlib.image

    return np.asarray(matplotlib.image.imread(path), dtype=float)[..., :3]


def hue_pixels(rgb: np.ndarray, lo: float, hi: float) -> int:
    """Count of saturated, bright pixels with hue in [lo, hi] degrees."""
    from matplotlib.colors import rgb_to_hsv

    hsv = rgb_to_hsv(np.clip(rgb, 0.0, 1.0))
    hue = hsv[..., 0] * 360.0
    return int(np.count_nonzero((hue >= lo) & (hue <= hi) & (hsv[..., 1] > 0.6)
                                & (hsv[..., 2] > 0.4)))


@pytest.mark.skipif(chromium() is None,
                    reason=f"needs Chromium for a headless render: {CHROMIUM_INSTALL}")
def test_replay_renders_in_headless_chromium(replay: Path, tmp_path: Path) -> None:
    png = tmp_path / "replay.png"
    args = [chromium(), "--headless", "--no-sandbox", "--disable-gpu",
            "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
            "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--no-first-run", "--disable-quic",
            "--host-resolver-rules=MAP * ~NOTFOUND",        # no network at all
            f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={png}",
            "--window-size=800,600", "--virtual-time-budget=2000", replay.as_uri()]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert png.is_file(), f"Chromium wrote no screenshot (rc {proc.returncode}):\n" \
                          f"{proc.stderr[-3000:]}"
    rgb = read_png(png)
    assert rgb.shape == (600, 800, 3)
    assert rgb.std() > 0.05, "blank screenshot"
    # the vehicle (rgba 0.95 0.75 0.10, hue 46 deg) and the links (0.90 0.35 0.05, 21 deg)
    yellow, orange = hue_pixels(rgb, 38.0, 60.0), hue_pixels(rgb, 10.0, 32.0)
    assert yellow > 2000, f"no vehicle in the render ({yellow} yellow pixels)"
    assert orange > 1000, f"no arm in the render ({orange} orange pixels)"


#: Appended to a replay page: seek the animation to some keyframes and write the animated
#: nodes' local position, quaternion, scale and visibility into the page (read back with
#: --dump-dom).
PROBE = """<script>
(function () {
  var out = {samples: []};
  try {
    var animator = viewer.animator;
    out.actions = animator.actions.length;
    out.duration = animator.duration;
    var times = %s, paths = %s;
    times.forEach(function (t) {
      animator.seek(t);
      var row = {};
      paths.forEach(function (p) {
        var o = viewer.scene_tree.find(p.split("/").filter(Boolean)).object;
        row[p] = [o.position.toArray(), o.quaternion.toArray(), o.scale.toArray(), o.visible];
      });
      out.samples.push(row);
    });
  } catch (e) {
    out.error = String((e && e.stack) || e);
  }
  var pre = document.createElement("pre");
  pre.id = "uvms-probe";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
})();
</script>
"""


def probe_in_chromium(page: str, times: list[float], paths: list[str], folder: Path) -> dict:
    """Open ``page`` in headless Chromium (no network), run :data:`PROBE`, return its JSON."""
    import html as html_lib
    import json

    folder.mkdir(parents=True, exist_ok=True)
    probe = PROBE % (json.dumps(times), json.dumps(paths))
    target = folder / "probe.html"
    target.write_text(page.replace("</body>", probe + "</body>"), encoding="utf-8")
    args = [chromium(), "--headless", "--no-sandbox", "--disable-gpu",
            "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
            "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--no-first-run", "--disable-quic",
            "--host-resolver-rules=MAP * ~NOTFOUND", f"--user-data-dir={folder / 'profile'}",
            "--window-size=800,600", "--virtual-time-budget=1000", "--dump-dom",
            target.as_uri()]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=120)
    found = re.search(r'<pre id="uvms-probe">(.*?)</pre>', proc.stdout, re.S)
    assert found, f"no probe output (rc {proc.returncode}):\n{proc.stderr[-3000:]}"
    return json.loads(html_lib.unescape(found.group(1)))


@pytest.mark.skipif(chromium() is None,
                    reason=f"needs Chromium for a headless render: {CHROMIUM_INSTALL}")
def test_replay_animation_plays_as_the_frame_by_frame_one_in_chromium(
        run, replay: Path, reference_animation: dict, tmp_path: Path) -> None:
    """In the browser's own decoder (msgpack-lite, three.js): the typed-array animation
    drives every node exactly as the frame-by-frame recording (``keys``) does."""
    import umsgpack

    _, result = run
    page = replay.read_text(encoding="utf-8")
    samples, rate = replay_samples.frame_samples(result.t, 30.0, replay_samples.MAX_FRAMES)
    # the same page with the animation recorded frame by frame (the last command)
    strings = re.findall(r'"([A-Za-z0-9+/=]+)"',
                         page.split("var commands = [", 1)[1].split("];", 1)[0])
    old = [base64.b64decode(s) for s in strings[:-1]]
    old.append(umsgpack.packb(reference_animation, force_float_precision="single"))
    old_page = replay_page.static_page(old)
    paths = [a["path"] for a in reference_animation["animations"]]
    force = np.linalg.norm(result.f_contact[samples], axis=1)
    frames = sorted({0, len(samples) // 3, int(np.argmax(force)), len(samples) - 1})
    times = [k / rate for k in frames] + [(frames[1] + 0.4) / rate]    # and between two
    new = probe_in_chromium(page, times, paths, tmp_path / "new")
    ref = probe_in_chromium(old_page, times, paths, tmp_path / "old")
    assert "error" not in new, new["error"]
    assert "error" not in ref, ref["error"]
    assert new["actions"] == ref["actions"] == len(paths)
    assert new["duration"] == pytest.approx((len(samples) - 1) / rate, rel=1e-6)
    assert new["duration"] == ref["duration"]
    assert new["samples"] == ref["samples"]
    # and the poses are the run's: the force arrow shows at the peak of the contact force
    peak = frames.index(int(np.argmax(force)))
    arrow = new["samples"][peak]["/meshcat/uvms_ned/forces/end_effector"]
    assert arrow[3] is True
    vehicle = new["samples"][0]["/meshcat/uvms_ned/robot/visuals/vehicle_0"]
    (clip,) = [a["clip"] for a in reference_animation["animations"]
               if a["path"] == "/meshcat/uvms_ned/robot/visuals/vehicle_0"]
    np.testing.assert_allclose(vehicle[0], clip["tracks"][0]["keys"][0]["value"], atol=1e-6)
