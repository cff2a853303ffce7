"""Saddle frame (Appendix A, eqs. A.1-A.5) and the TS <-> SS transform of eq. (1).

Task space (TS, ``_w``): x forward, y left, z up, ground at z = 0. Saddle space (SS, ``_ss``): y_SS runs
along the segment from the right extrapolated CoP to the left one, x_SS is perpendicular to it pointing
forward, and the origin is the saddle point, where the two pendulum spheres of eq. (3) cross on the segment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reference.errors import GeometryError
from reference.validation import as_points, check_positive

__all__ = ["SaddleFrame", "saddle_frame", "saddle_point_appendix_a", "ss_to_ts", "ts_to_ss"]

_MIN_COP_DISTANCE_M = 1e-6


@dataclass(frozen=True, eq=False)
class SaddleFrame:
    """Pose of the saddle space in the task space, eq. (1): ``x_w = R(lambda) x_ss + origin_w``.

    Attributes:
        origin_w: saddle point (x_S0, y_S0) in TS [m], eq. (A.5) with the sign of y_S0 corrected.
        lambda_rad: rotation from TS to SS axes [rad]; equals atan(m_perp) of eq. (1) when y_CoPl > y_CoPr.
        cop_left_ss: left extrapolated CoP in SS [m] (on the y_SS axis, y > 0).
        cop_right_ss: right extrapolated CoP in SS [m] (on the y_SS axis, y < 0).
    """

    origin_w: np.ndarray
    lambda_rad: float
    cop_left_ss: np.ndarray
    cop_right_ss: np.ndarray

    @property
    def rotation(self) -> np.ndarray:
        """R(lambda) of eq. (1), mapping SS axes to TS axes."""
        c, s = np.cos(self.lambda_rad), np.sin(self.lambda_rad)
        return np.array([[c, -s], [s, c]])


def saddle_frame(
    cop_left_w: np.ndarray,
    cop_right_w: np.ndarray,
    leg_length_left_m: float,
    leg_length_right_m: float,
) -> SaddleFrame:
    """Saddle frame from the two extrapolated CoPs and pendulum lengths (Appendix A).

    The saddle point is where the radical axis of the two pendulum circles (A.2-A.3: equal CoM heights of
    eq. (3)) crosses the CoP-CoP line (A.4). Measured from the right CoP along the segment of length D it
    lies at ``s0 = (D^2 + h_RF^2 - h_LF^2) / (2 D)``: the midpoint for equal legs, moved toward the shorter
    leg otherwise. This equals (A.5) with y_S0 = C_par - (C_par - C_perp)/(m_perp^2 + 1) (the printed
    sign is wrong), but unlike (A.3)-(A.5) stays defined when the feet are side by side (d_AP = 0) or the
    walker has turned (d_ML -> 0); the SS axes come from the segment direction with atan2 for the same
    reason, and reduce to lambda = atan(m_perp) of eq. (1) whenever y_CoPl > y_CoPr.

    Args:
        cop_left_w: left extrapolated CoP (x, y) in TS [m].
        cop_right_w: right extrapolated CoP (x, y) in TS [m].
        leg_length_left_m: left pendulum length h_LF [m].
        leg_length_right_m: right pendulum length h_RF [m].

    Raises:
        GeometryError: if the CoPs coincide or the spheres do not intersect between them.
    """
    left = as_points("cop_left_w", cop_left_w)[0]
    right = as_points("cop_right_w", cop_right_w)[0]
    check_positive("leg_length_left_m", leg_length_left_m)
    check_positive("leg_length_right_m", leg_length_right_m)
    seg = left - right
    dist = float(np.hypot(seg[0], seg[1]))
    if dist < _MIN_COP_DISTANCE_M:
        raise GeometryError(f"CoPs coincide (distance {dist:.3g} m): the saddle frame is undefined")
    u_y = seg / dist
    s0 = (dist**2 + leg_length_right_m**2 - leg_length_left_m**2) / (2.0 * dist)
    if not 0.0 < s0 < dist:
        raise GeometryError(
            f"saddle point at {s0:.3g} m from the right CoP lies outside the CoP segment of {dist:.3g} m: "
            f"leg lengths {leg_length_left_m} m / {leg_length_right_m} m differ too much"
        )
    reach = leg_length_right_m**2 - s0**2
    if reach <= 0.0:
        raise GeometryError(
            f"legs too short to reach the stance: CoPs {dist:.3g} m apart, legs "
            f"{leg_length_left_m} m / {leg_length_right_m} m"
        )
    origin = right + s0 * u_y
    lam = float(np.arctan2(-u_y[0], u_y[1]))  # x_SS = (u_y[1], -u_y[0])
    return SaddleFrame(
        origin_w=origin,
        lambda_rad=lam,
        cop_left_ss=np.array([0.0, dist - s0]),
        cop_right_ss=np.array([0.0, -s0]),
    )


def saddle_point_appendix_a(
    cop_left_w: np.ndarray, cop_right_w: np.ndarray, leg_length_left_m: float, leg_length_right_m: float
) -> tuple[float, float, float]:
    """Saddle point and slope exactly as Appendix A writes them, eqs. (A.3)-(A.5), y_S0 sign corrected.

    Returns (x_S0, y_S0, m_perp) in TS [m, m, -]. Kept as the paper's literal form to test
    :func:`saddle_frame` against; singular when the feet are side by side (x_CoPl = x_CoPr) or
    y_CoPl = y_CoPr.
    """
    (xl, yl), (xr, yr) = as_points("cop_left_w", cop_left_w)[0], as_points("cop_right_w", cop_right_w)[0]
    if abs(yl - yr) < _MIN_COP_DISTANCE_M or abs(xl - xr) < _MIN_COP_DISTANCE_M:
        raise GeometryError("Appendix A form is singular for d_ML = 0 or d_AP = 0; use saddle_frame()")
    d_ml = yl - yr
    m_perp = (xr - xl) / d_ml  # (A.3)
    c_perp = (leg_length_right_m**2 - leg_length_left_m**2 + xl**2 - xr**2 + yl**2 - yr**2) / (2.0 * d_ml)
    m_par = d_ml / (xl - xr)  # (A.4)
    c_par = (xl * yr - xr * yl) / (xl - xr)
    del m_par  # m_par = -1/m_perp; (A.5) is written with m_perp only
    x_s0 = m_perp * (c_par - c_perp) / (m_perp**2 + 1.0)  # (A.5)
    y_s0 = c_par - (c_par - c_perp) / (m_perp**2 + 1.0)  # (A.5), sign corrected (NOTES.md)
    return float(x_s0), float(y_s0), float(m_perp)


def ts_to_ss(points_w: np.ndarray, frame: SaddleFrame) -> np.ndarray:
    """TS -> SS, inverse of eq. (1): ``x_ss = R(lambda)^T (x_w - origin_w)``; points (N, 2) [m]."""
    pts = as_points("points_w", points_w)
    return (pts - frame.origin_w) @ frame.rotation


def ss_to_ts(points_ss: np.ndarray, frame: SaddleFrame) -> np.ndarray:
    """SS -> TS, eq. (1): ``x_w = R(lambda) x_ss + origin_w``; points (N, 2) [m]."""
    pts = as_points("points_ss", points_ss)
    return pts @ frame.rotation.T + frame.origin_w
