"""The stance equality of one sole: its acceleration held at zero, with a Baumgarte term to the anchor."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import pinocchio as pin

from controller.wbc.tasks.base import FootContacts, PdRows, WbcTask, check_side, zeros

if TYPE_CHECKING:
    from controller.wbc.terms import WbcTerms
    from controller.wbc.types import WbcReference

__all__ = ["ContactTask"]

@dataclass(frozen=True, kw_only=True, eq=False, slots=True)
class ContactTask(WbcTask):
    """Stance sole (rows of the QP's equality constraints, not of its cost), in the sole frame:

        J_local v_dot = -kp log6(anchor^-1 oMf) - kd v_local - Jdot_local v     [m/s^2, rad/s^2]

    The small Baumgarte term only removes drift from the anchor pose stored at touchdown
    (``feet.anchor_w``). While the sole swings the rows keep its Jacobian (the QP's sparsity pattern never
    changes) with a zero target, and the QP relaxes them to ``(-inf, inf)``. The whole-body QP needs
    exactly one per sole: the sole's wrench, cone and normal-force rows belong to it.

    Attributes:
        side: ``"left"`` or ``"right"``.
        kp [1/s^2], kd [1/s]: Baumgarte gains. weight: unused (equality rows), 0 by default.
    """

    side: str
    weight: float = 0.0
    n_rows: ClassVar[int] = 6
    _index: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        WbcTask.__post_init__(self)  # (no zero-argument super() in a slots dataclass)
        object.__setattr__(self, "_index", check_side("ContactTask.side", self.side))

    @property
    def contact_side(self) -> str:  # type: ignore[override]
        return self.side

    def rows(self, terms: WbcTerms, ref: WbcReference, feet: FootContacts) -> PdRows:
        frame = terms.left_sole if self._index == 0 else terms.right_sole
        anchor_w = feet.anchor_w[self._index]
        if not feet.status[self._index].is_contact or anchor_w is None:
            zero6 = zeros(6)
            return PdRows(frame.jacobian_local, zero6, zero6, None, zero6)
        return PdRows(
            frame.jacobian_local,
            -pin.log6(anchor_w.actInv(frame.placement_w)).vector,
            -frame.velocity_local,
            None,
            frame.drift_local,
        )
