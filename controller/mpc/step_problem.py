"""The footstep variables' part of the MPC's QP (symbolic, CasADi; assembled by ``problem.build_problem``).

F (n_f slots x (x, y)) follows the ZMPs in the decision vector. Parameters (per solve, from
``footsteps.knot_layout``; shapes in :func:`footstep_param_shapes`), and the terms they give:

- support shift of knot k: sum_s w_ks (F_s - F_s^nom); the ZMP row is S_k (p_k - shift_k) <= s_k (the ZMP
  cost's reference does not move: ``footsteps`` module docstring).
- eq. 9 BoS of knot j tested at xi_k: CoPs c_i = c_i^fixed + sum_s w_is F_s, linearised about
  (xi_k^lin, c_i(F^lin)) (``step_bos``): g0 + G_xi (xi_k - xi_k^lin) + G_1 (c1 - c1^lin) + G_2 (c2 - c2^lin),
  with g0 and the G's numbers of the expansion point (parameter ``bos_lin``, packed by ``step_numbers``:
  ``step_kernels.edge_linearisations_into``, equal to CasADi's ``step_bos.edge_linearisation``
  to rounding), so that the QP's graph does not differentiate the BoS at every evaluation. The part
  of G_1, G_2 that turns the pair's axis is scaled down where the XCoM is not inside the BoS, with
  ``StepAdaptation.steer_depth_m`` (off by default).
- reach rows of slot s (hard; F alone is always feasible for them): L_s (F_s - base_s) <= l_s with
  base_s = fixed_s + sum_s' W_ss' F_s' (the foot it is placed from).
- trust region rows |F - F^lin| <= max_change_per_solve_m (hard; F^lin inside the reach limits).
- with ``StepAdaptation.fade_reach``: the reach rows of the footstep after the last variable at its
  re-planned place (hard; relaxed to F^lin where F^lin cannot meet them, ``step_kernels.fade_clip_into``).
- cost w_footstep |F_s - target_s|^2.
- relaxation of each eq. 9 row of knot k (against its own BoS, then knot k - 1's): g_lin - s_k <= -margin +
  relax (``StepAdaptation.mos_from_reference``; 0 otherwise), plus, with
  ``StepAdaptation.mos_feasibility``, the test's least violation over the reachable footsteps ("relax")
  or a never-active offset where that is > 0 ("drop"), and the same offset for the tests that are not capture
  tests with ``StepAdaptation.mos_tests = "capture"``.
"""

from __future__ import annotations

import casadi as ca

from controller.mpc.config import MpcProblemConfig

__all__ = ["bos_rows", "fade_rows", "footstep_cost", "footstep_param_shapes", "limit_rows", "support_shift",
           "trust_rows"]


def footstep_param_shapes(config: MpcProblemConfig) -> dict[str, tuple[int, ...]]:
    """Names and shapes of the footstep parameters (empty without ``config.step_adaptation``)."""
    if config.step_adaptation is None:
        return {}
    k, n_f, n_rows = config.horizon_knots, config.step_adaptation.n_footsteps, config.n_bos_rows
    n_per = 2 if config.mos_intersample else 1  # eq. 9 tests per knot (of n_rows rows each)
    return {
        "f_nominal": (n_f, 2), "f_target": (n_f, 2), "support_w": (k + 1, n_f),
        "cop_fixed": (k + 1, 2, 2), "cop_w": (k + 1, 2, n_f), "f_lin": (n_f, 2), "xi_lin": (k + 1, 2),
        "bos_lin": (k, n_per, n_rows, 7), "limit_a": (n_f, 4, 2), "limit_b": (n_f, 4),
        "limit_fixed": (n_f, 2), "limit_w": (n_f, n_f), "mos_relax": (k, n_per, n_rows),
        **({"fade_a": (4, 2), "fade_b": (4,), "fade_fixed": (2,), "fade_w": (n_f,)}
           if config.step_adaptation.fade_reach else {}),
    }


def _slot(vec: ca.SX, s: int) -> ca.SX:
    return vec[2 * s : 2 * s + 2]


def support_shift(par: dict[str, ca.SX], f: ca.SX, k: int, n_f: int) -> ca.SX:
    """Displacement (2,) of knot k's support polygon from its nominal place."""
    w = par["support_w"][k * n_f : (k + 1) * n_f]
    return sum((w[s] * (_slot(f, s) - _slot(par["f_nominal"], s)) for s in range(n_f)), ca.SX.zeros(2))


def _cop(par: dict[str, ca.SX], f: ca.SX, j: int, i: int, n_f: int) -> ca.SX:
    fixed = par["cop_fixed"][4 * j + 2 * i : 4 * j + 2 * i + 2]
    w = par["cop_w"][(2 * j + i) * n_f : (2 * j + i + 1) * n_f]
    return fixed + sum((w[s] * _slot(f, s) for s in range(n_f)), ca.SX.zeros(2))


def bos_rows(par: dict[str, ca.SX], f: ca.SX, xi: ca.SX, k: int, j: int, n_f: int, n_per: int,
             n_rows: int) -> ca.SX:
    """The ``n_rows`` linearised eq. 9 rows g_lin (n_rows,) of knot j's BoS (j = k, or k - 1 with ``n_per``
    == 2 tests per knot) at the XCoM ``xi`` of knot k >= 1 (g_lin <= -margin keeps xi inside the shrunk BoS
    polygon, to first order in the CoP motion)."""
    f_lin = par["f_lin"]
    c1, c2 = _cop(par, f, j, 0, n_f), _cop(par, f, j, 1, n_f)
    c1_lin, c2_lin = _cop(par, f_lin, j, 0, n_f), _cop(par, f_lin, j, 1, n_f)
    xi_lin = par["xi_lin"][2 * k : 2 * k + 2]
    at = 7 * n_rows * ((k - 1) * n_per + k - j)  # (n_rows rows x (g0, G_xi, G_1, G_2)) per test
    lin = ca.reshape(par["bos_lin"][at : at + 7 * n_rows], 7, n_rows).T
    g0, g_xi, g_1, g_2 = lin[:, 0], lin[:, 1:3], lin[:, 3:5], lin[:, 5:7]
    return g0 + g_xi @ (xi - xi_lin) + g_1 @ (c1 - c1_lin) + g_2 @ (c2 - c2_lin)


def limit_rows(par: dict[str, ca.SX], f: ca.SX, n_f: int) -> list[tuple[ca.SX, ca.SX, ca.SX]]:
    """Reach rows (expression, -inf, upper) of every slot."""
    rows = []
    for s in range(n_f):
        w = par["limit_w"][s * n_f : (s + 1) * n_f]
        base = _slot(par["limit_fixed"], s) + sum((w[t] * _slot(f, t) for t in range(n_f)), ca.SX.zeros(2))
        a = ca.reshape(par["limit_a"][8 * s : 8 * s + 8], 2, 4).T
        rows.append((a @ (_slot(f, s) - base), ca.SX.ones(4) * -ca.inf, par["limit_b"][4 * s : 4 * s + 4]))
    return rows


def fade_rows(par: dict[str, ca.SX], f: ca.SX, n_f: int) -> list[tuple[ca.SX, ca.SX, ca.SX]]:
    """``StepAdaptation.fade_reach``'s rows (expression, -inf, upper): the reach of the footstep after the
    last variable at its re-planned place, L (fixed + sum_s w_s F_s) <= l
    (``step_kernels.fade_rows_into``)."""
    at = par["fade_fixed"] + sum((par["fade_w"][s] * _slot(f, s) for s in range(n_f)), ca.SX.zeros(2))
    a = ca.reshape(par["fade_a"], 2, 4).T
    return [(a @ at, ca.SX.ones(4) * -ca.inf, par["fade_b"])]


def trust_rows(par: dict[str, ca.SX], f: ca.SX, config: MpcProblemConfig) -> list[tuple[ca.SX, ca.SX, ca.SX]]:
    """Trust region of the linearisation: -delta <= F - F^lin <= delta as rows F - F^lin <= delta and
    F^lin - F <= delta (upper bounds only, as the active-set reuse wants)."""
    delta = config.step_adaptation.max_change_per_solve_m * ca.SX.ones(f.numel())
    return [(f - par["f_lin"], -ca.inf * ca.SX.ones(f.numel()), delta),
            (par["f_lin"] - f, -ca.inf * ca.SX.ones(f.numel()), delta)]


def footstep_cost(par: dict[str, ca.SX], f: ca.SX, config: MpcProblemConfig) -> ca.SX:
    """w_footstep sum_s |F_s - target_s|^2."""
    return config.step_adaptation.w_footstep * ca.sumsqr(f - par["f_target"])
