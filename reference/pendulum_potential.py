"""Pendulum heights (eq. 3), the bipedal potential energy (eq. 2) and its gradient (eq. 4)."""

from __future__ import annotations

import numpy as np

from reference.constants import GRAVITY_MPS2
from reference.errors import GeometryError
from reference.saddle import saddle_frame, ts_to_ss
from reference.validation import as_points, check_positive

__all__ = ["pendulum_height", "potential", "potential_gradient"]


def pendulum_height(points_w: np.ndarray, cop_w: np.ndarray, leg_length_m: float) -> np.ndarray:
    """CoM height above a pendulum's CoP, eq. (3): ``h = sqrt(h_F^2 - (x - x_CoP)^2 - (y - y_CoP)^2)``.

    Args:
        points_w: CoM positions (N, 2) in TS [m].
        cop_w: the pendulum's extrapolated CoP (2,) in TS [m].
        leg_length_m: pendulum length h_F [m].

    Returns:
        heights (N,) [m].

    Raises:
        GeometryError: if a point is out of the pendulum's reach (|x - x_CoP| >= h_F).
    """
    pts = as_points("points_w", points_w)
    cop = as_points("cop_w", cop_w)[0]
    check_positive("leg_length_m", leg_length_m)
    h2 = leg_length_m**2 - np.sum((pts - cop) ** 2, axis=1)
    if np.any(h2 <= 0.0):
        worst = pts[int(np.argmin(h2))]
        raise GeometryError(
            f"point {worst.tolist()} is out of reach of a {leg_length_m} m pendulum at {cop.tolist()}"
        )
    return np.sqrt(h2)


def _sides(points_w, cop_left_w, cop_right_w, leg_length_left_m, leg_length_right_m):
    frame = saddle_frame(cop_left_w, cop_right_w, leg_length_left_m, leg_length_right_m)
    on_left = ts_to_ss(points_w, frame)[:, 1] >= 0.0
    return on_left


def potential(
    points_w: np.ndarray,
    cop_left_w: np.ndarray,
    cop_right_w: np.ndarray,
    leg_length_left_m: float,
    leg_length_right_m: float,
    mass_kg: float,
    gravity_mps2: float = GRAVITY_MPS2,
) -> np.ndarray:
    """Bipedal potential energy U(x, y) [J], eq. (2).

    ``U = M g h_CoML`` where y_SS >= 0 (left of the saddle line) and ``M g h_CoMR`` otherwise, heights from
    eq. (3). The surface is continuous across the saddle line, where both heights are equal (A.2).

    Args:
        points_w: CoM positions (N, 2) in TS [m].
        cop_left_w, cop_right_w: extrapolated CoPs (2,) in TS [m].
        leg_length_left_m, leg_length_right_m: pendulum lengths [m].
        mass_kg: CoM mass M [kg].
        gravity_mps2: g [m/s^2].
    """
    check_positive("mass_kg", mass_kg)
    check_positive("gravity_mps2", gravity_mps2)
    on_left = _sides(points_w, cop_left_w, cop_right_w, leg_length_left_m, leg_length_right_m)
    pts = as_points("points_w", points_w)
    h = np.empty(len(pts))
    if np.any(on_left):
        h[on_left] = pendulum_height(pts[on_left], cop_left_w, leg_length_left_m)
    if np.any(~on_left):
        h[~on_left] = pendulum_height(pts[~on_left], cop_right_w, leg_length_right_m)
    return mass_kg * gravity_mps2 * h


def potential_gradient(
    points_w: np.ndarray,
    cop_left_w: np.ndarray,
    cop_right_w: np.ndarray,
    leg_length_left_m: float,
    leg_length_right_m: float,
    mass_kg: float,
    gravity_mps2: float = GRAVITY_MPS2,
) -> np.ndarray:
    """Gradient of eq. (2) in TS, (N, 2) [J/m]; the gravitational force on the CoM is F = -grad U (eq. 4).

    On each side of the saddle line: ``grad U = -M g (x - x_CoP) / h`` with the side's CoP and height.
    Defined on both sides of the line (the point of the saddle-space formulation); on the line itself the
    left side is used, as in eq. (2).
    """
    check_positive("mass_kg", mass_kg)
    check_positive("gravity_mps2", gravity_mps2)
    pts = as_points("points_w", points_w)
    on_left = _sides(pts, cop_left_w, cop_right_w, leg_length_left_m, leg_length_right_m)
    grad = np.empty_like(pts)
    for mask, cop, leg in (
        (on_left, cop_left_w, leg_length_left_m),
        (~on_left, cop_right_w, leg_length_right_m),
    ):
        if np.any(mask):
            h = pendulum_height(pts[mask], cop, leg)
            grad[mask] = -(pts[mask] - np.asarray(cop, dtype=float)) / h[:, None]
    return mass_kg * gravity_mps2 * grad
