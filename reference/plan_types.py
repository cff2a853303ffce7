"""Data crossing the planner's border: footsteps, contact phases, samples; and the plan's internal tables."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["ContactPhase", "FootTrack", "Footstep", "PhaseTable", "PlanSample"]


@dataclass(frozen=True, eq=False)
class Footstep:
    """One footstep (foot frame at the sole centre, on the ground).

    Attributes:
        side: "left" or "right".
        position_w: sole centre (x, y, z) in TS [m].
        yaw_rad: foot yaw about z [rad].
        t_liftoff_s, t_touchdown_s: swing start and end [s] (equal for the initial stance).
        swing_law: "eq7" (AP progress of eq. 7) or "minimum_jerk" (reported fallback when eq. 7 is not
            monotone for this step), "" for the initial stance.
    """

    side: str
    position_w: np.ndarray
    yaw_rad: float
    t_liftoff_s: float
    t_touchdown_s: float
    swing_law: str = "eq7"

    def __post_init__(self) -> None:
        pos = np.array(self.position_w, dtype=float)
        pos.flags.writeable = False
        object.__setattr__(self, "position_w", pos)


@dataclass(frozen=True)
class ContactPhase:
    """A contact phase [t_start_s, t_end_s) with support "double", "left" or "right"."""

    t_start_s: float
    t_end_s: float
    support: str


@dataclass(frozen=True, eq=False)
class PlanSample:
    """References at N times (leading axis N; a scalar time gives N = 1). TS frame, SI units.

    com_w, com_vel_w, com_acc_w: (N, 3) [m, m/s, m/s^2]. *_foot_pos_w/_vel_w/_acc_w: sole centre (N, 3).
    *_foot_yaw_rad, *_foot_yaw_rate_rps, *_foot_yaw_acc_rps2: (N,). *_in_contact: (N,) bool.
    cop_left_w, cop_right_w: (N, 2) the extrapolated CoP pair whose eq. (9) BoS applies (in single support
    the swing side's CoP is its planned touchdown point). zmp_ref_w, zmp_ref_vel_w: (N, 2) a ZMP reference
    at the stance foot in single support, moving smoothly across double support. omega0_rps: (N,)
    sqrt(g / z_CoM). xcom_w: (N, 2) com + com_vel / omega0. phase_index: (N,) index into Plan.phases.
    cop_yaw_rad: (N, 2) the yaws of the feet of the CoP pair (left, right) [rad] (a BoS that holds the
    soles needs them: ``reference.bos``).
    """

    t_s: np.ndarray
    com_w: np.ndarray
    com_vel_w: np.ndarray
    com_acc_w: np.ndarray
    left_foot_pos_w: np.ndarray
    left_foot_vel_w: np.ndarray
    left_foot_acc_w: np.ndarray
    left_foot_yaw_rad: np.ndarray
    left_foot_yaw_rate_rps: np.ndarray
    left_foot_yaw_acc_rps2: np.ndarray
    right_foot_pos_w: np.ndarray
    right_foot_vel_w: np.ndarray
    right_foot_acc_w: np.ndarray
    right_foot_yaw_rad: np.ndarray
    right_foot_yaw_rate_rps: np.ndarray
    right_foot_yaw_acc_rps2: np.ndarray
    left_in_contact: np.ndarray
    right_in_contact: np.ndarray
    cop_left_w: np.ndarray
    cop_right_w: np.ndarray
    zmp_ref_w: np.ndarray
    zmp_ref_vel_w: np.ndarray
    omega0_rps: np.ndarray
    xcom_w: np.ndarray
    phase_index: np.ndarray
    cop_yaw_rad: np.ndarray


@dataclass(frozen=True, eq=False)
class PhaseTable:
    """Per-phase data (one row per contact phase); "left"/"right" columns are the two pendula.

    Heights: z = (1 - beta) (w_a . h) + beta (w_b . h), h = (h_left, h_right) from eq. (3) with the foot
    positions foot_xy and leg lengths legs_m (+ the eq. (8) extension hs_pitch_rad on a landing leg),
    beta = smoothstep over the phase where blend is True. The ZMP blends zmp_a -> zmp_b with the same beta.
    """

    bounds_s: np.ndarray  # (P + 1,) relative to t0
    blend: np.ndarray  # (P,) bool
    foot_xy: np.ndarray  # (P, 2, 2) [left, right]
    foot_yaw: np.ndarray  # (P, 2)
    legs_m: np.ndarray  # (P, 2)
    hs_pitch_rad: np.ndarray  # (P, 2)
    w_a: np.ndarray  # (P, 2)
    w_b: np.ndarray  # (P, 2)
    zmp_a: np.ndarray  # (P, 2)
    zmp_b: np.ndarray  # (P, 2)
    cop_left: np.ndarray  # (P, 2)
    cop_right: np.ndarray  # (P, 2)
    cop_yaw: np.ndarray  # (P, 2) [rad] the yaws of the CoPs' feet (left, right)
    contact: np.ndarray  # (P, 2) bool

    def index(self, t_rel: np.ndarray) -> np.ndarray:
        """Phase index of each relative time."""
        idx = np.searchsorted(self.bounds_s, t_rel, side="right") - 1
        return np.clip(idx, 0, len(self.blend) - 1)


@dataclass(frozen=True, eq=False)
class FootTrack:
    """One foot's segments: stationary (from = to) or swing (eq. 7 progress + clearance), relative times."""

    bounds_s: np.ndarray  # (S + 1,)
    from_pose: np.ndarray  # (S, 3) x, y, yaw
    to_pose: np.ndarray  # (S, 3)
    swing: np.ndarray  # (S,) bool
    eq7: np.ndarray  # (S,) bool
    stance_pose: np.ndarray  # (S, 3)
    g_lo: np.ndarray  # (S,) eq. (7) value at lift-off [m]
    g_td: np.ndarray  # (S,) eq. (7) value at touchdown [m]

    @cached_property
    def delta_pose(self) -> np.ndarray:
        """to - from (S, 3), yaw wrapped to [-pi, pi)."""
        d = self.to_pose - self.from_pose
        d[:, 2] = (d[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
        return d

    @cached_property
    def stance_cos(self) -> np.ndarray:
        """cos(stance yaw) (S,)."""
        return np.cos(self.stance_pose[:, 2])

    @cached_property
    def stance_sin(self) -> np.ndarray:
        """sin(stance yaw) (S,)."""
        return np.sin(self.stance_pose[:, 2])
