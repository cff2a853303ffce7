"""The start's forward lean (GaitRequest.start_liftoff_mos_m): the plan's XCoM at the first lift-off sits
at the requested eq. (9) margin, with the least lean, a C2 trajectory, and nothing else of the plan
changed."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controller.cli import EXIT_BAD_ARGS, main
from reference import GaitRequest, InvalidParameterError, WalkerGeometry, mos, plan
from reference.errors import InfeasibleGaitError

GEO = WalkerGeometry()
#: The lean is found with the XCoM's omega0 of the unleaned plan; the lean moves the eq. (3) height at the
#: lift-off by well under a millimetre, which moves omega0 by under 0.1 % and the XCoM (v / omega0, v < 0.3
#: m/s at the lift-off) by under 0.3 mm.
MARGIN_TOL_M = 3e-4


def liftoff_mos_m(p, lean_m: float | None = None) -> float:
    """The plan's eq. (9) MoS at the first lift-off against the first single support's CoP pair (as
    ``Plan.liftoff_mos_m``); with ``lean_m``, of the same plan's trajectory with that lean instead (omega0
    and offsets of the plan)."""
    if lean_m is None:
        return p.liftoff_mos_m()
    fs = p.footsteps[0]
    at_lo = p.sample(fs.t_liftoff_s)
    in_ss = p.sample(0.5 * (fs.t_liftoff_s + fs.t_touchdown_s))
    traj = p.com_trajectory
    t = np.array([fs.t_liftoff_s - p.t0_s])
    c0, v0, _ = traj.evaluate(t)
    c1, v1, _ = replace(traj, lean_m=lean_m).evaluate(t)
    xcom_w = at_lo.xcom_w + (c1 - c0) + (v1 - v0) / at_lo.omega0_rps[0]
    return float(mos(xcom_w, in_ss.cop_left_w, in_ss.cop_right_w, p.bos_params)[0])


def test_talos_start_from_rest_is_outside_the_bos_and_the_lean_puts_it_at_the_margin():
    plain = plan(GaitRequest(speed_mps=0.4, start_liftoff_mos_m=None), GEO)
    leaned = plan(GaitRequest(speed_mps=0.4, start_liftoff_mos_m=0.01), GEO)
    assert liftoff_mos_m(plain) < -0.01  # -1.7 cm: the reason for the lean
    assert liftoff_mos_m(leaned) == pytest.approx(0.01, abs=MARGIN_TOL_M)
    assert 0.0 < leaned.com_trajectory.lean_m < 0.5 * leaned.request.step_length_m


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    speed=st.floats(0.25, 0.6),
    turn=st.floats(-0.3, 0.3),
    lateral=st.floats(-0.1, 0.1),
    margin=st.floats(0.0, 0.015),
    first=st.sampled_from(["left", "right"]),
)
def test_lean_gives_the_margin_with_the_least_lean_and_changes_nothing_else(speed, turn, lateral, margin,
                                                                            first):
    kw = dict(speed_mps=speed, turn_rate_rps=turn, lateral_speed_mps=lateral, n_steps=4,
              first_swing_side=first)
    plain = plan(GaitRequest(**kw, start_liftoff_mos_m=None), GEO)
    leaned = plan(GaitRequest(**kw, start_liftoff_mos_m=margin), GEO)
    lean = leaned.com_trajectory.lean_m
    got = liftoff_mos_m(leaned)
    if lean == 0.0:  # the start from rest already has the margin
        assert liftoff_mos_m(plain) >= margin
        assert got == liftoff_mos_m(plain)
    else:
        assert got == pytest.approx(margin, abs=MARGIN_TOL_M)
        assert liftoff_mos_m(leaned, 0.97 * lean) < margin  # the least lean: 3 % less misses the margin
    # footsteps, timing and contact phases are the plan's own
    for a, b in zip(plain.footsteps, leaned.footsteps, strict=True):
        np.testing.assert_array_equal(a.position_w, b.position_w)
        assert (a.yaw_rad, a.t_liftoff_s, a.t_touchdown_s) == (b.yaw_rad, b.t_liftoff_s, b.t_touchdown_s)
    assert plain.phases == leaned.phases
    # the CoM is the plan's own outside the lean's window (exactly: the bump adds nothing there)
    traj = leaned.com_trajectory
    t = np.linspace(0.0, plain.duration_s, 2001)
    outside = (t <= traj.lean_start_s) | (t >= traj.lean_start_s + traj.lean_duration_s)
    a, b = plain.com_trajectory.jet(t), traj.jet(t)
    np.testing.assert_array_equal(a[..., outside], b[..., outside])
    # and it never moves backward along the path
    assert traj.progress(t)[1].min() >= 0.0


def test_lean_trajectory_is_c2_by_finite_differences():
    p = plan(GaitRequest(speed_mps=0.5, turn_rate_rps=0.2, start_liftoff_mos_m=0.01), GEO)
    traj = p.com_trajectory
    t0, dur = traj.lean_start_s, traj.lean_duration_s
    t = np.linspace(t0 - 0.05, t0 + dur + 0.05, 301)
    h = 1e-5
    _, ds, dds = traj.progress(t)
    sp, sm = traj.progress(t + h)[0], traj.progress(t - h)[0]
    vp, vm = traj.progress(t + h)[1], traj.progress(t - h)[1]
    # central differences: O(h^2) truncation (|s'''| < 100 m/s^3 here) plus 1e-16 / h rounding
    np.testing.assert_allclose((sp - sm) / (2 * h), ds, atol=1e-7)
    np.testing.assert_allclose((vp - vm) / (2 * h), dds, atol=1e-6)
    _, v, a = traj.evaluate(t)
    cp, vp2, _ = traj.evaluate(t + h)
    cm, vm2, _ = traj.evaluate(t - h)
    np.testing.assert_allclose((cp - cm) / (2 * h), v, atol=1e-7)
    np.testing.assert_allclose((vp2 - vm2) / (2 * h), a, atol=1e-6)
    # C2 at the window's ends: no jump in position, speed or acceleration across them
    for edge in (t0, t0 + dur):
        e = np.array([edge - 1e-9, edge + 1e-9])
        for k, tol in ((0, 1e-9), (1, 1e-7), (2, 1e-5)):
            jet = traj.jet(e)[k]
            assert np.abs(jet[:, 1] - jet[:, 0]).max() < tol


def test_no_lean_when_the_start_from_rest_already_has_the_margin():
    plain = plan(GaitRequest(speed_mps=0.2, start_liftoff_mos_m=None), GEO)
    assert liftoff_mos_m(plain) > 0.0  # +0.2 cm at 0.2 m/s
    same = plan(GaitRequest(speed_mps=0.2, start_liftoff_mos_m=0.0), GEO)
    assert same.com_trajectory.lean_m == 0.0


def test_bad_margins_name_the_field():
    with pytest.raises(InvalidParameterError, match="start_liftoff_mos_m"):
        GaitRequest(start_liftoff_mos_m=float("nan"))
    # the diamond's half-width a bounds every margin (its centre is a b / sqrt(a^2 + b^2) < a inside)
    with pytest.raises(InfeasibleGaitError, match="start_liftoff_mos_m"):
        plan(GaitRequest(start_liftoff_mos_m=GEO.d_h_m / 2), GEO)


def test_an_unreachable_margin_gets_the_best_lean_on_the_scan():
    """A wide stance with a long double support (0.21 m/s, 0.42 m steps, 0.27 m wide, 57 % double support):
    the start from rest has 0.94 cm, short of the 1 cm asked, and any lean only lowers it (the XCoM moves
    toward the diamond's narrow end): the best effort is no lean, the plan of the start from rest."""
    kw = dict(speed_mps=0.2141, step_length_m=0.4206, step_width_m=0.2703, double_support_share=0.5669,
              turn_rate_rps=0.1033, lateral_speed_mps=-0.055, n_steps=4, first_swing_side="right")
    best = plan(GaitRequest(**kw, start_liftoff_mos_m=0.01), GEO)
    plain = plan(GaitRequest(**kw, start_liftoff_mos_m=None), GEO)
    got = liftoff_mos_m(best)
    assert got == liftoff_mos_m(plain) < 0.01
    # the lean's window as documented: it ends at the second progress knot, and the lift-off t_lo is
    # (3 - sqrt 3) / 6 of the way into it
    traj = best.com_trajectory
    t_lo, knot = best.footsteps[0].t_liftoff_s - best.t0_s, float(traj.knot_times_s[1])
    tau = (3.0 - np.sqrt(3.0)) / 6.0
    t_a = t_lo - tau / (1.0 - tau) * (knot - t_lo)
    windowed = replace(best, com_trajectory=replace(traj, lean_start_s=t_a, lean_duration_s=knot - t_a))
    leans = np.linspace(0.0, 0.5 * best.request.step_length_m, 49)[1:]  # the scan's own grid
    assert max(liftoff_mos_m(windowed, a) for a in leans) < got
    assert best.com_trajectory.lean_m == 0.0 and "start lean 0.00 cm" in best.summary()


@pytest.mark.parametrize(("value", "needle"), [("abc", "--start-mos"), ("0.06", "--start-mos")])
def test_cli_start_mos_errors_name_the_flag(value, needle, capsys, tmp_path):
    try:
        code = main(["walk", "--start-mos", value, "--check", "--out", str(tmp_path)])
    except SystemExit as stop:  # argparse's own exit for an unparsable value
        code = stop.code
    assert code == EXIT_BAD_ARGS
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
