"""The previous solve's primal-dual solution moved to the new knots (for warm-started backends)."""

from __future__ import annotations

import numpy as np

from controller.mpc.backends.base import WarmStart
from controller.mpc.problem import MpcProblem

__all__ = ["shifted_warm_start"]


def shifted_warm_start(problem: MpcProblem, t_old_s: np.ndarray, z_old: np.ndarray, lam_a_old: np.ndarray,
                       t_new_s: np.ndarray) -> WarmStart:
    """Previous primal solution resampled at the new knot times (duals kept as they were).

    States (sparse form) are interpolated linearly in time; the ZMPs and the slacks of interval k are
    those of the old interval containing ``t_new_s[k]`` [s].
    """
    var, k = problem.var, problem.config.problem.horizon_knots
    z = z_old.copy()
    idx = np.clip(np.searchsorted(t_old_s, t_new_s[:k], side="right") - 1, 0, k - 1)
    if "X" in var:
        x_old = z_old[var["X"]].reshape(k + 1, 4)
        z[var["X"]] = np.stack([np.interp(t_new_s, t_old_s, x_old[:, j]) for j in range(4)], axis=1).ravel()
    z[var["U"]] = z_old[var["U"]].reshape(k, 2)[idx].ravel()
    for name in ("s_zmp", "s_mos"):
        if name in var:
            z[var[name]] = z_old[var[name]][idx]
    return WarmStart(z=z, lam_a=lam_a_old)
