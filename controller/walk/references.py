"""The controllers' references over the tick grid: the MPC's CoM flow and the plan's whole-body part."""

from __future__ import annotations

import numpy as np

from controller.mpc import MpcSolution
from controller.mpc.model import lip_coefficients
from controller.wbc import WbcReference
from reference import Plan, PlanSample

__all__ = ["WbcReferenceTable", "com_references", "time_to_next_liftoff"]


def com_references(sol: MpcSolution, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CoM position, velocity, acceleration (N, 2) at the times ``t_s`` [s] from the MPC's exact LIP flow.

    Row for row equal to :meth:`MpcSolution.com_reference_at`: ``lip_flow``'s formula with each time's
    knot k (constant ZMP p_k, omega_k, h = t - t_k), c = p + (c_k - p) cosh(omega h) + c_dot_k sinh(omega
    h) / omega, evaluated for all times at once.
    """
    t_s = np.asarray(t_s, dtype=float)
    k = np.clip(np.searchsorted(sol.t_s, t_s, side="right") - 1, 0, sol.zmp.shape[0] - 1)
    omega = sol.omega_rps[k][:, None]
    h = np.maximum(t_s - sol.t_s[k], 0.0)[:, None]
    ch, sh_w, w_sh, _ = lip_coefficients(omega, h)
    zmp = sol.zmp[k]
    d = sol.com_pos[k] - zmp
    v = sol.com_vel[k]
    pos = zmp + d * ch + v * sh_w
    return pos, d * w_sh + v * ch, omega**2 * (pos - zmp)


class WbcReferenceTable:
    """The plan's part of every tick's whole-body reference, packed once as :meth:`WbcReference.from_packed`
    takes it (world frame): CoM height [m] and vertical rates, feet, yaws, contacts, lift-off times.
    :meth:`replace_from` rewrites the remaining ticks after a re-plan (step adaptation)."""

    def __init__(self, S: PlanSample, com_plan_z_w: np.ndarray, left_pos_w: np.ndarray,
                 right_pos_w: np.ndarray, left_liftoff_in_s: np.ndarray,
                 right_liftoff_in_s: np.ndarray) -> None:
        packed = _pack(S, slice(None), com_plan_z_w, left_pos_w, right_pos_w, left_liftoff_in_s,
                       right_liftoff_in_s)
        self.vectors_w, self.scalars, self.contacts = packed

    def replace_from(self, k0: int, S: PlanSample, com_plan_z_w: np.ndarray, left_pos_w: np.ndarray,
                     right_pos_w: np.ndarray, left_liftoff_in_s: np.ndarray,
                     right_liftoff_in_s: np.ndarray) -> None:
        """Rows k0.. from a re-planned walk's sample ``S`` of every tick (the other arguments as the
        constructor's, for ticks k0..N-1); the horizontal CoM columns are the MPC's and are rewritten by
        :meth:`references`."""
        vectors, scalars, contacts = _pack(S, slice(k0, None), com_plan_z_w, left_pos_w, right_pos_w,
                                           left_liftoff_in_s, right_liftoff_in_s)
        self.vectors_w[k0:, :, :] = vectors
        self.vectors_w[k0:, :3, :2] = 0.0
        self.scalars[k0:] = scalars
        self.contacts[k0:] = contacts

    def references(self, sol: MpcSolution, t_grid: np.ndarray, block: slice, wbc_every: int,
                   log_com_ref_w: np.ndarray) -> dict[int, WbcReference]:
        """The references of the ticks in ``block`` on the WBC period, keyed by tick: the horizontal CoM
        from the exact LIP flow of ``sol`` (also written, with the plan's height, to ``log_com_ref_w``
        [m] for every tick of the block), the rest from the plan."""
        v = self.vectors_w
        v[block, 0, :2], v[block, 1, :2], v[block, 2, :2] = com_references(sol, t_grid[block])
        log_com_ref_w[block] = v[block, 0]
        ticks = np.arange(block.start, block.stop)
        sel = ticks[ticks % wbc_every == 0]
        refs = WbcReference.from_packed(v[sel], self.scalars[sel], self.contacts[sel])
        return dict(zip(sel.tolist(), refs, strict=True))


def _pack(S: PlanSample, rows: slice, com_plan_z_w: np.ndarray, left_pos_w: np.ndarray,
          right_pos_w: np.ndarray, left_liftoff_in_s: np.ndarray, right_liftoff_in_s: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vectors (N, 9, 3), scalars (N, 6), contacts (N, 2)) in :meth:`WbcReference.from_packed`'s layout,
    from the ``rows`` of ``S`` and the other arrays (already those rows)."""
    n = com_plan_z_w.shape[0]
    columns = {"com_pos_w": np.c_[np.zeros((n, 2)), com_plan_z_w],
               "com_vel_w": np.c_[np.zeros((n, 2)), S.com_vel_w[rows, 2]],
               "com_acc_w": np.c_[np.zeros((n, 2)), S.com_acc_w[rows, 2]],
               "left_foot_pos_w": left_pos_w, "right_foot_pos_w": right_pos_w,
               "left_liftoff_in_s": left_liftoff_in_s, "right_liftoff_in_s": right_liftoff_in_s}

    def column(name: str) -> np.ndarray:
        return columns[name] if name in columns else getattr(S, name)[rows]

    vectors = np.stack([column(name) for name in WbcReference.PACKED_VECTORS], axis=1)
    scalars = np.stack([column(name) for name in WbcReference.PACKED_SCALARS], axis=1)
    contacts = np.stack([np.asarray(S.left_in_contact[rows], dtype=bool),
                         np.asarray(S.right_in_contact[rows], dtype=bool)], axis=1)
    return vectors, scalars, contacts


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
