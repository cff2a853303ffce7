"""What the walk viewer draws: footprints, one frame of a walk, and a recorded sequence of frames.

All positions are in the world frame ``_w`` [m], forces in newtons [N], times in seconds [s];
``q`` is Pinocchio's configuration (free flyer ``[p_w, quat_xyzw, joints]``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive

__all__ = ["Footprint", "ReplayFrames", "Side", "VizFrame", "subsample_indices"]

Side = Literal["left", "right"]


def _array(name: str, value: object, shape: tuple[int | None, ...]) -> np.ndarray:
    """A read-only float copy of ``value`` with ``shape`` (``None`` = any size), finite."""
    arr = np.array(value, dtype=float)
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape, strict=True)):
        expected = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise InvalidParameterError(name, arr.shape, f"an array of shape {expected}")
    check_finite(name, arr)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True)
class Footprint:
    """A sole rectangle on the floor.

    Attributes:
        center_w: (3,) sole centre [m] (z is the floor contact height).
        yaw_rad: heading of the sole x axis about world z [rad].
        side: ``"left"`` (drawn blue) or ``"right"`` (drawn red).
        half_length_m: half extent along the sole x axis [m].
        half_width_m: half extent along the sole y axis [m].
    """

    center_w: np.ndarray
    yaw_rad: float
    side: Side
    half_length_m: float
    half_width_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_w", _array("center_w", self.center_w, (3,)))
        check_finite("yaw_rad", self.yaw_rad)
        if self.side not in ("left", "right"):
            raise InvalidParameterError("side", self.side, "'left' or 'right'")
        check_positive("half_length_m", self.half_length_m)
        check_positive("half_width_m", self.half_width_m)

    def corners_w(self) -> np.ndarray:
        """(4, 2) rectangle corners in the floor plane, counter-clockwise [m]."""
        c, s = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [self.half_length_m, self.half_width_m]
        return self.center_w[:2] + local @ np.array([[c, s], [-s, c]])


@dataclass(frozen=True)
class VizFrame:
    """The walk at one instant.

    Attributes:
        t_s: time [s].
        q: (nq,) Pinocchio configuration.
        com_w: (3,) centre of mass [m].
        xcom_w: (2,) extrapolated CoM on the floor [m].
        bos_polygon_w: (K, 2) base-of-support polygon of the current CoP pair [m], or None.
        contact_points_w: (C, 3) points where contact forces act [m], or None.
        contact_forces_w: (C, 3) contact forces [N], or None (given together with the points).
    """

    t_s: float
    q: np.ndarray
    com_w: np.ndarray
    xcom_w: np.ndarray
    bos_polygon_w: np.ndarray | None = None
    contact_points_w: np.ndarray | None = None
    contact_forces_w: np.ndarray | None = None

    def __post_init__(self) -> None:
        check_finite("t_s", self.t_s)
        object.__setattr__(self, "q", _array("q", self.q, (None,)))
        object.__setattr__(self, "com_w", _array("com_w", self.com_w, (3,)))
        object.__setattr__(self, "xcom_w", _array("xcom_w", self.xcom_w, (2,)))
        if self.bos_polygon_w is not None:
            object.__setattr__(self, "bos_polygon_w", _array("bos_polygon_w", self.bos_polygon_w, (None, 2)))
        _check_force_pair(self.contact_points_w, self.contact_forces_w)
        if self.contact_points_w is not None:
            pts = _array("contact_points_w", self.contact_points_w, (None, 3))
            frc = _array("contact_forces_w", self.contact_forces_w, (pts.shape[0], 3))
            object.__setattr__(self, "contact_points_w", pts)
            object.__setattr__(self, "contact_forces_w", frc)


def _check_force_pair(points: object, forces: object) -> None:
    if (points is None) != (forces is None):
        raise InvalidParameterError(
            "contact_forces_w",
            "given" if forces is not None else None,
            "contact points and forces given together or both None",
        )


@dataclass(frozen=True)
class ReplayFrames:
    """A recorded walk: N frames of :class:`VizFrame` stored as arrays.

    Attributes:
        t_s: (N,) strictly increasing times [s].
        q: (N, nq) Pinocchio configurations.
        com_w: (N, 3) centre of mass [m].
        xcom_w: (N, 2) extrapolated CoM on the floor [m].
        bos_polygons_w: (N, K, 2) BoS polygon per frame [m] (repeat a vertex to pad), or None.
        contact_points_w: (N, C, 3) contact points [m] (e.g. the sole centres), or None.
        contact_forces_w: (N, C, 3) contact forces [N]; zero for a foot in swing. None with the points.
    """

    t_s: np.ndarray
    q: np.ndarray
    com_w: np.ndarray
    xcom_w: np.ndarray
    bos_polygons_w: np.ndarray | None = None
    contact_points_w: np.ndarray | None = None
    contact_forces_w: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = _array("t_s", self.t_s, (None,))
        n = t.shape[0]
        if n == 0:
            raise InvalidParameterError("t_s", "empty", "at least one frame")
        if n > 1 and not np.all(np.diff(t) > 0):
            raise InvalidParameterError("t_s", "not increasing", "strictly increasing times [s]")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "q", _array("q", self.q, (n, None)))
        object.__setattr__(self, "com_w", _array("com_w", self.com_w, (n, 3)))
        object.__setattr__(self, "xcom_w", _array("xcom_w", self.xcom_w, (n, 2)))
        if self.bos_polygons_w is not None:
            bos = _array("bos_polygons_w", self.bos_polygons_w, (n, None, 2))
            object.__setattr__(self, "bos_polygons_w", bos)
        _check_force_pair(self.contact_points_w, self.contact_forces_w)
        if self.contact_points_w is not None:
            pts = _array("contact_points_w", self.contact_points_w, (n, None, 3))
            frc = _array("contact_forces_w", self.contact_forces_w, (n, pts.shape[1], 3))
            object.__setattr__(self, "contact_points_w", pts)
            object.__setattr__(self, "contact_forces_w", frc)

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    def frame(self, i: int) -> VizFrame:
        """Frame ``i`` as a :class:`VizFrame`."""
        return VizFrame(
            t_s=float(self.t_s[i]),
            q=self.q[i],
            com_w=self.com_w[i],
            xcom_w=self.xcom_w[i],
            bos_polygon_w=None if self.bos_polygons_w is None else self.bos_polygons_w[i],
            contact_points_w=None if self.contact_points_w is None else self.contact_points_w[i],
            contact_forces_w=None if self.contact_forces_w is None else self.contact_forces_w[i],
        )


def subsample_indices(t_s: np.ndarray, fps: float) -> np.ndarray:
    """Indices of the samples nearest to ``t_s[0] + k / fps``, k = 0, 1, ..., up to t_s[-1] + half a frame.

    Args:
        t_s: (N,) increasing sample times [s].
        fps: replay frame rate [1/s].

    Returns:
        (M,) indices into ``t_s``, one per replay frame (repeats where the log is sparser than fps).
    """
    check_positive("fps", fps)
    t = _array("t_s", t_s, (None,))
    if t.size == 0 or np.any(np.diff(t) < 0):
        raise InvalidParameterError(
            "t_s", t_s if t.size == 0 else "decreasing", "non-empty increasing times [s]"
        )
    # a last target up to half a frame past t[-1] still has t[-1] as its nearest sample: a log that was
    # already sampled at fps (with times rounded to its tick) keeps its last frame
    n_frames = int(np.floor((t[-1] - t[0]) * fps + 0.5)) + 1
    targets = t[0] + np.arange(n_frames) / fps
    right = np.clip(np.searchsorted(t, targets), 1, max(len(t) - 1, 1))
    left = right - 1
    if len(t) == 1:
        return np.zeros(n_frames, dtype=int)
    nearer_left = np.abs(targets - t[left]) <= np.abs(t[right] - targets)
    return np.where(nearer_left, left, right)
