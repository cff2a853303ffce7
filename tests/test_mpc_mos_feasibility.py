"""``StepAdaptation.mos_feasibility``: the least violation of an eq. 9 test over the reachable footsteps
(``controller.mpc.step_kernels.least_violations_into``), on hand-checked single-support cases.

The case: the stance sole at the origin (yaw 0), the swing foot (the one footstep variable) stepping to its
left within the reach box x in [-0.2, 0.4] m, y in [0.1, 0.45] m (no crossing), the pair (stance CoP,
touchdown), the diamond a = e = 0.05 m, no margin.
"""

from __future__ import annotations

import numpy as np
import pytest

from controller.mpc import Mpc, MpcConfig, MpcProblemConfig, StepAdaptation
from controller.mpc.step_bos import MIN_COP_DISTANCE_M
from controller.mpc.step_kernels import (
    INACTIVE_ROW_M,
    edge_rows_into,
    feasibility_into,
    least_violations_into,
)
from controller.mpc.step_numbers import FEASIBILITY_GRID, FEASIBILITY_REFINE
from reference import StepLimits
from reference.bos import DIAMOND_EDGES
from reference.errors import InvalidParameterError

A_M = E_M = 0.05
FORWARD_M, BACKWARD_M, MIN_WIDTH_M, MAX_WIDTH_M = 0.4, 0.2, 0.1, 0.45


def _least_violation(xi_w: tuple[float, float], f_lin_w: tuple[float, float], *, moves: bool = True) -> float:
    """v* [m] of the XCoM ``xi_w`` against (stance CoP at 0, touchdown F) over the reach box; ``f_lin_w``
    the expansion point; ``moves`` False: the touchdown is not a variable (the pair is fixed at f_lin)."""
    n_knots = 1
    xi_lin = np.zeros((n_knots + 1, 2))
    xi_lin[1] = xi_w
    cop_fixed = np.zeros((n_knots + 1, 2, 2))
    cop_w = np.zeros((n_knots + 1, 2, 1))
    if moves:
        cop_w[1, 1, 0] = 1.0  # the second CoP of knot 1's pair is the footstep variable
    else:
        cop_fixed[1, 1] = f_lin_w
    limit_a = np.array([[[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]])
    limit_b = np.array([[FORWARD_M, BACKWARD_M, MAX_WIDTH_M, -MIN_WIDTH_M]])
    out = np.full((n_knots, 1), np.nan)
    least_violations_into(xi_lin, cop_fixed, cop_w, np.zeros((n_knots + 1, 6)),
                          np.array([f_lin_w], dtype=float), np.zeros((1, 2)), np.zeros((1, 1)), limit_a,
                          limit_b, A_M, E_M, DIAMOND_EDGES, np.zeros(3), MIN_COP_DISTANCE_M,
                          np.zeros((n_knots, 1, 4)), FEASIBILITY_GRID, FEASIBILITY_REFINE, out)
    return float(out[0, 0])


def _violation(xi_w: tuple[float, float], touchdown_w: tuple[float, float]) -> float:
    """max of the exact eq. 9 rows of ``xi_w`` against (0, ``touchdown_w``) [m] (> 0: outside)."""
    rows = np.empty((1, 4))
    edge_rows_into(np.array([xi_w], dtype=float), np.zeros((1, 2)), np.array([touchdown_w], dtype=float),
                   np.zeros((1, 6)), A_M, E_M, DIAMOND_EDGES, np.zeros(3), MIN_COP_DISTANCE_M, rows)
    return float(rows.max())


def test_an_xcom_the_swing_foot_can_cover_is_not_relaxed() -> None:
    """XCoM 0.15 m to the swing side of the stance CoP: the expansion point (touchdown 0.3 m ahead, 0.2 m
    out) leaves it 4.4 cm outside its diamond, but a touchdown straight out (e.g. (0, 0.2): the XCoM on the
    axis, 0.05 m from the diamond's centre along it, inside the half-length 0.15 m) covers it: v* = 0."""
    xi, f_lin = (0.0, 0.15), (0.3, 0.2)
    assert _violation(xi, f_lin) > 0.04  # infeasible at the expansion point: the search ran
    assert _violation(xi, (0.0, 0.2)) < 0.0
    assert _least_violation(xi, f_lin) == 0.0
    assert _least_violation(xi, (0.0, 0.3)) == 0.0  # feasible at the expansion point


def test_an_xcom_beyond_the_stance_foot_needs_a_crossing_step_and_is_relaxed() -> None:
    """XCoM 0.15 m to the stance side (away from the swing side): no touchdown without crossing covers it.
    Best: the touchdown straight out at the widest, (0, 0.45): on the axis, |along| = 0.15 + 0.225 from the
    centre, b = 0.225 + 0.05 = 0.275, so N = 0.375 / 0.275 - 1 = 0.1 / 0.275 and the row distance is
    N / sqrt(1/a^2 + 1/b^2) = 0.1 / sqrt(400 * 0.275^2 + 1) = 0.1 / sqrt(31.25) = 0.0178885 m."""
    xi = (0.0, -0.15)
    hand = 0.1 / np.sqrt(31.25)
    assert _violation(xi, (0.0, MAX_WIDTH_M)) == pytest.approx(hand, abs=1e-12)
    v_star = _least_violation(xi, (0.3, 0.2))
    assert v_star == pytest.approx(hand, abs=2e-5)  # the compass search ends within 0.15 mm of x = 0
    assert v_star >= hand - 1e-12  # an upper bound of the minimum: a reachable touchdown's violation
    for touchdown in [(x, y) for x in np.linspace(-0.2, 0.4, 13) for y in np.linspace(0.1, 0.45, 8)]:
        assert _violation(xi, touchdown) >= hand - 1e-12  # no reachable touchdown does better


@pytest.mark.parametrize("mode", [1, 2])  # "relax", "drop"
def test_a_least_violation_within_the_tolerance_keeps_the_rows(mode: int) -> None:
    """``StepAdaptation.mos_feasibility_tolerance_m``: the crossing-step case above (v* = 1.79 cm) against
    a tolerance of 2 cm keeps its rows as they are (the ZMP is left to correct it); against 1 cm (and 0)
    "relax" relaxes every row by v*, "drop" switches them off; v* is reported either way."""
    xi_lin = np.array([[0.0, 0.0], [0.0, -0.15]])
    cop_fixed, cop_w = np.zeros((2, 2, 2)), np.zeros((2, 2, 1))
    cop_w[1, 1, 0] = 1.0
    limit_a = np.array([[[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]])
    limit_b = np.array([[FORWARD_M, BACKWARD_M, MAX_WIDTH_M, -MIN_WIDTH_M]])
    hand = 0.1 / np.sqrt(31.25)
    for tol, kept in ((0.02, True), (0.01, False), (0.0, False)):
        relax, bound, least = np.zeros((1, 1, 4)), np.zeros((1, 1, 4)), np.zeros((1, 1))
        n, worst = feasibility_into(xi_lin, cop_fixed, cop_w, np.zeros((len(cop_fixed), 6)),
                                    np.array([[0.3, 0.2]]), np.zeros((1, 2)), np.zeros((1, 1)), limit_a,
                                    limit_b, A_M, E_M, DIAMOND_EDGES, np.zeros(3), MIN_COP_DISTANCE_M, 0.0,
                                    mode, FEASIBILITY_GRID, FEASIBILITY_REFINE, relax, bound, least, tol)
        assert (n, worst) == (1, pytest.approx(hand, abs=2e-5))
        want = 0.0 if kept else (worst if mode == 1 else INACTIVE_ROW_M)
        np.testing.assert_allclose(relax[0, 0], want, rtol=0, atol=1e-15)
        np.testing.assert_allclose(bound[0, 0], -want, rtol=0, atol=1e-15)


def test_a_pair_that_moves_with_no_footstep_keeps_its_rows() -> None:
    """The same infeasible XCoM against a fixed pair: nothing to relax (the ZMPs' to meet)."""
    assert _least_violation((0.0, -0.15), (0.3, 0.2), moves=False) == 0.0


def test_the_mode_is_checked_and_report_leaves_the_qp_alone() -> None:
    """"report" computes v* and changes no number of the QP: its solves equal "off"'s to the bit, and it
    counts infeasible tests once the measured CoM velocity is kicked by 0.5 m/s sideways."""
    from lip_gait import LipGait

    limits = StepLimits(max_forward_m=0.4, max_backward_m=0.2, min_width_m=0.1, max_width_m=0.45)
    with pytest.raises(InvalidParameterError, match="mos_feasibility"):
        StepAdaptation(limits=limits, mos_feasibility="on")
    gait = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
    mpcs = [Mpc(MpcConfig(problem=MpcProblemConfig(
        step_adaptation=StepAdaptation(limits=limits, mos_feasibility=mode)))) for mode in ("off", "report")]
    s0 = gait.sample(1.7)
    pos, vel = s0["com_pos_w"][0], s0["com_vel_w"][0]
    counted = 0
    for j in range(40):
        t = 1.7 + j * 0.01
        ref = gait.mpc_reference(t, mpcs[0].config.problem, {})
        kick = np.array([0.0, 0.5]) if j >= 10 else np.zeros(2)
        sols = [mpc.solve(pos, vel + kick, ref) for mpc in mpcs]
        assert not sols[0].fallback
        np.testing.assert_array_equal(mpcs[0]._p, mpcs[1]._p)
        np.testing.assert_array_equal(sols[0].zmp, sols[1].zmp)
        np.testing.assert_array_equal(sols[0].footsteps_xy_w, sols[1].footsteps_xy_w)
        assert sols[0].mos_infeasible_tests == 0
        assert (sols[1].mos_infeasible_tests > 0) == (sols[1].mos_least_violation_m > 0)
        counted += sols[1].mos_infeasible_tests
    assert counted > 0
