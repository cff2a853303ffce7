"""The MPC's report on a planned ZMP sequence: margins, violations, status, as an :class:`MpcSolution`.

Given the exact LIP rollout of the ZMPs from the measured state (CoM c_k, XCoM xi_k = c_k + c_dot_k /
omega_k at the knots), with unit-normal half-planes ``a p <= b`` so that ``b - a p`` is a signed distance:

- MoS_k = min_i (b_i - a_i xi_k) against the unshrunk BoS of knot k (positive inside);
- the XCoM path over interval k is the segment xi_k -> xi_{k+1} (the LIP with a constant ZMP), so its
  margin to the BoS of knot k is min(MoS_k, margin of xi_{k+1} to that BoS);
- the ZMP margin of interval k to its support polygon; the terminal XCoM to the last support polygon.

A constraint is violated when it misses by more than ``violation_tol_m`` (the shrunk BoS for the MoS).
With step adaptation the polygons and the MoS are the adapted ones (:class:`AdaptedSteps`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from controller.mpc.backends.base import BackendResult
from controller.mpc.config import MpcConfig
from controller.mpc.reference import MpcReference
from controller.mpc.solution import MpcSolution
from reference.bos import xcom

__all__ = ["AdaptedSteps", "diagnose", "halfplane_margin"]


@dataclass(frozen=True)
class AdaptedSteps:
    """What step adaptation changes in the report (``controller.mpc.step_numbers``).

    Attributes:
        support_a, support_b: the support polygons with the footsteps adapted (K+1, n_s, 2), (K+1, n_s).
        xcom_w: the XCoM of the rollout (K+1, 2) [m] (computed for the margins).
        mos_m: exact MoS of the XCoM at each knot against the adapted eq. 9 BoS (K+1,) [m]; mos_end_m:
            of xi_{k+1} against knot k's (K,) [m].
        footsteps_xy_w, footstep_indices, bos_linearisation_error_m, mos_infeasible_tests,
            mos_least_violation_m: as in :class:`MpcSolution`.
    """

    support_a: np.ndarray
    support_b: np.ndarray
    xcom_w: np.ndarray
    mos_m: np.ndarray
    mos_end_m: np.ndarray
    footsteps_xy_w: np.ndarray
    footstep_indices: tuple[int, ...]
    bos_linearisation_error_m: float
    mos_infeasible_tests: int = 0
    mos_least_violation_m: float = 0.0


def halfplane_margin(a: np.ndarray, b: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """min_i (b_i - a_i . p) per point: (N, R, 2), (N, R), (N, 2) -> (N,) [m] (unit normals)."""
    return (b - np.einsum("nrj,nj->nr", a, pts)).min(axis=1)


def diagnose(config: MpcConfig, ref: MpcReference, omega: np.ndarray, com_pos_w: np.ndarray,
             com_vel_w: np.ndarray, zmp_w: np.ndarray, slacks: dict[str, np.ndarray], margin_m: float,
             res: BackendResult, t_start_s: float, adapted: AdaptedSteps | None = None) -> MpcSolution:
    """The :class:`MpcSolution` of the ZMPs ``zmp_w`` (K, 2) [m] and their exact LIP rollout (K+1, 2)
    [m], [m/s] at the LIP frequencies ``omega`` (K+1,) [rad/s]: margins against ``ref``'s polygons, the BoS
    shrunk by ``margin_m`` [m] for the MoS violation; ``slacks`` by QP block name ("s_zmp", "s_mos",
    "s_term"); ``res``: the backend's result (not ``ok``: the ZMPs are the fallback's); ``t_start_s``: the
    ``perf_counter`` time the solve started [s] (``solve_time_us`` runs to the end of this call);
    ``adapted``: the adapted polygons, BoS margins and footsteps (step adaptation), else the reference's."""
    pc, k = config.problem, config.problem.horizon_knots
    if adapted is None:
        xi = xcom(com_pos_w, com_vel_w, omega, validate=False)  # omega > 0 checked, the rollout is exact
        mos = halfplane_margin(ref.bos_a, ref.bos_b, xi)
        mos_end = halfplane_margin(ref.bos_a[:k], ref.bos_b[:k], xi[1:])
        sup_a, sup_b = ref.support_a, ref.support_b
    else:
        xi, mos, mos_end = adapted.xcom_w, adapted.mos_m, adapted.mos_end_m
        sup_a, sup_b = adapted.support_a, adapted.support_b
    zmp_margin = halfplane_margin(sup_a[:k], sup_b[:k], zmp_w)
    s_zmp = slacks["s_zmp"] if "s_zmp" in slacks else np.zeros(k)
    s_mos = slacks["s_mos"] if "s_mos" in slacks else np.zeros(k)
    s_term = slacks["s_term"] if "s_term" in slacks else np.zeros(1)
    viol: dict[str, float] = {}
    if pc.has_zmp:  # the ZMP itself is inside after the projection; report what the optimiser wanted
        viol["zmp"] = float(max(0.0, -zmp_margin.min(), s_zmp.max()))
    if pc.has_mos:
        worst = min(mos[1:].min(), mos_end.min()) if pc.mos_intersample else mos[1:].min()
        viol["mos"] = float(max(0.0, margin_m - worst))
    if pc.has_terminal:
        term = halfplane_margin(sup_a[k:], sup_b[k:], xi[k:])
        viol["terminal"] = float(max(0.0, -term[0]))
    violated = tuple(name for name, v in viol.items() if v > config.solver.violation_tol_m)
    if not res.ok:
        status = f"failed:{res.status}"
    elif violated:
        status = "violated:" + ",".join(violated)
    elif "inaccurate" in str(res.status).lower():
        status = "solved_inaccurate"
    else:
        status = "solved"
    return MpcSolution(
        t_s=ref.t_s.copy(),
        omega_rps=omega.copy(),
        com_pos=com_pos_w,
        com_vel=com_vel_w,
        com_acc=omega[:k, None] ** 2 * (com_pos_w[:k] - zmp_w),
        zmp=zmp_w,
        xcom=xi,
        mos_m=mos,
        mos_interval_m=np.minimum(mos[:k], mos_end),
        zmp_margin_m=zmp_margin,
        slack_zmp=s_zmp,
        slack_mos=s_mos,
        slack_terminal=float(s_term[0]),
        max_violation_m=max(viol.values(), default=0.0),
        violated=violated,
        status=status,
        solver_status=str(res.status),
        ok=res.ok and not violated,
        fallback=not res.ok,
        solve_time_us=(time.perf_counter() - t_start_s) * 1e6,
        iterations=res.iterations,
        constraint_set=pc.constraint_set,
        mos_margin_m=float(margin_m),
        reference_time_us=float(ref.build_time_us),
        **({} if adapted is None else {"footsteps_xy_w": adapted.footsteps_xy_w,
                                       "footstep_indices": adapted.footstep_indices,
                                       "bos_linearisation_error_m": adapted.bos_linearisation_error_m,
                                       "mos_infeasible_tests": adapted.mos_infeasible_tests,
                                       "mos_least_violation_m": adapted.mos_least_violation_m}),
    )
