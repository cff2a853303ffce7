"""The MPC's output: the planned CoM/ZMP/XCoM trajectory, margins, slacks and solver status."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from controller.mpc.model import lip_flow
from reference.errors import InvalidParameterError

__all__ = ["ComReference", "MpcSolution"]


class ComReference(NamedTuple):
    """Horizontal CoM reference for the whole-body QP at one instant (world frame); unpacks as
    ``pos, vel, acc = ...``.

    Attributes:
        pos_w (2,) [m]; vel_w (2,) [m/s]; acc_w (2,) [m/s^2] = omega^2 (c - zmp) (LIP).
    """

    pos_w: np.ndarray
    vel_w: np.ndarray
    acc_w: np.ndarray


@dataclass(frozen=True)
class MpcSolution:
    """One MPC solve. Arrays are in the world frame; knot k is at ``t_s[k]``.

    Attributes:
        t_s: knot times (K+1,) [s].
        omega_rps: LIP frequency at the knots (K+1,) [rad/s].
        com_pos, com_vel: planned CoM (K+1, 2) [m], [m/s] (knot 0 = the measured state).
        com_acc: LIP acceleration omega_k^2 (c_k - zmp_k) at the start of each interval (K, 2) [m/s^2].
        zmp: piecewise-constant ZMP on [t_k, t_{k+1}] (K, 2) [m].
        xcom: extrapolated CoM c + c_dot / omega (K+1, 2) [m].
        mos_m: margin of stability: signed distance of the XCoM to the unshrunk BoS polygon, positive
            inside (K+1,) [m] (min over half-planes with unit normals: exact inside, outside the largest
            half-plane violation).
        mos_interval_m: signed distance of the XCoM path over interval k (a straight segment under the
            LIP with a constant ZMP) to the BoS of knot k (K,) [m]; interval 0 starts at the measurement.
        zmp_margin_m: signed distance of the ZMP to the support polygon, positive inside (K,) [m].
        slack_zmp: ZMP slack per interval (K,) [m]; slack_mos: XCoM slack at knots 1..K (K,) [m];
            slack_terminal: terminal DCM slack [m]. Zero (to solver accuracy) when feasible.
        max_violation_m: largest violation of an active constraint (shrunk BoS for the MoS) [m].
        violated: names of the active constraints that the solution violates ("zmp", "mos", "terminal").
        status: "solved", "solved_inaccurate" (the solver met only its relaxed tolerances; the output is
            still dynamically exact and the ZMP inside), "violated:<names>" or "failed:<solver status>"
            (then ``fallback`` is True).
        solver_status: the solver's own status string.
        ok: solved, nothing violated, no fallback.
        fallback: the solver failed; the trajectory is the previous solution shifted in time (or the ZMP
            reference if there was none), re-simulated from the measured state.
        solve_time_us: wall time of the whole ``Mpc.solve`` call [us]; iterations: solver iterations.
        reference_time_us: wall time spent building the reference [us] (``MpcReference.build_time_us``:
            ``mpc_reference_from_plan``'s, 0 for a reference built otherwise), not in ``solve_time_us``.
        constraint_set: the active constraint set; mos_margin_m: the BoS shrink used [m].
        footsteps_xy_w: (n_adapted, 2) the adapted positions of the footsteps that were variables in this
            solve (``MpcProblemConfig.step_adaptation``), sole centres in the world frame [m]; (0, 2) when
            adaptation is off (and the reference positions of those footsteps on a fallback).
        footstep_indices: their indices in the plan's footstep list (``FootstepReference.indices``), same
            order; () when adaptation is off.
        bos_linearisation_error_m: with adaptation, the largest |g - g_lin| over the BoS rows at the
            solution: the exact eq. 9 rows (the BoS polygon) of the adapted CoPs against their linearisation
            in the QP (``controller.mpc.step_bos``), at XCoM points inside or at most 5 cm outside their BoS
            (``step_numbers.LINEARISATION_CHECK_DEPTH_M``) [m]; 0 without adaptation (exact BoS).
        mos_infeasible_tests: with ``StepAdaptation.mos_feasibility`` not "off", the number of eq. 9 tests
            (a knot's XCoM against one CoP pair) of this solve whose pair moves with the footsteps and
            whose rows no reachable footstep meets at the expansion XCoM (relaxed or dropped unless
            "report"); 0 otherwise. mos_least_violation_m: the largest such least violation [m].
    """

    t_s: np.ndarray
    omega_rps: np.ndarray
    com_pos: np.ndarray
    com_vel: np.ndarray
    com_acc: np.ndarray
    zmp: np.ndarray
    xcom: np.ndarray
    mos_m: np.ndarray
    mos_interval_m: np.ndarray
    zmp_margin_m: np.ndarray
    slack_zmp: np.ndarray
    slack_mos: np.ndarray
    slack_terminal: float
    max_violation_m: float
    violated: tuple[str, ...]
    status: str
    solver_status: str
    ok: bool
    fallback: bool
    solve_time_us: float
    iterations: int
    constraint_set: str
    mos_margin_m: float
    reference_time_us: float = 0.0
    footsteps_xy_w: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    footstep_indices: tuple[int, ...] = ()
    bos_linearisation_error_m: float = 0.0
    mos_infeasible_tests: int = 0
    mos_least_violation_m: float = 0.0

    def com_reference_at(self, t_s: float) -> ComReference:
        """CoM position, velocity, acceleration at time ``t_s`` [s] from the exact LIP flow (``lip_flow``).

        Meant for the first interval (the whole-body QP runs between two MPC solves); later times follow the
        planned piecewise-constant ZMP. Raises :class:`InvalidParameterError` outside [t_0, t_K].
        """
        t = float(t_s)
        t_knots = self.t_s
        if not (math.isfinite(t) and t_knots[0] - 1e-12 <= t <= t_knots[-1] + 1e-12):
            raise InvalidParameterError("t_s", t_s, f"a time in [{t_knots[0]}, {t_knots[-1]}] s")
        k = min(max(int(t_knots.searchsorted(t, side="right")) - 1, 0), self.zmp.shape[0] - 1)
        pos, vel, acc = lip_flow(self.com_pos[k], self.com_vel[k], self.zmp[k], float(self.omega_rps[k]),
                                 max(t - float(t_knots[k]), 0.0))
        return ComReference(pos_w=pos, vel_w=vel, acc_w=acc)
