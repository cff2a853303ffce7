"""Gait laws: cadence, oscillation frequency and ML amplitude (eqs. 5-6), heel-strike extension (eq. 8).

Amplitude laws for A_y of eq. (5) (eq. 6 as printed has units of seconds, see NOTES.md):

- ``"lip_periodic"`` (default): ``A_y = (d_SW/2)(1 - sech(omega0 T/2))``, T = 1/omega_step. The lateral motion
  of a periodic linear inverted pendulum gait with the CoP at the foot: the only law whose CoM reference
  the MPC's LIP can follow with the ZMP inside the feet. Dynamically consistent for a robot, and it falls
  with speed (shorter T) as human data do.
- ``"tangency"``: ``A_y = d_SW/pi``, from the paper's observation (ii) (CoM path tangent to the CoP
  segment at the saddle: A_y omega = v d_SW/d_SL). Independent of speed, unlike human data.
- ``"literal_unit_speed"``: ``A_y = d_SW/(2 pi v)`` with v in m/s: eq. (6) as printed with a hidden 1 m/s.
"""

from __future__ import annotations

import math

from reference.constants import GRAVITY_MPS2
from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive

__all__ = [
    "AMPLITUDE_LAWS",
    "amplitude_m",
    "cadence_sps",
    "heel_strike_extension_m",
    "lip_omega0_rps",
    "oscillation_frequency_rps",
]

AMPLITUDE_LAWS = ("lip_periodic", "tangency", "literal_unit_speed")


def cadence_sps(speed_mps: float, step_length_m: float) -> float:
    """Cadence omega_step = v / d_SL [steps/s] (the paper's text inverts it; see NOTES.md)."""
    check_positive("speed_mps", speed_mps)
    check_positive("step_length_m", step_length_m)
    return speed_mps / step_length_m


def oscillation_frequency_rps(cadence: float) -> float:
    """Lateral oscillation frequency of eq. (5), omega = pi * omega_step [rad/s]: one cycle per two steps."""
    check_positive("cadence", cadence)
    return math.pi * cadence


def lip_omega0_rps(com_height_m: float, gravity_mps2: float = GRAVITY_MPS2) -> float:
    """Natural frequency of the linear inverted pendulum, omega0 = sqrt(g / z) [rad/s]."""
    check_positive("com_height_m", com_height_m)
    check_positive("gravity_mps2", gravity_mps2)
    return math.sqrt(gravity_mps2 / com_height_m)


def amplitude_m(
    law: str,
    *,
    step_width_m: float,
    speed_mps: float,
    step_length_m: float,
    omega0_rps: float,
) -> float:
    """ML CoM amplitude A_y of eq. (5) [m] under the chosen law (eq. 6 and its consistent forms).

    Args:
        law: one of :data:`AMPLITUDE_LAWS`.
        step_width_m: d_SW, lateral distance between the CoPs [m].
        speed_mps: v_des [m/s].
        step_length_m: d_SL [m].
        omega0_rps: LIP natural frequency sqrt(g/z) [rad/s] (used by ``"lip_periodic"``).
    """
    if law not in AMPLITUDE_LAWS:
        raise InvalidParameterError("amplitude_law", law, f"one of {AMPLITUDE_LAWS}")
    check_positive("step_width_m", step_width_m)
    step_period_s = 1.0 / cadence_sps(speed_mps, step_length_m)
    check_positive("omega0_rps", omega0_rps)
    if law == "tangency":
        return step_width_m / math.pi
    if law == "literal_unit_speed":
        return step_width_m / (2.0 * math.pi * speed_mps)
    x = 0.5 * omega0_rps * step_period_s
    sech = 2.0 * math.exp(-x) / (1.0 + math.exp(-2.0 * x))  # 1/cosh(x), no overflow for large x
    return 0.5 * step_width_m * (1.0 - sech)


def heel_strike_extension_m(d_h_m: float, foot_pitch_rad: float) -> float:
    """Pendulum extension at heel strike, eq. (8): ``dh_iF = 2 d_h sin(theta_zFoot / 2)`` [m].

    The chord of a circle of radius d_h (heel to extrapolated CoP) swept by the foot pitch theta [rad].
    """
    check_positive("d_h_m", d_h_m)
    check_finite("foot_pitch_rad", foot_pitch_rad)
    return 2.0 * d_h_m * math.sin(0.5 * foot_pitch_rad)
