"""The swing leg's momentum in the MPC's LIP: the effective ZMP moved by the planned swing-foot acceleration.

The MPC's LIP (``controller.mpc.model``) takes the CoM's horizontal acceleration from the ZMP alone, c_ddot
= omega^2 (c - p). The whole robot obeys the centroidal form, c_ddot = omega^2 (c - p - d) with d =
(L_dot_y, -L_dot_x) / (m (g + z_ddot)) the ZMP shift that the rate L_dot of the centroidal angular momentum
gives (the ZMP equation with the angular momentum kept, as in Sardain and Bessonnet, IEEE T-SMC A 34(5),
2004; the MPC's LIP, like the paper's pendulum, sets L_dot = 0). A fast swing leg makes that rate large: on
the G1 at 0.63 m/s (a 0.30 m swing in 0.39 s) the CoM moved as a ZMP 7 cm (RMS) from the one the MPC chose,
with the contact ZMP inside the sole, and the walk fell at step 3. The shift follows the swing foot's
planned acceleration: regressed on walk logs, d_x = k a_x with k = -4.7 to -5.6 mm / (m/s^2) (R^2 0.55-0.86,
at 0.36 and 0.63 m/s). :func:`shift_for_swing` gives the MPC that LIP: its ZMP variable becomes the
effective ZMP u = p + d, so the support rows that bind the contact ZMP p = u - d are moved by d (A u <= b +
A d), and the ZMP reference with them; d is k times the swing foot's planned horizontal acceleration at the
middle of each knot interval (zero in double support). The gain is the robot's
(``RobotConfig.swing_zmp_gain_s2``); 0 leaves the reference as it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from controller.mpc import MpcReference
from reference import Plan
from reference.validation import check_finite

if TYPE_CHECKING:
    from controller.walk.loop import Walk

__all__ = ["SwingZmpShift", "shift_for_swing", "swing_zmp_shift_m"]


def swing_zmp_shift_m(plan: Plan, t_s: np.ndarray, gain_s2: float) -> np.ndarray:
    """The effective-ZMP shift d (N, 2) [m] at times ``t_s`` [s]: ``gain_s2`` [s^2] times the horizontal
    acceleration of the planned swing foot [m/s^2] (the foot not in contact; zero in double support)."""
    s = plan.sample(np.asarray(t_s, float))
    acc = np.where(~s.left_in_contact[:, None], s.left_foot_acc_w[:, :2],
                   np.where(~s.right_in_contact[:, None], s.right_foot_acc_w[:, :2], 0.0))
    return gain_s2 * acc


def shift_for_swing(plan: Plan, ref: MpcReference, gain_s2: float) -> MpcReference:
    """``ref`` with its support polygons and ZMP reference moved by the swing's ZMP shift of each knot
    interval (at the interval's middle; the last knot's at its time): the MPC's ZMP is then the effective
    ZMP u = p + d of the LIP with the swing leg's momentum, its contact ZMP p = u - d kept in the support."""
    check_finite("swing_zmp_gain_s2", gain_s2)
    t = ref.t_s
    shift = swing_zmp_shift_m(plan, np.r_[0.5 * (t[:-1] + t[1:]), t[-1]], gain_s2)
    return ref.with_zmp_shift(shift)


@dataclass(frozen=True)
class SwingZmpShift:
    """The walk's MPC-reference hook applying :func:`shift_for_swing` with the walk's current plan.

    Attributes:
        gain_s2: effective-ZMP shift per unit of swing-foot acceleration [s^2] (the robot's
            ``swing_zmp_gain_s2``).
    """

    gain_s2: float

    def __post_init__(self) -> None:
        check_finite("swing_zmp_gain_s2", self.gain_s2)

    def __call__(self, walk: Walk, tick: int, ref: MpcReference) -> MpcReference:
        return shift_for_swing(walk.plan, ref, self.gain_s2)
