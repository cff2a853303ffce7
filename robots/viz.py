"""Meshcat visualisation of a walk: :class:`WalkViewer` (live or offline) and :func:`write_replay`.

The viewer draws the robot's visual meshes (loaded by Pinocchio's ``MeshcatVisualizer``), the
footsteps (thin sole boxes, left blue, right red), the CoM path (a line), the CoM and the XCoM
(spheres; the XCoM ``ξ = c + ċ/ω₀`` is eq. (9)'s extrapolated CoM), the BoS polygon of the current
CoP pair (a loop of thin cylinders on the floor), contact forces as cylinders of length
``|f| · force_scale_m_per_n`` and a floor grid that covers the walk.

Every moving node is placed through one code path (:meth:`WalkViewer._place_frame`) whether the
target is a live viewer (``set_transform``) or an animation keyframe (position, quaternion and
scale tracks), so a replay shows exactly what the live viewer shows.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer

from reference.errors import InvalidParameterError, RobotModelError
from reference.validation import check_positive
from robots.meshcat_frames import Footprint, ReplayFrames, VizFrame, subsample_indices
from robots.meshcat_shapes import Pose, quat_xyzw_from_rotation, segment_pose
from robots.meshcat_window import StaticSceneWindow

__all__ = [
    "SCENE_NODE",
    "WALK_NODE",
    "Footprint",
    "ReplayFrames",
    "StaticSceneWindow",
    "ViewerStyle",
    "VizFrame",
    "WalkViewer",
    "load_visual_model",
    "subsample_indices",
    "write_replay",
]

SCENE_NODE = "scene"
"""Root of everything drawn. meshcat's orbit camera always looks at the world origin, so "following"
the robot shifts this node by minus the camera target instead of moving the camera."""
ROBOT_NODE = f"{SCENE_NODE}/robot"
"""Root node of the robot meshes (``scene/robot/visuals/<geometry name>``)."""
WALK_NODE = f"{SCENE_NODE}/walk"
"""Root node of the overlays (``scene/walk/footsteps``, ``.../com_path``, ``.../com``, ...)."""
GRID_NODE = f"{SCENE_NODE}/grid"
CAMERA_OBJECT_NODE = "/Cameras/default/rotated/<object>"


@dataclass(frozen=True)
class ViewerStyle:
    """Colours (0xRRGGBB) and sizes [m] of the overlays; camera placement.

    Attributes:
        force_scale_m_per_n: drawn arrow length per newton [m/N] (1 mm/N: Talos' weight ≈ 0.9 m).
        camera_offset_w: camera position relative to its target, world axes [m].
        camera_target_height_m: height of the point the camera looks at [m].
        follow_camera: keep the camera target above the CoM (x, y) (else above the world origin).
        grid_spacing_m: floor grid cell size [m]; the grid covers the drawn walk plus
            ``grid_margin_m`` on each side.
        max_show_rate_hz: most live updates sent per wall-clock second [1/s] (:meth:`WalkViewer.show`).
    """

    left_color: int = 0x1F5FD0
    right_color: int = 0xD02020
    com_path_color: int = 0x20A040
    com_color: int = 0xFF9900
    xcom_color: int = 0xC000C0
    bos_color: int = 0xE0C000
    force_color: int = 0x00B0B0
    footprint_thickness_m: float = 0.004
    com_radius_m: float = 0.035
    xcom_radius_m: float = 0.025
    bos_radius_m: float = 0.005
    bos_height_m: float = 0.006
    force_radius_m: float = 0.01
    force_scale_m_per_n: float = 1e-3
    camera_offset_w: tuple[float, float, float] = (1.6, -2.4, 0.6)
    camera_target_height_m: float = 0.75
    follow_camera: bool = True
    grid_color: int = 0x8090A0
    grid_spacing_m: float = 0.5
    grid_margin_m: float = 3.0
    max_show_rate_hz: float = 25.0

    def __post_init__(self) -> None:
        for name in (
            "footprint_thickness_m",
            "com_radius_m",
            "xcom_radius_m",
            "bos_radius_m",
            "force_radius_m",
            "force_scale_m_per_n",
            "grid_spacing_m",
            "grid_margin_m",
            "max_show_rate_hz",
        ):
            check_positive(name, getattr(self, name))


def load_visual_model(robot: Any) -> pin.GeometryModel:
    """The robot's visual geometry: ``robot.visual_model`` if present (Pinocchio ``RobotWrapper``),
    else built from ``robot.urdf_path`` and ``robot.mesh_dirs`` (``robots.RobotModel``).

    A built one is a copy of the one this process built first for the same URDF, mesh dirs and
    kinematic tree (the meshes are read once per process: Talos 0.6 s, the G1 1.3 s of CPU); the copy
    shares the read-only meshes, and what a caller changes in it stays in it."""
    visual = getattr(robot, "visual_model", None)
    if isinstance(visual, pin.GeometryModel):
        return visual
    urdf = getattr(robot, "urdf_path", None)
    if urdf is None:
        raise RobotModelError(f"{type(robot).__name__} has neither visual_model nor urdf_path")
    # ``package://PKG/x`` resolves to ``<dir>/PKG/x``: search each mesh dir and its parent, so a dir
    # given as the package itself (``.../share/example-robot-data``) also resolves.
    dirs = [Path(d) for d in robot.mesh_dirs]
    package_dirs = tuple(dict.fromkeys(str(p) for d in dirs for p in (d, d.parent)))
    model = robot.model
    key = (str(urdf), package_dirs, tuple(model.names), tuple(f.name for f in model.frames))
    if key not in _VISUAL_MODELS:
        try:
            _VISUAL_MODELS[key] = pin.buildGeomFromUrdf(
                model, str(urdf), pin.GeometryType.VISUAL, package_dirs=list(package_dirs)
            )
        except (RuntimeError, ValueError) as exc:
            raise RobotModelError(f"cannot load the visual meshes of {str(urdf)!r}: {exc}") from exc
    return _VISUAL_MODELS[key].copy()


#: :func:`load_visual_model`'s built models, by URDF, mesh dirs and the kinematic tree's joint and frame
#: names (a reduced model has other joints, so its own entry).
_VISUAL_MODELS: dict[tuple, pin.GeometryModel] = {}


class _LiveSink:
    """Places nodes now (``set_transform``; three.js decomposes the matrix)."""

    def __init__(self, vis: meshcat.Visualizer) -> None:
        self._vis = vis

    def place(self, path: str, pose: Pose, *, scaled: bool) -> None:
        self._vis[path].set_transform(pose.matrix())


class _KeyframeSink:
    """Places nodes at one animation frame: position, quaternion (and scale) tracks."""

    def __init__(self, animation: Animation, vis: meshcat.Visualizer, frame: int) -> None:
        self._at = animation.at_frame(vis, frame)

    def place(self, path: str, pose: Pose, *, scaled: bool) -> None:
        node = self._at[path]
        node.set_property("position", "vector3", [float(x) for x in pose.position_w])
        node.set_property(
            "quaternion", "quaternion", [float(x) for x in quat_xyzw_from_rotation(pose.rotation_w)]
        )
        if scaled:
            node.set_property("scale", "vector3", [float(x) for x in pose.scale])


class _Sink(Protocol):
    def place(self, path: str, pose: Pose, *, scaled: bool) -> None: ...


class WalkViewer:
    """Draws a walking robot and its walk overlays in meshcat.

    Args:
        robot: a robot name for :func:`robots.load_robot` (``"talos"``), a ``robots.RobotModel``
            (``model``, ``urdf_path``, ``mesh_dirs``) or a Pinocchio ``RobotWrapper`` (``model``,
            ``visual_model``).
        zmq_url: live mode: ``None`` starts a meshcat server (shut down by :meth:`close`), a URL
            connects to a running one. Ignored with ``offline``.
        offline: record into an in-process :class:`StaticSceneWindow` (no server, no ports), for
            :meth:`static_html` and :func:`write_replay`.
        show_robot: draw the robot meshes (False: overlays only).
        style: colours, sizes and camera.
        clock: the wall clock [s] of :meth:`show`'s rate limit (``time.monotonic``; tests inject one).

    :meth:`live` and :meth:`offline` are the two ways to build one.
    """

    def __init__(
        self,
        robot: Any,
        *,
        zmq_url: str | None = None,
        offline: bool = False,
        show_robot: bool = True,
        style: ViewerStyle | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if isinstance(robot, str):
            from robots.model import load_robot

            robot = load_robot(robot)
        self.style = style if style is not None else ViewerStyle()
        self._clock = clock
        self._model: pin.Model = robot.model
        self._data = self._model.createData()
        # load the meshes before starting a server, so a bad robot leaves no process behind
        self._visual_model: pin.GeometryModel | None = load_visual_model(robot) if show_robot else None
        self._server_proc = None
        if offline:
            self.vis = meshcat.Visualizer(window=StaticSceneWindow(float_precision="single"))
        else:
            self.vis = meshcat.Visualizer(zmq_url=zmq_url)
            self._server_proc = getattr(self.vis.window, "server_proc", None)
        # camera and grid first: a browser that connects to a live server gets the scene in this order
        self.vis["/Grid"].set_property("visible", False)
        self.vis["/Axes"].set_property("visible", False)
        dx, dy, dz = self.style.camera_offset_w
        # the camera object lives in meshcat's y-up "rotated" frame: world (x, y, z) -> (x, z, -y)
        self.vis[CAMERA_OBJECT_NODE].set_property("position", [dx, dz, -dy])
        self.draw_grid(np.zeros(2), np.zeros(2))
        if self._visual_model is not None:
            self._visual_data = self._visual_model.createData()
            pin_viz = MeshcatVisualizer(self._model, None, self._visual_model)
            pin_viz.initViewer(viewer=self.vis[SCENE_NODE])
            pin_viz.loadViewerModel(rootNodeName=ROBOT_NODE.split("/", 1)[1])
            self._robot_paths = [
                f"{SCENE_NODE}/{pin_viz.getViewerNodeName(g, pin.GeometryType.VISUAL)}"
                for g in self._visual_model.geometryObjects
            ]
            self._mirrored = [bool(np.any(g.meshScale != 1.0)) for g in self._visual_model.geometryObjects]
        self._n_bos_edges = 0
        self._n_forces = 0
        self._overlays_created = False
        self._last_show_s = -np.inf

    @classmethod
    def live(
        cls,
        robot: Any = "talos",
        *,
        zmq_url: str | None = None,
        show_robot: bool = True,
        style: ViewerStyle | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> WalkViewer:
        """A live viewer; ``zmq_url=None`` starts a meshcat server (its URL is printed and in :attr:`url`)."""
        return cls(robot, zmq_url=zmq_url, show_robot=show_robot, style=style, clock=clock)

    @classmethod
    def offline(
        cls, robot: Any = "talos", *, show_robot: bool = True, style: ViewerStyle | None = None
    ) -> WalkViewer:
        """A viewer that records in process, for :meth:`static_html` and :func:`write_replay`."""
        return cls(robot, offline=True, show_robot=show_robot, style=style)

    # -- lifecycle -------------------------------------------------------------------------------
    @property
    def url(self) -> str | None:
        """Web address of the live viewer (None offline)."""
        return getattr(self.vis.window, "web_url", None)

    def close(self) -> None:
        """Shut down the meshcat server this viewer started (no-op otherwise)."""
        if self._server_proc is not None:
            self._server_proc.kill()
            self._server_proc.wait(timeout=10)
            for stream in (self._server_proc.stdout, self._server_proc.stderr):
                if stream is not None:
                    stream.close()
            self._server_proc = None
        socket = getattr(self.vis.window, "zmq_socket", None)
        if socket is not None:
            socket.close(linger=0)

    def __enter__(self) -> WalkViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def static_html(self) -> str:
        """meshcat's standalone HTML of the current scene (JavaScript and meshes inlined)."""
        return self.vis.static_html()

    # -- static overlays -------------------------------------------------------------------------
    def draw_grid(self, lo_w: np.ndarray, hi_w: np.ndarray) -> None:
        """Floor grid covering the box ``lo_w``-``hi_w`` (2,) [m] plus ``style.grid_margin_m``."""
        st = self.style
        self._grid_box_w = (np.asarray(lo_w, float).copy(), np.asarray(hi_w, float).copy())
        lo = np.floor((np.asarray(lo_w, float) - st.grid_margin_m) / st.grid_spacing_m) * st.grid_spacing_m
        hi = np.ceil((np.asarray(hi_w, float) + st.grid_margin_m) / st.grid_spacing_m) * st.grid_spacing_m
        xs = np.arange(lo[0], hi[0] + 0.5 * st.grid_spacing_m, st.grid_spacing_m)
        ys = np.arange(lo[1], hi[1] + 0.5 * st.grid_spacing_m, st.grid_spacing_m)
        segments = [([x, lo[1], 0.0], [x, hi[1], 0.0]) for x in xs] + [
            ([lo[0], y, 0.0], [hi[0], y, 0.0]) for y in ys
        ]
        points = np.array([p for seg in segments for p in seg], dtype=np.float32).T
        self.vis[GRID_NODE].set_object(
            mg.LineSegments(mg.PointsGeometry(points), mg.LineBasicMaterial(color=st.grid_color))
        )

    def draw_footsteps(self, footprints: Sequence[Footprint]) -> None:
        """Draw each footprint as a thin box on the floor (left blue, right red)."""
        self.vis[f"{WALK_NODE}/footsteps"].delete()
        h = self.style.footprint_thickness_m
        for i, fp in enumerate(footprints):
            if not isinstance(fp, Footprint):
                raise InvalidParameterError(f"footprints[{i}]", type(fp).__name__, "a Footprint")
            color = self.style.left_color if fp.side == "left" else self.style.right_color
            node = self.vis[f"{WALK_NODE}/footsteps/{i:03d}_{fp.side}"]
            node.set_object(
                mg.Box([2 * fp.half_length_m, 2 * fp.half_width_m, h]),
                mg.MeshLambertMaterial(color=color, opacity=0.8, transparent=True),
            )
            c, s = np.cos(fp.yaw_rad), np.sin(fp.yaw_rad)
            rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            node.set_transform(Pose(fp.center_w + np.array([0.0, 0.0, h / 2]), rot, np.ones(3)).matrix())

    def draw_com_path(self, com_w: np.ndarray) -> None:
        """Draw the CoM path, (M, 3) [m], as a line."""
        pts = np.asarray(com_w, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 2:
            raise InvalidParameterError("com_w", pts.shape, "an (M, 3) array with M >= 2")
        if not np.all(np.isfinite(pts)):
            raise InvalidParameterError("com_w", "non-finite", "finite CoM positions [m]")
        self.vis[f"{WALK_NODE}/com_path"].set_object(
            mg.Line(
                mg.PointsGeometry(pts.T.astype(np.float32)),
                mg.LineBasicMaterial(color=self.style.com_path_color),
            )
        )

    # -- moving nodes ----------------------------------------------------------------------------
    def _create_overlays(self, n_bos_edges: int, n_forces: int) -> None:
        """(Re)create the moving overlay objects when their counts change."""
        st = self.style
        if not self._overlays_created:
            self.vis[f"{WALK_NODE}/com"].set_object(
                mg.Sphere(st.com_radius_m), mg.MeshLambertMaterial(color=st.com_color)
            )
            self.vis[f"{WALK_NODE}/xcom"].set_object(
                mg.Sphere(st.xcom_radius_m), mg.MeshLambertMaterial(color=st.xcom_color)
            )
            self._overlays_created = True
        if n_bos_edges != self._n_bos_edges:
            self.vis[f"{WALK_NODE}/bos"].delete()
            for k in range(n_bos_edges):
                self.vis[f"{WALK_NODE}/bos/{k:02d}"].set_object(
                    mg.Cylinder(1.0, st.bos_radius_m), mg.MeshBasicMaterial(color=st.bos_color)
                )
            self._n_bos_edges = n_bos_edges
        if n_forces != self._n_forces:
            self.vis[f"{WALK_NODE}/forces"].delete()
            for c in range(n_forces):
                self.vis[f"{WALK_NODE}/forces/{c:02d}"].set_object(
                    mg.Cylinder(1.0, st.force_radius_m), mg.MeshLambertMaterial(color=st.force_color)
                )
            self._n_forces = n_forces

    def _place_frame(self, sink: _Sink, frame: VizFrame) -> None:
        """Place the robot meshes and every moving overlay for ``frame``."""
        st = self.style
        if self._visual_model is not None:
            self._check_q(frame.q)
            pin.forwardKinematics(self._model, self._data, frame.q)
            pin.updateGeometryPlacements(self._model, self._data, self._visual_model, self._visual_data)
            for gid, geom in enumerate(self._visual_model.geometryObjects):
                oMg = self._visual_data.oMg[gid]
                pose = Pose(
                    oMg.translation.copy(), oMg.rotation.copy(), np.asarray(geom.meshScale, dtype=float)
                )
                sink.place(self._robot_paths[gid], pose, scaled=self._mirrored[gid])
        eye = np.eye(3)
        sink.place(f"{WALK_NODE}/com", Pose(frame.com_w, eye, np.ones(3)), scaled=False)
        xcom = np.r_[frame.xcom_w, st.bos_height_m]
        sink.place(f"{WALK_NODE}/xcom", Pose(xcom, eye, np.ones(3)), scaled=False)
        if frame.bos_polygon_w is not None:
            ring = np.c_[frame.bos_polygon_w, np.full(len(frame.bos_polygon_w), st.bos_height_m)]
            for k in range(self._n_bos_edges):
                pose = segment_pose(ring[k], ring[(k + 1) % len(ring)])
                sink.place(f"{WALK_NODE}/bos/{k:02d}", pose, scaled=True)
        if frame.contact_points_w is not None and frame.contact_forces_w is not None:
            for c in range(self._n_forces):
                p = frame.contact_points_w[c]
                pose = segment_pose(p, p + st.force_scale_m_per_n * frame.contact_forces_w[c])
                sink.place(f"{WALK_NODE}/forces/{c:02d}", pose, scaled=True)
        xy = frame.com_w[:2] if st.follow_camera else np.zeros(2)
        sink.place(SCENE_NODE, Pose(-np.r_[xy, st.camera_target_height_m], eye, np.ones(3)), scaled=False)

    def _check_q(self, q: np.ndarray) -> None:
        if q.shape != (self._model.nq,):
            raise InvalidParameterError("q", q.shape, f"a ({self._model.nq},) Pinocchio configuration")

    def _overlay_counts(self, frame: VizFrame) -> tuple[int, int]:
        n_bos = 0 if frame.bos_polygon_w is None else len(frame.bos_polygon_w)
        n_forces = 0 if frame.contact_points_w is None else len(frame.contact_points_w)
        if n_bos == 1 or n_bos == 2:
            raise InvalidParameterError("bos_polygon_w", n_bos, "a polygon of >= 3 vertices (or None)")
        return n_bos, n_forces

    def show(self, frame: VizFrame, *, force: bool = False) -> bool:
        """Live update: place the robot and overlays at ``frame``; the grid grows to stay under the CoM.

        At most ``style.max_show_rate_hz`` updates per wall-clock second are sent (each costs one
        meshcat round trip per node, ~7 ms for Talos); calls in between return False at once unless
        ``force``. Returns whether the frame was sent.
        """
        counts = self._overlay_counts(frame)
        self._check_q(frame.q)
        now = self._clock()
        if not force and now - self._last_show_s < 1.0 / self.style.max_show_rate_hz:
            return False
        self._create_overlays(*counts)
        lo, hi = self._grid_box_w
        com_xy = frame.com_w[:2]
        if np.any(com_xy < lo) or np.any(com_xy > hi):
            self.draw_grid(
                np.minimum(lo, com_xy - self.style.grid_margin_m),
                np.maximum(hi, com_xy + self.style.grid_margin_m),
            )
        self._place_frame(_LiveSink(self.vis), frame)
        self._last_show_s = now
        return True

    def record(self, frames: ReplayFrames, *, fps: float = 30.0) -> int:
        """Record ``frames`` subsampled to ``fps`` as a meshcat animation and load it (plays on open).

        Returns:
            the number of animation frames.
        """
        check_positive("fps", fps)
        indices = subsample_indices(frames.t_s, fps)
        first = frames.frame(int(indices[0]))
        self._create_overlays(*self._overlay_counts(first))
        self._place_frame(_LiveSink(self.vis), first)
        animation = Animation(default_framerate=fps)
        for k, i in enumerate(indices):
            self._place_frame(_KeyframeSink(animation, self.vis, k), frames.frame(int(i)))
        self.vis.set_animation(animation, play=True, repetitions=1)
        return len(indices)


def write_replay(
    path: str | Path,
    robot: Any,
    frames: ReplayFrames,
    footsteps: Sequence[Footprint] = (),
    fps: float = 30.0,
    *,
    show_robot: bool = True,
    style: ViewerStyle | None = None,
) -> Path:
    """Write a standalone (offline) meshcat HTML replay of a walk.

    Args:
        path: output file (``.html``); parent directories are created.
        robot: see :class:`WalkViewer`.
        frames: the recorded walk; subsampled to ``fps`` by nearest sample.
        footsteps: sole rectangles to draw on the floor.
        fps: replay frame rate [1/s] (25-50 keeps files small).
        show_robot: draw the robot meshes.
        style: overlay colours and sizes.

    Returns:
        the path written.
    """
    check_positive("fps", fps)
    out = Path(path)
    viewer = WalkViewer(robot, offline=True, show_robot=show_robot, style=style)
    viewer.draw_footsteps(footsteps)
    xy = np.vstack([frames.com_w[:, :2], *[fp.center_w[None, :2] for fp in footsteps]])
    viewer.draw_grid(xy.min(axis=0), xy.max(axis=0))
    if len(frames) >= 2:
        viewer.draw_com_path(frames.com_w)
    viewer.record(frames, fps=fps)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(viewer.static_html(), encoding="utf-8")
    return out
