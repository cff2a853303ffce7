"""Swing-foot AP law (eq. 7) and a clearance (swing height) profile; the paper gives no swing height."""

from __future__ import annotations

import numpy as np

from reference.errors import GeometryError
from reference.validation import as_points, check_positive

__all__ = ["SINGULAR_ML_DISTANCE_M", "clearance_profile", "swing_ap_position", "swing_ap_position_jet"]

SINGULAR_ML_DISTANCE_M = 1e-3
"""Eq. (7) is singular when the CoM is level with the stance CoP in ML; closer than this raises."""


def _ml_distance(com_y: np.ndarray, stance_y: float) -> np.ndarray:
    dy = com_y - stance_y
    if np.any(np.abs(dy) < SINGULAR_ML_DISTANCE_M):
        raise GeometryError(
            f"eq. (7) is singular: the CoM comes within {np.min(np.abs(dy)):.2e} m of the stance CoP in ML "
            f"(guard {SINGULAR_ML_DISTANCE_M} m); the ML amplitude must stay below half the step width"
        )
    return np.abs(dy)


def swing_ap_position(com_xy: np.ndarray, stance_cop_xy: np.ndarray, step_width_m: float) -> np.ndarray:
    """AP position of the swing foot's CoP, eq. (7), in a frame whose x is the walking direction [m].

    ``x_swing = x_stance + d_SW / m_S//``, with ``m_S// = d_ML / d_AP`` the slope of the segment from the
    STANCE CoP to the CoM (not between the two CoPs, NOTES.md): the swing foot stays on the line from the
    stance CoP through the CoM, at ML distance d_SW. With the CoM at the saddle midpoint it lands one step
    length ahead of the stance foot.

    Args:
        com_xy: CoM positions (N, 2) [m], walking frame.
        stance_cop_xy: stance extrapolated CoP (2,) [m], same frame.
        step_width_m: d_SW [m].

    Raises:
        GeometryError: at the singularity y_CoM = y_stance.
    """
    com = as_points("com_xy", com_xy)
    st = as_points("stance_cop_xy", stance_cop_xy)[0]
    check_positive("step_width_m", step_width_m)
    return st[0] + step_width_m * (com[:, 0] - st[0]) / _ml_distance(com[:, 1], st[1])


def swing_ap_position_jet(
    com_xy: np.ndarray,
    com_vel_xy: np.ndarray,
    com_acc_xy: np.ndarray,
    stance_cop_xy: np.ndarray,
    step_width_m: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (7) with its first and second time derivatives, from the CoM position, velocity, acceleration.

    With X = x_CoM - x_st and Y = |y_CoM - y_st|: g = d_SW X / Y, g' = d_SW (X'Y - XY')/Y^2,
    g'' = d_SW (X''/Y - 2X'Y'/Y^2 - XY''/Y^2 + 2XY'^2/Y^3). Returns (x, x_dot, x_ddot) [m, m/s, m/s^2].
    """
    st = np.asarray(stance_cop_xy, dtype=float)
    com = np.asarray(com_xy, dtype=float)
    vel = np.asarray(com_vel_xy, dtype=float)
    acc = np.asarray(com_acc_xy, dtype=float)
    rel_y = com[:, 1] - st[1]
    y = _ml_distance(com[:, 1], st[1])
    sign = rel_y / y
    x = com[:, 0] - st[0]
    dx, ddx = vel[:, 0], acc[:, 0]
    dy, ddy = sign * vel[:, 1], sign * acc[:, 1]
    d = step_width_m
    inv_y = 1.0 / y
    g = d * x * inv_y
    dg_y = (dx - x * dy * inv_y) * inv_y  # (X'Y - XY')/Y^2
    ddg = d * (ddx - 2.0 * dy * dg_y - x * ddy * inv_y) * inv_y
    return st[0] + g, d * dg_y, ddg


def clearance_profile(tau: np.ndarray, swing_height_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Swing-foot height z(tau) = 64 h tau^3 (1 - tau)^3 for tau in [0, 1] and dz/dtau, d2z/dtau2 [m].

    Peaks at h for tau = 1/2; position, velocity and acceleration are zero at lift-off and touchdown, so
    the foot lands with zero vertical velocity.
    """
    t = np.minimum(np.maximum(tau, 0.0), 1.0)
    u = 1.0 - t
    k = 64.0 * swing_height_m
    tu = t * u
    tu2 = tu * tu
    z = k * tu2 * tu
    dz = 3.0 * k * tu2 * (u - t)
    ddz = 6.0 * k * tu * (u * u - 3.0 * tu + t * t)
    return z, dz, ddz
