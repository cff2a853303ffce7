"""The common base of the whole-body QP's tasks: the PD law on k rows and what a task declares.

Every task (and each sole's stance equality) is the same law on its rows,

    J v_dot = a_des - Jdot v,   a_des = a_ff + kp e + kd e_dot,

so a task only returns its pieces (:class:`PdRows`: J, e, e_dot, a_ff, Jdot v) and the stack
(controller.wbc.tasks.stack) evaluates every row at once. A cost task adds ``w |J v_dot - b|^2`` with
``b = a_des - Jdot v`` to the QP's cost; a contact task's rows are the equality ``J v_dot = b`` of one sole
(controller.wbc.problem). All vectors are in the world frame unless named otherwise.
"""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, NamedTuple

import numpy as np
import pinocchio as pin

from reference.errors import InvalidParameterError
from reference.validation import check_positive

if TYPE_CHECKING:
    from controller.wbc.contact import ContactStatus
    from controller.wbc.terms import WbcTerms
    from controller.wbc.types import WbcReference

__all__ = [
    "SIDES",
    "FootContacts",
    "PdRows",
    "WbcTask",
    "check_side",
    "rotation_error_w",
    "yaw_rotation",
    "zero_rows",
    "zeros",
]

#: The two soles, in the order of every per-sole tuple (index 0 left, 1 right).
SIDES = ("left", "right")


class PdRows(NamedTuple):
    """Pieces of ``J v_dot = a_ff + kp e + kd e_dot - Jdot v`` for k rows (immutable; a NamedTuple because
    several are built every control tick and a frozen dataclass costs ~1 us more each).

    Attributes:
        jacobian: (k, nv). error: e (k,). error_rate: e_dot (k,). feedforward: a_ff (k,) or None (zero).
        drift: ``Jdot v`` (k,).
    """

    jacobian: np.ndarray
    error: np.ndarray
    error_rate: np.ndarray
    feedforward: np.ndarray | None
    drift: np.ndarray

    def target(self, kp: float, kd: float) -> np.ndarray:
        """``b = a_ff + kp e + kd e_dot - Jdot v`` for this block alone (reference form of the stack)."""
        ff = 0.0 if self.feedforward is None else self.feedforward
        return ff + kp * self.error + kd * self.error_rate - self.drift


class FootContacts(NamedTuple):
    """The two soles' contact state at one tick, indexed like :data:`SIDES` (0 left, 1 right).

    Attributes:
        status: each sole's ``controller.wbc.contact.ContactStatus`` (phase, load, contact flag).
        anchor_w: each stance sole's pose stored at touchdown (``pin.SE3``, world), None in swing.
    """

    status: tuple[ContactStatus, ContactStatus]
    anchor_w: tuple[pin.SE3 | None, pin.SE3 | None]


@functools.lru_cache(maxsize=16)
def zeros(*shape: int) -> np.ndarray:
    """A read-only zero array of ``shape``, shared (cached by shape)."""
    z = np.zeros(shape)
    z.setflags(write=False)
    return z


@functools.lru_cache(maxsize=16)
def zero_rows(k: int, nv: int) -> PdRows:
    """k inactive rows (zero Jacobian and target); read-only and shared."""
    z = zeros(k)
    return PdRows(zeros(k, nv), z, z, None, z)


@functools.lru_cache(maxsize=8)
def yaw_rotation(yaw_rad: float) -> np.ndarray:
    """Rotation about world z by ``yaw_rad`` [rad] (roll = pitch = 0); read-only, cached (the torso and the
    base orientation tasks ask for the same one every tick)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    rot = np.array(((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))
    rot.setflags(write=False)
    return rot


def rotation_error_w(rotation_ref: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """World-frame rotation vector taking ``rotation`` to ``rotation_ref``: ``log3(R_ref R^T)`` [rad].

    (``ndarray.dot``: the same BLAS product as ``@``, a quarter of its call overhead on 3x3 matrices.)"""
    return pin.log3(rotation_ref.dot(rotation.T))


def check_side(name: str, side: str) -> int:
    """Index of ``side`` in :data:`SIDES`; raises naming ``name`` otherwise."""
    if side not in SIDES:
        raise InvalidParameterError(name, side, "'left' or 'right'")
    return SIDES.index(side)


@dataclass(frozen=True, kw_only=True, eq=False, slots=True)
class WbcTask(ABC):
    """One task of the whole-body QP: k rows of the PD law of this module, with its weight and gains.

    A subclass declares its size (:attr:`n_rows`), the extra Pinocchio frames it reads (:attr:`frames`, by
    name: ``controller.wbc.Wbc`` resolves them and hands their world-aligned terms over in
    ``terms.frames[name]``) and whether its rows are a sole's stance equality (:attr:`contact_side`) rather
    than cost rows, and implements :meth:`rows`. :class:`controller.wbc.Wbc` stacks the tasks it is given
    and computes every offset from the list, so adding a task is one class and one list entry.

    Attributes:
        weight: cost weight ``w`` of ``w |J v_dot - b|^2``, in the inverse square of the rows' unit (unused
            by contact tasks, whose rows are constraints).
        kp: position gain [1/s^2]. kd: velocity gain [1/s].
    """

    weight: float
    kp: float
    kd: float

    #: Rows the task adds (k).
    n_rows: ClassVar[int] = 0
    #: Pinocchio frames (names) whose world-aligned terms :meth:`rows` reads from ``terms.frames``.
    frames: ClassVar[tuple[str, ...]] = ()
    #: None for a cost task; ``"left"`` / ``"right"`` for the stance equality rows of that sole.
    contact_side: ClassVar[str | None] = None

    def __post_init__(self) -> None:
        label = type(self).__name__
        for name in ("weight", "kp", "kd"):
            check_positive(f"{label}.{name}", getattr(self, name), allow_zero=True)

    @abstractmethod
    def rows(self, terms: WbcTerms, ref: WbcReference, feet: FootContacts) -> PdRows:
        """This tick's :class:`PdRows` (``n_rows`` rows) from Pinocchio's terms, the reference and the
        feet's contact state."""

