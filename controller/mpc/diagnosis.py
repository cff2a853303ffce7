"""How far a planned ZMP sequence keeps the MPC's constraints: margins, violations and the status text.

Given the exact LIP rollout of the ZMPs from the measured state (CoM c_k, XCoM xi_k = c_k + c_dot_k /
omega_k at the knots), with unit-normal half-planes ``a p <= b`` so that ``b - a p`` is a signed distance:

- MoS_k = min_i (b_i - a_i xi_k) against the unshrunk BoS of knot k (positive inside);
- the XCoM path over interval k is the segment xi_k -> xi_{k+1} (the LIP with a constant ZMP), so its
  margin to the BoS of knot k is min(MoS_k, margin of xi_{k+1} to that BoS);
- the ZMP margin of interval k to its support polygon; the terminal XCoM to the last support polygon.

A constraint is violated when it misses by more than ``violation_tol_m`` (the shrunk BoS for the MoS).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.mpc.config import MpcConfig
from controller.mpc.reference import MpcReference

__all__ = ["Diagnosis", "diagnose", "halfplane_margin"]


def halfplane_margin(a: np.ndarray, b: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """min_i (b_i - a_i . p) per point: (N, R, 2), (N, R), (N, 2) -> (N,) [m] (unit normals)."""
    return np.min(b - np.einsum("nrj,nj->nr", a, pts), axis=1)


@dataclass(frozen=True)
class Diagnosis:
    """Margins and violations of one planned trajectory (see the module docstring).

    Attributes:
        mos_m (K+1,), mos_interval_m (K,), zmp_margin_m (K,): signed distances [m], positive inside.
        slack_zmp (K,), slack_mos (K,) [m], slack_terminal [m]: the QP's slacks (zeros without them).
        max_violation_m: the largest violation of an active constraint [m]; violated: the names of the
            constraints missed by more than the tolerance ("zmp", "mos", "terminal").
        status: "solved", "solved_inaccurate", "violated:<names>" or "failed:<solver status>".
    """

    mos_m: np.ndarray
    mos_interval_m: np.ndarray
    zmp_margin_m: np.ndarray
    slack_zmp: np.ndarray
    slack_mos: np.ndarray
    slack_terminal: float
    max_violation_m: float
    violated: tuple[str, ...]
    status: str


def diagnose(config: MpcConfig, ref: MpcReference, zmp_w: np.ndarray, xcom_w: np.ndarray,
             slacks: dict[str, np.ndarray], margin_m: float, solver_status: str,
             fallback: bool) -> Diagnosis:
    """Margins of the ZMPs ``zmp_w`` (K, 2) [m] and the rolled-out XCoM ``xcom_w`` (K+1, 2) [m] against
    ``ref``'s polygons, with the BoS shrunk by ``margin_m`` [m] for the MoS violation; ``slacks`` by QP
    block name ("s_zmp", "s_mos", "s_term"); ``fallback``: the solver failed."""
    pc, k = config.problem, config.problem.horizon_knots
    mos = halfplane_margin(ref.bos_a, ref.bos_b, xcom_w)
    mos_end = halfplane_margin(ref.bos_a[:k], ref.bos_b[:k], xcom_w[1:])
    zmp_margin = halfplane_margin(ref.support_a[:k], ref.support_b[:k], zmp_w)
    s_zmp = slacks.get("s_zmp", np.zeros(k))
    s_mos = slacks.get("s_mos", np.zeros(k))
    s_term = slacks.get("s_term", np.zeros(1))
    viol: dict[str, float] = {}
    if pc.has_zmp:  # the ZMP itself is inside after the projection; report what the optimiser wanted
        viol["zmp"] = float(max(0.0, -zmp_margin.min(), s_zmp.max()))
    if pc.has_mos:
        worst = min(mos[1:].min(), mos_end.min()) if pc.mos_intersample else mos[1:].min()
        viol["mos"] = float(max(0.0, margin_m - worst))
    if pc.has_terminal:
        term = halfplane_margin(ref.support_a[k:], ref.support_b[k:], xcom_w[k:])
        viol["terminal"] = float(max(0.0, -term[0]))
    violated = tuple(name for name, v in viol.items() if v > config.solver.violation_tol_m)
    if fallback:
        status = f"failed:{solver_status}"
    elif violated:
        status = "violated:" + ",".join(violated)
    elif "inaccurate" in str(solver_status).lower():
        status = "solved_inaccurate"
    else:
        status = "solved"
    return Diagnosis(mos_m=mos, mos_interval_m=np.minimum(mos[:k], mos_end), zmp_margin_m=zmp_margin,
                     slack_zmp=s_zmp, slack_mos=s_mos, slack_terminal=float(s_term[0]),
                     max_violation_m=max(viol.values(), default=0.0), violated=violated, status=status)
