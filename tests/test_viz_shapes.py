"""Geometry of the viewer overlays: segment poses, quaternions, footprints, frame subsampling."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reference.errors import InvalidParameterError
from robots.meshcat_frames import Footprint, ReplayFrames, VizFrame, subsample_indices
from robots.meshcat_shapes import MIN_SEGMENT_LENGTH_M, quat_xyzw_from_rotation, rotation_y_to, segment_pose

coord = st.floats(-5.0, 5.0, allow_nan=False)
point = st.tuples(coord, coord, coord).map(np.array)


def _rotation_from_quat_xyzw(q: np.ndarray) -> np.ndarray:
    """Closed form R(q) for a unit quaternion [x, y, z, w] (independent of the code under test)."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@settings(max_examples=200, deadline=None, derandomize=True)
@given(point)
def test_rotation_y_to_is_a_rotation_taking_y_to_direction(d: np.ndarray) -> None:
    if np.linalg.norm(d) < 1e-6:
        return
    R = rotation_y_to(d)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-10)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-10)
    np.testing.assert_allclose(R @ [0.0, 1.0, 0.0], d / np.linalg.norm(d), atol=1e-10)


def test_rotation_y_to_antiparallel_and_bad_input() -> None:
    R = rotation_y_to(np.array([0.0, -2.0, 0.0]))
    np.testing.assert_allclose(R @ [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    with pytest.raises(InvalidParameterError, match="direction"):
        rotation_y_to(np.zeros(3))
    with pytest.raises(InvalidParameterError, match="direction"):
        rotation_y_to(np.array([np.nan, 1.0, 0.0]))


@settings(max_examples=200, deadline=None, derandomize=True)
@given(point, point)
def test_segment_pose_maps_unit_cylinder_ends_to_the_endpoints(p0: np.ndarray, p1: np.ndarray) -> None:
    T = segment_pose(p0, p1).matrix()
    top = T @ [0.0, 0.5, 0.0, 1.0]
    bottom = T @ [0.0, -0.5, 0.0, 1.0]
    if np.linalg.norm(p1 - p0) >= MIN_SEGMENT_LENGTH_M:
        np.testing.assert_allclose(top[:3], p1, atol=1e-9)
        np.testing.assert_allclose(bottom[:3], p0, atol=1e-9)
    # the cylinder's radius is not stretched: local x and z keep unit length
    np.testing.assert_allclose(np.linalg.norm(T[:3, [0, 2]], axis=0), 1.0, atol=1e-9)


def test_segment_pose_degenerate_is_a_tiny_stub() -> None:
    p = np.array([1.0, 2.0, 3.0])
    pose = segment_pose(p, p)
    np.testing.assert_allclose(pose.position_w, p)
    assert pose.scale[1] == MIN_SEGMENT_LENGTH_M


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 4))
def test_quaternion_round_trip(raw: tuple[float, float, float, float]) -> None:
    q = np.array(raw)
    if np.linalg.norm(q) < 1e-3:
        return
    q /= np.linalg.norm(q)
    R = _rotation_from_quat_xyzw(q)
    q_back = quat_xyzw_from_rotation(R)
    assert q_back[3] >= 0.0
    np.testing.assert_allclose(abs(q_back @ q), 1.0, atol=1e-9)  # same rotation, up to sign
    np.testing.assert_allclose(_rotation_from_quat_xyzw(q_back), R, atol=1e-9)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(coord, coord, st.floats(-np.pi, np.pi), st.floats(0.01, 0.3), st.floats(0.01, 0.3))
def test_footprint_corners_form_the_rectangle(x: float, y: float, yaw: float, hl: float, hw: float) -> None:
    fp = Footprint(np.array([x, y, 0.0]), yaw, "left", hl, hw)
    c = fp.corners_w()
    np.testing.assert_allclose(c.mean(axis=0), [x, y], atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(c[0] - c[1]), 2 * hl, rtol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(c[1] - c[2]), 2 * hw, rtol=1e-9)
    # shoelace: counter-clockwise with area 4 hl hw
    area = 0.5 * np.sum(c[:, 0] * np.roll(c[:, 1], -1) - np.roll(c[:, 0], -1) * c[:, 1])
    assert area == pytest.approx(4 * hl * hw, rel=1e-9)
    # the sole x axis points along the heading
    front = 0.5 * (c[0] + c[3]) - [x, y]
    np.testing.assert_allclose(front, hl * np.array([np.cos(yaw), np.sin(yaw)]), atol=1e-9)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(
    st.lists(st.floats(1e-3, 0.2), min_size=1, max_size=60),
    st.floats(1.0, 120.0),
)
def test_subsample_indices_pick_the_nearest_sample(dts: list[float], fps: float) -> None:
    t = np.concatenate([[0.0], np.cumsum(dts)])
    idx = subsample_indices(t, fps)
    targets = t[0] + np.arange(len(idx)) / fps
    assert targets[-1] <= t[-1] + 0.5 / fps + 1e-9 and targets[-1] + 0.5 / fps > t[-1] - 1e-9
    best = np.min(np.abs(t[None, :] - targets[:, None]), axis=1)
    np.testing.assert_allclose(np.abs(t[idx] - targets), best, atol=1e-12)
    assert np.all(np.diff(idx) >= 0)


def test_subsampling_an_already_subsampled_log_is_the_identity() -> None:
    fps = 30.0
    t_ms = np.round(np.arange(301) / fps, 3)  # a 1 kHz log subsampled to 30 fps: times rounded to ticks
    np.testing.assert_array_equal(subsample_indices(t_ms, fps), np.arange(301))


def test_bad_frames_name_the_bad_value() -> None:
    n, nq = 3, 39
    ok = dict(t_s=np.arange(n) * 0.1, q=np.zeros((n, nq)), com_w=np.zeros((n, 3)), xcom_w=np.zeros((n, 2)))
    ReplayFrames(**ok)
    for name, bad in [
        ("t_s", np.array([0.0, 0.2, 0.1])),
        ("t_s", np.array([0.0, np.nan, 0.2])),
        ("q", np.full((n, nq), np.nan)),
        ("com_w", np.zeros((n, 2))),
        ("xcom_w", np.zeros((n + 1, 2))),
        ("bos_polygons_w", np.zeros((n, 4, 3))),
    ]:
        with pytest.raises(InvalidParameterError, match=name):
            ReplayFrames(**{**ok, name: bad})
    with pytest.raises(InvalidParameterError, match="contact_forces_w"):
        ReplayFrames(**ok, contact_points_w=np.zeros((n, 2, 3)))
    with pytest.raises(InvalidParameterError, match="contact_forces_w"):
        ReplayFrames(**ok, contact_points_w=np.zeros((n, 2, 3)), contact_forces_w=np.zeros((n, 1, 3)))
    with pytest.raises(InvalidParameterError, match="t_s"):
        ReplayFrames(t_s=np.zeros(0), q=np.zeros((0, nq)), com_w=np.zeros((0, 3)), xcom_w=np.zeros((0, 2)))
    with pytest.raises(InvalidParameterError, match="xcom_w"):
        VizFrame(0.0, np.zeros(nq), np.zeros(3), np.array([0.0, np.inf]))
    with pytest.raises(InvalidParameterError, match="side"):
        Footprint(np.zeros(3), 0.0, "middle", 0.1, 0.05)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="half_width_m"):
        Footprint(np.zeros(3), 0.0, "left", 0.1, 0.0)
    with pytest.raises(InvalidParameterError, match="fps"):
        subsample_indices(np.arange(3.0), 0.0)
    with pytest.raises(InvalidParameterError, match="t_s"):
        subsample_indices(np.zeros(0), 30.0)
    with pytest.raises(InvalidParameterError, match="t_s"):
        subsample_indices(np.array([0.0, 0.2, 0.1]), 30.0)


def test_frames_are_read_only_copies() -> None:
    q = np.zeros((2, 5))
    frames = ReplayFrames(np.array([0.0, 0.1]), q, np.zeros((2, 3)), np.zeros((2, 2)))
    q[0, 0] = 1.0
    assert frames.q[0, 0] == 0.0
    with pytest.raises(ValueError):
        frames.q[0, 0] = 2.0


def test_public_exports_exist() -> None:
    import robots.meshcat_frames
    import robots.meshcat_shapes
    import robots.meshcat_window
    import robots.viz

    for mod in (robots.viz, robots.meshcat_frames, robots.meshcat_shapes, robots.meshcat_window):
        missing = [name for name in mod.__all__ if not hasattr(mod, name)]
        assert not missing, f"{mod.__name__}: {missing}"
