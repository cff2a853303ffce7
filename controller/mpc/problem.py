"""Build the MPC's parametric QP once with CasADi; evaluate its numbers per solve in a fixed pattern.

Decision vector z = [X (K+1 knots x (c_x, c_y, v_x, v_y)), U (K x (p_x, p_y)), s_zmp (K), s_mos (K), s_T (1)]
(slack blocks only for the active constraint set). In the condensed form X is eliminated and U holds the
ZMP offsets from the XCoM (p_k = xi_k + v_k, a prestabilised parametrisation). The QP, in OSQP form, is

    min 1/2 z'Pz + q(p)'z   s.t.   l(p) <= A(p) z <= u(p)

- X_0 = x0 (the measured CoM state); X_{k+1} = A_k X_k + B_k U_k, the exact LIP map (``model``).
- cost: sum_k w_c |c_k - c_ref|^2 + w_v |v_k - v_ref|^2 (x w_terminal_scale at k = K) + w_p |p_k - p_ref|^2
  + w_r |p_k - p_{k-1}|^2 (p_{-1} = the previously applied ZMP) + L1 penalties on the slacks.
- ZMP:      S_k p_k - s_zmp_k <= s_k                     (support polygon at t_k), k = 0..K-1
- MoS:      M_k xi_k - s_mos_k <= m_k - margin,  xi_k = c_k + v_k / omega_k   (eq. 9 BoS), k = 1..K
            and, with ``mos_intersample``, also M_{k-1} xi_k <= m_{k-1} - margin: over an interval with a
            constant ZMP the XCoM moves on the straight segment xi_k -> xi_{k+1} (xi - p scales by
            e^{omega t}), so with both ends in the interval's (convex) BoS the whole segment is inside;
            with the knots on the contact events (``knots.knot_times``, default) each interval has one
            BoS, so at a lift-off knot the XCoM is in both the double-support BoS and the single-support
            one (eq. 9 holds in continuous time, the lift-off instant included).
- terminal: S_K xi_K - s_T <= s_K (DCM at the end inside the final support polygon)
- s >= 0. One slack per knot and constraint type: the exact penalty weight times the largest violation.

P is constant (weights only); q, the values of A (not its pattern), l and u depend on the parameters.
The ZMP is the input (not the CoM jerk): the support polygon is then a bound on the decision variable
itself, the exact discretisation has a closed form, and no extra state is needed.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import lru_cache

import casadi as ca
import numpy as np
import scipy.sparse as sp

from controller.mpc.config import MpcConfig, MpcProblemConfig
from controller.mpc.model import lip_coefficients
from controller.mpc.step_problem import (
    bos_rows,
    fade_rows,
    footstep_cost,
    footstep_param_shapes,
    limit_rows,
    support_shift,
    trust_rows,
)
from reference.errors import InvalidParameterError

__all__ = ["MpcProblem", "ParamLayout", "build_problem"]


class ParamLayout:
    """Names and slices of the flat parameter vector of the QP (built once, used to pack per solve)."""

    def __init__(self, config: MpcProblemConfig) -> None:
        k, ns, nb = config.horizon_knots, config.n_support_rows, config.n_bos_rows
        shapes: dict[str, tuple[int, ...]] = {
            "x0": (4,),
            "t_s": (k + 1,),
            "omega": (k + 1,),
            "com_ref": (k + 1, 2),
            "vel_ref": (k + 1, 2),
            "zmp_ref": (k, 2),
            "zmp_prev": (2,),
            "margin": (1,),
        }
        if config.has_zmp:
            shapes["support_a"] = (k, ns, 2)
            shapes["support_b"] = (k, ns)
        if config.has_mos and not config.adapts_steps:
            shapes["bos_a"] = (k + 1, nb, 2)
            shapes["bos_b"] = (k + 1, nb)
        if config.has_terminal:
            shapes["term_a"] = (ns, 2)
            shapes["term_b"] = (ns,)
        shapes.update(footstep_param_shapes(config))
        self.shapes = shapes
        self.slices: dict[str, slice] = {}
        start = 0
        for name, shape in shapes.items():
            size = int(np.prod(shape))
            self.slices[name] = slice(start, start + size)
            start += size
        self.size = start

    def symbols(self, p: ca.SX) -> dict[str, ca.SX]:
        """Views of the symbolic parameter vector; arrays are row-major, like numpy's ``ravel``."""
        return {name: p[sl.start : sl.stop] for name, sl in self.slices.items()}

    def pack(self, values: dict[str, np.ndarray], out: np.ndarray | None = None) -> np.ndarray:
        """Flat parameter vector from named arrays (shapes checked)."""
        vec = np.empty(self.size) if out is None else out
        for name, shape in self.shapes.items():
            arr = np.asarray(values[name], dtype=float)
            if arr.shape != shape:
                raise ValueError(f"parameter {name}: shape {arr.shape}, expected {shape}")
            vec[self.slices[name]] = arr.ravel()
        return vec


@dataclass(frozen=True)
class MpcProblem:
    """The built QP: constant P and pattern of A, one CasADi function for the per-solve numbers.

    Attributes:
        config: the configuration it was built for (``config.problem``: horizon, weights, constraints).
        params: layout of the parameter vector.
        p_upper: cost Hessian, upper triangle, CSC (what OSQP wants), at p = 0 (constant in the sparse
            formulation; in the condensed one it depends on the LIP frequencies and durations).
        p_full: the full symmetric Hessian, CSC, at p = 0.
        p_upper_indptr, ..., p_full_indices: fixed CSC patterns of the Hessian's upper triangle / full.
        a_indptr, a_indices: fixed CSC pattern of A(p).
        numbers: CasADi function p -> (q, A nonzeros in CSC order, l, u, P upper nonzeros, P nonzeros).
        var: slices of z: "X" (sparse form only), "U" (the ZMPs; in the condensed form their offsets
            from the XCoM, p_k = xi_k + v_k), "s_zmp", "s_mos", "s_term".
        lbx: lower bounds of z (0 for the slacks unless they are rows, else -inf).
        states: CasADi function (p, ZMPs (2K,)) -> exact LIP states (c_x, c_y, v_x, v_y) of knots 0..K
            from x0, (4(K+1),).
        zmps: CasADi function (p, z) -> the ZMPs (2K,) of a decision vector.
        rows: slices of the rows of A: "init", "dyn", "zmp", "mos", "term", "slack" (empty when the
            slack bounds are variable bounds).
        var_stage, row_stage: stage-order keys of each variable / row (knot k: 10 k + slot; init rows -1);
            sorting a KKT system's unknowns by them makes it banded with a bandwidth independent of K
            (the sparse form's banded working-set solve, ``controller.mpc.active_set.BandedKkt``).
    """

    config: MpcConfig
    lbx: np.ndarray
    states: ca.Function
    zmps: ca.Function
    p_upper_indptr: np.ndarray
    p_upper_indices: np.ndarray
    p_full_indptr: np.ndarray
    p_full_indices: np.ndarray
    params: ParamLayout
    p_upper: sp.csc_matrix
    p_full: sp.csc_matrix
    a_indptr: np.ndarray
    a_indices: np.ndarray
    numbers: ca.Function
    var: dict[str, slice]
    rows: dict[str, slice]
    var_stage: np.ndarray
    row_stage: np.ndarray

    @property
    def n_var(self) -> int:
        """Number of decision variables."""
        return self.p_full.shape[0]

    @property
    def n_con(self) -> int:
        """Number of constraint rows."""
        return int(self.rows["slack"].stop)

    @property
    def condensed(self) -> bool:
        """States eliminated (decision variables: ZMPs and slacks only)."""
        return "X" not in self.var

    def evaluate(self, p: np.ndarray) -> tuple[np.ndarray, ...]:
        """(q, A nonzeros, l, u, P upper nonzeros, P nonzeros) at the parameter vector ``p``."""
        return tuple(np.asarray(v).ravel() for v in self.numbers(p))

    def matrices(
        self, p: np.ndarray
    ) -> tuple[sp.csc_matrix, np.ndarray, sp.csc_matrix, np.ndarray, np.ndarray]:
        """(P, q, A, l, u) as scipy/numpy objects, for inspection in tests."""
        q, a_nz, lo, up, _, p_nz = self.evaluate(p)
        a = sp.csc_matrix((a_nz, self.a_indices, self.a_indptr), shape=(self.n_con, self.n_var))
        n = self.n_var
        p_full = sp.csc_matrix((p_nz, self.p_full_indices, self.p_full_indptr), shape=(n, n))
        return p_full, q, a, lo, up


#: Problems kept per process (least recently used first out): a walk, a study case or a test building an
#: Mpc for a configuration already built reuses its QP instead of rebuilding it (0.3-0.6 s of CasADi each).
PROBLEM_CACHE_SIZE = 32


@lru_cache(maxsize=PROBLEM_CACHE_SIZE)
def build_problem(mpc_config: MpcConfig) -> MpcProblem:
    """The parametric QP for ``mpc_config`` (CasADi SX): the problem part's horizon, weights and constraints
    in the solver part's formulation (condensed or sparse, slack bounds as rows or as variable bounds).
    Built once per configuration and process (equal configurations share it: its arrays are read-only, and
    every Mpc evaluates its functions into buffers of its own).

    Raises:
        InvalidParameterError: footstep variables without their reach (``StepAdaptation.limits`` None,
            which only a walk fills in from its robot)."""
    adaptation = mpc_config.problem.step_adaptation
    if adaptation is not None and adaptation.limits is None:
        raise InvalidParameterError("step_adaptation.limits", None, "a reference.StepLimits (a walk fills in "
                                    "its robot's reach, robots.step_limits)")
    problem = _build_problem(mpc_config)
    for f in fields(problem):
        value = getattr(problem, f.name)
        for array in (value,) if isinstance(value, np.ndarray) else (
                (value.data, value.indices, value.indptr) if sp.issparse(value) else ()):
            array.setflags(write=False)
    return problem


def _build_problem(mpc_config: MpcConfig) -> MpcProblem:
    """A fresh :func:`build_problem`."""
    config = mpc_config.problem
    k_n, ns, nb = config.horizon_knots, config.n_support_rows, config.n_bos_rows
    layout = ParamLayout(config)
    p = ca.SX.sym("p", layout.size)
    par = layout.symbols(p)

    # --- decision variables
    condensed = mpc_config.qp_form == "condensed"
    sizes = {"U": 2 * k_n} if condensed else {"X": 4 * (k_n + 1), "U": 2 * k_n}
    n_f = config.step_adaptation.n_footsteps if config.adapts_steps else 0
    if n_f:
        sizes["F"] = 2 * n_f  # footstep (x, y) variables (controller.mpc.step_problem)
    if config.has_zmp:
        sizes["s_zmp"] = k_n
    if config.has_mos:
        sizes["s_mos"] = k_n
    if config.has_terminal:
        sizes["s_term"] = 1
    var, start = {}, 0
    for name, size in sizes.items():
        var[name] = slice(start, start + size)
        start += size
    z = ca.SX.sym("z", start)
    f_var = z[var["F"]] if n_f else None
    slack_start = var["F"].stop if n_f else var["U"].stop

    def shift(k: int) -> ca.SX:  # displacement of knot k's support by the footsteps
        return support_shift(par, f_var, k, n_f) if n_f else ca.SX.zeros(2)

    def step(k: int, c: ca.SX, v: ca.SX, u: ca.SX) -> tuple[ca.SX, ca.SX]:  # exact LIP map, interval k
        h = par["t_s"][k + 1] - par["t_s"][k]
        ch, sh_w, w_sh, one_m_ch = lip_coefficients(par["omega"][k], h, symbolic=True)
        return ch * c + sh_w * v + one_m_ch * u, w_sh * c + ch * v - w_sh * u

    def rollout_of(zmps: list[ca.SX] | None, offsets: ca.SX | None = None) -> tuple[list, list]:
        """States from x0 under the given ZMPs, or under ZMP = XCoM + offset (prestabilised)."""
        states, out = [(par["x0"][0:2], par["x0"][2:4])], []
        for k in range(k_n):
            c, v = states[-1]
            u = zmps[k] if zmps is not None else c + v / par["omega"][k] + offsets[2 * k : 2 * k + 2]
            out.append(u)
            states.append(step(k, c, v, u))
        return states, out

    if condensed:
        # p_k = xi_k + v_k with the offsets v as variables: the DCM then moves by (1 - e^{omega h}) v_k
        # instead of growing with e^{omega h}, so the condensed matrices stay well conditioned for long
        # horizons (plain condensing multiplies by e^{omega T}, ~1e9 for 6.4 s).
        qp_states, qp_zmps = rollout_of(None, z[var["U"]])
    else:
        qp_zmps = [z[var["U"].start + 2 * k : var["U"].start + 2 * k + 2] for k in range(k_n)]

    def zmp(k: int) -> ca.SX:
        return qp_zmps[k]

    def state(k: int) -> tuple[ca.SX, ca.SX]:
        if condensed:
            return qp_states[k]
        base = var["X"].start + 4 * k
        return z[base : base + 2], z[base + 2 : base + 4]

    def slack(name: str, k: int) -> ca.SX:
        return z[var[name].start + k]

    def row2(name: str, k: int) -> ca.SX:  # k-th row of a (., 2) parameter
        return par[name][2 * k : 2 * k + 2]

    def halfplanes(a_name: str, b_name: str, k: int, n_rows: int) -> tuple[ca.SX, ca.SX]:
        a_flat = par[a_name][k * n_rows * 2 : (k + 1) * n_rows * 2]
        a = ca.reshape(a_flat, 2, n_rows).T  # row-major (n_rows, 2)
        return a, par[b_name][k * n_rows : (k + 1) * n_rows]

    # --- constraints: lists of (expression, lower, upper)
    blocks: dict[str, list[tuple[ca.SX, ca.SX, ca.SX]]] = {}
    if not condensed:
        c0, v0 = state(0)
        blocks["init"] = [(ca.vertcat(c0, v0), par["x0"], par["x0"])]
        dyn = []
        for k in range(k_n):
            c1, v1 = state(k + 1)
            c_next, v_next = step(k, *state(k), zmp(k))
            dyn.append((ca.vertcat(c1 - c_next, v1 - v_next), ca.SX.zeros(4), ca.SX.zeros(4)))
        blocks["dyn"] = dyn
    minus_inf = -ca.inf
    if config.has_zmp:
        rows = []
        for k in range(k_n):
            a, b = halfplanes("support_a", "support_b", k, ns)
            rows.append((a @ (zmp(k) - shift(k)) - slack("s_zmp", k), ca.SX.ones(ns) * minus_inf, b))
        blocks["zmp"] = rows
    if config.has_mos:
        rows = []
        for k in range(1, k_n + 1):
            c, v = state(k)
            xi = c + v / par["omega"][k]
            n_per = 2 if config.mos_intersample else 1
            for jj, j in enumerate((k, k - 1)[:n_per]):
                if n_f:  # the moving eq. 9 BoS, linearised (step_problem.bos_rows): g_lin <= -margin + relax
                    at = nb * ((k - 1) * n_per + jj)
                    rows.append((bos_rows(par, f_var, xi, k, j, n_f, n_per, nb) - slack("s_mos", k - 1),
                                 ca.SX.ones(nb) * minus_inf, par["mos_relax"][at : at + nb] - par["margin"]))
                    continue
                a, b = halfplanes("bos_a", "bos_b", j, nb)
                rows.append((a @ xi - slack("s_mos", k - 1), ca.SX.ones(nb) * minus_inf, b - par["margin"]))
        blocks["mos"] = rows
    if config.has_terminal:
        a = ca.reshape(par["term_a"], 2, ns).T
        c, v = state(k_n)
        xi = c + v / par["omega"][k_n]
        blocks["term"] = [(a @ (xi - shift(k_n)) - z[var["s_term"].start], ca.SX.ones(ns) * minus_inf,
                           par["term_b"])]
    if n_f:
        blocks["step"] = limit_rows(par, f_var, n_f) + trust_rows(par, f_var, config)
        if config.step_adaptation.fade_reach:
            blocks["step"] += fade_rows(par, f_var, n_f)
    n_slack = start - slack_start
    lbx = np.full(start, -np.inf)
    if n_slack and mpc_config.solver.slack_rows:
        s_all = z[slack_start : start]
        blocks["slack"] = [(s_all, ca.SX.zeros(n_slack), ca.SX.ones(n_slack) * ca.inf)]
    else:  # s >= 0 as simple bounds on the variables (solvers with bounds: casadi.conic)
        blocks["slack"] = []
        lbx[slack_start:] = 0.0

    exprs, lows, ups, row_slices, r = [], [], [], {}, 0
    for name, items in blocks.items():
        r0 = r
        for e, lo, up in items:
            exprs.append(e)
            lows.append(lo)
            ups.append(up)
            r += e.numel()
        row_slices[name] = slice(r0, r)
    g = ca.vertcat(*exprs)
    lo_all = ca.vertcat(*lows)
    up_all = ca.vertcat(*ups)
    a_sym = ca.jacobian(g, z)
    g0 = ca.substitute(g, z, ca.SX.zeros(z.numel()))  # constant part: g = A z + g0
    lo_shift = lo_all - g0
    up_shift = up_all - g0

    # --- cost
    w_c, w_v = config.w_com_pos, config.w_com_vel
    cost = ca.SX(0)
    for k in range(1, k_n + 1):
        scale = config.w_terminal_scale if k == k_n else 1.0
        c, v = state(k)
        cost += scale * (w_c * ca.sumsqr(c - row2("com_ref", k)) + w_v * ca.sumsqr(v - row2("vel_ref", k)))
    prev = par["zmp_prev"]
    for k in range(k_n):
        u = zmp(k)
        cost += (config.w_zmp * ca.sumsqr(u - row2("zmp_ref", k))
                 + config.w_zmp_rate * ca.sumsqr(u - prev))
        prev = u
    if n_f:
        cost += footstep_cost(par, f_var, config)
    weights = {"s_zmp": config.slack_weight_zmp, "s_mos": config.slack_weight_mos,
               "s_term": config.slack_weight_terminal}
    for name, weight in weights.items():
        if name in var:
            s_block = z[var[name]]
            cost += weight * ca.sum1(s_block) + 0.5 * config.slack_quadratic_weight * ca.sumsqr(s_block)
    hess, grad = ca.hessian(cost, z)
    if not condensed and not n_f and ca.depends_on(hess, p):
        raise AssertionError("internal: the sparse MPC Hessian must not depend on the parameters")
    q_sym = ca.substitute(grad, z, ca.SX.zeros(z.numel()))
    hess_upper = ca.triu(hess)
    hess_dm = ca.Function("mpc_hessian", [p], [hess])(np.zeros(layout.size))
    p_full = _to_csc(hess_dm)
    p_upper = sp.triu(p_full, format="csc")

    a_sp = a_sym.sparsity()
    outputs = [q_sym, ca.vertcat(*a_sym.nonzeros()), lo_shift, up_shift, ca.vertcat(*hess_upper.nonzeros()),
               ca.vertcat(*hess.nonzeros())]
    numbers = ca.Function(  # common subexpressions merged: the per-solve evaluation is the hot path
        "mpc_numbers", [p], ca.cse(outputs), ["p"], ["q", "a_nz", "l", "u", "p_upper_nz", "p_full_nz"]
    )
    hu_sp, hf_sp = hess_upper.sparsity(), hess.sparsity()
    u_sym = ca.SX.sym("u", 2 * k_n)
    plain_states, _ = rollout_of([u_sym[2 * k : 2 * k + 2] for k in range(k_n)])
    x_all = ca.vertcat(*[ca.vertcat(*plain_states[k]) for k in range(k_n + 1)])
    states = ca.Function("mpc_states", [p, u_sym], [x_all], ["p", "zmp"], ["x"])
    zmps = ca.Function("mpc_zmps", [p, z], [ca.vertcat(*qp_zmps)], ["p", "z"], ["zmp"])
    var_stage, row_stage = _stage_keys(config, var, row_slices, slack_start)
    return MpcProblem(
        config=mpc_config,
        var_stage=var_stage,
        row_stage=row_stage,
        lbx=lbx,
        states=states,
        zmps=zmps,
        p_upper_indptr=np.array(hu_sp.colind(), dtype=np.int64),
        p_upper_indices=np.array(hu_sp.row(), dtype=np.int64),
        p_full_indptr=np.array(hf_sp.colind(), dtype=np.int64),
        p_full_indices=np.array(hf_sp.row(), dtype=np.int64),
        params=layout,
        p_upper=p_upper,
        p_full=p_full,
        a_indptr=np.array(a_sp.colind(), dtype=np.int64),
        a_indices=np.array(a_sp.row(), dtype=np.int64),
        numbers=numbers,
        var=var,
        rows=row_slices,
    )


def _stage_keys(config: MpcProblemConfig, var: dict[str, slice], rows: dict[str, slice],
                slack_start: int) -> tuple[np.ndarray, np.ndarray]:
    """Stage-order keys: knot k's state, its MoS rows and slack, then interval k's ZMP, its rows and slack,
    then the dynamics rows k -> k+1 (each row only couples unknowns of neighbouring keys). Footstep
    variables and their rows (key 0) couple many stages: with them the system is not banded."""
    k_n = config.horizon_knots
    n_var = max(sl.stop for sl in var.values())
    var_key = np.zeros(n_var)
    slots = {"X": (4, 0.0, 0), "U": (2, 3.0, 0), "s_zmp": (1, 5.0, 0), "s_mos": (1, 2.0, 1)}
    for name, (per, slot, first) in slots.items():
        if name in var:
            i = np.arange(var[name].stop - var[name].start)
            var_key[var[name]] = 10.0 * (first + i // per) + slot
    if "s_term" in var:
        var_key[var["s_term"]] = 10.0 * k_n + 2.0
    n_con = max((sl.stop for sl in rows.values()), default=0)
    row_key = np.zeros(n_con)
    per_mos = config.n_bos_rows * (2 if config.mos_intersample else 1)
    row_slots = {"init": (4, -1.0, 0), "dyn": (4, 6.0, 0), "zmp": (config.n_support_rows, 4.0, 0),
                 "mos": (per_mos, 1.0, 1), "term": (config.n_support_rows, 1.0, k_n)}
    for name, (per, slot, first) in row_slots.items():
        if name in rows:
            i = np.arange(rows[name].stop - rows[name].start)
            row_key[rows[name]] = 10.0 * (first + i // per) + slot
    if rows["slack"].stop > rows["slack"].start:
        row_key[rows["slack"]] = var_key[slack_start:]
    return var_key, row_key


def _to_csc(m: ca.DM) -> sp.csc_matrix:
    s = m.sparsity()
    data = np.array(m.nonzeros(), dtype=float)
    return sp.csc_matrix((data, np.array(s.row()), np.array(s.colind())), shape=(s.size1(), s.size2()))
