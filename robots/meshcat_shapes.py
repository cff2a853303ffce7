"""Poses of the walk overlays (footsteps, BoS edges, force arrows) as pure numpy, for meshcat.

A :class:`Pose` keeps rotation and scale apart (``T = [R diag(s), p]``) because meshcat's animation
tracks carry position, quaternion and scale separately: composing them into one matrix and letting
three.js decompose it loses the sign of mirrored meshes (Talos has ``meshScale = (1, -1, 1)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reference.errors import InvalidParameterError
from reference.validation import check_finite

__all__ = [
    "MIN_SEGMENT_LENGTH_M",
    "Pose",
    "quat_xyzw_from_rotation",
    "rotation_y_to",
    "segment_pose",
]

MIN_SEGMENT_LENGTH_M = 1e-6
"""Segments shorter than this are drawn with this length (a zero scale is singular in three.js)."""

_E_Y = np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True)
class Pose:
    """A node placement in the world frame.

    Attributes:
        position_w: (3,) origin [m].
        rotation_w: (3, 3) rotation matrix, det = +1.
        scale: (3,) per-axis scale along the node's own axes (may be negative for mirrored meshes).
    """

    position_w: np.ndarray
    rotation_w: np.ndarray
    scale: np.ndarray

    def matrix(self) -> np.ndarray:
        """Homogeneous (4, 4) ``[R diag(scale), p]``, what meshcat's ``set_transform`` takes."""
        T = np.eye(4)
        T[:3, :3] = self.rotation_w * self.scale[None, :]
        T[:3, 3] = self.position_w
        return T


def rotation_y_to(direction: np.ndarray) -> np.ndarray:
    """A rotation taking the y axis to ``direction`` (any non-zero (3,) vector).

    Rodrigues' formula about ``e_y x d`` (after a half turn about x when ``d`` points below the
    x-z plane, which keeps ``1 / (1 + e_y · d)`` well conditioned).
    """
    d = np.asarray(direction, dtype=float)
    if d.shape != (3,):
        raise InvalidParameterError("direction", d.shape, "a (3,) vector")
    check_finite("direction", d)
    norm = float(np.linalg.norm(d))
    if norm == 0.0:
        raise InvalidParameterError("direction", d.tolist(), "a non-zero vector")
    d = d / norm
    c = float(_E_Y @ d)
    if c < 0.0:
        # near -e_y, 1 / (1 + c) loses all precision: turn half about x first (it maps e_y to -e_y)
        half_turn_x = np.diag([1.0, -1.0, -1.0])
        return half_turn_x @ _rodrigues_from_y(half_turn_x @ d)
    return _rodrigues_from_y(d)


def _rodrigues_from_y(d: np.ndarray) -> np.ndarray:
    """Rotation taking e_y to the unit vector ``d`` with ``e_y · d >= 0``."""
    c = float(_E_Y @ d)
    k = np.cross(_E_Y, d)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)


def segment_pose(p0_w: np.ndarray, p1_w: np.ndarray) -> Pose:
    """Pose of a unit-height y-axis cylinder (meshcat ``Cylinder(1.0, r)``) spanning ``p0_w -> p1_w``.

    The cylinder's local ends ``(0, ±1/2, 0)`` map to ``p1_w`` and ``p0_w``; coincident points give a
    ``MIN_SEGMENT_LENGTH_M`` stub pointing up.
    """
    p0 = np.asarray(p0_w, dtype=float)
    p1 = np.asarray(p1_w, dtype=float)
    check_finite("p0_w", p0)
    check_finite("p1_w", p1)
    delta = p1 - p0
    length = float(np.linalg.norm(delta))
    if length < MIN_SEGMENT_LENGTH_M:
        return Pose(0.5 * (p0 + p1), np.eye(3), np.array([1.0, MIN_SEGMENT_LENGTH_M, 1.0]))
    return Pose(0.5 * (p0 + p1), rotation_y_to(delta), np.array([1.0, length, 1.0]))


def quat_xyzw_from_rotation(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion ``[x, y, z, w]`` (three.js and Pinocchio order) of a rotation, with ``w >= 0``."""
    q = pin.Quaternion(np.asarray(rotation, dtype=float)).normalized().coeffs().copy()
    return -q if q[3] < 0 else q
