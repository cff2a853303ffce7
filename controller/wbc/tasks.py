"""Acceleration-level tasks of the whole-body QP as PD laws on stacked rows.

Every task (and the stance-foot equality) is the same law on its rows:

    J v_dot = a_des - Jdot v,   a_des = a_ff + kp * e + kd * e_dot,

so a task only returns its pieces (:class:`PdRows`: J, e, e_dot, a_ff, Jdot v) and :class:`TaskStack`
evaluates all rows at once (a handful of vectorised numpy calls instead of a dozen per task). The cost
then sums ``w |J v_dot - b|^2`` with ``b = a_des - Jdot v``; see controller.wbc.problem. All vectors are
in the world frame unless named otherwise.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from controller.wbc.terms import FrameTerms, WbcTerms

__all__ = [
    "PdRows",
    "TaskStack",
    "angular_momentum_task",
    "com_task",
    "contact_task",
    "foot_task",
    "orientation_task",
    "yaw_rotation",
    "zero_rows",
]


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


def zero_rows(k: int, nv: int) -> PdRows:
    """k inactive rows (zero Jacobian and target)."""
    z = np.zeros(k)
    return PdRows(np.zeros((k, nv)), z, z, None, z)


def yaw_rotation(yaw_rad: float) -> np.ndarray:
    """Rotation about world z by ``yaw_rad`` [rad] (roll = pitch = 0)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array(((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))


def _rotation_error_w(rotation_ref: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """World-frame rotation vector taking ``rotation`` to ``rotation_ref``: ``log3(R_ref R^T)`` [rad]."""
    return pin.log3(rotation_ref @ rotation.T)


def com_task(terms: WbcTerms, pos_w: np.ndarray, vel_w: np.ndarray, acc_w: np.ndarray) -> PdRows:
    """CoM: ``Jcom v_dot = acc_ref + kp (c_ref - c) + kd (cdot_ref - cdot) - Jcom_dot v`` [m/s^2]."""
    return PdRows(
        terms.com_jacobian_w, pos_w - terms.com_w, vel_w - terms.com_vel_w, acc_w, terms.com_drift_w
    )


def orientation_task(frame: FrameTerms, rotation_ref_w: np.ndarray) -> PdRows:
    """Orientation toward ``R_ref`` (world): ``J_ang v_dot = kp log3(R_ref R^T) - kd omega - Jdot_ang v``."""
    return PdRows(
        frame.jacobian_lwa[3:],
        _rotation_error_w(rotation_ref_w, frame.placement_w.rotation),
        -frame.velocity_lwa[3:],
        None,
        frame.drift_classical_lwa[3:],
    )


def foot_task(
    frame: FrameTerms,
    pos_w: np.ndarray,
    vel_w: np.ndarray,
    acc_w: np.ndarray,
    yaw_rad: float,
    yaw_rate_rps: float,
    *,
    descend_mps: float | None = None,
) -> PdRows:
    """Swing-foot SE3 task on the sole frame, world-aligned axes (classical acceleration).

    Linear: ``a = acc_ref + kp (p_ref - p) + kd (v_ref - v)``; angular: toward ``Rz(yaw)`` with the yaw rate
    as velocity reference. With ``descend_mps`` (late touchdown) the vertical row only tracks a downward
    speed [m/s] (no position error).
    """
    error = np.concatenate(
        (
            pos_w - frame.placement_w.translation,
            _rotation_error_w(yaw_rotation(yaw_rad), frame.placement_w.rotation),
        )
    )
    rate_ref = np.array((vel_w[0], vel_w[1], vel_w[2], 0.0, 0.0, yaw_rate_rps))
    if descend_mps is not None:
        error[2] = 0.0
        rate_ref[2] = -descend_mps
    feedforward = np.concatenate((acc_w, np.zeros(3)))
    return PdRows(
        frame.jacobian_lwa, error, rate_ref - frame.velocity_lwa, feedforward, frame.drift_classical_lwa
    )


def contact_task(frame: FrameTerms, anchor_w: pin.SE3) -> PdRows:
    """Stance foot (an equality): ``J_local v_dot = -kp log6(anchor^-1 oMf) - kd v_local - Jdot_local v``.

    Spatial acceleration in the sole frame; the small Baumgarte term only removes drift from the anchor
    pose stored at touchdown.
    """
    return PdRows(
        frame.jacobian_local,
        -pin.log6(anchor_w.actInv(frame.placement_w)).vector,
        -frame.velocity_local,
        None,
        frame.drift_local,
    )


def angular_momentum_task(terms: WbcTerms) -> PdRows:
    """Centroidal angular momentum damping: ``Ag_ang v_dot = -kd L - dAg_ang v`` [N m] (kp unused)."""
    l_ang = terms.angular_momentum_w
    return PdRows(terms.angular_momentum_jacobian, l_ang * 0.0, -l_ang, None, terms.angular_momentum_drift)


class TaskStack:
    """Rows of several :class:`PdRows` blocks evaluated together: ``b = a_ff + kp e + kd e_dot - Jdot v``.

    Args:
        sizes: rows of each block, in stacking order.
        kp, kd: gain of each block [1/s^2], [1/s].
        nv: number of velocity variables.
    """

    def __init__(self, sizes: tuple[int, ...], kp: tuple[float, ...], kd: tuple[float, ...], nv: int) -> None:
        self.sizes = sizes
        self.n_rows = int(sum(sizes))
        # b = [kp, kd, -1, 1] . [e, e_dot, Jdot v, a_ff], row by row
        self._gains = np.stack(
            (
                np.repeat(np.asarray(kp, dtype=float), sizes),
                np.repeat(np.asarray(kd, dtype=float), sizes),
                np.full(self.n_rows, -1.0),
                np.ones(self.n_rows),
            )
        )
        self._zeros = {k: np.zeros(k) for k in set(sizes)}  # a_ff of the blocks without one
        self.jacobian = np.zeros((self.n_rows, nv))
        self.target = np.zeros(self.n_rows)
        self._parts = np.zeros((4, self.n_rows))

    def evaluate(self, blocks: list[PdRows]) -> None:
        """Fill :attr:`jacobian` (n_rows, nv) and :attr:`target` (n_rows,) from one block per size."""
        np.concatenate([blk.jacobian for blk in blocks], out=self.jacobian)
        zeros = self._zeros
        feedforward = [
            zeros[k] if blk.feedforward is None else blk.feedforward
            for blk, k in zip(blocks, self.sizes, strict=True)
        ]
        parts = self._parts
        np.concatenate(
            [blk.error for blk in blocks]
            + [blk.error_rate for blk in blocks]
            + [blk.drift for blk in blocks]
            + feedforward,
            out=parts.reshape(-1),
        )
        parts *= self._gains
        parts.sum(axis=0, out=self.target)
