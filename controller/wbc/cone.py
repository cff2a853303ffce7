"""Contact wrench cone of a rectangular sole with Coulomb friction (linearised), as ``U w <= 0``.

The wrench ``w = [fx, fy, fz, tx, ty, tz]`` is expressed in the sole frame (z along the normal), torque about
the sole-frame origin. For a rectangle of half-sizes X (along x) and Y (along y) centred at the origin and
friction coefficient mu, the set of wrenches that four corner forces inside their friction pyramids can
produce is exactly (Caron, Pham, Nakamura, "Stability of surface contacts for humanoid robots", ICRA 2015):

    |fx| <= mu fz,  |fy| <= mu fz,                       (friction)
    |tx| <= Y fz,   |ty| <= X fz,                        (CoP inside the rectangle: cop = (-ty, tx) / fz)
    -mu (X+Y) fz + |Y fx - mu tx| + |X fy - mu ty| <= tz <= mu (X+Y) fz - |Y fx + mu tx| - |X fy + mu ty|.

A rectangle centred at ``c`` in the sole frame uses the torque about ``c``: ``t_c = t - c x f`` (``c`` may lie
below the frame's origin when the contact plane is the collision box's bottom face).
"""

from __future__ import annotations

import numpy as np

from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive

__all__ = ["cone_violation", "rectangle_wrench_cone"]


def rectangle_wrench_cone(
    half_length_m: float,
    half_width_m: float,
    friction_coefficient: float,
    *,
    center_offset_m: np.ndarray | tuple[float, ...] = (0.0, 0.0, 0.0),
    cop_margin_m: float = 0.0,
) -> np.ndarray:
    """Face matrix ``U`` (16, 6) of the contact wrench cone: ``w`` is feasible iff ``U @ w <= 0``.

    Args:
        half_length_m: half-size of the sole rectangle along the sole's x axis [m].
        half_width_m: half-size along the sole's y axis [m].
        friction_coefficient: Coulomb friction coefficient mu [-] (pyramid inscribed in the cone's axes).
        center_offset_m: (x, y) or (x, y, z) of the rectangle's centre (on the contact plane) in the sole
            frame [m].
        cop_margin_m: margin by which the CoP rectangle is shrunk on every side [m].

    Raises:
        InvalidParameterError: non-positive sizes or friction, or a margin that leaves no rectangle.
    """
    check_positive("half_length_m", half_length_m)
    check_positive("half_width_m", half_width_m)
    check_positive("friction_coefficient", friction_coefficient)
    check_positive("cop_margin_m", cop_margin_m, allow_zero=True)
    offset = np.asarray(center_offset_m, dtype=float).reshape(-1)
    if offset.shape not in ((2,), (3,)):
        raise InvalidParameterError("center_offset_m", center_offset_m, "(x, y) or (x, y, z) [m]")
    check_finite("center_offset_m", offset)
    x_half = half_length_m - cop_margin_m
    y_half = half_width_m - cop_margin_m
    if x_half <= 0 or y_half <= 0:
        raise InvalidParameterError(
            "cop_margin_m",
            cop_margin_m,
            f"< min(half_length_m, half_width_m) = {min(half_length_m, half_width_m)}",
        )
    mu, big_x, big_y = friction_coefficient, x_half, y_half
    rows = [
        [1, 0, -mu, 0, 0, 0],
        [-1, 0, -mu, 0, 0, 0],
        [0, 1, -mu, 0, 0, 0],
        [0, -1, -mu, 0, 0, 0],
        [0, 0, -big_y, 1, 0, 0],
        [0, 0, -big_y, -1, 0, 0],
        [0, 0, -big_x, 0, 1, 0],
        [0, 0, -big_x, 0, -1, 0],
    ]
    tz_coeff = -mu * (big_x + big_y)
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            # tz <= mu (X+Y) fz - |Y fx + mu tx| - |X fy + mu ty|
            rows.append([s1 * big_y, s2 * big_x, tz_coeff, s1 * mu, s2 * mu, 1.0])
            # -tz <= mu (X+Y) fz - |Y fx - mu tx| - |X fy - mu ty|
            rows.append([s1 * big_y, s2 * big_x, tz_coeff, -s1 * mu, -s2 * mu, -1.0])
    u_center = np.array(rows, dtype=float)
    # w_c = T w with t_c = t - c x f; U_origin = U_center T.
    c = np.zeros(3)
    c[: offset.size] = offset
    cross = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
    transform = np.eye(6)
    transform[3:, :3] = -cross
    return u_center @ transform


def cone_violation(face_matrix: np.ndarray, wrench_sole: np.ndarray) -> float:
    """Largest violation ``max(U w)`` clipped at 0 (0 means inside the cone) [N or N m]."""
    return float(max(0.0, np.max(face_matrix @ np.asarray(wrench_sole, dtype=float))))
