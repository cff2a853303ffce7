"""The recorded meshcat scene: animation tracks reproduce Pinocchio's placements, overlays sit where
the walk says, the HTML is self-contained and identical to a live server's, servers shut down."""

from __future__ import annotations

import base64
import re
import types

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from meshcat.animation import Animation
from meshcat.commands import SetAnimation, SetObject, SetProperty, SetTransform

from reference.errors import InvalidParameterError, RobotModelError
from robots import load_robot
from robots.meshcat_frames import Footprint, ReplayFrames, VizFrame
from robots.meshcat_window import StaticSceneWindow
from robots.viz import SCENE_NODE, WALK_NODE, ViewerStyle, WalkViewer, load_visual_model, write_replay

ROOT = "/meshcat"


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return load_robot("talos")


def _walk(robot, n: int, dt_s: float, seed: int = 7) -> ReplayFrames:  # type: ignore[no-untyped-def]
    """A synthetic walk: base moving forward and turning, joints perturbed inside their limits."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt_s
    q = np.tile(robot.q_nominal, (n, 1))
    q[:, 0] = 0.3 * t
    q[:, 1] = 0.05 * np.sin(2 * t)
    for i in range(n):
        yaw = 0.2 * t[i]
        q[i, 3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.05, -0.03, yaw)).coeffs()
    lo, hi = robot.q_min[7:], robot.q_max[7:]
    q[:, 7:] = np.clip(q[:, 7:] + rng.normal(0.0, 0.15, (n, robot.nq - 7)), lo, hi)
    com = np.c_[q[:, 0], q[:, 1], np.full(n, 0.87)]
    xcom = com[:, :2] + [0.06, 0.0]
    square = np.array([[0.15, 0.2], [-0.1, 0.2], [-0.1, -0.2], [0.15, -0.2], [0.15, -0.2]])
    bos = square[None] + com[:, None, :2]
    pts = np.stack([np.c_[c[:2] + np.array([[0.0, 0.1], [0.0, -0.1]]), np.zeros(2)] for c in com])
    forces = np.stack([[[10.0, 0.0, 400.0 + 100 * np.sin(ti)], [0.0, -5.0, 300.0]] for ti in t])
    return ReplayFrames(t, q, com, xcom, bos, pts, forces)


def _tracks(window: StaticSceneWindow) -> dict[str, dict[str, np.ndarray]]:
    """Animation tracks by node path (relative to /meshcat) and property: (n_keys, dim) values."""
    anim = window.recorded("/")["animation"]
    assert anim is not None
    out: dict[str, dict[str, np.ndarray]] = {}
    for entry in anim["animations"]:
        path = entry["path"].removeprefix(ROOT + "/")
        out[path] = {
            tr["name"].lstrip("."): np.array([k["value"] for k in tr["keys"]])
            for tr in entry["clip"]["tracks"]
        }
    return out


def _compose(p: np.ndarray, quat_xyzw: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """three.js Object3D.matrix = T(p) R(q) S(s)."""
    T = np.eye(4)
    T[:3, :3] = pin.Quaternion(np.asarray(quat_xyzw, float)).normalized().toRotationMatrix() * scale[None, :]
    T[:3, 3] = p
    return T


def _static_matrix(window: StaticSceneWindow, path: str) -> np.ndarray:
    cmd = window.recorded(f"{ROOT}/{path}")["transform"]
    return np.eye(4) if cmd is None else np.array(cmd["matrix"]).reshape(4, 4).T


def test_animation_reproduces_pinocchio_placements_including_mirrored_meshes(robot) -> None:  # type: ignore[no-untyped-def]
    frames = _walk(robot, n=12, dt_s=0.05)
    viewer = WalkViewer(robot, offline=True)
    assert viewer.record(frames, fps=20.0) == 12
    tracks = _tracks(viewer.vis.window)
    visual = load_visual_model(robot)
    vdata, data = visual.createData(), robot.model.createData()
    scene_offset = tracks[SCENE_NODE]["position"]
    n_mirrored = 0
    for k in range(len(frames)):
        pin.forwardKinematics(robot.model, data, frames.q[k])
        pin.updateGeometryPlacements(robot.model, data, visual, vdata)
        for gid, geom in enumerate(visual.geometryObjects):
            path = f"{SCENE_NODE}/robot/visuals/{geom.name}"
            tr = tracks[path]
            if "scale" in tr:
                scale = tr["scale"][k]
            else:  # no scale track: the static transform's scale (1) holds
                scale = np.linalg.norm(_static_matrix(viewer.vis.window, path)[:3, :3], axis=0)
            n_mirrored += int(k == 0 and np.any(scale < 0))
            T_w = _compose(tr["position"][k], tr["quaternion"][k], scale)  # in the scene node = world
            expected = vdata.oMg[gid].homogeneous.copy()
            expected[:3, :3] *= np.asarray(geom.meshScale)[None, :]
            np.testing.assert_allclose(T_w, expected, atol=2e-5, err_msg=f"{geom.name} at key {k}")
    assert n_mirrored > 0, "Talos has mirrored meshes; the test must cover them"
    # the scene node is shifted so that the camera target (over the CoM) sits at meshcat's origin
    target = np.c_[frames.com_w[:, :2], np.full(len(frames), viewer.style.camera_target_height_m)]
    np.testing.assert_allclose(scene_offset, -target, atol=1e-5)


def test_overlays_follow_the_walk(robot) -> None:  # type: ignore[no-untyped-def]
    frames = _walk(robot, n=8, dt_s=0.1)
    style = ViewerStyle(force_scale_m_per_n=2e-3)
    viewer = WalkViewer(robot, offline=True, show_robot=False, style=style)
    viewer.record(frames, fps=10.0)
    tracks = _tracks(viewer.vis.window)
    unit_ends = np.array([[0.0, -0.5, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0]]).T  # (bottom, top) of the cylinder
    for k in range(len(frames)):
        bos = frames.bos_polygons_w[k]
        for j in range(len(bos)):
            tr = tracks[f"{WALK_NODE}/bos/{j:02d}"]
            ends = _compose(tr["position"][k], tr["quaternion"][k], tr["scale"][k]) @ unit_ends
            expected = np.c_[np.vstack([bos[j], bos[(j + 1) % len(bos)]]), [style.bos_height_m] * 2]
            np.testing.assert_allclose(ends[:3].T, expected, atol=1e-5)
        for c in range(2):
            tr = tracks[f"{WALK_NODE}/forces/{c:02d}"]
            ends = _compose(tr["position"][k], tr["quaternion"][k], tr["scale"][k]) @ unit_ends
            p, f = frames.contact_points_w[k, c], frames.contact_forces_w[k, c]
            np.testing.assert_allclose(ends[:3].T, [p, p + 2e-3 * f], atol=1e-5)
        np.testing.assert_allclose(tracks[f"{WALK_NODE}/com"]["position"][k], frames.com_w[k], atol=1e-5)
        xcom = np.r_[frames.xcom_w[k], style.bos_height_m]
        np.testing.assert_allclose(tracks[f"{WALK_NODE}/xcom"]["position"][k], xcom, atol=1e-5)


def test_footsteps_are_sole_boxes_coloured_by_side(robot) -> None:  # type: ignore[no-untyped-def]
    viewer = WalkViewer(robot, offline=True, show_robot=False)
    fps = [
        Footprint(np.array([0.0, 0.1, 0.0]), 0.0, "left", 0.1, 0.05),
        Footprint(np.array([0.3, -0.1, 0.0]), 0.4, "right", 0.11, 0.06),
    ]
    viewer.draw_footsteps(fps)
    for i, fp in enumerate(fps):
        rec = viewer.vis.window.recorded(f"{ROOT}/{WALK_NODE}/footsteps/{i:03d}_{fp.side}")
        obj = rec["object"]["object"]
        box = obj["geometries"][0]
        assert (box["width"], box["height"]) == pytest.approx((2 * fp.half_length_m, 2 * fp.half_width_m))
        color = obj["materials"][0]["color"]
        assert color == (viewer.style.left_color if fp.side == "left" else viewer.style.right_color)
        T = np.array(rec["transform"]["matrix"]).reshape(4, 4).T
        corners = (
            T
            @ np.c_[
                [[1, 1], [-1, 1], [-1, -1], [1, -1]] * np.r_[fp.half_length_m, fp.half_width_m],
                np.zeros(4),
                np.ones(4),
            ].T
        )[:2].T
        np.testing.assert_allclose(corners, fp.corners_w(), atol=1e-6)  # float32 in the scene


def test_replay_html_is_self_contained_and_subsampled(robot, tmp_path) -> None:  # type: ignore[no-untyped-def]
    frames = _walk(robot, n=201, dt_s=0.01)  # 2 s at 100 Hz
    path = write_replay(tmp_path / "sub" / "replay.html", robot, frames, fps=25)
    html = path.read_text(encoding="utf-8")
    assert "<script src" not in html and "<link" not in html
    urls = set(re.findall(r"https?://[^\s\"'()<>]+", html))
    assert urls <= {"http://www.w3.org/1999/xhtml"}, urls  # an XML namespace, not a download
    assert "MeshCat.Viewer" in html and len(html) > 5e6  # viewer JS and meshes are inlined
    # decode the embedded commands; 2 s at 25 fps -> 51 keys per track
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    cmds = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
    anim = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anim) == 1 and anim[0]["options"]["play"] is True
    keys = {len(tr["keys"]) for a in anim[0]["animations"] for tr in a["clip"]["tracks"]}
    assert keys == {51}


def test_static_window_html_equals_a_live_servers() -> None:
    """Same commands to the in-process window and to a real meshcat server -> identical HTML."""
    box = SetObject(
        mg.Box([0.2, 0.1, 0.05]),
        mg.MeshLambertMaterial(color=0x123456),
        path=meshcat.path.Path(("meshcat", "b")),
    )
    move = SetTransform(
        np.diag([1.0, 1.0, 1.0, 1.0]) + np.eye(4, k=3) * 0.5, meshcat.path.Path(("meshcat", "b"))
    )
    prop = SetProperty("visible", False, meshcat.path.Path(("Grid",)))
    anim = Animation(default_framerate=10)
    offline = meshcat.Visualizer(window=StaticSceneWindow())
    for k in range(3):
        with anim.at_frame(offline, k) as frame:
            frame["b"].set_transform(np.eye(4) + np.eye(4, k=3) * 0.1 * k)
    commands = [box, move, prop, SetAnimation(anim)]
    live = meshcat.Visualizer()  # starts a server subprocess
    proc = live.window.server_proc
    try:
        for cmd in commands:
            offline.window.send(cmd)
            live.window.send(cmd)
        assert offline.static_html() == live.static_html()
    finally:
        proc.kill()
        proc.wait(timeout=10)
        live.window.zmq_socket.close(linger=0)
    assert proc.poll() is not None


class _FakeClock:
    """A wall clock that moves only when told (the rate limit must not depend on the machine's speed)."""

    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


def test_live_viewer_starts_and_stops_its_server(robot) -> None:  # type: ignore[no-untyped-def]
    frame = _walk(robot, n=1, dt_s=0.1).frame(0)
    clock = _FakeClock()
    with WalkViewer.live(robot, zmq_url=None, show_robot=False, clock=clock) as viewer:
        proc = viewer._server_proc
        assert proc is not None and proc.poll() is None
        assert viewer.url is not None and viewer.url.startswith("http://127.0.0.1:")
        period_s = 1.0 / viewer.style.max_show_rate_hz
        assert viewer.show(frame)
        clock.now_s += 0.5 * period_s
        assert not viewer.show(frame)  # rate-limited to style.max_show_rate_hz
        assert viewer.show(frame, force=True)  # updates reuse the created nodes
        clock.now_s += 0.99 * period_s  # one period after the forced frame, less 1 %
        assert not viewer.show(frame)
        clock.now_s += 0.02 * period_s
        assert viewer.show(frame)
        html = viewer.static_html()  # the server's own export of what it received
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    paths = {umsgpack.unpackb(base64.b64decode(b))["path"] for b in blobs}
    for node in ("com", "xcom", "bos/00", "bos/04", "forces/00", "forces/01"):
        assert f"{ROOT}/{WALK_NODE}/{node}" in paths
    assert proc.poll() is not None


def _grid_extent(viewer: WalkViewer) -> tuple[np.ndarray, np.ndarray]:
    geom = viewer.vis.window.recorded(f"{ROOT}/scene/grid")["object"]["object"]["geometries"][0]
    arr = geom["data"]["attributes"]["position"]["array"]
    pts = np.frombuffer(arr.data if hasattr(arr, "data") else arr, dtype=np.float32).reshape(-1, 3)
    return pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)


def test_grid_covers_the_walk_and_grows_under_the_com(robot) -> None:  # type: ignore[no-untyped-def]
    viewer = WalkViewer.offline(robot, show_robot=False)
    margin = viewer.style.grid_margin_m
    lo, hi = _grid_extent(viewer)
    assert np.all(lo <= -margin) and np.all(hi >= margin)
    frame = _walk(robot, n=1, dt_s=0.1).frame(0)
    far = VizFrame(0.0, frame.q, np.array([7.3, -1.2, 0.87]), np.array([7.35, -1.2]))
    viewer.show(far)
    lo, hi = _grid_extent(viewer)
    assert np.all(lo <= far.com_w[:2] - margin) and np.all(hi >= far.com_w[:2] + margin)
    assert np.all(lo <= -margin)  # still covers where the walk started


def test_bad_input_raises_our_errors(robot) -> None:  # type: ignore[no-untyped-def]
    viewer = WalkViewer(robot, offline=True)
    good = _walk(robot, n=1, dt_s=0.1).frame(0)
    with pytest.raises(InvalidParameterError, match="q"):
        viewer.show(VizFrame(0.0, good.q[:10], good.com_w, good.xcom_w))
    with pytest.raises(InvalidParameterError, match="bos_polygon_w"):
        viewer.show(VizFrame(0.0, good.q, good.com_w, good.xcom_w, bos_polygon_w=np.zeros((2, 2))))
    with pytest.raises(InvalidParameterError, match="com_w"):
        viewer.draw_com_path(np.array([[0.0, 0.0, np.nan], [1.0, 0.0, 0.9]]))
    with pytest.raises(InvalidParameterError, match="footprints"):
        viewer.draw_footsteps([(0.0, 0.1)])  # type: ignore[list-item]
    with pytest.raises(InvalidParameterError, match="fps"):
        write_replay("/nonexistent/x.html", robot, _walk(robot, n=2, dt_s=0.1), fps=-1.0)
    with pytest.raises(InvalidParameterError, match="force_scale_m_per_n"):
        ViewerStyle(force_scale_m_per_n=0.0)
    with pytest.raises(InvalidParameterError, match="float_precision"):
        StaticSceneWindow(float_precision="half")  # type: ignore[arg-type]
    with pytest.raises(RobotModelError):
        load_visual_model(types.SimpleNamespace(model=robot.model))
    with pytest.raises(RobotModelError):  # raised before any server is started
        WalkViewer.live("no_such_robot")
    assert WalkViewer.offline("talos", show_robot=False).url is None
