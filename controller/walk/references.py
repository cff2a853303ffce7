"""The controllers' references on the tick grid: the plan sampled once per plan (:class:`PlanTrack`, world
frame) and the MPC's CoM flow merged into it for the whole-body QP (:meth:`PlanTrack.wbc_references`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from controller.mpc import MpcSolution
from controller.mpc.model import lip_flow
from controller.walk.adaptation import with_swings
from controller.walk.frames import PlanToWorld
from controller.wbc import WbcReference
from reference import Plan, PlanSample, RetargetedSwing

__all__ = ["PlanTrack", "com_references", "time_to_next_liftoff"]


def com_references(sol: MpcSolution, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CoM position, velocity, acceleration (N, 2) at the times ``t_s`` [s] from the MPC's exact LIP flow.

    Row for row equal to :meth:`MpcSolution.com_reference_at`: :func:`lip_flow` with each time's knot k
    (constant ZMP p_k, omega_k, h = t - t_k), evaluated for all times at once.
    """
    t_s = np.asarray(t_s, dtype=float)
    k = np.clip(np.searchsorted(sol.t_s, t_s, side="right") - 1, 0, sol.zmp.shape[0] - 1)
    h = np.maximum(t_s - sol.t_s[k], 0.0)
    return lip_flow(sol.com_pos[k], sol.com_vel[k], sol.zmp[k], sol.omega_rps[k], h)


def time_to_next_liftoff(the_plan: Plan, side: str, t_s: np.ndarray) -> np.ndarray:
    """Time [s] from each ``t_s`` to the next planned lift-off of ``side`` (inf when none is left)."""
    liftoffs = np.sort([fs.t_liftoff_s for fs in the_plan.footsteps if fs.side == side])
    if liftoffs.size == 0:
        return np.full(t_s.shape, np.inf)
    idx = np.searchsorted(liftoffs, t_s, side="left")
    out = np.full(t_s.shape, np.inf)
    has = idx < liftoffs.size
    out[has] = liftoffs[idx[has]] - t_s[has]
    return out


class PlanTrack:
    """``plan`` sampled (vectorised, once) at the ticks ``tick0 .. tick0 + n - 1`` of period ``dt_s``, with
    the ``swings`` retargeted in it (side, :class:`reference.RetargetedSwing`) over their windows.

    Attributes:
        plan: the plan. frame: its transform to the world. tick0: first tick. t_s: (n,) tick times [s].
        sample: the :class:`PlanSample` at ``t_s`` (plan frame, as the planner gives it).
        com_w: (n, 3) planned CoM, world [m]. left_sole_w, right_sole_w: (n, 3) planned sole frames'
            origins, world [m] (what the whole-body QP tracks).

    The plan's part of every tick's whole-body reference is packed once here, as
    :meth:`WbcReference.from_packed` takes it: CoM height and its vertical rates, feet, yaws, contacts,
    lift-off times. :meth:`wbc_references` adds the MPC's horizontal CoM.
    """

    def __init__(self, plan: Plan, frame: PlanToWorld, tick0: int, n: int, dt_s: float,
                 swings: Sequence[tuple[str, RetargetedSwing]] = ()) -> None:
        self.plan = plan
        self.frame = frame
        self.tick0 = int(tick0)
        self.t_s = np.arange(self.tick0, self.tick0 + n) * dt_s
        S = with_swings(plan.sample(self.t_s), swings)
        self.sample: PlanSample = S
        self.com_w = frame.point_to_world(S.com_w)
        self.left_sole_w = frame.sole_frame_to_world(S.left_foot_pos_w)
        self.right_sole_w = frame.sole_frame_to_world(S.right_foot_pos_w)
        columns = {"com_pos_w": np.c_[np.zeros((n, 2)), self.com_w[:, 2]],
                   "com_vel_w": np.c_[np.zeros((n, 2)), S.com_vel_w[:, 2]],
                   "com_acc_w": np.c_[np.zeros((n, 2)), S.com_acc_w[:, 2]],
                   "left_foot_pos_w": self.left_sole_w, "right_foot_pos_w": self.right_sole_w,
                   "left_liftoff_in_s": time_to_next_liftoff(plan, "left", self.t_s),
                   "right_liftoff_in_s": time_to_next_liftoff(plan, "right", self.t_s)}

        def column(name: str) -> np.ndarray:
            return columns[name] if name in columns else getattr(S, name)

        self._vectors_w = np.stack([column(name) for name in WbcReference.PACKED_VECTORS], axis=1)
        self._scalars = np.stack([column(name) for name in WbcReference.PACKED_SCALARS], axis=1)
        self._contacts = np.stack([np.asarray(S.left_in_contact, dtype=bool),
                                   np.asarray(S.right_in_contact, dtype=bool)], axis=1)

    @property
    def tick_end(self) -> int:
        """One past the last tick sampled."""
        return self.tick0 + self.t_s.shape[0]

    def wbc_references(self, sol: MpcSolution, ticks: range, wbc_every: int
                       ) -> tuple[dict[int, WbcReference], np.ndarray]:
        """The whole-body references of the ``ticks`` (a range inside this track) on the WBC period, keyed by
        tick, and the CoM reference (len(ticks), 3) of every one of them, world [m]: horizontal from the
        exact LIP flow of ``sol``, height from the plan."""
        block = slice(ticks.start - self.tick0, ticks.stop - self.tick0)
        v = self._vectors_w
        v[block, 0, :2], v[block, 1, :2], v[block, 2, :2] = com_references(sol, self.t_s[block])
        every = np.arange(ticks.start, ticks.stop)
        sel = every[every % wbc_every == 0]
        rows = sel - self.tick0
        refs = WbcReference.from_packed(v[rows], self._scalars[rows], self._contacts[rows])
        return dict(zip(sel.tolist(), refs, strict=True)), v[block, 0].copy()
