"""Per-solve numbers of the footstep variables: pack the QP parameters of ``step_problem`` from the
reference, and measure a solution against the *adapted* support polygons and the exact eq. 9 BoS.

Linearisation point of the BoS (``step_bos``): the previous solution's footsteps where it adapted the same
plan footsteps (else the reference's), moved into the reach limits, and the XCoM of the exact LIP rolled out
from the *measured* state under the previous solution's ZMPs shifted in time (else the reference's XCoM
c + c_dot / omega), so that a push is already in the expansion point: one real-time iteration per solve,
re-linearised every control period.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Callable

import numpy as np

from controller.mpc.backends.base import QpNumbers
from controller.mpc.config import MpcProblemConfig
from controller.mpc.footsteps import KnotLayout, PlacementTable, fill_knot_layout
from controller.mpc.problem import MpcProblem
from controller.mpc.reference import MpcReference
from controller.mpc.solution import MpcSolution
from controller.mpc.step_bos import MIN_COP_DISTANCE_M, edges_for_rows
from controller.mpc.step_kernels import (
    adapted_supports_into,
    bos_linearisation_error,
    bos_rows_into,
    expansion_into,
    fade_clip_into,
    held_zmps_into,
    xcom_innovation,
    xcom_into,
)
from controller.mpc.step_problem import footstep_param_shapes
from reference.bos import DIAMOND_EDGES
from reference.errors import InvalidParameterError

__all__ = ["FADE_CLIP_ROUNDS", "FEASIBILITY_GRID", "FEASIBILITY_REFINE", "LINEARISATION_CHECK_DEPTH_M",
           "StepNumbers"]

#: The linearisation error is reported for XCoM points inside their BoS or outside it by at most this [m].
#: Farther out (predicted XCoMs diverging after a push, late in the horizon) the edge lines' rotation
#: times the lever arm dominates; such points are reported as violations (``mos_m``) anyway.
LINEARISATION_CHECK_DEPTH_M = 0.05

#: Points per coordinate of the reach box and halvings of the compass search that refines the best one,
#: in the search for an eq. 9 test's least violation (``StepAdaptation.mos_feasibility``; a pair with both
#: footsteps variable: 5^4 = 625 candidates, searched only where the expansion point is infeasible).
FEASIBILITY_GRID, FEASIBILITY_REFINE = 5, 10

#: Alternating projections of the expansion point between the reach boxes and the rows of
#: ``StepAdaptation.fade_reach`` (``step_kernels.fade_clip_into``; exact after one where both frames share a
#: yaw, and within 1e-4 of a 0.25 m box after 8 at the yaw differences of a 0.3 rad/s turn).
FADE_CLIP_ROUNDS = 8

#: ``StepAdaptation.mos_feasibility`` as ``step_kernels.expansion_into``'s mode (-1: no search).
_FEASIBILITY_MODE = {"off": -1, "report": 0, "relax": 1, "drop": 2}


def _xcom_innovation(x0: np.ndarray, t_s: float, prev: MpcSolution | None) -> tuple[float, float, float]:
    """(t - t_prev [s], xi_m - xi_p (x, y) [m]): the measured XCoM xi_m = c + c_dot / omega (``x0`` = (c_x,
    c_y, v_x, v_y) at ``t_s``) less the XCoM the previous solve predicted for now: its exact LIP flow from its
    knot k at or before ``t_s``, xi_p = z_k + (xi_k - z_k) e^{omega_k (t - t_k)} (the XCoM's own first-order
    flow under the knot's ZMP z_k; ``omega_k`` for both); (0, 0, 0) without one. An external force F moves
    the XCoM away from the prediction at F / (m omega) (the XCoM's velocity is the CoM's acceleration /
    omega plus its velocity)."""
    if prev is None or t_s <= float(prev.t_s[0]):
        return 0.0, 0.0, 0.0
    return xcom_innovation(np.ascontiguousarray(x0, dtype=float), t_s, prev.t_s, prev.omega_rps, prev.com_pos,
                           prev.com_vel, prev.zmp)  # compiled: the formula above, one call


class StepNumbers:
    """The footstep part of one MPC's per-solve work (built once per :class:`controller.mpc.Mpc`)."""

    def __init__(self, config: MpcProblemConfig) -> None:
        if config.step_adaptation is None:
            raise InvalidParameterError("step_adaptation", None, "a StepAdaptation")
        self.config, self.adaptation = config, config.step_adaptation
        k = config.horizon_knots
        n = 2 * k + 1  # the knots' XCoM against their own BoS, and xi_{k+1} against knot k's
        self._xi_pts, self._cop_1, self._cop_2 = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
        self._pair_axes = np.zeros((n, 6))
        n_rows = config.n_bos_rows  # the eq. 9 polygon's edges (reference.bos.bos_edges)
        self._rows = np.zeros((n, n_rows))
        self._lin_work = np.zeros(k * (2 if config.mos_intersample else 1) * n_rows)
        #: (problem, the nonzeros of its MoS rows: _block_nonzeros), for the linearisation error
        self._mos_nonzeros: tuple[MpcProblem, np.ndarray, np.ndarray, np.ndarray] | None = None
        self.layout: KnotLayout | None = None
        self._in_params: tuple[np.ndarray, KnotLayout] | None = None  # (p, the layout written into it)
        #: the placement table of the last packed reference's footsteps and, for each number m of variables,
        #: the layout of the arrays in p with its free footsteps table.free[:m] (refilled by each pack)
        self._table: PlacementTable | None = None
        self._layouts: tuple[KnotLayout, ...] = ()
        self._views: tuple[np.ndarray, ...] = ()  # f_lin, xi_lin, bos_lin, mos_relax: views into p
        self._zmp_held = np.zeros((k, 2))  # the previous solution's ZMPs at the new knots
        n_s = config.n_support_rows
        self._nominal_support = np.zeros((k + 1, n_s, 2)), np.zeros((k + 1, n_s))  # refilled by pack
        self.f_lin = np.zeros((self.adaptation.n_footsteps, 2))
        self.xi_lin = np.zeros((k + 1, 2))
        #: the eq. 9 BoS' (a, e) [m], edges (R, 3) (``reference.bos.bos_edges``) and soles (length, width,
        #: p) (``FootstepReference.bos_hull``) of the last packed reference
        self._shape: tuple[float, float, np.ndarray, np.ndarray] = (0.0, 0.0, DIAMOND_EDGES, np.zeros(3))
        self._edges_of: dict[tuple[float, bool], np.ndarray] = {}  # (p, soles) -> its n_bos_rows edges
        #: (K, n_per, R) [m] the eq. 9 rows' relaxation packed into the QP (a view into its parameters once
        #: packed): from the reference (``StepAdaptation.mos_from_reference``) and the feasibility search
        self.mos_relax = np.zeros((k, 2 if config.mos_intersample else 1, n_rows))
        self._bound = np.zeros_like(self.mos_relax)  # the rows' bounds, margin - mos_relax
        #: (K, n_per) weight of the turn of each eq. 9 test's CoP pair in the last packed QP's rows
        #: (``StepAdaptation.steer_depth_m``; 1: the exact expansion; 1 everywhere without MoS rows).
        self.steer = np.ones_like(self.mos_relax[:, :, 0])
        depth = self.adaptation.steer_depth_m
        self._steer_depth_m = 0.0 if depth is None else float(depth)  # the kernel's "off"
        #: (K, n_per) least violation v* [m] of each eq. 9 test over the reachable footsteps in the last
        #: packed QP (``StepAdaptation.mos_feasibility``; 0 where feasible, and everywhere when "off").
        self.least_violation = np.zeros_like(self.steer)
        #: knots of the last packed QP whose double-support region is the midpoint rectangle
        #: (``StepAdaptation.double_support_region``; ``step_kernels.midpoint_regions_into``).
        self.midpoint_knots = 0
        #: the number of tests with a least violation > 0 and the largest one [m], in the last packed QP
        self.mos_infeasible_tests, self.mos_least_violation_m = 0, 0.0
        #: the number of eq. 9 tests of the last packed QP that ``StepAdaptation.mos_tests = "capture"``
        #: switched off (not capture tests; ``step_kernels.capture_scope_into``), 0 with "all"
        self.mos_scoped_tests = 0
        #: how fast the measured XCoM left the previous solves' predictions [m/s] (the last packed
        #: measurement's :func:`_xcom_innovation` summed over ``push_window_s``), and whether
        #: ``StepAdaptation.mos_tests = "capture_when_pushed"`` has seen it above ``push_xcom_rate_mps``
        self.xcom_rate_mps, self.pushed = 0.0, False
        self._innovations: deque[tuple[float, float, float]] = deque()

    def reset(self) -> None:
        """Re-arm ``StepAdaptation.mos_tests = "capture_when_pushed"`` (a new walk)."""
        self.pushed = False
        self._innovations.clear()

    def _push_rate(self, x0: np.ndarray, t_s: float, prev: MpcSolution | None) -> float:
        """``xcom_rate_mps`` of this measurement: its :func:`_xcom_innovation` and those of the solves
        before it within ``push_window_s``, summed, over the time they span [m/s]."""
        self._innovations.append(_xcom_innovation(x0, t_s, prev))
        window_s = sum(e[0] for e in self._innovations)
        while window_s > self.adaptation.push_window_s + 1e-9:
            window_s -= self._innovations.popleft()[0]
        d_x, d_y = sum(e[1] for e in self._innovations), sum(e[2] for e in self._innovations)
        self.xcom_rate_mps = math.hypot(d_x, d_y) / window_s if window_s > 0.0 else 0.0
        return self.xcom_rate_mps

    def _edges(self, p: float, holds_soles: bool) -> np.ndarray:
        """The eq. 9 polygon's edges (R, 3) of the exponent ``p``, R = ``n_bos_rows``, or the rows of the BoS
        that holds the soles (``step_bos.edges_for_rows``), computed once per exponent."""
        edges = self._edges_of.get((p, holds_soles))
        if edges is None:
            edges = self._edges_of[p, holds_soles] = edges_for_rows(p, self.config.n_bos_rows, holds_soles)
        return edges

    def check(self, ref: MpcReference) -> None:
        """Raise if ``ref`` cannot drive the footstep variables."""
        if ref.footsteps is None:
            raise InvalidParameterError("reference.footsteps", None,
                                        "a FootstepReference (config.step_adaptation is set)")

    def pack(self, p: np.ndarray, slices: dict[str, slice], ref: MpcReference, omega: np.ndarray,
             prev: MpcSolution | None,
             rollout: Callable[[np.ndarray], np.ndarray]) -> None:
        """Write the footstep parameters (and the moved support polygons) into ``p``. ``rollout`` maps ZMPs
        (K, 2) [m] to the exact LIP states (c_x, c_y, v_x, v_y) (K+1, 4) from the measured state (the
        MPC's own compiled map, ``Mpc._states``): it gives the XCoM expansion point."""
        cfg, k = self.config, self.config.horizon_knots
        fs = ref.footsteps
        if self._in_params is None or self._in_params[0] is not p:
            self._in_params = p, self._layout_in(p, slices)
            shapes = footstep_param_shapes(cfg)
            names = ("f_lin", "xi_lin", "bos_lin", "mos_relax")
            self._views = tuple(p[slices[n]].reshape(shapes[n]) for n in names)
            self._table = None
        if self._table is None or self._table.n_footsteps != fs.n_footsteps:
            n_f = self.adaptation.n_footsteps
            self._table = PlacementTable.empty(fs.n_footsteps, n_f)
            self._layouts = tuple(dataclasses.replace(self._in_params[1], free=self._table.free[:m])
                                  for m in range(n_f + 1))
        # the layout, written into p
        lay = self._layouts[fill_knot_layout(fs, ref.t_s, ref.zmp_w, self.adaptation, self._in_params[1],
                                             self._table)]
        self.layout = lay
        f_lin, xi_lin, bos_lin, self.mos_relax = self._views  # written in place
        f_lin[:] = lay.f_nominal
        if prev is None:
            xi_lin[:] = ref.com_pos_w + ref.com_vel_w / omega[:, None]
        else:
            for s, j in enumerate(lay.free.tolist()):
                i = fs.indices[j]
                if i in prev.footstep_indices:
                    f_lin[s] = prev.footsteps_xy_w[prev.footstep_indices.index(i)]
            held_zmps_into(prev.t_s, ref.t_s, prev.zmp, self._zmp_held)
            xcom_into(rollout(self._zmp_held), omega, xi_lin)
        hull = fs.bos_hull
        a_m, e_m, edges, hull = self._shape = (float(fs.bos_a_m), float(fs.bos_e_m),
                                               self._edges(fs.bos_p, bool(hull[0] > 0.0)), hull)
        # in one compiled call: the eq. 9 rows' relaxation relative to the reference (by how much the
        # reference's own XCoM c + c_dot / omega is beyond each edge of the BoS shrunk by the margin,
        # footsteps at the reference's places: StepAdaptation.mos_from_reference) and their bounds; the
        # feasibility search (StepAdaptation.mos_feasibility: each test's least violation over the reachable
        # footsteps about the expansion point, the rows of the infeasible ones relaxed by it / switched off);
        # f_lin into the reach limits (so that the trust region around it meets them), the eq. 9 expansion
        # about it, the double-support regions about its trust region and the nominal support polygons
        ad = self.adaptation
        gated_tests = ad.mos_tests == "capture_when_pushed"
        gated = cfg.has_mos and (gated_tests or ad.mos_liftoff_test in ("once_pushed", "until_pushed")
                                 or ad.mos_moves_footsteps != "always")
        if gated and not self.pushed:  # the push detector (latched; nothing to gate without eq. 9)
            self.pushed = self._push_rate(p[slices["x0"]], float(ref.t_s[0]), prev) > ad.push_xcom_rate_mps
        capture = cfg.has_mos and (ad.mos_tests == "capture" or (gated_tests and self.pushed))
        # StepAdaptation.mos_liftoff_test: whether this solve's lift-off tests are switched off
        mode = ad.mos_liftoff_test
        liftoff_off = cfg.mos_intersample and (mode == "never" or (mode == "once_pushed" and not self.pushed)
                                               or (mode == "until_pushed" and self.pushed))
        margin = float(p[slices["margin"]][0])
        # the most a single-support eq. 9 test is relaxed by (StepAdaptation.single_support_relax_max_m):
        # before a push only (after it the capture scope's rows are relaxed as the reference's miss says)
        cap = ad.single_support_relax_max_m
        ss_cap = math.inf if cap is None or capture else float(cap)
        sup_a, sup_b = self._nominal_support
        feasibility = _FEASIBILITY_MODE[ad.mos_feasibility] if cfg.has_mos else -1
        if ad.fade_reach:  # f_lin toward the fade rows too, which are relaxed to it where it cannot meet them
            fade_clip_into(lay.limit_fixed, lay.limit_w, lay.limit_a, lay.limit_b, lay.fade_a, lay.fade_b,
                           lay.fade_fixed, lay.fade_w, f_lin, FADE_CLIP_ROUNDS)
        n_infeasible, worst, self.midpoint_knots, self.mos_scoped_tests = expansion_into(
            lay.limit_fixed, lay.limit_w, lay.limit_a, lay.limit_b, ref.com_pos_w, ref.com_vel_w, omega,
            lay.f_nominal, xi_lin, lay.cop_fixed, lay.cop_w, lay.cop_axes, a_m, e_m, edges, hull,
            MIN_COP_DISTANCE_M,
            margin, cfg.has_mos, ad.mos_from_reference and cfg.has_mos,
            feasibility, FEASIBILITY_GRID, FEASIBILITY_REFINE, ref.support_a, ref.support_b,
            lay.support_variable, lay.support_a, lay.support_b, self._steer_depth_m, self.mos_relax,
            self._bound, self.least_violation, self.steer, f_lin, bos_lin, sup_a, sup_b,
            ad.double_support_region == "midpoint", lay.double_support,
            np.ascontiguousarray(ref.zmp_w, dtype=float), ad.max_change_per_solve_m, 0.5 * fs.sole_length_m,
            0.5 * fs.sole_width_m, lay.support_w, capture, ss_cap,
            ad.mos_feasibility_tolerance_m, liftoff_off)
        if cfg.has_mos and ad.mos_moves_footsteps != "always" and not self.pushed:
            # StepAdaptation.mos_moves_footsteps: no CoP part before a push (of every test, or of the
            # lift-off tests: row [k - 1, 1] where knot k - 1 is in double support and knot k is not)
            if ad.mos_moves_footsteps == "once_pushed":
                bos_lin[..., 3:] = 0.0
            elif bos_lin.shape[1] > 1:
                ds = lay.double_support
                bos_lin[ds[:-1] & ~ds[1:], 1, :, 3:] = 0.0
        self.mos_infeasible_tests, self.mos_least_violation_m = int(n_infeasible), float(worst)
        self.f_lin, self.xi_lin = f_lin.copy(), xi_lin.copy()
        if cfg.has_zmp or cfg.has_terminal:
            if cfg.has_zmp:
                p[slices["support_a"]] = sup_a[:k].ravel()
                p[slices["support_b"]] = sup_b[:k].ravel()
            if cfg.has_terminal:
                p[slices["term_a"]] = sup_a[k].ravel()
                p[slices["term_b"]] = sup_b[k].ravel()

    def _layout_in(self, p: np.ndarray, slices: dict[str, slice]) -> KnotLayout:
        """A :class:`KnotLayout` whose parameter arrays are views into ``p`` (its own arrays for the rest)."""
        shapes = footstep_param_shapes(self.config)
        in_p = ("f_nominal", "f_target", "support_w", "cop_fixed", "cop_w", "limit_a", "limit_b",
                "limit_fixed", "limit_w") + (("fade_a", "fade_b", "fade_fixed", "fade_w")
                                             if self.adaptation.fade_reach else ())
        view = {name: p[slices[name]].reshape(shapes[name]) for name in in_p}
        n_k = self.config.horizon_knots + 1
        return KnotLayout(free=np.zeros(0, dtype=np.int64), support_variable=np.zeros(n_k, dtype=np.bool_),
                          cop_axes=np.zeros((n_k, 6)),
                          double_support=np.zeros(n_k, dtype=np.bool_),
                          support_a=np.zeros((n_k, 8, 2)), support_b=np.zeros((n_k, 8)), **view)

    def support_polygons(self) -> tuple[np.ndarray, np.ndarray]:
        """Support polygons (K+1, n_s, 2), (K+1, n_s) of the last packed reference's knots with the footsteps
        at their nominal places (as written into the QP's parameters; do not write into them): the
        reference's where every foot is fixed, the sliding sole or the midpoint rectangle of a double support
        (``StepAdaptation.double_support_region``; 8 rows, padded by repetition) elsewhere."""
        return self._nominal_support

    def moved_support_polygons(self, f_xy_w: np.ndarray, zmp_ref_w: np.ndarray
                               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`support_polygons` with the footsteps at ``f_xy_w`` (n_f, 2) [m]: each knot's support moves
        by d_k = sum_s w_ks (F_s - F_s^nom) (its offsets move, its normals stay); third, the ZMP reference
        ``zmp_ref_w`` (K+1, 2) moved by d_k, a point inside the moved polygon. Compiled:
        :func:`controller.mpc.step_kernels.adapted_supports_into`."""
        a, b = self._nominal_support
        lay = self.layout
        b_moved, interior = np.empty_like(b), np.empty((a.shape[0], 2))
        adapted_supports_into(lay.support_w, np.ascontiguousarray(f_xy_w, dtype=float), lay.f_nominal, a, b,
                              zmp_ref_w, b_moved, interior)
        return a, b_moved, interior

    def exact_rows(self, xi: np.ndarray, f_xy_w: np.ndarray) -> np.ndarray:
        """Exact eq. 9 rows g (2K+1, R) [m]: xi_0..xi_K against their knots' BoS, then xi_1..xi_K against
        the BoS of knots 0..K-1, with the footsteps at ``f_xy_w`` (:meth:`bos_margins`)."""
        return self.bos_margins(xi, f_xy_w)[2]

    def bos_margins(self, xi: np.ndarray, f_xy_w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact eq. 9 margins of the XCoM ``xi`` (K+1, 2) with the footsteps at ``f_xy_w``: MoS at each knot
        (K+1,), of xi_{k+1} against knot k's BoS (K,) [m], and the rows (2K+1, R) (:meth:`exact_rows`;
        the knots' CoP pairs affine in the footsteps, compiled:
        :func:`controller.mpc.step_kernels.bos_rows_into`)."""
        k, lay = self.config.horizon_knots, self.layout
        mos_all = np.empty(2 * k + 1)
        a_m, e_m, edges, hull = self._shape
        bos_rows_into(np.ascontiguousarray(xi, dtype=float), lay.cop_fixed, lay.cop_w, lay.cop_axes,
                      np.ascontiguousarray(f_xy_w, dtype=float), a_m, e_m, edges, hull, MIN_COP_DISTANCE_M,
                      self._xi_pts, self._cop_1, self._cop_2, self._pair_axes, self._rows, mos_all)
        return mos_all[: k + 1], mos_all[k + 1 :], self._rows.copy()

    def linearisation_error(self, rows: np.ndarray, problem: MpcProblem, numbers: QpNumbers, z: np.ndarray,
                            margin_m: float, s_mos: np.ndarray) -> float:
        """Largest |g - g_lin| [m] between exact rows (:meth:`exact_rows` at the QP's solution) and the QP's
        linearised rows there: A z minus the shifted bound u - g(0), minus the margin ``margin_m`` less the
        packed relaxation, plus the slack ``s_mos`` (K,) (``problem``: g_lin - s <= -margin + relax; A and u
        of ``numbers``, ``z`` the QP's
        solution): xi_k against the BoS of knot k, then of knot k - 1; at points with MoS >=
        -:data:`LINEARISATION_CHECK_DEPTH_M` whose test has the exact expansion (:attr:`steer` == 1, not
        the held axis of ``StepAdaptation.steer_depth_m``; compiled:
        ``step_kernels.bos_linearisation_error``)."""
        if self._mos_nonzeros is None or self._mos_nonzeros[0] is not problem:
            self._mos_nonzeros = problem, *_block_nonzeros(problem, problem.rows["mos"])
        return float(bos_linearisation_error(
            *self._mos_nonzeros[1:], numbers.a_nz, z, numbers.upper, problem.rows["mos"].start,
            self.config.horizon_knots, 2 if self.config.mos_intersample else 1,
            margin_m, self.mos_relax, s_mos, rows, LINEARISATION_CHECK_DEPTH_M, self.steer, self._lin_work))


def _block_nonzeros(problem: MpcProblem, rows: slice) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The nonzeros of A (fixed CSC pattern) in the rows ``rows``: their indices into A's nonzero values (in
    CSC order), their rows from ``rows.start`` and their columns (int64 each)."""
    index = np.flatnonzero((problem.a_indices >= rows.start) & (problem.a_indices < rows.stop))
    cols = np.repeat(np.arange(problem.n_var, dtype=np.int64), np.diff(problem.a_indptr))
    return index.astype(np.int64), problem.a_indices[index] - rows.start, cols[index]


def _unused_rollout(zmp_w: np.ndarray) -> np.ndarray:
    raise AssertionError("warm_up packs without a previous solution: no rollout")  # pragma: no cover


def warm_up(config: MpcProblemConfig, problem: MpcProblem, numbers: QpNumbers) -> None:
    """Compile (first run) or load from the on-disk cache every footstep kernel now, not in the first
    control period (the first solve of a walk paid for it: 0.1-0.2 s from the cache, about 30 s after a fresh
    install).
    Runs a throwaway :class:`StepNumbers` of ``config`` through a solve's calls (pack, its expansion rollout
    from a previous solution, adapted polygons, exact eq. 9 rows, linearisation error) on the reference of a
    default plan, with the layouts a solve passes;
    nothing of ``problem`` or ``numbers`` is written (``numbers`` is only read)."""
    from controller.mpc.from_plan import mpc_reference_from_plan
    from reference import GaitRequest, WalkerGeometry, plan

    the_plan = plan(GaitRequest(), WalkerGeometry())
    # a BoS with config.n_bos_rows edges: the diamond's 4, else an inscribed ellipse's (the same kernels)
    bos = dataclasses.replace(the_plan.bos_params, p=1.0 if config.n_bos_rows == 4 else 2.0)
    ref = mpc_reference_from_plan(the_plan, the_plan.footsteps[0].t_liftoff_s, config, bos_params=bos)
    steps = StepNumbers(config)
    p, slices = np.zeros(problem.params.size), problem.params.slices
    p[slices["margin"]] = config.mos_margin_m
    omega = ref.omega_rps(config.gravity_mps2)
    steps.pack(p, slices, ref, omega, None, _unused_rollout)
    k = config.horizon_knots
    # pack's expansion rollout from a previous solution (whose knot times and ZMPs are copies, writeable)
    held_zmps_into(ref.t_s.copy(), ref.t_s, ref.zmp_w[:k].copy(), steps._zmp_held)
    # the push detector's innovation against a previous solution (writeable copies, as MpcSolution's)
    xcom_innovation(np.zeros(4), float(ref.t_s[1]), ref.t_s.copy(), omega.copy(), ref.com_pos_w.copy(),
                    ref.com_vel_w.copy(), ref.zmp_w[:k].copy())
    xcom_into(np.zeros((k + 1, 4)), omega, steps._views[1])
    f_xy = steps.layout.f_nominal.copy()
    steps.moved_support_polygons(f_xy, ref.zmp_w)
    xi = ref.com_pos_w + ref.com_vel_w / omega[:, None]
    rows = steps.exact_rows(xi, f_xy)
    if "mos" in problem.rows:
        steps.linearisation_error(rows, problem, numbers, np.zeros(problem.n_var), config.mos_margin_m,
                                  np.zeros(k))
