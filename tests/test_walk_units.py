"""Unit facts of the walk's post-processing: measured ZMP, polygon recovery, slip, log."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controller.walk import measured_zmp
from controller.walk.log import LOG_FIELDS, WalkLog
from controller.walk.references import time_to_next_liftoff
from controller.walk.summary import foot_slip_per_stance
from reference import halfplanes_to_polygon


@given(
    x=st.floats(-1, 1), y=st.floats(-1, 1), fz=st.floats(50, 1000), fx=st.floats(-50, 50),
    split=st.floats(0.0, 1.0), h=st.floats(-0.01, 0.01),
)
@settings(max_examples=60, deadline=None)
def test_measured_zmp_recovers_point_of_application(x, y, fz, fx, split, h):
    """Forces applied at points on the plane z = h, no torque about those points: the ZMP is their
    normal-force-weighted mean; a horizontal force applied in the plane does not move it."""
    p_left = np.array([x, y + 0.1, h])
    p_right = np.array([x + 0.2, y - 0.1, h])
    f_left = np.array([fx, 0.0, split * fz])
    f_right = np.array([0.0, -fx, (1 - split) * fz])
    w_left = np.concatenate([f_left, np.zeros(3)])
    w_right = np.concatenate([f_right, np.zeros(3)])
    zmp = measured_zmp(w_left, w_right, p_left, p_right, h)[0]
    expected = split * p_left[:2] + (1 - split) * p_right[:2]
    np.testing.assert_allclose(zmp, expected, atol=1e-9)


def test_measured_zmp_nan_without_support():
    z = measured_zmp(np.zeros(6), np.zeros(6), np.zeros(3), np.zeros(3), 0.0)
    assert np.all(np.isnan(z))


@given(n=st.integers(3, 12), r=st.floats(0.05, 2.0), cx=st.floats(-3, 3), cy=st.floats(-3, 3),
       phase=st.floats(0, 2 * np.pi))
@settings(max_examples=50, deadline=None)
def test_halfplanes_to_polygon_recovers_regular_polygon(n, r, cx, cy, phase):
    ang = phase + 2 * np.pi * np.arange(n) / n
    verts = np.c_[cx + r * np.cos(ang), cy + r * np.sin(ang)]
    nxt = np.roll(verts, -1, axis=0)
    edge = nxt - verts
    normal = np.c_[edge[:, 1], -edge[:, 0]]  # outward for counter-clockwise vertices
    A = np.vstack([normal, np.zeros((2, 2))])  # two padding rows
    b = np.concatenate([np.einsum("ij,ij->i", normal, verts), np.ones(2)])
    poly = halfplanes_to_polygon(A, b)
    assert poly.shape == (n, 2)
    # Same vertex set (order may start elsewhere): every recovered vertex is one of the true ones.
    d = np.linalg.norm(poly[:, None, :] - verts[None, :, :], axis=2).min(axis=1)
    assert d.max() < 1e-7 * max(1.0, r)


def test_foot_slip_measures_drift_after_landing():
    t = np.arange(0, 1.0, 1e-3)
    planned = (t >= 0.2) & (t < 0.8)
    foot = np.zeros((t.size, 3))
    # The foot slides 4 mm along x at constant speed during the stance, after the anchor delay.
    slide = np.clip((t - 0.3) / 0.4, 0, 1) * 0.004
    foot[:, 0] = np.where(planned, slide, 0.5)
    slips = foot_slip_per_stance(t, foot, planned, planned)
    assert slips.shape == (1,)
    assert slips[0] == pytest.approx(0.004, abs=1e-9)


def test_walk_log_preallocates_every_field_grows_and_trims_to_ticks_run():
    log = WalkLog(capacity=5, nq=3, nv=2, nu=1)
    assert set(log.arrays) == set(LOG_FIELDS)
    assert log.arrays["q"].shape == (5, 3) and log.arrays["tau"].shape == (5, 1)
    assert np.all(np.isnan(log.arrays["v"]))  # never silently zero
    log.arrays["t_s"][:2] = [0.0, 0.001]
    log.n = 2
    view = log.view()
    np.testing.assert_array_equal(view["t_s"], [0.0, 0.001])
    assert all(a.shape[0] == 2 for a in view.values())
    log.reserve(3)  # within capacity: nothing moves
    assert log.capacity == 5
    log.reserve(9)
    assert log.capacity == 9 and all(a.shape[0] == 9 for a in log.arrays.values())
    np.testing.assert_array_equal(log.arrays["t_s"][:2], [0.0, 0.001])  # rows kept
    assert np.all(np.isnan(log.arrays["t_s"][2:]))  # new rows NaN


def test_time_to_next_liftoff_counts_down_to_each_planned_liftoff():
    from reference import GaitRequest, plan

    p = plan(GaitRequest(n_steps=4), _geometry())
    t = np.linspace(0.0, p.t_end_s + 1.0, 2001)
    left = time_to_next_liftoff(p, "left", t)
    liftoffs = sorted(fs.t_liftoff_s for fs in p.footsteps if fs.side == "left")
    for tl in liftoffs:
        before = (t < tl) & (t > tl - 0.05)
        np.testing.assert_allclose(left[before], tl - t[before], atol=1e-12)
    assert np.all(np.isinf(left[t > liftoffs[-1]]))
    assert np.all(left[np.isfinite(left)] >= 0.0)


def _geometry():
    from reference import WalkerGeometry

    return WalkerGeometry()


def test_halfplanes_to_polygon_inverts_hull_halfplanes_of_the_plan_bos():
    """The BoS half-planes the MPC uses, turned back into a polygon, contain the CoPs (their diamond tips
    lie beyond them along y_SS by e)."""
    from reference import BosParams, bos_halfplanes_from_cops

    params = BosParams(p=1.0, a_m=0.05, e_m=0.05)
    cl, cr = np.array([0.3, 0.1]), np.array([0.0, -0.1])
    A, b = bos_halfplanes_from_cops(cl, cr, params, n_rows=8)
    poly = halfplanes_to_polygon(A[0], b[0])
    assert len(poly) == 4  # a diamond
    for cop in (cl, cr):
        assert np.all(A[0] @ cop <= b[0] + 1e-12)
    # The tip beyond the left CoP is e away from it.
    tip = poly[np.argmax(poly @ (cl - cr))]
    assert np.linalg.norm(tip - cl) == pytest.approx(params.e_m, abs=1e-9)


def test_com_references_equal_the_solution_at_each_time():
    from controller.mpc import Mpc, MpcConfig, mpc_reference_from_plan
    from controller.walk.references import com_references
    from reference import GaitRequest, WalkerGeometry, plan

    p = plan(GaitRequest(n_steps=4), WalkerGeometry())
    cfg = MpcConfig()
    for t0 in (0.0, 0.95, 1.337):  # standing, near a switch, off the 0.1 s grid
        s = p.sample(t0)
        ref = mpc_reference_from_plan(p, t0, cfg.problem)
        sol = Mpc(cfg).solve(s.com_w[0, :2] + 0.01, s.com_vel_w[0, :2], ref)
        # one control period, and 0.35 s across several knot intervals (each with its own ZMP and omega)
        t = t0 + np.r_[np.arange(10) * 1e-3, np.linspace(0.0, 0.35, 37)]
        assert np.unique(np.searchsorted(sol.t_s, t, side="right")).size >= 3
        pos, vel, acc = com_references(sol, t)
        for i, ti in enumerate(t):
            one = sol.com_reference_at(ti)
            np.testing.assert_allclose(pos[i], one.pos_w, atol=1e-12)
            np.testing.assert_allclose(vel[i], one.vel_w, atol=1e-12)
            np.testing.assert_allclose(acc[i], one.acc_w, atol=1e-12)


@pytest.mark.parametrize("field", ["mpc_period_s", "wbc_period_s"])
@pytest.mark.parametrize("bad", [0.0, -0.001, 0.0015, float("nan")])
def test_walk_config_periods_must_be_positive_multiples_of_the_physics_step(field, bad):
    from controller.walk import WalkConfig
    from reference import InvalidParameterError

    with pytest.raises(InvalidParameterError, match=field):
        WalkConfig(**{field: bad})


def test_degradation_notices_are_rate_limited_in_simulated_time_and_counted():
    from controller.walk.degradation import DegradationMonitor

    lines: list[str] = []
    monitor = DegradationMonitor(lines.append, max_held_wbc_ticks=5, period_s=1.0)
    assert not monitor.wbc_tick(True, 0.0)
    stops = [monitor.wbc_tick(False, 0.001 * k) for k in range(1, 5)]
    assert stops == [False] * 4 and len(lines) == 1 and "1 in a row, 1 in all" in lines[0]
    assert not monitor.wbc_tick(True, 0.006)  # a good solve resets the run, not the total
    assert [monitor.wbc_tick(False, 0.006 + 0.001 * k) for k in range(1, 6)] == [False] * 4 + [True]
    assert len(lines) == 1  # still within the second after the first notice
    assert "5 solves in a row" in monitor.held_reason()
    monitor.mpc_solve(True, 0.5)
    monitor.mpc_solve(True, 1.6)  # more than a period after its own first notice: a new one
    assert sum("MPC" in line for line in lines) == 2
    monitor.flush(2.0)
    assert "8 more since the last notice (9 in all)" in lines[-1]


def test_summary_json_is_strict_with_null_for_non_finite_numbers():
    import json

    from controller.walk.summary import strict_json_value

    value = {"a": float("nan"), "b": [1.0, float("inf"), {"c": -float("inf")}], "d": (2, "x"), "e": 0.5}
    text = json.dumps(strict_json_value(value), allow_nan=False)
    assert json.loads(text) == {"a": None, "b": [1.0, None, {"c": None}], "d": [2, "x"], "e": 0.5}


def test_a_negative_vector_after_its_flag_is_taken_as_its_value():
    from controller.cli import build_parser, join_negative_values

    opts = {"--push-direction", "--speed"}
    assert join_negative_values(["walk", "--push-direction", "-1,0,0", "--quiet"], opts) == [
        "walk", "--push-direction=-1,0,0", "--quiet"]
    joined = join_negative_values(["--speed", "-.5", "--speed", "-inf"], opts)
    assert joined == ["--speed=-.5", "--speed=-inf"]
    assert join_negative_values(["--push-direction", "--quiet"], opts) == ["--push-direction", "--quiet"]
    args = build_parser().parse_args(join_negative_values(["walk", "--push-direction", "-1,0,0"], opts))
    assert args.push_direction == "-1,0,0"


def test_planned_duration_is_the_plans():
    from reference import GaitRequest, WalkerGeometry, plan
    from reference.planner import planned_duration_s

    for request in (GaitRequest(), GaitRequest(n_steps=3, speed_mps=0.25, double_support_share=0.3),
                    GaitRequest(n_steps=5, start_duration_s=0.4, stop_duration_s=0.9)):
        assert planned_duration_s(request) == pytest.approx(plan(request, WalkerGeometry()).duration_s,
                                                            abs=1e-12)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"robot": "nope"}, "robot"),
        ({"robot": 3}, "robot"),
        ({"gait": None}, "gait"),
        ({"mpc": {}}, "mpc"),
        ({"bos": "diamond"}, "bos"),
        ({"wbc_period_s": 0.02}, "wbc_period_s"),  # slower than the 10 ms MPC
        ({"max_held_wbc_ticks": 0}, "max_held_wbc_ticks"),
        ({"max_held_wbc_ticks": 2.5}, "max_held_wbc_ticks"),
        ({"max_log_mib": -1.0}, "max_log_mib"),
        ({"settle_s": 1e308, "tail_s": 1e308}, "settle_s"),
    ],
)
def test_walk_config_validates_every_field_on_construction(kwargs, field):
    from controller.walk import WalkConfig
    from reference import InvalidParameterError

    with pytest.raises(InvalidParameterError, match=field) as err:
        WalkConfig(**kwargs)
    assert err.value.name == field


def test_walk_config_checks_how_its_parts_combine():
    from controller.mpc import MpcConfig, MpcProblemConfig
    from controller.walk import PushConfig, WalkConfig
    from reference import BosParams, GaitRequest, InvalidParameterError

    cfg = WalkConfig(gait=GaitRequest(n_steps=4))
    end = cfg.walk_duration_s
    WalkConfig(gait=cfg.gait, push=PushConfig(force_w=(0.0, 50.0, 0.0), start_s=end - 0.01))
    with pytest.raises(InvalidParameterError, match="start_s"):  # a push after the walk ends
        WalkConfig(gait=cfg.gait, push=PushConfig(force_w=(0.0, 50.0, 0.0), start_s=end))
    bos = BosParams(a_m=0.05, e_m=0.05)
    WalkConfig(bos=bos, mpc=MpcConfig(problem=MpcProblemConfig(mos_margin_m=0.03)))
    with pytest.raises(InvalidParameterError, match="mos_margin_m"):  # no BoS left inside the margin
        WalkConfig(bos=bos, mpc=MpcConfig(problem=MpcProblemConfig(mos_margin_m=0.05)))
    with pytest.raises(InvalidParameterError, match="n_steps") as err:  # over the memory budget
        WalkConfig(gait=GaitRequest(n_steps=20000))
    assert "max_log_mib" in str(err.value)
    WalkConfig(gait=GaitRequest(n_steps=20000), max_log_mib=1e6)  # a stated, raisable budget
    with pytest.raises(InvalidParameterError, match="speed_mps"):
        WalkConfig(gait=GaitRequest(speed_mps=0.01, step_length_m=0.25))  # 25 s per step


def test_sim_push_rejects_a_negative_start():
    from reference import InvalidParameterError
    from robots import Sim, load_robot

    sim = Sim(load_robot("talos"))
    with pytest.raises(InvalidParameterError, match="start_s"):
        sim.push([0.0, 10.0, 0.0], start_s=-0.1, duration_s=0.1)
    assert sim.push([0.0, 10.0, 0.0], start_s=0.0, duration_s=0.1).start_s == 0.0


def test_the_plan_starts_from_the_true_stance_whatever_the_sensor_noise():
    from controller.walk import WalkConfig
    from controller.walk.build import plan_walk
    from robots import SimConfig

    quiet = plan_walk(WalkConfig()).plan
    noisy = plan_walk(WalkConfig(sim=SimConfig(q_noise_std=0.5, v_noise_std=0.5, noise_seed=3))).plan
    for a, b in zip(quiet.footsteps, noisy.footsteps, strict=True):
        np.testing.assert_array_equal(a.position_w, b.position_w)


def test_the_walks_bos_is_the_robots_ellipse_and_soles_in_six_rows():
    """Talos' BoS is eq. 9's ellipse (``RobotConfig.bos_p`` = 2, a = e = d_h / 2 from its sole), and with step
    adaptation its soles less 1 cm a side too (``RobotConfig.bos_sole_inset_m``: the hull, 0.19 x 0.11 m of
    the 0.21 x 0.13 m sole): the adapted walk's MPC gets the hull's 6 rows where ``n_bos_rows`` is at its
    default and refuses another number by name (the fixed MPC takes more, padded, not fewer); the
    fixed-footstep walk gets the ellipse's octagon, 8 rows, keeps a user's number, a diamond keeps 4, and
    the footstep MPC refuses rows that are not the polygon's: not 4 for the diamond, an odd number for
    p > 1 (the errors name n_bos_rows)."""
    from dataclasses import replace

    from controller.mpc import MpcConfig, MpcProblemConfig
    from controller.walk import WalkConfig
    from controller.walk.build import plan_walk
    from controller.walk.config import BOS_ROWS_ABOVE_DIAMOND, for_robot
    from reference import BosParams, InvalidParameterError
    from robots import ROBOT_CONFIGS, load_robot

    talos = ROBOT_CONFIGS["talos"]
    assert talos.bos_p == 2.0 and talos.bos_sole_inset_m == 0.01 and BOS_ROWS_ABOVE_DIAMOND == 8
    robot = load_robot("talos")
    planned = plan_walk(WalkConfig(step_adaptation=True), robot)
    half_d_h = 0.5 * planned.geometry.d_h_m
    assert planned.bos == BosParams(p=2.0, a_m=half_d_h, e_m=half_d_h, sole_length_m=0.19, sole_width_m=0.11)
    assert planned.bos.a_m == pytest.approx(0.0525, abs=1e-4)  # half of d_h, half the 0.21 m sole
    assert planned.config.mpc.problem.n_bos_rows == 6
    fixed = plan_walk(WalkConfig(), robot)
    assert fixed.bos == BosParams(p=2.0, a_m=half_d_h, e_m=half_d_h)
    assert fixed.config.mpc.problem.n_bos_rows == 8
    twelve = MpcConfig(problem=MpcProblemConfig(n_bos_rows=12))
    assert for_robot(WalkConfig(mpc=twelve), talos).mpc.problem.n_bos_rows == 12
    with pytest.raises(InvalidParameterError, match="n_bos_rows") as err:
        plan_walk(WalkConfig(mpc=twelve, step_adaptation=True), robot)
    assert "soles" in str(err.value)
    plan_walk(WalkConfig(mpc=twelve, bos=planned.bos), robot)  # the fixed MPC: 6 rows padded to 12
    with pytest.raises(InvalidParameterError, match="n_bos_rows") as err:
        plan_walk(WalkConfig(mpc=MpcConfig(problem=MpcProblemConfig(n_bos_rows=5)), bos=planned.bos), robot)
    assert "soles" in str(err.value)
    diamond = BosParams.from_d_h(planned.geometry.d_h_m)
    assert for_robot(WalkConfig(bos=diamond), talos).mpc.problem.n_bos_rows == 4
    assert for_robot(WalkConfig(), replace(talos, bos_p=1.0)).mpc.problem.n_bos_rows == 4
    assert for_robot(WalkConfig(step_adaptation=True), replace(talos, bos_p=1.0)).mpc.problem.n_bos_rows == 6
    with pytest.raises(InvalidParameterError, match="n_bos_rows") as err:
        plan_walk(WalkConfig(bos=diamond, step_adaptation=True,
                             mpc=MpcConfig(problem=MpcProblemConfig(n_bos_rows=8))), robot)
    assert "diamond" in str(err.value)
    with pytest.raises(InvalidParameterError, match="n_bos_rows") as err:
        plan_walk(WalkConfig(bos=fixed.bos, step_adaptation=True,
                             mpc=MpcConfig(problem=MpcProblemConfig(n_bos_rows=9))), robot)
    assert "even" in str(err.value)
    plan_walk(WalkConfig(step_adaptation=True), robot)  # the defaults: the hull's 6 rows
