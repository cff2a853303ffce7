"""Centroidal angular-momentum damping."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from controller.wbc.tasks.base import FootContacts, PdRows, WbcTask

if TYPE_CHECKING:
    from controller.wbc.terms import WbcTerms
    from controller.wbc.types import WbcReference

__all__ = ["AngularMomentumTask"]


@dataclass(frozen=True, kw_only=True, eq=False, slots=True)
class AngularMomentumTask(WbcTask):
    """Angular momentum about the CoM damped to zero: ``Ag_ang v_dot = -kd L - dAg_ang v`` [N m].

    Attributes: ``weight`` [(N m)^-2], ``kd`` [1/s]; ``kp`` is unused (there is no angular "position"),
    0 by default.
    """

    kp: float = 0.0
    n_rows: ClassVar[int] = 3

    def rows(self, terms: WbcTerms, ref: WbcReference, feet: FootContacts) -> PdRows:
        l_ang = terms.angular_momentum_w
        return PdRows(
            terms.angular_momentum_jacobian, l_ang * 0.0, -l_ang, None, terms.angular_momentum_drift
        )
