"""Bridge from the saddle-space planner (``reference.Plan``) to the MPC's own :class:`MpcReference`."""

from __future__ import annotations

from typing import Any

import numpy as np

from controller.mpc_config import MpcConfig
from controller.mpc_knots import knot_times
from controller.mpc_reference import MpcReference

__all__ = ["mpc_reference_from_plan"]


def mpc_reference_from_plan(plan: Any, t_s: float, config: MpcConfig, *, bos_params: Any = None,
                            ground_z_m: float = 0.0) -> MpcReference:
    """Sample ``plan`` (a ``reference.Plan``) at the MPC knots starting at ``t_s`` [s].

    CoM position/velocity (x, y), the ZMP reference, the CoM height above ``ground_z_m`` and its
    acceleration (omega^2 = (g + z_ddot) / z), the support polygon of each knot's contact phase and the
    eq. 9 BoS (reconstruction, ``plan.bos_halfplanes``) of its CoP pair. Times after the plan's end are
    clamped by the plan (standing).

    Args:
        plan: the planner's ``Plan``.
        t_s: time of the measured state [s].
        config: gives the knot times and the half-plane row counts.
        bos_params: ``reference.BosParams`` of the BoS (default: the plan's own).
        ground_z_m: ground height under the CoM [m].
    """
    t = knot_times(t_s, config)
    s, sup_a, sup_b, bos_a, bos_b = plan.sample_with_halfplanes(
        t, n_support_rows=config.n_support_rows, bos_params=bos_params, n_bos_rows=config.n_bos_rows
    )
    return MpcReference(
        t_s=t,
        com_pos_w=np.asarray(s.com_w)[:, :2],
        com_vel_w=np.asarray(s.com_vel_w)[:, :2],
        zmp_w=np.asarray(s.zmp_ref_w),
        com_z_m=np.asarray(s.com_w)[:, 2] - ground_z_m,
        com_z_ddot_mps2=np.asarray(s.com_acc_w)[:, 2],
        support_a=sup_a,
        support_b=sup_b,
        bos_a=bos_a,
        bos_b=bos_b,
    )
