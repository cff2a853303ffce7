"""The swing-foot SE3 task of one sole (zero rows while that sole is a contact)."""

from __future__ import annotations

import operator
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from controller.wbc.tasks.base import (
    FootContacts,
    PdRows,
    WbcTask,
    check_side,
    rotation_error_w,
    yaw_rotation,
    zero_rows,
)
from reference.validation import check_positive

if TYPE_CHECKING:
    from controller.wbc.terms import WbcTerms
    from controller.wbc.types import WbcReference

__all__ = ["SwingFootTask"]

@dataclass(frozen=True, kw_only=True, eq=False, slots=True)
class SwingFootTask(WbcTask):
    """Swing-foot SE3 task on one sole frame, world-aligned axes (classical acceleration):

        linear:  a = p_ddot_ref + kp (p_ref - p) + kd (p_dot_ref - p_dot)      [m/s^2]
        angular: toward Rz(yaw_ref), yaw rate as the velocity reference          [rad/s^2]

    from ``ref.<side>_foot_pos_w`` / ``_vel_w`` / ``_acc_w`` / ``_yaw_rad`` / ``_yaw_rate_rps``. While the
    sole is a contact its rows are zero (its stance equality, :class:`ContactTask`, holds it). A sole
    planned in contact but not yet touching (late touchdown) keeps descending: its vertical row tracks only
    the speed ``late_touchdown_descent_mps`` downward (no position error).

    Attributes:
        side: ``"left"`` or ``"right"``.
        late_touchdown_descent_mps: descent speed of a late touchdown [m/s].
        weight [(m/s^2)^-2], kp [1/s^2], kd [1/s]: as in :class:`WbcTask`.
    """

    side: str
    late_touchdown_descent_mps: float
    n_rows: ClassVar[int] = 6
    _index: int = field(init=False, repr=False)
    _read_ref: Callable[[Any], tuple] = field(init=False, repr=False)  # this side's reference fields

    def __post_init__(self) -> None:
        WbcTask.__post_init__(self)  # (no zero-argument super() in a slots dataclass)
        check_positive("SwingFootTask.late_touchdown_descent_mps", self.late_touchdown_descent_mps,
                       allow_zero=True)  # fmt: skip
        object.__setattr__(self, "_index", check_side("SwingFootTask.side", self.side))
        names = (f"{self.side}_foot_{k}" for k in ("pos_w", "vel_w", "acc_w", "yaw_rad", "yaw_rate_rps"))
        object.__setattr__(self, "_read_ref", operator.attrgetter(*names))

    def rows(self, terms: WbcTerms, ref: WbcReference, feet: FootContacts) -> PdRows:
        frame = terms.left_sole if self._index == 0 else terms.right_sole
        status = feet.status[self._index]
        if status.is_contact:
            return zero_rows(6, terms.mass_matrix.shape[0])
        pos, vel, acc, yaw, yaw_rate = self._read_ref(ref)
        placement = frame.placement_w
        # 6-vectors filled in place (fewer numpy calls than concatenating 3-vectors; the same numbers)
        error = np.empty(6)
        np.subtract(pos, placement.translation, out=error[:3])
        error[3:] = rotation_error_w(yaw_rotation(yaw), placement.rotation)
        rate_ref = np.zeros(6)
        rate_ref[:3] = vel
        rate_ref[5] = yaw_rate
        if status.descending:
            error[2] = 0.0
            rate_ref[2] = -self.late_touchdown_descent_mps
        feedforward = np.zeros(6)
        feedforward[:3] = acc
        rate_ref -= frame.velocity_lwa
        return PdRows(frame.jacobian_lwa, error, rate_ref, feedforward, frame.drift_classical_lwa)
