"""The centre-of-mass task: three rows tracking the reference CoM position, velocity and acceleration."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from controller.wbc.tasks.base import FootContacts, PdRows, WbcTask

if TYPE_CHECKING:
    from controller.wbc.terms import WbcTerms
    from controller.wbc.types import WbcReference

__all__ = ["ComTask"]


@dataclass(frozen=True, kw_only=True, eq=False, slots=True)
class ComTask(WbcTask):
    """CoM: ``Jcom v_dot = c_ddot_ref + kp (c_ref - c) + kd (c_dot_ref - c_dot) - Jcom_dot v`` [m/s^2], world
    frame, from ``ref.com_pos_w``, ``com_vel_w`` and ``com_acc_w``.

    Attributes: ``weight`` [(m/s^2)^-2], ``kp`` [1/s^2], ``kd`` [1/s] (:class:`WbcTask`).
    """

    n_rows: ClassVar[int] = 3

    def rows(self, terms: WbcTerms, ref: WbcReference, feet: FootContacts) -> PdRows:
        return PdRows(
            terms.com_jacobian_w,
            ref.com_pos_w - terms.com_w,
            ref.com_vel_w - terms.com_vel_w,
            ref.com_acc_w,
            terms.com_drift_w,
        )
