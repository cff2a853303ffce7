"""User-facing configuration: what gait to plan (GaitRequest) and for which walker (WalkerGeometry)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reference.constants import GRAVITY_MPS2
from reference.errors import InvalidParameterError
from reference.gait_laws import AMPLITUDE_LAWS
from reference.validation import check_in_range, check_positive, check_real

__all__ = ["SIDES", "SWING_LAWS", "GaitRequest", "WalkerGeometry"]

SIDES = ("left", "right")
#: Swing-foot progress laws of :attr:`GaitRequest.swing_law`.
SWING_LAWS = ("eq7", "minimum_jerk")

DEFAULT_CADENCE_SPS = 1.6
"""Cadence [steps/s] behind the default step length (96 steps/min; Talos walks it at 0.2-0.5 m/s)."""
MIN_DEFAULT_STEP_LENGTH_M = 0.10
MAX_DEFAULT_STEP_LENGTH_M = 0.30
"""Bounds of the default step length [m]; beyond 0.48 m/s the cadence rises instead (2 steps/s at 0.6 m/s)."""
_MAX_YAW_PER_STEP_RAD = 0.5


@dataclass(frozen=True)
class GaitRequest:
    """What to walk, SI units. Validated on construction; errors name the field.

    Attributes:
        speed_mps: v_des, forward speed in steady walking [m/s], > 0.
        step_length_m: d_SL, forward distance between consecutive footsteps [m], > 0. ``None`` (default)
            picks speed / :data:`DEFAULT_CADENCE_SPS` clipped to [:data:`MIN_DEFAULT_STEP_LENGTH_M`,
            :data:`MAX_DEFAULT_STEP_LENGTH_M`]: 0.25 m at 0.4 m/s (1.6 steps/s, 0.625 s per step), 0.125 m at
            0.2 m/s, 0.30 m at 0.6 m/s (2 steps/s). Humans, too, raise step length and cadence together.
        step_width_m: d_SW, lateral distance between the feet [m], > 0.
        n_steps: number of footsteps, >= 2; the last one closes the stance (feet side by side).
        double_support_share: double-support share of each step period, in (0, 1).
        turn_rate_rps: yaw rate in steady walking [rad/s]; footstep yaw grows by turn_rate / cadence.
        lateral_speed_mps: side-stepping speed [m/s] (positive to the left).
        swing_height_m: swing-foot clearance [m], >= 0.
        amplitude_law: ML amplitude law (see :mod:`reference.gait_laws`); default ``"lip_periodic"``.
        first_swing_side: ``"left"`` or ``"right"``.
        heel_strike_pitch_rad: foot pitch theta at touchdown for eq. (8) [rad]; 0 for a flat-foot robot.
        start_duration_s: initial double support (weight shift) [s]; None = one step period.
        stop_duration_s: final double support (back to the midpoint) [s]; None = one step period.
        ramp_up_steps: N_up >= 1, the steps over which the walk speeds up from rest: at the same cadence
            the step length grows as d_SL j / N_up (j = 1..N_up) and the CoM's speed ramps from 0 to v over
            N_up step periods, each period one smoothstep from v (j - 1) / N_up to v j / N_up, so the
            planned CoM acceleration peaks at 1.875 v / (N_up T) instead of 1.875 v / T
            (:func:`reference.com_trajectory.progress_knot_speeds_mps`). 1 (default): full-length steps
            from the first one.
        ramp_down_steps: N_down >= 1, the same for the stop: the last N_down steps before the closing
            one shrink as d_SL (n - j) / N_down.
        swing_law: ``"eq7"`` (default): the swing foot's progress follows the CoM by eq. (7) where that is
            monotone (else the minimum-jerk fallback); ``"minimum_jerk"``: the minimum-jerk progress S(tau)
            for every swing (eq. (7)'s progress bunches the travel where the CoM crosses the stance foot:
            peak foot accelerations 2-3x the minimum-jerk ones at the same step).
        start_liftoff_mos_m: the eq. (9) MoS [m] of the plan's XCoM at the first lift-off, against the first
            single support's BoS (default 0.01, the MPC's margin): the initial double support leans the CoM
            forward along the path by the least amount that gives it (:func:`reference.planner.plan`).
            ``None``: the CoM starts from rest as eq. (5) has it, with no forward speed at the first
            lift-off, where the plan's XCoM lies outside that BoS at speed (-1.7 cm for Talos at 0.4 m/s).
    """

    speed_mps: float = 0.4
    step_length_m: float | None = None
    step_width_m: float = 0.17
    n_steps: int = 10
    double_support_share: float = 0.2
    turn_rate_rps: float = 0.0
    lateral_speed_mps: float = 0.0
    swing_height_m: float = 0.05
    amplitude_law: str = "lip_periodic"
    first_swing_side: str = "left"
    heel_strike_pitch_rad: float = 0.0
    start_duration_s: float | None = None
    stop_duration_s: float | None = None
    ramp_up_steps: int = 1
    ramp_down_steps: int = 1
    swing_law: str = "eq7"
    start_liftoff_mos_m: float | None = 0.01

    def __post_init__(self) -> None:
        check_positive("speed_mps", self.speed_mps)
        if self.step_length_m is None:
            default = min(max(self.speed_mps / DEFAULT_CADENCE_SPS, MIN_DEFAULT_STEP_LENGTH_M),
                          MAX_DEFAULT_STEP_LENGTH_M)
            object.__setattr__(self, "step_length_m", default)
        check_positive("step_length_m", self.step_length_m)
        check_positive("step_width_m", self.step_width_m)
        integer = isinstance(self.n_steps, (int, np.integer)) and not isinstance(self.n_steps, bool)
        if not integer or self.n_steps < 2:
            raise InvalidParameterError("n_steps", self.n_steps, "an integer >= 2")
        for name in ("ramp_up_steps", "ramp_down_steps"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
                raise InvalidParameterError(name, value, "an integer >= 1")
        check_in_range("double_support_share", self.double_support_share, 0.0, 1.0, closed=False)
        check_real("turn_rate_rps", self.turn_rate_rps)
        check_real("lateral_speed_mps", self.lateral_speed_mps)
        check_positive("swing_height_m", self.swing_height_m, allow_zero=True)
        if self.amplitude_law not in AMPLITUDE_LAWS:
            raise InvalidParameterError("amplitude_law", self.amplitude_law, f"one of {AMPLITUDE_LAWS}")
        if self.swing_law not in SWING_LAWS:
            raise InvalidParameterError("swing_law", self.swing_law, f"one of {SWING_LAWS}")
        if self.first_swing_side not in SIDES:
            raise InvalidParameterError("first_swing_side", self.first_swing_side, f"one of {SIDES}")
        check_in_range("heel_strike_pitch_rad", self.heel_strike_pitch_rad, -math.pi / 2, math.pi / 2)
        for name in ("start_duration_s", "stop_duration_s"):
            value = getattr(self, name)
            if value is not None:
                check_positive(name, value)
        if self.start_liftoff_mos_m is not None:
            check_real("start_liftoff_mos_m", self.start_liftoff_mos_m)
        yaw_per_step = abs(self.turn_rate_rps) * self.step_period_s
        if yaw_per_step > _MAX_YAW_PER_STEP_RAD:
            raise InvalidParameterError(
                "turn_rate_rps",
                self.turn_rate_rps,
                f"|turn_rate| * step period <= {_MAX_YAW_PER_STEP_RAD} rad per step "
                f"(step period {self.step_period_s:.3g} s)",
            )
        if abs(self.lateral_speed_mps) * self.step_period_s >= 0.5 * self.step_width_m:
            raise InvalidParameterError(
                "lateral_speed_mps",
                self.lateral_speed_mps,
                f"|lateral speed| * step period < step_width/2 = {0.5 * self.step_width_m} m "
                "(feet would cross)",
            )

    @property
    def cadence_sps(self) -> float:
        """omega_step = v / d_SL [steps/s]."""
        return self.speed_mps / self.step_length_m

    @property
    def step_period_s(self) -> float:
        """T = 1 / omega_step = d_SL / v [s]."""
        return self.step_length_m / self.speed_mps


@dataclass(frozen=True)
class WalkerGeometry:
    """The walker as the planner sees it; defaults are Talos-like.

    Attributes:
        leg_length_left_m, leg_length_right_m: pendulum lengths h_LF, h_RF [m]; for a robot the nominal
            CoM height above the soles.
        sole_length_m, sole_width_m: sole rectangle [m], centred on the foot position.
        d_h_m: heel to extrapolated CoP [m] (eq. 8, BoS size); None = sole_length / 2 (CoP at the sole
            centre).
        mass_kg: total mass M [kg].
        gravity_mps2: g [m/s^2].
        com_height_m: nominal CoM height above the soles [m] (omega0 of the LIP amplitude law);
            None = mean pendulum length.
    """

    leg_length_left_m: float = 0.87
    leg_length_right_m: float = 0.87
    sole_length_m: float = 0.20
    sole_width_m: float = 0.10
    d_h_m: float | None = None
    mass_kg: float = 93.0
    gravity_mps2: float = GRAVITY_MPS2
    com_height_m: float | None = None

    def __post_init__(self) -> None:
        for name in ("leg_length_left_m", "leg_length_right_m", "sole_length_m", "sole_width_m",
                     "mass_kg", "gravity_mps2"):
            check_positive(name, getattr(self, name))
        if self.d_h_m is None:
            object.__setattr__(self, "d_h_m", 0.5 * self.sole_length_m)
        check_positive("d_h_m", self.d_h_m)
        if self.com_height_m is None:
            object.__setattr__(self, "com_height_m", 0.5 * (self.leg_length_left_m + self.leg_length_right_m))
        check_positive("com_height_m", self.com_height_m)

    def leg_length_m(self, side: str) -> float:
        """Pendulum length of ``side`` ("left" or "right") [m]."""
        if side not in SIDES:
            raise InvalidParameterError("side", side, f"one of {SIDES}")
        return self.leg_length_left_m if side == "left" else self.leg_length_right_m
