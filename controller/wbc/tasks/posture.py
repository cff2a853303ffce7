"""The joint posture task toward a nominal posture, added in closed form by the assembly kernel by default."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from controller.wbc.tasks.base import FootContacts, PdRows, WbcTask, zeros
from reference.errors import InvalidParameterError

if TYPE_CHECKING:
    from controller.wbc.terms import WbcTerms
    from controller.wbc.types import WbcReference

__all__ = ["PostureTask"]


@dataclass(frozen=True, kw_only=True, eq=False, slots=True)
class PostureTask(WbcTask):
    """Actuated joints toward ``q_nominal``: one row per joint, ``J = [0 | I]``,

        v_dot_j = kp (q_nom - q_j) - kd v_j      [rad/s^2]

    Its cost ``w |v_dot_j - a_des|^2`` adds ``w I`` to the joints' block of P and ``-w a_des`` to q. With
    ``closed_form`` (default) the assembly kernel (controller.wbc.kernels.assemble_qp) adds exactly that
    from this task's ``weight``, ``kp``, ``kd`` and ``q_nominal`` instead of stacking na rows into
    ``T^T T``; with ``closed_form=False`` its :meth:`rows` are stacked like any other task's (the same QP up
    to rounding; a test checks it). At most one closed-form posture per QP.

    Attributes:
        q_nominal: (na,) nominal actuated-joint positions [rad] (the part of ``q`` after the free flyer).
        closed_form: use the kernel's closed form.
        weight [(rad/s^2)^-2], kp [1/s^2], kd [1/s]: as in :class:`WbcTask`.
    """

    q_nominal: np.ndarray
    closed_form: bool = True
    _jacobian: np.ndarray = field(init=False, repr=False)
    _drift: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        WbcTask.__post_init__(self)  # (no zero-argument super() in a slots dataclass)
        q_nom = np.array(self.q_nominal, dtype=float).reshape(-1)
        if q_nom.size == 0 or not np.isfinite(q_nom).all():
            raise InvalidParameterError(
                "PostureTask.q_nominal", self.q_nominal, "finite joint positions [rad]"
            )
        q_nom.setflags(write=False)
        na = q_nom.size
        jacobian = np.hstack((np.zeros((na, 6)), np.eye(na)))
        jacobian.setflags(write=False)
        object.__setattr__(self, "q_nominal", q_nom)
        object.__setattr__(self, "_jacobian", jacobian)
        object.__setattr__(self, "_drift", zeros(na))

    @property
    def n_rows(self) -> int:  # type: ignore[override]
        return int(self.q_nominal.size)

    def rows(self, terms: WbcTerms, ref: WbcReference, feet: FootContacts) -> PdRows:
        na = self.q_nominal.size
        q_joints, v_joints = terms.q[-na:], terms.v[-na:]
        return PdRows(self._jacobian, self.q_nominal - q_joints, -v_joints, None, self._drift)
