"""The controllers' references on the tick grid: the plan sampled once per plan (:class:`PlanTrack`, world
frame) and the MPC's CoM flow merged into it for the whole-body QP (:meth:`PlanTrack.wbc_references`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from controller.mpc import MpcSolution
from controller.mpc.model import lip_flow
from controller.walk.adaptation import with_swings
from controller.walk.frames import PlanToWorld
from controller.walk.log import WalkLog
from controller.wbc import WbcReference
from reference import Plan, RetargetedSwing

__all__ = ["PlanTrack", "com_references", "time_to_next_liftoff"]


def com_references(sol: MpcSolution, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CoM position, velocity, acceleration (N, 2) at the times ``t_s`` [s] from the MPC's exact LIP flow.

    Row for row equal to :meth:`MpcSolution.com_reference_at`: :func:`lip_flow` with each time's knot k
    (constant ZMP p_k, omega_k, h = t - t_k), evaluated for all times at once.
    """
    t_s = np.asarray(t_s, dtype=float)
    k = np.searchsorted(sol.t_s, t_s, side="right") - 1
    np.minimum(np.maximum(k, 0, out=k), sol.zmp.shape[0] - 1, out=k)  # np.clip without its Python wrapper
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
    """``plan`` on the ticks ``tick0 .. tick0 + n - 1`` of period ``dt_s``, with the ``swings`` retargeted in
    it (side, :class:`reference.RetargetedSwing`) over their windows, sampled (vectorised) a block of at
    least :attr:`BLOCK_TICKS` ticks at a time as the walk reaches them, not all at once: a re-plan replaces
    the track long before its end (38 re-plans in the 10-step Talos walk with step adaptation each sampled
    the whole rest of the walk). Every sample is elementwise in time, so a tick's numbers are the same
    whichever block it is sampled in.

    Attributes:
        plan: the plan. frame: its transform to the world. tick0: first tick. t_s: (n,) tick times [s].

    The plan's part of every tick's whole-body reference is packed here, as :meth:`WbcReference.from_packed`
    takes it: CoM height and its vertical rates, feet, yaws, contacts, lift-off times;
    :meth:`wbc_references` adds the MPC's horizontal CoM. With ``log``, each block's plan references (world
    frame) are written into its rows (the :class:`controller.walk.log.WalkLog` fields ``t_s``,
    ``com_plan_w``, ``zmp_plan_w``, the feet, planned contacts, CoP pair, ``omega0_plan_rps``).
    """

    #: Ticks sampled at least per block [-] (0.25 s at 1 kHz: one plan call per 25 MPC periods).
    BLOCK_TICKS = 250

    def __init__(self, plan: Plan, frame: PlanToWorld, tick0: int, n: int, dt_s: float,
                 swings: Sequence[tuple[str, RetargetedSwing]] = (), log: WalkLog | None = None) -> None:
        self.plan = plan
        self.frame = frame
        self.tick0 = int(tick0)
        self.t_s = np.arange(self.tick0, self.tick0 + n) * dt_s
        self._swings = tuple(swings)
        self._log = log
        self._vectors_w = np.empty((n, len(WbcReference.PACKED_VECTORS), 3))
        self._scalars = np.empty((n, len(WbcReference.PACKED_SCALARS)))
        self._contacts = np.empty((n, 2), dtype=bool)
        self._sampled = 0  # rows [0, _sampled) are sampled

    @property
    def tick_end(self) -> int:
        """One past the last tick sampled."""
        return self.tick0 + self.t_s.shape[0]

    def sample_to(self, tick: int) -> None:
        """Sample the ticks before ``tick`` not sampled yet, at least :attr:`BLOCK_TICKS` of them (or to the
        end), with their log rows (:meth:`wbc_references` does, for the ticks it is asked for)."""
        lo = self._sampled
        if tick - self.tick0 <= lo:
            return
        hi = min(max(tick - self.tick0, lo + self.BLOCK_TICKS), self.t_s.shape[0])
        t = self.t_s[lo:hi]
        S = with_swings(self.plan.sample(t), self._swings)
        frame, n = self.frame, hi - lo
        com_w = frame.point_to_world(S.com_w)
        left_sole_w = frame.sole_frame_to_world(S.left_foot_pos_w)
        right_sole_w = frame.sole_frame_to_world(S.right_foot_pos_w)
        columns = {"com_pos_w": np.c_[np.zeros((n, 2)), com_w[:, 2]],
                   "com_vel_w": np.c_[np.zeros((n, 2)), S.com_vel_w[:, 2]],
                   "com_acc_w": np.c_[np.zeros((n, 2)), S.com_acc_w[:, 2]],
                   "left_foot_pos_w": left_sole_w, "right_foot_pos_w": right_sole_w,
                   "left_liftoff_in_s": time_to_next_liftoff(self.plan, "left", t),
                   "right_liftoff_in_s": time_to_next_liftoff(self.plan, "right", t)}
        for i, name in enumerate(WbcReference.PACKED_VECTORS):
            self._vectors_w[lo:hi, i] = columns[name] if name in columns else getattr(S, name)
        for i, name in enumerate(WbcReference.PACKED_SCALARS):
            self._scalars[lo:hi, i] = columns[name] if name in columns else getattr(S, name)
        self._contacts[lo:hi, 0] = S.left_in_contact
        self._contacts[lo:hi, 1] = S.right_in_contact
        if self._log is not None:
            L, rows = self._log.arrays, slice(self.tick0 + lo, self.tick0 + hi)
            L["t_s"][rows] = t
            L["com_plan_w"][rows] = com_w
            L["zmp_plan_w"][rows] = S.zmp_ref_w
            L["left_foot_plan_w"][rows] = left_sole_w
            L["right_foot_plan_w"][rows] = right_sole_w
            L["contact_planned"][rows, 0] = S.left_in_contact
            L["contact_planned"][rows, 1] = S.right_in_contact
            L["cop_left_plan_w"][rows] = S.cop_left_w
            L["cop_right_plan_w"][rows] = S.cop_right_w
            L["cop_yaw_plan_rad"][rows] = S.cop_yaw_rad
            L["omega0_plan_rps"][rows] = S.omega0_rps
        self._sampled = hi

    def wbc_references(self, sol: MpcSolution, ticks: range, wbc_every: int
                       ) -> tuple[dict[int, WbcReference], np.ndarray]:
        """The whole-body references of the ``ticks`` (a range inside this track) on the WBC period, keyed by
        tick, and the CoM reference (len(ticks), 3) of every one of them, world [m]: horizontal from the
        exact LIP flow of ``sol``, height from the plan (sampled to the ticks' end, with their log rows)."""
        block = slice(ticks.start - self.tick0, ticks.stop - self.tick0)
        self.sample_to(ticks.stop)
        v = self._vectors_w
        v[block, 0, :2], v[block, 1, :2], v[block, 2, :2] = com_references(sol, self.t_s[block])
        every = np.arange(ticks.start, ticks.stop)
        sel = every[every % wbc_every == 0]
        rows = sel - self.tick0
        refs = WbcReference.from_packed(v[rows], self._scalars[rows], self._contacts[rows])
        return dict(zip(sel.tolist(), refs, strict=True)), v[block, 0].copy()
