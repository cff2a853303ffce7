"""``StepAdaptation.mos_tests = "capture"``: which eq. 9 tests keep their rows
(``controller.mpc.step_kernels.capture_scope_into``), on hand-built one-knot cases.

The case: one knot in single support on a Talos-sized sole (0.21 x 0.13 m, centre at the origin, yaw 0)
whose polygon is the knot's support, the MoS margin 1 cm, two footstep slots. A test is a capture test
when its pair is (fixed stance CoP, the first slot's touchdown) or has no variable, and its XCoM is
outside the support shrunk by the margin.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

import numpy as np
import pytest
from lip_gait import LipGait

from controller.mpc import Mpc, MpcConfig, MpcProblemConfig, StepAdaptation
from controller.mpc.from_plan import mpc_reference_from_plan
from controller.mpc.model import lip_flow
from controller.mpc.step_bos import MIN_COP_DISTANCE_M
from controller.mpc.step_kernels import INACTIVE_ROW_M, capture_scope_into, edge_rows_into
from reference import GaitRequest, StepLimits, WalkerGeometry, plan
from reference.bos import DIAMOND_EDGES
from reference.errors import InvalidParameterError

HALF_LENGTH_M, HALF_WIDTH_M, MARGIN_M = 0.105, 0.065, 0.01
#: the relaxation a row has before the scope (from the reference, mos_from_reference) [m]
RELAX_M = 0.02
#: the closed-loop LIP of the push detector's test (as ``tests/test_mpc_step_numbers.py``'s)
GAIT = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
ADAPT = StepAdaptation(limits=StepLimits(max_forward_m=0.4, max_backward_m=0.2, min_width_m=0.1,
                                         max_width_m=0.45), w_footstep=100.0)
PERIOD_S = 0.01


def _scope(xi_w: tuple[float, float], moving: dict[tuple[int, int], float], *,
           shift_w: tuple[float, float] = (0.0, 0.0), relax_m: float = RELAX_M) -> tuple[int, np.ndarray]:
    """(number switched off, the test's 4 relaxations [m]) of the XCoM ``xi_w`` against knot 1's pair whose
    CoP i moves with slot s by weight ``moving[(i, s)]``; ``shift_w``: slot 0 at f_lin moved from its
    nominal place by this, the support polygon moving with slot 0 (weight 1) if it is nonzero."""
    xi_lin = np.array([[0.0, 0.0], xi_w])
    cop_w = np.zeros((2, 2, 2))
    for (i, s), w in moving.items():
        cop_w[1, i, s] = w
    normals = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    sup_a = np.repeat(normals[None], 2, axis=0)
    sup_b = np.repeat(np.array([[HALF_LENGTH_M, HALF_LENGTH_M, HALF_WIDTH_M, HALF_WIDTH_M]]), 2, axis=0)
    support_w = np.zeros((2, 2))
    f_nominal = np.zeros((2, 2))
    f_lin = f_nominal.copy()
    if shift_w != (0.0, 0.0):
        support_w[1, 0] = 1.0
        f_lin[0] = shift_w
    relax = np.full((1, 1, 4), relax_m)
    bound = MARGIN_M - relax
    n = capture_scope_into(xi_lin, cop_w, sup_a, sup_b, support_w, f_lin, f_nominal, MARGIN_M, relax, bound)
    np.testing.assert_array_equal(bound, MARGIN_M - relax)  # the bounds follow the relaxation
    return int(n), relax[0, 0].copy()


def test_an_xcom_over_the_heel_is_captured_by_the_stance_foot() -> None:
    """XCoM 9 cm behind the stance sole's centre (1.5 cm inside its heel, beyond the shrunk diamond's tip, at
    most 3.8 cm beyond a CoP: ``test_the_shrunk_diamond_of_a_long_pair_leaves_out_its_cops``): capturable
    without a step, the test is switched off; 10 cm behind (0.5 cm inside, within the margin) and 20 cm behind
    (outside) it is a capture test and keeps its rows."""
    touchdown = {(1, 0): 1.0}  # (fixed stance CoP, touchdown of slot 0): eq. 9's pair
    n, relax = _scope((-0.09, 0.0), touchdown)
    assert n == 1
    np.testing.assert_allclose(relax, RELAX_M + INACTIVE_ROW_M, rtol=0, atol=1e-12)
    for xi in ((-0.10, 0.0), (-0.20, 0.0), (0.0, 0.06)):
        n, relax = _scope(xi, touchdown)
        assert n == 0, xi
        np.testing.assert_array_equal(relax, RELAX_M)


def test_pairs_on_a_stance_not_yet_landed_are_switched_off() -> None:
    """XCoM outside the support (20 cm behind): the pair (slot 0 as stance, slot 1's touchdown), a pair with
    only slot 1 (the footsteps after the last variable move with it) and a pair whose two CoPs move with
    slot 0 are not capture tests; a pair with no variable keeps its rows (the ZMPs' to meet)."""
    xi = (-0.20, 0.0)
    for moving in ({(0, 0): 1.0, (1, 1): 1.0}, {(1, 1): 1.0}, {(0, 0): 1.0, (1, 0): 1.0}):
        assert _scope(xi, moving)[0] == 1, moving
    assert _scope(xi, {})[0] == 0


def test_the_support_moves_with_its_footstep_and_an_off_test_is_left_alone() -> None:
    """The support of a variable foot moved 0.3 m forward at the expansion point: an XCoM at x = 0.25 m is
    inside it (switched off) but outside the nominal one (kept); a test already off (relaxed by
    INACTIVE_ROW_M, e.g. by mos_feasibility = "drop") is not counted again."""
    touchdown = {(1, 0): 1.0}
    assert _scope((0.25, 0.0), touchdown, shift_w=(0.3, 0.0))[0] == 1
    assert _scope((0.25, 0.0), touchdown)[0] == 0
    n, relax = _scope((-0.09, 0.0), touchdown, relax_m=INACTIVE_ROW_M + RELAX_M)
    assert n == 0
    np.testing.assert_array_equal(relax, INACTIVE_ROW_M + RELAX_M)


def test_the_scope_is_checked() -> None:
    limits = StepLimits(max_forward_m=0.4, max_backward_m=0.2, min_width_m=0.1, max_width_m=0.45)
    assert StepAdaptation(limits=limits).mos_tests == "capture_when_pushed"
    with pytest.raises(InvalidParameterError, match="mos_tests"):
        StepAdaptation(limits=limits, mos_tests="near")


def _closed_loop_lip(adapt: StepAdaptation, kick_mps: tuple[float, float], kick_at_s: float = 2.2,
                     n_solves: int = 80) -> tuple[Mpc, list[tuple[float, float, bool]]]:
    """A step-adapting MPC closing the loop on its own LIP (``tests/lip_gait.LipGait``, 10 ms periods, the
    first ZMP of each solve held), the CoM velocity kicked by ``kick_mps`` at ``kick_at_s``: per solve
    (t [s], ``StepNumbers.xcom_rate_mps`` [m/s], ``StepNumbers.pushed``)."""
    mpc = Mpc(MpcConfig(problem=MpcProblemConfig(step_adaptation=adapt)))
    s0 = GAIT.sample(1.7)
    pos, vel = s0["com_pos_w"][0], s0["com_vel_w"][0]
    moved: dict[int, np.ndarray] = {}
    out = []
    for j in range(n_solves):
        t = 1.7 + j * PERIOD_S
        if abs(t - kick_at_s) < 1e-9:
            vel = vel + np.asarray(kick_mps)
        ref = GAIT.mpc_reference(t, mpc.config.problem, moved)
        sol = mpc.solve(pos, vel, ref)
        assert not sol.fallback, sol.status
        out.append((t, mpc._steps.xcom_rate_mps, mpc._steps.pushed))
        moved.update(zip(sol.footstep_indices, sol.footsteps_xy_w, strict=True))
        pos, vel, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], PERIOD_S)
    return mpc, out


def _plan_closed_loop(adapt: StepAdaptation, n_solves: int) -> Iterator[Mpc]:
    """A step-adapting MPC closing the loop on its own LIP along the default plan (which has double
    supports, unlike :data:`GAIT`), from 0.2 s before the first touchdown, 10 ms periods, the first ZMP of
    each solve held, the CoM velocity kicked 0.3 m/s sideways before the 31st solve: the MPC after each
    solve (none falls back)."""
    mpc = Mpc(MpcConfig(problem=MpcProblemConfig(step_adaptation=adapt)))
    the_plan = plan(GaitRequest(), WalkerGeometry())
    t0 = the_plan.footsteps[0].t_touchdown_s - 0.2
    s0 = the_plan.sample(t0)
    pos, vel = s0.com_w[0, :2], s0.com_vel_w[0, :2]
    for j in range(n_solves):
        if j == 30:
            vel = vel + np.array([0.0, 0.3])
        sol = mpc.solve(pos, vel, mpc_reference_from_plan(the_plan, t0 + j * PERIOD_S, mpc.config.problem))
        assert not sol.fallback, sol.status
        yield mpc
        pos, vel, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], PERIOD_S)


def test_the_push_detector_sees_a_kick_and_not_its_own_lip() -> None:
    """``mos_tests = "capture_when_pushed"`` on the MPC's own LIP: without a kick the measured XCoM is the
    previous solve's exact prediction, the departure rate is 0 to round-off (< 1e-9 m/s) and the gate never
    opens; a 0.3 m/s sideways kick at 2.2 s moves the XCoM by dv / omega off the prediction in one 10 ms
    period, which the 50 ms window averages to (dv / omega) / 0.05 s [m/s] at the kick's solve (to 1e-9: the
    window holds the kick's period and four exact ones), above the 0.6 m/s threshold: the gate opens
    there and stays open (latched: the detector stops); ``Mpc.reset`` re-arms it."""
    adapt = dataclasses.replace(ADAPT, mos_tests="capture_when_pushed")
    _, quiet = _closed_loop_lip(adapt, (0.0, 0.0), n_solves=60)
    assert max(r for _, r, _ in quiet) < 1e-9
    assert not any(p for *_, p in quiet)
    kick = 0.3
    mpc, kicked = _closed_loop_lip(adapt, (0.0, kick))
    omega = np.sqrt(GAIT.gravity_mps2 / GAIT.com_height_m)
    i = next(j for j, (t, *_) in enumerate(kicked) if abs(t - 2.2) < 1e-9)
    assert kicked[i][1] == pytest.approx(kick / omega / adapt.push_window_s, abs=1e-9)
    assert not any(p for *_, p in kicked[:i]) and all(p for *_, p in kicked[i:])
    assert kicked[-1][1] == kicked[i][1]  # latched: the detector no longer runs
    mpc.reset()
    assert not mpc._steps.pushed


@pytest.mark.parametrize("mode", ["always", "never", "once_pushed", "until_pushed"])
def test_the_liftoff_test_is_on_when_its_mode_says(mode: str) -> None:
    """``StepAdaptation.mos_liftoff_test``: the lift-off tests (the XCoM of a single-support knot against the
    double-support BoS of the knot before it: intersample row [k - 1, 1] where knot k - 1 is in double
    support and knot k is not) keep their rows ("on": relaxed by less than :data:`INACTIVE_ROW_M`) in
    every solve with "always", in none with "never", from the push detector's solve on with "once_pushed"
    and until it with "until_pushed"; the detector runs for the last two although ``mos_tests`` is "all"
    (a 0.3 m/s sideways kick, 0.3 s into an MPC closing the loop on its own LIP along the default plan,
    10 ms periods). The feasibility search only reports, so that nothing else switches a test off; every
    other test keeps its rows."""
    adapt = dataclasses.replace(ADAPT, mos_tests="all", mos_feasibility="report", mos_liftoff_test=mode)
    seen: list[tuple[bool, np.ndarray, np.ndarray]] = []
    for mpc in _plan_closed_loop(adapt, 80):
        ds = mpc._steps.layout.double_support
        seen.append((mpc._steps.pushed, ds[:-1] & ~ds[1:], mpc._steps.mos_relax < 0.5 * INACTIVE_ROW_M))
    gated = mode in ("once_pushed", "until_pushed")
    assert any(p for p, *_ in seen) == gated  # the detector fired, and only where the mode needs it
    for pushed in (False, True) if gated else (False,):
        solves = [(lo, on) for p, lo, on in seen if p == pushed]
        assert sum(int(lo.sum()) for lo, _ in solves) > 0  # lift-off tests in the horizons, before and after
        want = {"always": True, "never": False, "once_pushed": pushed, "until_pushed": not pushed}[mode]
        for lo, on in solves:
            assert (on[lo, 1] == want).all()
            assert on[:, 0].all() and on[~lo, 1].all()  # every other test keeps its rows
    with pytest.raises(InvalidParameterError, match="mos_liftoff_test"):
        dataclasses.replace(ADAPT, mos_liftoff_test="sometimes")


def test_the_push_detector_is_checked() -> None:
    limits = StepLimits(max_forward_m=0.4, max_backward_m=0.2, min_width_m=0.1, max_width_m=0.45)
    for name in ("push_xcom_rate_mps", "push_window_s"):
        for bad in (0.0, -1.0, float("nan")):
            with pytest.raises(InvalidParameterError, match=name):
                StepAdaptation(limits=limits, **{name: bad})


def test_the_shrunk_diamond_of_a_long_pair_leaves_out_its_cops() -> None:
    """Talos' eq. 9 diamond (p = 1, a = e = d_h / 2 = 0.0525 m) shrunk by the 1 cm margin: its rows at a CoP
    are -S e / b (b = L/2 + e, S = (1/a^2 + 1/b^2)^(-1/2)), so the shrunk BoS holds its CoPs only for pairs
    shorter than L* = 2 (sqrt((a e / m)^2 - a^2) - e) = 0.436 m: a 0.30 m pair keeps 3.2 mm, its tip 1.27 cm
    beyond the CoP (not e - m = 4.25 cm: the normal shrink moves the 9.6 deg tip back by m b / S), and a
    0.52 m pair (a backward step at the 0.511 m reach) leaves its CoPs 1.3 mm outside (README, push
    protocol, backward pushes)."""
    a = e = 0.0525
    m = MpcProblemConfig().mos_margin_m
    assert m == MARGIN_M

    def rows_at(length_m: float, beyond_m: float = 0.0) -> np.ndarray:
        c1, c2 = np.array([[0.0, 0.0]]), np.array([[length_m, 0.0]])
        out = np.empty((1, 4))
        edge_rows_into(np.array([[length_m + beyond_m, 0.0]]), c1, c2, np.zeros((1, 6)), a, e,
                       DIAMOND_EDGES, np.zeros(3), MIN_COP_DISTANCE_M, out)
        return out[0]

    def scale(length_m: float) -> float:
        b = 0.5 * length_m + e
        return 1.0 / np.sqrt(1.0 / a**2 + 1.0 / b**2)

    critical = 2.0 * (np.sqrt((a * e / m) ** 2 - a**2) - e)
    assert critical == pytest.approx(0.436, abs=5e-4)
    assert rows_at(critical).max() + m == pytest.approx(0.0, abs=1e-12)
    for length, spare in ((0.30, -0.0032), (0.52, 0.0013)):
        b = 0.5 * length + e
        assert rows_at(length).max() == pytest.approx(-scale(length) * e / b, abs=1e-12)
        assert rows_at(length).max() + m == pytest.approx(spare, abs=1e-4)
    tip = (0.5 * 0.30 + e) * (1.0 - m / scale(0.30)) - 0.15
    assert tip == pytest.approx(0.0127, abs=1e-4)
    assert rows_at(0.30, tip).max() + m == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("mode", ["always", "once_pushed", "liftoff_once_pushed"])
def test_the_eq9_rows_move_the_footsteps_when_their_mode_says(mode: str) -> None:
    """``StepAdaptation.mos_moves_footsteps``: the QP's eq. 9 rows have a nonzero block in the footstep
    variables in every solve with "always"; with "once_pushed" none before the push detector fires
    (A[mos rows, F] is exactly zero: the tests act on the XCoM through the ZMPs alone) and one from its solve
    on; with "liftoff_once_pushed" the lift-off tests' CoP part of the expansion (``bos_lin``) is zero before
    the push and nonzero from it, while the other tests keep theirs (the block nonzero throughout). The
    detector runs although ``mos_tests`` is "all" (the MPC closing the loop on its own LIP along the default
    plan, a 0.3 m/s sideways kick at 0.3 s, 10 ms periods, as above). Every test keeps its rows (the
    feasibility search only reports), so the switch changes the expansion, not which tests there are."""
    adapt = dataclasses.replace(ADAPT, mos_tests="all", mos_feasibility="report", mos_moves_footsteps=mode)
    seen: list[tuple[bool, float, float, int]] = []
    for mpc in _plan_closed_loop(adapt, 60):
        assert (mpc._steps.mos_relax < 0.5 * INACTIVE_ROW_M).all()
        rows, cols = mpc.problem.rows["mos"], mpc.problem.var["F"]
        a = mpc.problem.matrices(mpc._p)[2]
        bos_lin = mpc._steps._views[2]  # (K, 2, 4, 7): g0, dg/dxi, dg/dc1, dg/dc2 per row of each test
        ds = mpc._steps.layout.double_support
        lo = ds[:-1] & ~ds[1:]
        liftoff_cop = float(np.abs(bos_lin[lo, 1, :, 3:]).max()) if lo.any() else -1.0
        seen.append((mpc._steps.pushed, float(np.abs(a[rows, cols].toarray()).max()), liftoff_cop,
                     int(lo.sum())))
    before = [(m, c) for p, m, c, _ in seen if not p]
    after = [(m, c) for p, m, c, _ in seen if p]
    assert any(p for p, *_ in seen) == (mode != "always")  # the detector runs only where it is needed
    assert sum(n for p, *_, n in seen if not p) > 0  # lift-off tests in the horizons before the push,
    assert mode == "always" or sum(n for p, *_, n in seen if p) > 0  # and after it
    if mode == "always":
        assert min(m for m, _ in before) > 1e-3  # a unit CoP move changes some row by more than 1 mm per m
        return
    assert 20 <= len(before) <= 40 and after  # the kick is detected within the 50 ms window
    assert min(m for m, _ in after) > 1e-3
    assert all(c > 1e-3 for _, c in after if c >= 0.0)  # lift-off tests in the horizon move the feet again
    if mode == "once_pushed":
        assert max(m for m, _ in before) == 0.0
    else:
        assert all(c == 0.0 for _, c in before if c >= 0.0) and min(m for m, _ in before) > 1e-3
    with pytest.raises(InvalidParameterError, match="mos_moves_footsteps"):
        dataclasses.replace(ADAPT, mos_moves_footsteps="sometimes")
