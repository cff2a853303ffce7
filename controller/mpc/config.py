"""Configuration of the LIP MPC, in two parts: the problem (what optimum is asked for) and the solver (how it
is found). ``MpcConfig(problem=MpcProblemConfig(...), solver=MpcSolverConfig(...))``; all SI.

The split is by effect: every field of :class:`MpcProblemConfig` changes the QP's optimum (horizon, knots,
weights, constraints, margins); no field of :class:`MpcSolverConfig` does beyond solver tolerance
(formulation, backend, active-set reuse, iteration limits, tolerances).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from controller.mpc.footsteps import StepAdaptation
from reference.constants import GRAVITY_MPS2
from reference.errors import InvalidParameterError
from reference.validation import check_positive

__all__ = [
    "BACKENDS",
    "CONSTRAINT_SETS",
    "FORMULATIONS",
    "KNOT_ALIGNMENTS",
    "MpcConfig",
    "MpcProblemConfig",
    "MpcSolverConfig",
    "check_problem_config",
]

#: QP formulations (see ``MpcSolverConfig.formulation``).
FORMULATIONS: tuple[str, ...] = ("auto", "sparse", "condensed")

#: Constraint sets for constraint studies; each adds to the previous one.
CONSTRAINT_SETS: tuple[str, ...] = ("none", "zmp", "zmp+mos", "zmp+mos+terminal")

#: ``"contacts"``: the global grid k*dt with the plan's contact events (lift-offs, touchdowns) as knots, the
#: grid point nearest each taken out (every interval in one contact phase, ``knots.knot_times``); ``"grid"``:
#: knots on the global grid k*dt (first interval shorter, knots stay on the plan's contact switches only when
#: step times are multiples of dt); ``"relative"``: knots at t0 + k*dt.
KNOT_ALIGNMENTS: tuple[str, ...] = ("contacts", "grid", "relative")

#: ``"casadi:<plugin>"``: the QP matrices through ``casadi.conic`` called on zero-copy buffers (daqp: dual
#: active set, needs the positive definite Hessian that ``slack_quadratic_weight`` gives; qpOASES: hot
#: start); ``"osqp"``: OSQP called directly on the CasADi-generated sparse matrices (fixed pattern,
#: update + warm start; use it with ``formulation="sparse"``). One class each in ``controller.mpc.backends``.
BACKENDS: tuple[str, ...] = ("casadi:daqp", "casadi:qpoases", "osqp", "casadi:osqp", "casadi:highs")


def _check_ints(obj: object, names: tuple[str, ...], minimum: int) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise InvalidParameterError(name, value, f"an integer >= {minimum}")


def _check_bools(obj: object, names: tuple[str, ...]) -> None:
    for name in names:
        if not isinstance(getattr(obj, name), bool):
            raise InvalidParameterError(name, getattr(obj, name), "a bool")


@dataclass(frozen=True)
class MpcProblemConfig:
    """The MPC's QP: horizon, knots, cost weights, constraint set and margins. Validated on construction.

    Attributes:
        horizon_knots: number K of ZMP intervals in the horizon (K+1 state knots).
        dt_s: nominal knot spacing [s]; the horizon is K*dt_s (default 1.6 s).
        knot_alignment: one of :data:`KNOT_ALIGNMENTS` (used by ``mpc_reference_from_plan``); the default
            ``"contacts"`` puts knots on the contact events, so the eq. 9 BoS and the support polygon of
            each interval are those of the one contact phase it lies in.
        min_first_interval_s: with grid alignment, the first knot after t0 is at least this far [s].
        constraint_set: one of :data:`CONSTRAINT_SETS`.
        mos_margin_m: the eq. 9 BoS is shrunk by this margin for the XCoM constraint [m]; may be changed
            per solve (it is a QP parameter).
        mos_intersample: also keep the XCoM of knot k inside the BoS of knot k-1, which makes the XCoM
            stay inside over the whole interval when the BoS only changes at knots (see ``problem``).
        gravity_mps2: g in omega^2 = (g + z_ddot) / z [m/s^2].
        w_com_pos: weight on CoM position error [1/m^2]; w_com_vel on velocity error [s^2/m^2];
            w_zmp on ZMP-reference error [1/m^2]; w_zmp_rate on ZMP changes between intervals [1/m^2];
            w_terminal_scale multiplies the position/velocity weights at the last knot.
        slack_weight_zmp, slack_weight_mos, slack_weight_terminal: exact L1 penalties on the slacks
            [1/m]; large so that a feasible problem keeps its constraints hard; the ZMP one is the largest
            because a ZMP outside the support is physically impossible.
        slack_quadratic_weight: small quadratic term on the slacks [1/m^2] so the Hessian is positive
            definite (dense active-set solvers such as daqp reject a semidefinite one); it keeps the L1
            penalty exact.
        n_support_rows, n_bos_rows: half-plane rows of each support polygon / BoS (fixed sparsity); 4
            BoS rows are exact for the p = 1 diamond (more for p > 1, an inscribed polygon).
        step_adaptation: the next footsteps' (x, y) as decision variables (``controller.mpc.footsteps``;
            needs ``MpcReference.footsteps``, 8+ support rows, and 4 BoS rows for the p = 1 diamond or an
            even number for p > 1: the rows of the polygon ``reference.bos.bos_edges`` inscribes, whose CoPs
            move with the footsteps); None (default): fixed footsteps. Works with every constraint set.
    """

    horizon_knots: int = 16
    dt_s: float = 0.1
    knot_alignment: str = "contacts"
    min_first_interval_s: float = 0.005
    constraint_set: str = "zmp+mos"
    mos_margin_m: float = 0.01
    mos_intersample: bool = True
    gravity_mps2: float = GRAVITY_MPS2
    w_com_pos: float = 10.0
    w_com_vel: float = 1.0
    w_zmp: float = 1.0
    w_zmp_rate: float = 1.0
    w_terminal_scale: float = 10.0
    slack_weight_zmp: float = 1.0e5
    slack_weight_mos: float = 1.0e3
    slack_weight_terminal: float = 1.0e3
    slack_quadratic_weight: float = 1.0
    n_support_rows: int = 8
    n_bos_rows: int = 4
    step_adaptation: StepAdaptation | None = None

    def __post_init__(self) -> None:
        for name in ("n_support_rows", "n_bos_rows"):
            value = getattr(self, name)
            if isinstance(value, int) and not isinstance(value, bool) and value < 4:
                raise InvalidParameterError(name, value, "an integer >= 4 (a rectangle; the diamond BoS)")
        _check_ints(self, ("horizon_knots", "n_support_rows", "n_bos_rows"), 1)
        for name in ("dt_s", "gravity_mps2", "min_first_interval_s"):
            check_positive(name, getattr(self, name))
        for name in ("mos_margin_m", "w_com_pos", "w_com_vel", "w_zmp", "w_zmp_rate", "w_terminal_scale",
                     "slack_weight_zmp", "slack_weight_mos", "slack_weight_terminal",
                     "slack_quadratic_weight"):
            check_positive(name, getattr(self, name), allow_zero=True)
        if self.w_zmp + self.w_zmp_rate <= 0.0:
            raise InvalidParameterError("w_zmp", self.w_zmp,
                                        "w_zmp + w_zmp_rate > 0 (the ZMP must be regularised)")
        if self.min_first_interval_s >= self.dt_s:
            raise InvalidParameterError("min_first_interval_s", self.min_first_interval_s,
                                        f"a duration < dt_s={self.dt_s}")
        if self.constraint_set not in CONSTRAINT_SETS:
            raise InvalidParameterError("constraint_set", self.constraint_set, f"one of {CONSTRAINT_SETS}")
        if self.knot_alignment not in KNOT_ALIGNMENTS:
            raise InvalidParameterError("knot_alignment", self.knot_alignment, f"one of {KNOT_ALIGNMENTS}")
        if self.step_adaptation is not None:
            if not isinstance(self.step_adaptation, StepAdaptation):
                raise InvalidParameterError("step_adaptation", self.step_adaptation,
                                            "a StepAdaptation or None")
            if self.n_support_rows < 8:
                raise InvalidParameterError("n_support_rows", self.n_support_rows,
                                            ">= 8 with step_adaptation (the sliding sole has 8 edges)")
            if isinstance(self.n_bos_rows, int) and self.n_bos_rows % 2:
                raise InvalidParameterError("n_bos_rows", self.n_bos_rows,
                                            "an even number with step_adaptation (4 for the diamond; the "
                                            "point-symmetric polygon of p > 1)")
        _check_bools(self, ("mos_intersample",))

    @property
    def horizon_s(self) -> float:
        """Nominal horizon length K*dt [s]."""
        return self.horizon_knots * self.dt_s

    @property
    def has_zmp(self) -> bool:
        """The ZMP-in-support-polygon constraint is active."""
        return self.constraint_set != "none"

    @property
    def has_mos(self) -> bool:
        """The XCoM-in-shrunk-BoS (eq. 9) constraint is active."""
        return "mos" in self.constraint_set

    @property
    def adapts_steps(self) -> bool:
        """The next footsteps are decision variables (``step_adaptation`` set)."""
        return self.step_adaptation is not None

    @property
    def has_terminal(self) -> bool:
        """The terminal DCM constraint (XCoM at the last knot inside the last support polygon) is active."""
        return "terminal" in self.constraint_set


@dataclass(frozen=True)
class MpcSolverConfig:
    """How the MPC's QP is transcribed and solved. Validated on construction.

    Attributes:
        formulation: one of :data:`FORMULATIONS`: "sparse" keeps the states as variables with the exact
            LIP as equality rows (constant Hessian; the active-set solve is a banded LU, linear in K);
            "condensed" eliminates them (c_k = Phi_k x0 + Gamma_k U; a smaller, dense QP whose Hessian
            depends on omega and the knot times; dense LU, cubic in K but faster for short horizons);
            "auto": condensed up to ``sparse_above_knots`` knots, sparse above (measured crossover,
            ``bench/mpc.py --full``).
        sparse_above_knots: the "auto" switch (horizons with more knots use the sparse form).
        slack_bounds_as_rows: s >= 0 as constraint rows (needed by OSQP, which has no variable bounds)
            or as variable bounds; None = rows for ``backend="osqp"`` only.
        backend: one of :data:`BACKENDS`.
        reuse_active_set: first try the previous solve's active set, accepted only if the KKT conditions
            of the new QP hold (``controller.mpc.backends.ActiveSetFirst``); the backend runs otherwise
            (CasADi backends, slack bounds as variable bounds).
        active_set_max_changes: when the previous active set is not certified, change it one constraint at
            a time (``controller.mpc.active_set.repair_active_set``) up to this many times before running
            the backend (0: reuse only the unchanged set). Only speed depends on it: what is accepted is
            KKT-certified, i.e. the QP's unique optimum.
        cold_start_max_changes: the sparse form, without a previous active set (first solve, after a
            failure or ``reset``), first repairs the guess "no row active, slacks at 0" up to this many
            times (daqp needs its slower proximal iterations for the sparse form's semidefinite Hessian).
        max_iter: iteration limit of the backend (daqp iterations, qpOASES working-set recalculations,
            OSQP iterations).
        eps_abs, eps_rel, polish, check_termination: OSQP settings (ADMM tolerances; the
            returned ZMP is afterwards pulled into its support polygon and the states re-simulated
            exactly, so solver residuals never reach the output).
        violation_tol_m: a constraint violated by more than this is reported as violated [m]; it covers
            the solver tolerance.
    """

    formulation: str = "auto"
    sparse_above_knots: int = 24
    slack_bounds_as_rows: bool | None = None
    backend: str = "casadi:daqp"
    reuse_active_set: bool = True
    active_set_max_changes: int = 8
    cold_start_max_changes: int = 64
    max_iter: int = 1000
    eps_abs: float = 1.0e-4
    eps_rel: float = 1.0e-4
    polish: bool = False
    check_termination: int = 5
    violation_tol_m: float = 2.0e-4

    def __post_init__(self) -> None:
        _check_ints(self, ("max_iter", "check_termination", "sparse_above_knots"), 1)
        _check_ints(self, ("active_set_max_changes", "cold_start_max_changes"), 0)
        for name in ("eps_abs", "eps_rel", "violation_tol_m"):
            check_positive(name, getattr(self, name))
        if self.formulation not in FORMULATIONS:
            raise InvalidParameterError("formulation", self.formulation, f"one of {FORMULATIONS}")
        if self.backend not in BACKENDS:
            raise InvalidParameterError("backend", self.backend, f"one of {BACKENDS}")
        if self.backend == "osqp" and self.slack_bounds_as_rows is False:
            raise InvalidParameterError("slack_bounds_as_rows", False, "True or None with backend='osqp'")
        if self.slack_bounds_as_rows not in (None, True, False):
            raise InvalidParameterError("slack_bounds_as_rows", self.slack_bounds_as_rows, "None or a bool")
        _check_bools(self, ("polish", "reuse_active_set"))

    @property
    def slack_rows(self) -> bool:
        """Slack bounds s >= 0 are constraint rows (resolves ``slack_bounds_as_rows=None``)."""
        if self.slack_bounds_as_rows is None:
            return self.backend == "osqp"
        return self.slack_bounds_as_rows

    @property
    def reuses_active_set(self) -> bool:
        """The KKT-certified active-set path runs first: it needs rows with upper bounds only (or
        equalities: the sparse form's dynamics) and variables with lower bounds only, i.e. the slack
        bounds as variable bounds, and a backend that reports the bound multipliers (not direct OSQP)."""
        return self.reuse_active_set and self.backend != "osqp" and not self.slack_rows

    def qp_form(self, horizon_knots: int) -> str:
        """"sparse" or "condensed" for a horizon of ``horizon_knots`` (resolves ``formulation="auto"``)."""
        if self.formulation == "auto":
            return "sparse" if horizon_knots > self.sparse_above_knots else "condensed"
        return self.formulation


def check_problem_config(config: object) -> None:
    """Raise unless ``config`` is an :class:`MpcProblemConfig` (what the knot grid and the references
    read; a whole :class:`MpcConfig` is named as the mistake it usually is)."""
    if not isinstance(config, MpcProblemConfig):
        raise InvalidParameterError("config", type(config).__name__,
                                    "an MpcProblemConfig (MpcConfig.problem)")


@dataclass(frozen=True)
class MpcConfig:
    """Tuning of :class:`controller.mpc.Mpc`: the problem and the solver.

    Attributes:
        problem: :class:`MpcProblemConfig` (horizon, weights, constraints; what ``build_problem``,
            ``knot_times`` and ``mpc_reference_from_plan`` read).
        solver: :class:`MpcSolverConfig` (formulation, backend, active-set reuse, tolerances).
    """

    problem: MpcProblemConfig = field(default_factory=MpcProblemConfig)
    solver: MpcSolverConfig = field(default_factory=MpcSolverConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.problem, MpcProblemConfig):
            raise InvalidParameterError("problem", self.problem, "an MpcProblemConfig")
        if not isinstance(self.solver, MpcSolverConfig):
            raise InvalidParameterError("solver", self.solver, "an MpcSolverConfig")

    @property
    def qp_form(self) -> str:
        """"sparse" or "condensed" for this horizon (``MpcSolverConfig.qp_form``)."""
        return self.solver.qp_form(self.problem.horizon_knots)
