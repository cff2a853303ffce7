"""Footsteps as MPC decision variables: what the MPC is told (:class:`FootstepReference`), how it adapts
(:class:`StepAdaptation`), and where each knot's support and eq. 9 BoS stand (:func:`knot_layout`).

The (x, y) of the next ``n_footsteps`` footsteps that are still free (touchdown more than
``min_time_to_touchdown_s`` ahead, not ``FootstepReference.frozen``) are variables F_s (slot s); their yaw
stays the plan's, so every constraint stays linear. Footsteps after the last variable move rigidly with it
(they keep their planned placement relative to it, as a re-plan from the adapted stance would); earlier ones
are fixed:

- ZMP: the support of knot k is the sole rectangle that slides from the trailing foot a to the leading
  foot b, (1 - beta) R_a (+) beta R_b translated to (1 - beta) p_a + beta p_b (Minkowski sum; with the yaws
  fixed its 8 half-planes have fixed normals and offsets affine in the foot positions). It is a subset of
  the convex hull of both soles, and beta is where the plan's ZMP reference lies between them (0 in single
  support, 0 -> 1 across a double support): A_k (p_k - sum_s w_ks (F_s - F_s^plan)) <= b_k. In double
  support it is only one sole wide; with ``StepAdaptation.double_support_region = "midpoint"`` (default)
  a double-support knot takes instead, where that is larger, the rectangle about the feet's midpoint
  (weights 1/2, 1/2) whose half-sizes k hl - e_max / 2, k hw + d_min / 2 bound the feet's offset along
  and across their mean yaw over the trust region, so it is inside the soles' hull for every footstep
  the QP may return (``step_kernels.midpoint_regions_into``, packed per solve about the expansion point).
  Knots whose feet are all fixed keep the reference's polygon (the hull in double support).
- eq. 9 BoS of the knot's CoP pair (c1, c2), each affine in F (single support: stance CoP and the swing
  foot's touchdown; double support: both feet): its polygon's rows are nonlinear in (c1, c2) and are
  linearised in ``controller.mpc.step_bos`` about the previous solution.
- reach: each free footstep against the foot it is placed from (:class:`reference.StepLimits`, linear
  with the yaw fixed). Where the planned step's soles are apart only along the base foot's x (the short
  inner steps of side-stepping, a stance the re-plan widened to the 1 cm gap), d_x is kept at least the
  soles' length (``StepAdaptation.x_row_floor`` "sole", default) or at least the planned d_x ("planned").
  The planner tests the swings too, which pass the sole below 1 cm near lift-off and touchdown 2-7 % of
  their travel closer than at touchdown (eq. 7's progress there), and it refused every placement 0.22 m
  ahead with less than the lateral bound in the inward-pushed plans measured (README, push protocol); the
  planned step is one it accepted.
- trust region (hard): |F_s - F_s^lin|_inf <= max_change_per_solve_m, with F^lin inside the reach limits,
  so the linearised BoS is only used near its expansion point.
- cost: w_footstep |F_s - target_s|^2 (the plan's footsteps, or eq. 7 with the measured CoM; whatever
  ``FootstepReference.target_xy_w`` holds). The ZMP-tracking reference stays the plan's (like the CoM
  reference): moving it with the footsteps let them trade ZMP-rate and tracking residuals for footstep
  cost, a bias of 1-2 cm on an exactly tracked gait; now only the constraints move the footsteps.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from controller.mpc.step_bos import hull_numbers
from controller.mpc.step_kernels import clip_into_limits, fade_rows_into, layout_into
from reference.bos import check_bos_exponent, check_bos_soles
from reference.errors import InvalidParameterError
from reference.request import SIDES
from reference.step_limits import StepLimits
from reference.validation import check_finite, check_positive

__all__ = ["DOUBLE_SUPPORT_REGIONS", "MOS_FEASIBILITY_MODES", "MOS_FOOTSTEP_MODES", "MOS_LIFTOFF_TESTS",
           "MOS_TEST_SCOPES", "X_ROW_FLOORS", "FootstepReference", "KnotLayout", "PlacementTable",
           "StepAdaptation", "clip_to_limits", "fill_knot_layout", "knot_layout"]

#: ``StepAdaptation.mos_feasibility``'s values.
MOS_FEASIBILITY_MODES = ("off", "report", "relax", "drop")

#: ``StepAdaptation.mos_tests``' values.
MOS_TEST_SCOPES = ("all", "capture", "capture_when_pushed")

#: ``StepAdaptation.mos_liftoff_test``'s values.
MOS_LIFTOFF_TESTS = ("always", "never", "once_pushed", "until_pushed")

#: ``StepAdaptation.mos_moves_footsteps``' values.
MOS_FOOTSTEP_MODES = ("always", "once_pushed", "liftoff_once_pushed")

#: ``StepAdaptation.double_support_region``'s values.
DOUBLE_SUPPORT_REGIONS = ("sliding_sole", "midpoint")
#: ``StepAdaptation.x_row_floor`` values.
X_ROW_FLOORS = ("sole", "planned")


def _frozen(name: str, value: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        check_finite(name, value)  # names the value that is not a number
        raise
    if arr.size != math.prod(shape):
        raise InvalidParameterError(name, f"array of shape {np.shape(value)}", f"shape {shape}")
    arr = arr.reshape(shape)
    if not np.isfinite(arr).all():
        check_finite(name, arr)  # raises, naming the value
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class StepAdaptation:
    """Switch and tuning of the footstep variables (``MpcProblemConfig.step_adaptation``; None: fixed).

    Attributes:
        limits: the reach of one step (numbers, e.g. ``robots.step_limits(robot)``); None: the walk fills in
            its robot's (``controller.walk.build.plan_walk``), so that a study can set the other fields by
            path (``--set mpc.problem.step_adaptation.NAME=VALUE``, with ``step_adaptation = true``); an
            MPC built with None raises.
        n_footsteps: number of footstep variables (the next free footsteps; at least 1).
        w_footstep: weight on |F - target|^2 [1/m^2].
        min_time_to_touchdown_s: a footstep that lands sooner than this after the measurement is fixed at
            its reference position (the swing foot cannot be redirected that late) [s].
        max_change_per_solve_m: trust region of the BoS linearisation: each footstep coordinate moves by at
            most this from its linearisation point (the previous solution) in one solve [m].
        mos_from_reference: each eq. 9 row of a knot is relaxed by what the reference's own XCoM
            (c + c_dot / omega of the reference, footsteps at the reference's places) misses the shrunk BoS
            by, so that the reference is feasible and only the XCoM's departure from it moves the feet.
            The planned gait's XCoM leaves the thin double-support diamond by 2-5 cm (README, eq. 9): on a
            tracked gait that moved every footstep 3-10 cm longer than planned, and an undisturbed 0.6 m/s
            Talos walk fell with it. False: the BoS as it is.
        steer_depth_m: how far inside its BoS an eq. 9 test's XCoM must be for its rows to turn the CoP
            pair [m]; None (default): everywhere, the exact first-order expansion. The rows' CoP Jacobian
            has two parts: the pair moving the diamond's centre and half-length, and the pair turning
            its axis u (the du/dc terms, times the lever arm |xi - m|). With v the test's worst row plus
            the margin less its relaxation at the expansion point (v <= 0: the XCoM inside the shrunk
            BoS), the turn is scaled by w = clip(-v / depth, 0, 1): exact from the depth inside on, the
            axis held from the edge out (``StepNumbers.steer``; the rows' values and XCoM gradient stay
            exact). Measured on Talos (README, push protocol (c)), 0.01: after an inward 0.30 m/s push
            at 20 % of single support the exact rows of the thin diamond (2 a = 0.105 m across its pair)
            cover the XCoM by turning the pair toward it (the footsteps 23 cm forward and 27 cm back)
            and the robot falls, the held axis moves the next footstep 32-36 cm out and 3 cm back and
            the walk completes; but over the 16 at-target cells it survives 3 against 8, the outward
            and forward pushes falling in the closing stance after a recovery like ``zmp``'s. Not on by
            default for that.
        mos_feasibility: what the eq. 9 rows of a test (an XCoM against a CoP pair that moves with the
            footstep variables) demand when no reachable footstep puts the XCoM inside the pair's BoS
            (``step_kernels.least_violations_into``: v*, the least violation of the exact rows at the
            expansion XCoM over the reach boxes of the pair's footsteps, the other footsteps at the
            expansion point). "off" (default): the rows as they are (the slack's gradient then pulls the
            footsteps toward whatever lowers the violation to first order); "report": v* computed and
            reported (``MpcSolution.mos_infeasible_tests``, ``mos_least_violation_m``), the QP unchanged;
            "relax": every row of such a test relaxed by v*, so the rows ask for the best reachable
            placement and no more; "drop" (default): such a test's rows switched off (relaxed by
            :data:`~controller.mpc.step_kernels.INACTIVE_ROW_M`, counted in ``mos_infeasible_tests``),
            the MPC there is ``zmp``'s. Tests whose pair moves with no footstep keep their rows (the
            ZMPs' to meet). Measured on Talos (README, push protocol (c); 0.4 m/s, one walk per cell at
            issue 12's 16 target cells, ``zmp+mos`` adapted): after an inward 0.30 m/s push at ss20 every
            solve has infeasible tests, but at the far knots (5-15 of 16: the XCoM rolled out under the
            previous ZMPs diverges; v* 1.4 cm to 38 m), not the pushed step's pair, and their slack pulled
            the next footstep 74 cm back; cells survived: "off" 7/16, "relax" 9/16, "drop" 10/16 (``zmp``:
            11/16); the undisturbed 20-step walk is the same to 0.05 mm ("off" and "drop").
        double_support_region: the ZMP support of a double-support knot with a variable foot.
            "sliding_sole": the sole rectangle sliding from the trailing to the leading foot (module
            docstring), one sole wide. "midpoint" (default): where it is the larger, the rectangle about the
            feet's midpoint that stays inside the two soles' hull for every footstep of the trust region
            (``step_kernels.midpoint_regions_into``; chosen per knot and solve): with the feet side by side
            (the closing stance, side-stepping) it is wider than the sole by d_min / 2 on each side (a 6 cm
            sole, feet 0.15 m apart, one variable foot: 8 cm from the midpoint instead of 3 cm); a step
            apart along the sole (walking at speed) the sliding sole stays. Measured (README, MPC
            section): with the sliding sole the adapting MPC of a small humanoid moved the closing foot
            21 cm outward to stop the CoM and its last stance slipped 8-15 mm; with the midpoint rectangle
            it stays within 1 cm and the slip is that of the other stances.
        x_row_floor: the x row's bound where a planned step's soles are apart only along the base foot's
            x (module docstring, reach). "sole" (default): |d_x| >= the soles' support radii + the
            clearance (0.22 m on Talos). "planned": |d_x| >= max(that, the planned |d_x|), a placement the
            re-planner accepted (it tests the swings too, which pass the stance sole low and closer than
            at touchdown). Measured on Talos (README, push protocol, "Footsteps the re-planner refused";
            one walk per cell at issue 12's 16 target cells): ``zmp+mos`` 10 -> 11 / 16 with the default
            walk, 11 -> 12 with the best push configuration, and the undisturbed side-stepping walk's 8
            refused re-plans -> 0; but it binds in the undisturbed turning and side-stepping walks and
            lowers their single-support MoS from -0.1 / -1.3 cm to -2.0 / -3.1 cm, so it is off.
        fade_reach: the reach rows of the footstep N after the last variable F_m at the place the
            re-planner gives it (``reference.replan.remaining_step_displacements``: plan_N + w (F_m - plan_m),
            w = (c - i_N) / (c - i_m) with c the closing stance's first footstep, 0 when N is it), from F_m:
            linear in F_m (``step_kernels.fade_rows_into``; the packing relaxes them to the expansion point
            where F_m's own reach box does not meet them, ``fade_clip_into``). The MPC's supports and eq. 9
            pairs keep N moving rigidly with F_m; only these rows see the fade. Not modelled: the
            re-planner's move of a later footstep out to the 1 cm gap (``MIN_STANCE_CLEARANCE_M``) and the
            lengthening of a walk by recovery steps (both after the re-plan). False (default): no such rows
            (the QP as before, to the bit).
        mos_tests: which eq. 9 tests (a knot's XCoM against its CoP pair) keep their rows. "all": every
            one (``mos_feasibility`` aside). "capture": only the tests that describe the capture decision
            of this solve, the others switched off like "drop" (``step_kernels.capture_scope_into``, counted
            in ``StepNumbers.mos_scoped_tests``): (1) the pair must be the stance CoP (fixed) and the
            touchdown of the first free footstep, eq. 9's own pair, or a pair with no variable at all; a
            pair whose stance is itself a footstep not yet landed (the single support on the step being
            placed, its double support, and the footsteps that move rigidly with the last variable) is
            planned on a landing the next solves will see measured, about an XCoM rolled out under the
            previous ZMPs; (2) the expansion XCoM must be outside the knot's support polygon shrunk by the
            MoS margin: inside it, it is capturable without a step (Koolen et al. 2012: the ZMP can be put
            on it), while the diamond (2a = 0.105 m across its pair on Talos, its tip shrunk by the margin
            at most 3.8 cm beyond a CoP and inside it for pairs over 0.436 m; the heel 10.5 cm) would move
            the footsteps to cover it. Measured on Talos (README,
            push protocol, "eq. 9 tests that describe a capture"): after a 0.6 m/s backward push at ss45,
            with "all", 399 of the 599 active eq. 9 tests on moving pairs in 2.6-3.3 s are pairs with a
            variable stance, and they move the step being placed 51 cm behind the stance (5 cm per solve),
            the XCoM rolled back with it, and the robot falls walking backward; "capture" saves backward
            ss45 and ds, but in undisturbed walks, where every test is a margin of the planned gait, it
            lowers the single-support MoS by 0.4-2.3 cm. "capture_when_pushed" (default, session 11): "all"
            until the first solve at which the measured XCoM (c + c_dot / omega) left the previous solves'
            predictions faster than ``push_xcom_rate_mps`` over the last ``push_window_s`` (an external
            force: ``step_numbers._xcom_innovation``), "capture" from then on for the rest of the MPC's
            life (``Mpc.reset`` re-arms it): after a push the planned pairs beyond the next touchdown are no
            longer where the walk goes and the solve is the capture decision, while an undisturbed walk
            keeps every eq. 9 test as "all" does. Measured on Talos (README, push protocol, "eq. 9 tests
            once pushed"): ``zmp+mos`` adapted survives all 16 of issue 12's target cells, the undisturbed
            walk matrix keeps its single-support MoS.
        push_xcom_rate_mps: the XCoM departure rate that "capture_when_pushed" takes for a push [m/s],
            |sum of (measured - predicted XCoM) over the window| / window. An external force F gives F / (m
            omega): a 0.1 s push of 0.3 m/s on Talos (omega 3.3 1/s) 0.9 m/s. Default 0.6: undisturbed
            Talos walks with adaptation (20 steps) peak at 0.21 / 0.44 / 0.51 m/s at 0.2 / 0.4 m/s and
            side-stepping; the 0.6 m/s walk reaches 0.63 m/s once, late in the walk (9.96 s), and the turning
            walk 0.61 m/s in its final stop, so those two switch to "capture" there (their walk-matrix
            numbers are those of "all" to the printed 0.1 cm / 0.1 mm; README, push protocol).
        push_window_s: the window of that rate [s] (the innovations of the solves within it summed).
        single_support_relax_max_m: with ``mos_from_reference``, the most [m] that the rows of an eq. 9
            test against a single-support BoS (stance CoP and swing touchdown: eq. 9's own pair) are
            relaxed by, until a push is detected (``mos_tests="capture_when_pushed"``; with "all": always,
            with "capture": never); the double-support diamond's rows keep the full relaxation that
            ``mos_from_reference`` is for. None (default): no cap. 0: in an undisturbed walk the XCoM is
            kept inside the single-support BoS shrunk by the margin even where the reference's own XCoM is
            not (side-stepping it leaves it by 0.8-1.3 cm at every other lift-off). Measured on Talos
            (README, "Measured results", session 12): with 0 and ``mos_feasibility_tolerance_m`` 5 mm the
            undisturbed single-support MoS is +0.5 / +0.3 / -0.9 / +0.1 / +0.1 cm (0.2 / 0.4 / 0.6 m/s,
            turning, side-stepping; without: +0.5 / -0.0 / -1.2 / -0.1 / -1.3) and the 16 ``zmp+mos``
            target cells hold, but the bisection's worst inward push drops from 0.30 to 0.27 m/s (below
            issue 12's target; the pre-push XCoM moved by millimetres, 0.02 m/s is 6 mm of XCoM); a cap of
            1 cm kept after the push as well lost two target cells (inward ds, forward ss45). Off for that.
        mos_liftoff_test: when the lift-off test (with ``MpcProblemConfig.mos_intersample``: the XCoM of the
            first single-support knot against the double-support BoS of the knot before it) keeps its rows.
            "always" (default): every solve. "never": switched off like "drop" (the touchdown tests, the
            XCoM of the first double-support knot against the single-support BoS, keep theirs).
            "once_pushed": only from the first solve at which the push detector of
            ``mos_tests = "capture_when_pushed"`` fired (``push_xcom_rate_mps``; the detector runs for
            this whatever ``mos_tests`` is). "until_pushed": only before it. Undisturbed, the lift-off
            test is what lengthens the stance step of the ``zmp+mos`` gait (README, "Backward pushes with
            ``zmp+mos``"); once pushed it asks the capture step to be long enough that the XCoM is
            inside the next double support when the rear foot lifts. Measured on Talos (README,
            "eq. 9 lift-off test", session 13; ``bench/push.py --scan``, 44 walks per direction,
            walks completed outward / inward / forward / backward): "always" 36 / 31 / 26 / 29, "never"
            35 / 43 / 16 / 32, "once_pushed" 37 / 36 / 19 / 34, "until_pushed" 36 / 34 / 20 / 26
            (``zmp``: 34 / 34 / 18 / 39): before a push the test costs inward pushes, after it it buys
            forward ones; no setting reaches ``zmp`` backward. Every setting but "always" loses at least one
            target cell (forward ss20 / inward ss20 and backward ss45 / inward ds), so the default stays.
        mos_moves_footsteps: whether the eq. 9 rows move the footsteps. "always" (default): every solve's
            rows are expanded in the XCoM and in the CoPs of the variable footsteps (``bos_lin``, dg/dc1 and
            dg/dc2). "once_pushed": before the push detector of ``mos_tests = "capture_when_pushed"`` fires
            (``push_xcom_rate_mps``; it runs for this whatever ``mos_tests`` is) the CoP part of the
            expansion is zero, so the tests act on the XCoM through the ZMPs alone, at the footsteps of the
            expansion point, as with fixed footsteps (the footsteps still move for the ZMP polygons, the reach
            and their cost, and the feasibility search still judges a test over the reachable footsteps);
            from that solve on, the full expansion: the tests decide the capture step. It separates the
            two roles of eq. 9, shaping the undisturbed gait and deciding where a pushed robot steps.
            "liftoff_once_pushed": the same for the lift-off tests only (``mos_liftoff_test``; the XCoM of
            the first single-support knot against the double-support BoS before it), the test that moves
            the undisturbed footsteps most; the other tests move the footsteps in every solve.
            Measured on Talos (README, "Which role of eq. 9 costs which push", session 14): the undisturbed
            ``zmp+mos`` walk keeps the plan's footsteps (0.4 m/s, 7 steps: within 1 mm; "always" narrows
            the stance by 2.4 cm and moves it 1.2-1.6 cm forward), the undisturbed single-support MoS is
            +0.80 / +0.18 / -1.38 / -0.19 / +0.02 cm at 0.2 / 0.4 / 0.6 m/s, turning, side-stepping
            ("always": +0.50 / -0.01 / -1.17 / -0.13 / -1.32), and ``bench/push.py --scan`` (44 walks per
            direction) completes outward / inward / forward / backward 35 / 37 / 15 / 34 ("always" 36 / 31 /
            26 / 29, ``zmp`` 34 / 34 / 18 / 39): better inward and backward, worse forward, and the inward
            ss20, forward ss70 and backward ss45 target cells fall, so not the default.
            "liftoff_once_pushed": scans 35 / 39 / 18 / 32 (at least ``zmp``'s count but backward; the inward
            ss20 target walk falls), the issue-12 bisection 0.53 / 0.34 / 0.64 / 0.73 m/s against ``zmp``'s
            0.49 / 0.32 / 0.61 / 0.74 in the same session (backward one 0.012 m/s bisection step lower), the
            undisturbed single-support MoS +0.39 / +0.02 / -1.08 / -0.85 / -1.19 cm: the best balance found,
            not the default (a target cell and the turning walk's MoS for a backward bisection result that
            the scan does not confirm).
        mos_feasibility_tolerance_m: ``mos_feasibility`` "relax" / "drop" act only on a test whose least
            violation v* (the XCoM held at its expansion point, only the footsteps moving) exceeds this
            [m]; 0 (default): every test with v* > 0. A v* of a few mm is the expansion point's own error,
            which the ZMP can still correct before the knot (an XCoM moves by (e^(omega t) - 1) times a
            ZMP change: 0.5 cm for a 5 cm change 30 ms ahead). Measured on Talos side-stepping (README):
            30 ms before a lift-off the lift-off test's v* was 1 mm, the test was dropped, the MPC let
            the XCoM go and the measured MoS at the lift-off was -1.3 cm (+0.2 cm with 5 mm); over the
            walk the single-support minimum goes from -1.3 to -1.1 cm, the other walks unchanged, the 16
            ``zmp+mos`` target cells hold, and the bisection moves within one to two steps (inward 0.30,
            backward 0.66 -> 0.64 m/s). Not on by default for that.
    """

    limits: StepLimits | None = None
    n_footsteps: int = 2
    w_footstep: float = 10.0
    min_time_to_touchdown_s: float = 0.1
    max_change_per_solve_m: float = 0.05
    mos_from_reference: bool = True
    steer_depth_m: float | None = None
    mos_feasibility: str = "drop"
    double_support_region: str = "midpoint"
    x_row_floor: str = "sole"
    fade_reach: bool = False
    mos_tests: str = "capture_when_pushed"
    push_xcom_rate_mps: float = 0.6
    push_window_s: float = 0.05
    single_support_relax_max_m: float | None = None
    mos_feasibility_tolerance_m: float = 0.0
    mos_liftoff_test: str = "always"
    mos_moves_footsteps: str = "always"

    def __post_init__(self) -> None:
        if self.limits is not None and not isinstance(self.limits, StepLimits):
            raise InvalidParameterError("limits", self.limits, "a reference.StepLimits or None")
        n = self.n_footsteps
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise InvalidParameterError("n_footsteps", n, "an integer >= 1")
        check_positive("w_footstep", self.w_footstep)
        check_positive("min_time_to_touchdown_s", self.min_time_to_touchdown_s, allow_zero=True)
        check_positive("max_change_per_solve_m", self.max_change_per_solve_m)
        if self.steer_depth_m is not None:
            check_positive("steer_depth_m", self.steer_depth_m)
        if self.mos_feasibility not in MOS_FEASIBILITY_MODES:
            raise InvalidParameterError("mos_feasibility", self.mos_feasibility,
                                        f"one of {MOS_FEASIBILITY_MODES}")
        check_positive("push_xcom_rate_mps", self.push_xcom_rate_mps)
        check_positive("push_window_s", self.push_window_s)
        check_positive("mos_feasibility_tolerance_m", self.mos_feasibility_tolerance_m, allow_zero=True)
        cap = self.single_support_relax_max_m
        if cap is not None and (isinstance(cap, bool) or not isinstance(cap, (int, float))
                                or not math.isfinite(cap) or cap < 0.0):
            raise InvalidParameterError("single_support_relax_max_m", cap, "a finite number >= 0 [m] or None")
        if self.mos_liftoff_test not in MOS_LIFTOFF_TESTS:
            raise InvalidParameterError("mos_liftoff_test", self.mos_liftoff_test,
                                        f"one of {MOS_LIFTOFF_TESTS}")
        if self.mos_moves_footsteps not in MOS_FOOTSTEP_MODES:
            raise InvalidParameterError("mos_moves_footsteps", self.mos_moves_footsteps,
                                        f"one of {MOS_FOOTSTEP_MODES}")
        if self.mos_tests not in MOS_TEST_SCOPES:
            raise InvalidParameterError("mos_tests", self.mos_tests, f"one of {MOS_TEST_SCOPES}")
        if self.x_row_floor not in X_ROW_FLOORS:
            raise InvalidParameterError("x_row_floor", self.x_row_floor, f"one of {X_ROW_FLOORS}")
        if self.double_support_region not in DOUBLE_SUPPORT_REGIONS:
            raise InvalidParameterError("double_support_region", self.double_support_region,
                                        f"one of {DOUBLE_SUPPORT_REGIONS}")
        for name in ("mos_from_reference", "fade_reach"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidParameterError(name, getattr(self, name), "a bool")


@dataclass(frozen=True)
class FootstepReference:
    """The plan's feet around one MPC horizon (world frame, SI), part of :class:`MpcReference`.

    Attributes:
        feet_xy_w: (2, 2) where the left (row 0) and right (row 1) sole centres were last placed at or
            before the measurement time (a swinging foot: its lift-off point) [m].
        feet_yaw_rad: (2,) their yaws [rad].
        xy_w: (n, 2) the plan's next footsteps after the current stance, in order [m]: the one in swing
            (if any) first. yaw_rad (n,) [rad]; sides: "left"/"right" each; t_liftoff_s, t_touchdown_s
            (n,) [s] with t_liftoff_s[j] < t_touchdown_s[j] <= t_liftoff_s[j + 1].
        indices: (n,) their indices in the plan's footstep list (reported back in ``MpcSolution``).
        target_xy_w: (n, 2) the cost reference of each footstep [m] (default ``xy_w``).
        frozen: (n,) bool, footsteps that are not variables whatever their time (they stay at ``xy_w``):
            those the walk will not move, e.g. after a refused re-plan (default: none).
        sole_length_m, sole_width_m: the sole rectangle, centred on the footstep [m].
        bos_a_m, bos_e_m: eq. 9 BoS half-width and extension beyond the CoPs [m]
            (``reference.BosParams.a_m``, ``e_m``), the same as the reference's BoS.
        n_plan_footsteps: the plan's number of footsteps (its closing stance: the last two), which
            ``StepAdaptation.fade_reach`` needs (default None: unknown).
        bos_p: the BoS exponent (``reference.BosParams.p``; default 1, the diamond): the MPC's eq. 9 rows
            are the edges of the polygon ``reference.bos.bos_edges`` inscribes in it.
        bos_sole_length_m, bos_sole_width_m: the soles the BoS holds too (``reference.BosParams``
            ``sole_length_m``, ``sole_width_m``; default 0, 0: eq. 9 alone); > 0: the 6 rows of the hull
            (``controller.mpc.step_bos.hull_rows``). ``bos_hull`` (derived): the compiled rows' numbers
            (``step_bos.hull_numbers``).
    """

    feet_xy_w: np.ndarray
    feet_yaw_rad: np.ndarray
    xy_w: np.ndarray
    yaw_rad: np.ndarray
    sides: tuple[str, ...]
    t_liftoff_s: np.ndarray
    t_touchdown_s: np.ndarray
    indices: tuple[int, ...]
    sole_length_m: float
    sole_width_m: float
    bos_a_m: float
    bos_e_m: float
    target_xy_w: np.ndarray | None = field(default=None)
    frozen: np.ndarray | None = field(default=None)
    n_plan_footsteps: int | None = None
    bos_p: float = 1.0
    bos_sole_length_m: float = 0.0
    bos_sole_width_m: float = 0.0
    side_index: np.ndarray = field(init=False, repr=False, compare=False)
    bos_hull: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = len(self.sides)
        _set = object.__setattr__
        _set(self, "feet_xy_w", _frozen("feet_xy_w", self.feet_xy_w, (2, 2)))
        _set(self, "feet_yaw_rad", _frozen("feet_yaw_rad", self.feet_yaw_rad, (2,)))
        _set(self, "xy_w", _frozen("xy_w", self.xy_w, (n, 2)))
        _set(self, "yaw_rad", _frozen("yaw_rad", self.yaw_rad, (n,)))
        _set(self, "t_liftoff_s", _frozen("t_liftoff_s", self.t_liftoff_s, (n,)))
        _set(self, "t_touchdown_s", _frozen("t_touchdown_s", self.t_touchdown_s, (n,)))
        target = self.xy_w if self.target_xy_w is None else self.target_xy_w
        _set(self, "target_xy_w", _frozen("target_xy_w", target, (n, 2)))
        frozen = np.zeros(n, dtype=np.bool_) if self.frozen is None else np.array(self.frozen)
        if frozen.shape != (n,) or frozen.dtype != np.bool_:
            raise InvalidParameterError("frozen", self.frozen, f"{n} bools")
        frozen.setflags(write=False)
        _set(self, "frozen", frozen)
        _set(self, "sides", tuple(self.sides))
        _set(self, "indices", tuple(int(i) for i in self.indices))
        for side in self.sides:
            if side not in SIDES:
                raise InvalidParameterError("sides", self.sides, f"each one of {SIDES}")
        _set(self, "side_index", np.array([SIDES.index(s) for s in self.sides], dtype=np.int64))  # 0 left
        if len(self.indices) != n:
            raise InvalidParameterError("indices", self.indices, f"{n} plan footstep indices")
        total = self.n_plan_footsteps
        if total is not None and (isinstance(total, bool) or not isinstance(total, int)
                                  or (n and total <= self.indices[-1])):
            raise InvalidParameterError("n_plan_footsteps", total, "an int above every footstep index")
        if n and not (np.all(self.t_touchdown_s > self.t_liftoff_s)
                      and np.all(self.t_liftoff_s[1:] >= self.t_touchdown_s[:-1])):
            raise InvalidParameterError("t_touchdown_s", self.t_touchdown_s,
                                        "swings in order: t_liftoff[j] < t_touchdown[j] <= t_liftoff[j+1]")
        for name in ("sole_length_m", "sole_width_m", "bos_a_m", "bos_e_m"):
            check_positive(name, getattr(self, name))
        check_bos_exponent("bos_p", self.bos_p)
        check_bos_soles("bos_sole_length_m", self.bos_sole_length_m, "bos_sole_width_m",
                        self.bos_sole_width_m)
        # the BoS' soles and exponent as the compiled rows take them (``step_bos.hull_numbers``; a zero
        # length: eq. 9's rows alone), built once
        hull = hull_numbers(self.bos_sole_length_m, self.bos_sole_width_m, self.bos_p)
        hull.setflags(write=False)
        _set(self, "bos_hull", hull)

    @property
    def n_footsteps(self) -> int:
        """Number n of footsteps given."""
        return len(self.sides)

    def with_targets(self, target_xy_w: np.ndarray, frozen: np.ndarray) -> FootstepReference:
        """This reference with new cost targets ``target_xy_w`` (n, 2) [m] and ``frozen`` (n,) bools, checked
        as ``__post_init__`` checks them; the other fields are this instance's, already checked (what
        ``dataclasses.replace`` gives, without validating them again: the walk's step-adaptation hook
        calls this at every MPC period)."""
        n = len(self.sides)
        pinned = np.array(frozen)
        if pinned.shape != (n,) or pinned.dtype != np.bool_:
            raise InvalidParameterError("frozen", frozen, f"{n} bools")
        pinned.setflags(write=False)
        obj = object.__new__(type(self))
        obj.__dict__.update(self.__dict__)
        object.__setattr__(obj, "target_xy_w", _frozen("target_xy_w", target_xy_w, (n, 2)))
        object.__setattr__(obj, "frozen", pinned)
        return obj


@dataclass(frozen=True)
class KnotLayout:
    """Where each knot's support and BoS stand, affine in the footstep variables F (n_f, 2).

    A foot position is ``fixed + sum_s w_s F_s``. Attributes (K+1 knots, n_f slots):
        free: (m,) indices into the FootstepReference of the footsteps in slots 0..m-1 (m <= n_f).
        f_nominal: (n_f, 2) the reference positions of the slots' footsteps (0 for empty slots) [m].
        f_target: (n_f, 2) their cost references [m].
        support_variable: (K+1,) bool, the knot's support involves a variable footstep.
        double_support: (K+1,) bool, the knot is in double support on two distinct feet (its CoP pair).
        support_a, support_b: (K+1, 8, 2), (K+1, 8) the sliding sole at F = f_nominal (unit normals);
            meaningful where support_variable (``StepNumbers.pack`` turns double-support ones into the
            midpoint rectangle where ``StepAdaptation.double_support_region`` says so).
        support_w: (K+1, n_f) weight of each slot in the knot's support centre (0 where not variable).
        cop_fixed: (K+1, 2, 2) fixed part of the knot's two CoPs [m]; cop_w: (K+1, 2, n_f) their weights;
            cop_axes: (K+1, 6) their feet's sole axes and those of their mean yaw, (cos, sin) each
            (``step_kernels.knot_rows``; the BoS that holds the soles needs them).
        limit_a: (n_f, 4, 2) reach rows of each slot (stance frame axes); limit_b: (n_f, 4) [m];
            limit_fixed: (n_f, 2) the fixed part of the foot each slot is placed from [m];
            limit_w: (n_f, n_f) weight of slot s' in that foot of slot s.
        fade_a, fade_b, fade_fixed, fade_w: (4, 2), (4,), (2,), (n_f,) the rows of
            ``StepAdaptation.fade_reach``, fade_a (fade_fixed + sum_s fade_w[s] F_s) <= fade_b
            (``step_kernels.fade_rows_into``); None without it.
    """

    free: np.ndarray
    f_nominal: np.ndarray
    f_target: np.ndarray
    support_variable: np.ndarray
    double_support: np.ndarray
    support_a: np.ndarray
    support_b: np.ndarray
    support_w: np.ndarray
    cop_fixed: np.ndarray
    cop_w: np.ndarray
    cop_axes: np.ndarray
    limit_a: np.ndarray
    limit_b: np.ndarray
    limit_fixed: np.ndarray
    limit_w: np.ndarray
    fade_a: np.ndarray | None = None
    fade_b: np.ndarray | None = None
    fade_fixed: np.ndarray | None = None
    fade_w: np.ndarray | None = None


@dataclass(frozen=True)
class PlacementTable:
    """Work arrays of :func:`fill_knot_layout` for n footsteps and n_f slots (every entry overwritten by each
    fill; ``step_kernels.footstep_table``'s outputs, ``knot_rows``' inputs). Rows 0, 1: the current left /
    right foot, 2 + j: footstep j; ``xy`` (n+2, 2) nominal positions, ``yaw`` (n+2,), ``offset`` (n+2, 2) /
    ``slot`` (n+2,) (position = offset + F_slot, slot -1: fixed), ``side_of`` (n+2,) (0 left, 1 right),
    ``latest`` (n+1, 2) the row of each side's foot once footsteps 0..m-1 have landed, ``free`` (n_f,) the
    footstep indices of the variables (the first m)."""

    xy: np.ndarray
    yaw: np.ndarray
    offset: np.ndarray
    slot: np.ndarray
    side_of: np.ndarray
    latest: np.ndarray
    free: np.ndarray

    @classmethod
    def empty(cls, n: int, n_f: int) -> PlacementTable:
        """Uninitialised arrays for ``n`` footsteps and ``n_f`` slots."""
        return cls(xy=np.empty((n + 2, 2)), yaw=np.empty(n + 2), offset=np.empty((n + 2, 2)),
                   slot=np.empty(n + 2, dtype=np.int64), side_of=np.empty(n + 2, dtype=np.int64),
                   latest=np.empty((n + 1, 2), dtype=np.int64), free=np.empty(n_f, dtype=np.int64))

    @property
    def n_footsteps(self) -> int:
        """The number n of footsteps it holds."""
        return self.yaw.size - 2


def knot_layout(ref: FootstepReference, t_s: np.ndarray, zmp_ref_w: np.ndarray, adaptation: StepAdaptation,
                out: KnotLayout | None = None) -> KnotLayout:
    """The :class:`KnotLayout` of the knots ``t_s`` (K+1,) [s] (module docstring; :func:`fill_knot_layout`).

    Args:
        ref: the footsteps; t_s: knot times; zmp_ref_w: (K+1, 2) the reference ZMP (gives beta).
        adaptation: the number of slots, the limits, the freeze time.
        out: a layout of the same K and n_f whose arrays are refilled and returned in the new layout (e.g.
            views into the MPC's parameter vector, so that the packing writes nothing twice); default: new
            arrays.
    """
    n_f, n_k = adaptation.n_footsteps, t_s.size
    table = PlacementTable.empty(ref.n_footsteps, n_f)
    if out is None:  # the kernels overwrite every entry
        out = KnotLayout(free=table.free, f_nominal=np.empty((n_f, 2)), f_target=np.empty((n_f, 2)),
                         support_variable=np.empty(n_k, dtype=np.bool_),
                         double_support=np.empty(n_k, dtype=np.bool_), support_a=np.empty((n_k, 8, 2)),
                         support_b=np.empty((n_k, 8)), support_w=np.empty((n_k, n_f)),
                         cop_fixed=np.empty((n_k, 2, 2)), cop_w=np.empty((n_k, 2, n_f)),
                         cop_axes=np.empty((n_k, 6)),
                         limit_a=np.empty((n_f, 4, 2)), limit_b=np.empty((n_f, 4)),
                         limit_fixed=np.empty((n_f, 2)), limit_w=np.empty((n_f, n_f)))
        if adaptation.fade_reach:
            out = dataclasses.replace(out, fade_a=np.empty((4, 2)), fade_b=np.empty(4),
                                      fade_fixed=np.empty(2), fade_w=np.empty(n_f))
    m = fill_knot_layout(ref, t_s, zmp_ref_w, adaptation, out, table)
    return dataclasses.replace(out, free=table.free[:m])


def fill_knot_layout(ref: FootstepReference, t_s: np.ndarray, zmp_ref_w: np.ndarray,
                     adaptation: StepAdaptation, out: KnotLayout, table: PlacementTable) -> int:
    """Refill the arrays of ``out`` (a layout of the same K and n_f; all but ``free``) and ``table`` (of
    ``ref``'s n footsteps) for the knots ``t_s`` (K+1,) [s]; returns the number m of variables, whose
    footstep indices are ``table.free[:m]`` (:func:`knot_layout` makes the :class:`KnotLayout`; the MPC's
    packing keeps one per m, sharing these arrays).

    Compiled, one call (``step_kernels.layout_into``): :func:`controller.mpc.step_kernels.footstep_table`
    (placements, variables, reach rows of each slot against the foot it is placed from) and ``knot_rows``
    (per knot). Contact schedule from
    the footstep times: at time t, footstep j swings on [t_liftoff_j, t_touchdown_j)
    (single support on the latest foot of the other side; BoS pair: that foot and footstep j), otherwise
    both latest feet stand (double support; BoS pair: both). A knot's support applies to its interval and
    is taken at its start, like the reference's polygons.
    """
    if table.n_footsteps != ref.n_footsteps or table.free.size != adaptation.n_footsteps:
        raise InvalidParameterError("table", f"{table.n_footsteps} footsteps, {table.free.size} slots",
                                    f"{ref.n_footsteps} footsteps, {adaptation.n_footsteps} slots")
    tab, lim = table, adaptation.limits
    numbers = np.array([lim.max_forward_m, lim.max_backward_m, lim.max_width_m, lim.min_width_m,
                        lim.sole_clearance_m, ref.sole_length_m, ref.sole_width_m,
                        1.0 if adaptation.x_row_floor == "planned" else 0.0])
    m = layout_into(ref.feet_xy_w, ref.feet_yaw_rad, ref.xy_w, ref.yaw_rad, ref.side_index, ref.t_liftoff_s,
                    ref.t_touchdown_s, ref.frozen, ref.target_xy_w, adaptation.min_time_to_touchdown_s,
                    numbers, np.ascontiguousarray(t_s, dtype=float),
                    np.ascontiguousarray(zmp_ref_w, dtype=float), tab.xy, tab.yaw, tab.offset, tab.slot,
                    tab.side_of, tab.latest, tab.free, out.f_nominal, out.f_target, out.limit_a, out.limit_b,
                    out.limit_fixed, out.limit_w, out.support_a, out.support_b, out.support_w,
                    out.support_variable, out.double_support, out.cop_fixed, out.cop_w, out.cop_axes)
    if adaptation.fade_reach:
        if ref.n_plan_footsteps is None:
            raise InvalidParameterError("footsteps.n_plan_footsteps", None,
                                        "the plan's footstep count (StepAdaptation.fade_reach is on)")
        if out.fade_a is None:
            raise InvalidParameterError("out.fade_a", None,
                                        "the fade rows' arrays (StepAdaptation.fade_reach is on)")
        fade_rows_into(tab.xy, tab.yaw, tab.side_of, tab.latest, tab.free, int(m),
                       np.array(ref.indices, dtype=np.int64), int(ref.n_plan_footsteps), numbers, out.fade_a,
                       out.fade_b, out.fade_fixed, out.fade_w)
    return int(m)


def clip_to_limits(layout: KnotLayout, f_xy_w: np.ndarray) -> np.ndarray:
    """``f_xy_w`` (n_f, 2) moved into the reach limits of ``layout``, slot by slot (each slot's base foot is
    fixed or an earlier slot, already clipped): the box in the base foot's frame, coordinate-wise
    (compiled: :func:`controller.mpc.step_kernels.clip_into_limits`)."""
    out = np.array(f_xy_w, dtype=float)
    clip_into_limits(layout.limit_fixed, layout.limit_w, layout.limit_a, layout.limit_b, out)
    return out
