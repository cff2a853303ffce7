"""``StepAdaptation.fade_reach``: the reach rows of the footstep after the MPC's last footstep variable at
the place the re-planner gives it (``reference.replan.remaining_step_displacements``'s linear fade)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controller.mpc import MpcProblemConfig, StepAdaptation, mpc_reference_from_plan
from controller.mpc.footsteps import knot_layout
from controller.mpc.step_kernels import fade_clip_into
from controller.mpc.step_problem import footstep_param_shapes
from reference import GaitRequest, StepLimits, WalkerGeometry, plan
from reference.errors import InvalidParameterError
from reference.replan import remaining_step_displacements

#: Talos-like legs and soles (the README's push walks: 0.4 m/s, 7 steps, 0.17 m wide).
GEO = WalkerGeometry(leg_length_left_m=0.88, leg_length_right_m=0.88, sole_length_m=0.21, sole_width_m=0.13,
                     d_h_m=0.105, mass_kg=90.0, com_height_m=0.88)
#: A reach like Talos' (``robots.step_limits``: 0.51 m along the stance foot).
LIMITS = StepLimits(max_forward_m=0.51, max_backward_m=0.51, min_width_m=0.01, max_width_m=0.7)


def _layout(walk, t_s: float, fade: bool = True):
    cfg = MpcProblemConfig(step_adaptation=StepAdaptation(limits=LIMITS, fade_reach=fade))
    ref = mpc_reference_from_plan(walk, t_s, cfg)
    return ref.footsteps, knot_layout(ref.footsteps, ref.t_s, ref.zmp_w, cfg.step_adaptation)


def _row_value(lay, f_xy: np.ndarray) -> np.ndarray:
    """fade_a (fade_fixed + sum_s fade_w[s] F_s) - fade_b (<= 0: the rows hold)."""
    at = lay.fade_fixed + lay.fade_w @ f_xy
    return lay.fade_a @ at - lay.fade_b


@settings(max_examples=25, deadline=None)
@given(speed=st.floats(0.15, 0.5), width=st.floats(0.14, 0.24), n_steps=st.integers(5, 9),
       phase=st.floats(0.0, 1.0), move=st.tuples(st.floats(-1.2, 1.2), st.floats(-0.5, 0.5)))
def test_fade_rows_hold_at_the_plan_and_are_the_replanned_step(
        speed: float, width: float, n_steps: int, phase: float, move: tuple[float, float]) -> None:
    """Random plans and times: the rows exist where the footstep N after the last variable F_m is before the
    closing stance's second footstep and in the horizon; at the planned footsteps they hold (the plan stays
    feasible); for a random move of F_m, their left side is the reach rows of the step from F_m to N where
    ``remaining_step_displacements`` puts N (to 1e-12 m)."""
    walk = plan(GaitRequest(speed_mps=speed, n_steps=n_steps, step_width_m=width), GEO, t0_s=1.0)
    t = 1.0 + phase * (walk.footsteps[-3].t_touchdown_s - 1.0)
    fs, lay = _layout(walk, t)
    m = lay.free.size
    assert m >= 1
    j_m = int(lay.free[-1])
    i_m = fs.indices[j_m]
    has_next = j_m + 1 < fs.n_footsteps
    expect = has_next and i_m < n_steps - 2
    assert (lay.fade_w != 0.0).any() == expect
    if not expect:
        assert np.all(lay.fade_b == 1.0e3)
        return
    assert np.all(_row_value(lay, lay.f_nominal) <= 1e-12)
    f = lay.f_nominal.copy()
    f[m - 1] += np.array(move)
    changes = {fs.indices[int(j)]: f[s] - lay.f_nominal[s] for s, j in enumerate(lay.free)}
    delta = remaining_step_displacements(n_steps, changes)
    n_new = fs.xy_w[j_m + 1] + delta[i_m + 1]
    own = lay.fade_a @ (n_new - f[m - 1])  # the reach rows of the re-planned step
    assert np.allclose(lay.fade_a @ (lay.fade_fixed + lay.fade_w @ f), own, rtol=0.0, atol=1e-12)


def test_fade_rows_cut_the_backward_placement_of_the_measured_push() -> None:
    """The README's backward ss45 push (0.4 m/s, 7 steps): with footsteps 3 and 4 the variables, N is the
    closing stance (w = 0) and the rows are the reach of the fixed closing footstep from F_4: F_4 1.1 m
    behind its plan, 1.5 m behind the closing footstep, is infeasible (1.1 - 0.25 m beyond the 0.51 m
    reach), F_4 at the plan and 0.2 m behind it are feasible; the rigid model (no rows) accepted it. Off,
    the layout has no rows and an unset plan count is refused when on, naming it."""
    walk = plan(GaitRequest(speed_mps=0.4, n_steps=7, step_width_m=0.17), GEO, t0_s=1.0)
    t = walk.footsteps[3].t_liftoff_s - 0.2  # footstep 2 lands within the freeze time: 3, 4 free
    fs, lay = _layout(walk, t)
    assert [fs.indices[int(j)] for j in lay.free] == [3, 4]
    assert lay.fade_w.tolist() == [0.0, -1.0]  # w = 0: the closing stance does not move with F_4
    closing = walk.footsteps[5].position_w[:2]
    assert np.allclose(lay.fade_fixed, closing, atol=1e-12)
    f = lay.f_nominal.copy()
    f[1, 0] -= 1.1
    assert closing[0] - f[1, 0] > 1.3
    assert _row_value(lay, f).max() == pytest.approx(closing[0] - f[1, 0] - LIMITS.max_forward_m, abs=0.02)
    assert _row_value(lay, f).max() > 0.8
    for back in (0.0, 0.2):
        g = lay.f_nominal.copy()
        g[1, 0] -= back
        assert _row_value(lay, g).max() <= 1e-12
    _, off = _layout(walk, t, fade=False)
    assert off.fade_a is None
    off_cfg = MpcProblemConfig(step_adaptation=StepAdaptation(limits=LIMITS))
    assert "fade_b" not in footstep_param_shapes(off_cfg)
    with pytest.raises(InvalidParameterError, match="n_plan_footsteps"):
        knot_layout(dataclasses.replace(fs, n_plan_footsteps=None), np.linspace(t, t + 1.6, 17),
                    np.zeros((17, 2)), StepAdaptation(limits=LIMITS, fade_reach=True))
    with pytest.raises(InvalidParameterError, match="fade_reach"):
        StepAdaptation(limits=LIMITS, fade_reach=1)


def test_the_expansion_point_is_moved_into_the_fade_rows_or_they_are_relaxed_to_it() -> None:
    """``fade_clip_into``: an expansion point whose F_4 is 0.7 m behind the plan (F_3 at the plan) is moved
    into the intersection of its own reach box and the fade rows (both hold after, to 1e-12 m; the rows
    keep their bounds); with F_3 1.6 m behind (boxes disjoint) the rows are relaxed to the clipped point
    (hold with equality on the binding row) and the own reach box holds."""
    walk = plan(GaitRequest(speed_mps=0.4, n_steps=7, step_width_m=0.17), GEO, t0_s=1.0)
    _, lay = _layout(walk, walk.footsteps[3].t_liftoff_s - 0.2)
    bound = lay.fade_b.copy()
    for back_3, meets in ((0.0, True), (1.6, False)):
        b = bound.copy()
        f = lay.f_nominal.copy()
        f[0, 0] -= back_3
        f[1, 0] -= 0.7 + back_3
        fade_clip_into(lay.limit_fixed, lay.limit_w, lay.limit_a, lay.limit_b, lay.fade_a, b, lay.fade_fixed,
                       lay.fade_w, f, 8)
        for s in range(2):  # own reach box
            base = lay.limit_fixed[s] + lay.limit_w[s] @ f
            assert np.all(lay.limit_a[s] @ (f[s] - base) <= lay.limit_b[s] + 1e-12)
        value = lay.fade_a @ (lay.fade_fixed + lay.fade_w @ f)
        assert np.all(value <= b + 1e-12)
        assert np.array_equal(b, bound) == meets
        if not meets:
            assert np.isclose(value - b, 0.0, atol=1e-12).any()


def test_off_packs_main_s_parameters_and_on_adds_four_rows_that_the_solution_meets() -> None:
    """One MPC solve on the measured case's reference (footsteps 3, 4 free, the closing stance next), the
    CoM pushed 0.6 m/s backward: off, the parameter vector is the one with the rows less their 16 trailing
    entries (the fade rows' parameters are appended last; the expansion point equal to 1e-12 m: it is
    clipped more often on), and the QP has 4 rows fewer; on, solved (no fallback; soft rows violated
    by the push), the footsteps meet the rows (1e-6 m, the solver's tolerance; one solve moves them by at most
    the 5 cm trust region, so the rows do not bind yet)."""
    from controller.mpc import Mpc, MpcConfig

    walk = plan(GaitRequest(speed_mps=0.4, n_steps=7, step_width_m=0.17), GEO, t0_s=1.0)
    t = walk.footsteps[3].t_liftoff_s - 0.2
    sols, params, n_con = [], [], []
    for fade in (False, True):
        adapt = StepAdaptation(limits=LIMITS, fade_reach=fade)
        cfg = MpcConfig(problem=MpcProblemConfig(step_adaptation=adapt))
        mpc = Mpc(cfg)
        ref = mpc_reference_from_plan(walk, t, cfg.problem)
        sols.append(mpc.solve(ref.com_pos_w[0], ref.com_vel_w[0] + np.array([-0.6, 0.0]), ref))
        params.append(mpc._p.copy())
        n_con.append(mpc.problem.n_con)
        lay = mpc._steps.layout if fade else None
    assert n_con[1] == n_con[0] + 4 and params[1].size == params[0].size + 16
    f_lin = mpc.problem.params.slices["f_lin"]
    head = params[1][: params[0].size]
    keep = np.ones(params[0].size, dtype=bool)
    keep[f_lin] = False
    assert np.array_equal(params[0][keep], head[keep])
    assert np.allclose(params[0][f_lin], head[f_lin], rtol=0.0, atol=1e-12)
    on = sols[1]
    assert not on.fallback and list(on.footstep_indices) == [3, 4]
    assert np.all(_row_value(lay, np.asarray(on.footsteps_xy_w)) <= 1e-6)
