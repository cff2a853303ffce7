"""Plan: derivative consistency, contact phases, footsteps, start/stop at rest, eq. (5) steady state."""

import math

import numpy as np
import pytest

from reference import (
    GaitRequest,
    GeometryError,
    InvalidParameterError,
    Plan,
    WalkerGeometry,
    mos,
    pendulum_height,
    plan,
)

GEO = WalkerGeometry()
DEFAULT = plan(GaitRequest(), GEO)
TURNING = plan(
    GaitRequest(n_steps=6, turn_rate_rps=0.4, lateral_speed_mps=0.05, heel_strike_pitch_rad=0.3),
    GEO,
    left_foot_w=(0.3, 1.1, 0.5),
    right_foot_w=(0.38, 0.93, 0.4),
    com_w=(0.35, 1.0, 0.84),
    t0_s=3.0,
    require_feasible_com=False,  # a 0.3 rad heel strike asks the CoM to fall at 1.07 g
)
PLANS = {"default": DEFAULT, "turning": TURNING}


def _fd(p: Plan, t: np.ndarray, h: float = 1e-6):
    return p.sample(t), p.sample(t + h), p.sample(t - h), h


@pytest.mark.parametrize("name", list(PLANS))
def test_velocity_and_acceleration_match_finite_differences(name):
    """Central FD (h = 1e-6 s) of position/velocity vs the analytic rates; FD error ~1e-7, round-off ~1e-8."""
    p = PLANS[name]
    t = np.linspace(p.t0_s + 1e-5, p.t_end_s - 1e-5, 4001)
    s, sp, sm, h = _fd(p, t)
    for pos, vel, acc in [
        ("com_w", "com_vel_w", "com_acc_w"),
        ("left_foot_pos_w", "left_foot_vel_w", "left_foot_acc_w"),
        ("right_foot_pos_w", "right_foot_vel_w", "right_foot_acc_w"),
        ("left_foot_yaw_rad", "left_foot_yaw_rate_rps", "left_foot_yaw_acc_rps2"),
        ("right_foot_yaw_rad", "right_foot_yaw_rate_rps", "right_foot_yaw_acc_rps2"),
    ]:
        fd_v = (getattr(sp, pos) - getattr(sm, pos)) / (2 * h)
        fd_a = (getattr(sp, vel) - getattr(sm, vel)) / (2 * h)
        np.testing.assert_allclose(getattr(s, vel), fd_v, atol=1e-6, err_msg=pos)
        np.testing.assert_allclose(getattr(s, acc), fd_a, atol=1e-5, err_msg=vel)
    np.testing.assert_allclose(s.zmp_ref_vel_w, (sp.zmp_ref_w - sm.zmp_ref_w) / (2 * h), atol=1e-6)


@pytest.mark.parametrize("name", list(PLANS))
def test_c1_across_phase_switches(name):
    """No velocity or acceleration jumps at contact switches: compare both sides of every boundary."""
    p = PLANS[name]
    bounds = np.array([ph.t_start_s for ph in p.phases[1:]])
    eps = 1e-7
    before, after = p.sample(bounds - eps), p.sample(bounds + eps)
    for field in ("com_vel_w", "left_foot_vel_w", "right_foot_vel_w"):
        np.testing.assert_allclose(getattr(before, field), getattr(after, field), atol=1e-5)
    for field in ("com_acc_w", "left_foot_acc_w", "right_foot_acc_w"):
        np.testing.assert_allclose(getattr(before, field), getattr(after, field), atol=1e-4)


@pytest.mark.parametrize("name", list(PLANS))
def test_phases_tile_time_and_contacts_agree(name):
    p = PLANS[name]
    assert p.phases[0].t_start_s == p.t0_s
    assert p.phases[-1].t_end_s == pytest.approx(p.t_end_s)
    for a, b in zip(p.phases[:-1], p.phases[1:], strict=True):
        assert a.t_end_s == b.t_start_s and a.t_end_s > a.t_start_s
        assert {a.support, b.support} & {"double"}  # single supports are separated by double supports
    assert p.phases[0].support == p.phases[-1].support == "double"
    mids = np.array([0.5 * (ph.t_start_s + ph.t_end_s) for ph in p.phases])
    s = p.sample(mids)
    for k, ph in enumerate(p.phases):
        assert s.left_in_contact[k] == (ph.support in ("double", "left"))
        assert s.right_in_contact[k] == (ph.support in ("double", "right"))
        # the foot not in contact is off the ground at mid swing; feet in contact are still and on it
        for side in ("left", "right"):
            pos = getattr(s, f"{side}_foot_pos_w")[k]
            vel = getattr(s, f"{side}_foot_vel_w")[k]
            if getattr(s, f"{side}_in_contact")[k]:
                assert pos[2] == 0.0 and np.all(vel == 0.0)
            else:
                assert pos[2] == pytest.approx(p.request.swing_height_m, rel=1e-9)


@pytest.mark.parametrize("name", list(PLANS))
def test_footsteps_land_where_sampled(name):
    p = PLANS[name]
    assert len(p.footsteps) == p.request.n_steps
    for f in p.footsteps:
        for t in (f.t_touchdown_s, f.t_touchdown_s + 0.01, p.t_end_s):
            s = p.sample(t)
            if t == p.t_end_s and f is not p.footsteps[-1] and any(
                g.side == f.side and g.t_touchdown_s > f.t_touchdown_s for g in p.footsteps
            ):
                continue
            np.testing.assert_allclose(getattr(s, f"{f.side}_foot_pos_w")[0], f.position_w, atol=1e-12)
            assert getattr(s, f"{f.side}_foot_yaw_rad")[0] == pytest.approx(f.yaw_rad, abs=1e-12)
            assert np.all(getattr(s, f"{f.side}_foot_vel_w")[0] == 0.0)
        # lands with zero vertical velocity (and zero velocity overall) just before touchdown
        s = p.sample(f.t_touchdown_s - 1e-6)
        assert np.max(np.abs(getattr(s, f"{f.side}_foot_vel_w")[0])) < 1e-3


@pytest.mark.parametrize("name", list(PLANS))
def test_start_and_end_at_rest_on_the_given_stance(name):
    p = PLANS[name]
    start, end = p.sample(p.t0_s), p.sample(p.t_end_s)
    init_left, init_right = p.initial_stance
    np.testing.assert_allclose(start.left_foot_pos_w[0], init_left.position_w, atol=1e-15)
    np.testing.assert_allclose(start.right_foot_pos_w[0], init_right.position_w, atol=1e-15)
    assert start.left_foot_yaw_rad[0] == init_left.yaw_rad
    assert start.right_foot_yaw_rad[0] == init_right.yaw_rad
    for s in (start, end):
        np.testing.assert_allclose(s.com_vel_w, 0.0, atol=1e-12)
        np.testing.assert_allclose(s.com_acc_w, 0.0, atol=1e-12)
        assert s.left_in_contact[0] and s.right_in_contact[0]
    # end: CoM over the midpoint of the closed stance, ZMP there too
    mid = 0.5 * (end.left_foot_pos_w[0, :2] + end.right_foot_pos_w[0, :2])
    np.testing.assert_allclose(end.com_w[0, :2], mid, atol=1e-12)
    np.testing.assert_allclose(end.zmp_ref_w[0], mid, atol=1e-12)
    # clamping: outside the plan you get standing
    np.testing.assert_allclose(p.sample(p.t_end_s + 5.0).com_w, end.com_w)
    np.testing.assert_allclose(p.sample(p.t0_s - 5.0).com_w, start.com_w)


def test_given_com_is_the_start():
    s = TURNING.sample(TURNING.t0_s)
    np.testing.assert_allclose(s.com_w[0], [0.35, 1.0, 0.84], atol=1e-12)


def test_default_steady_state_is_eq5():
    """Between the first and last apexes: x = v t + c, y = A_y cos(omega t + phi); z = eq. (3) in SS."""
    p = DEFAULT
    ct = p.com_trajectory
    t = np.linspace(ct.knot_times_s[1], ct.knot_times_s[-2], 500) + p.t0_s
    s = p.sample(t)
    np.testing.assert_allclose(np.diff(s.com_w[:, 0]) / np.diff(t), p.request.speed_mps, rtol=1e-12)
    phase = p.omega_rps * (t - p.t0_s - ct.first_apex_s)
    # the first stance foot is the right one, so the first apex is at -A_y
    np.testing.assert_allclose(s.com_w[:, 1], -p.amplitude_m * np.cos(phase), atol=1e-12)
    assert p.omega_rps == pytest.approx(math.pi * p.cadence_sps)
    ss = [ph for ph in p.phases if ph.support != "double"]
    for ph in ss[1:-1]:
        tt = np.linspace(ph.t_start_s, ph.t_end_s, 7)[1:-1]
        smp = p.sample(tt)
        cop = smp.left_foot_pos_w[0, :2] if ph.support == "left" else smp.right_foot_pos_w[0, :2]
        np.testing.assert_allclose(smp.com_w[:, 2], pendulum_height(smp.com_w[:, :2], cop, 0.87), atol=1e-12)
        np.testing.assert_allclose(smp.zmp_ref_w, np.broadcast_to(cop, (5, 2)), atol=1e-15)


RAMPED = plan(GaitRequest(n_steps=9, ramp_up_steps=3, ramp_down_steps=2, lateral_speed_mps=0.05), GEO)


@pytest.mark.parametrize("p", [DEFAULT, RAMPED], ids=["default", "ramped"])
def test_com_crosses_saddle_midpoint_at_mid_double_support(p):
    for ph in p.phases[1:-1]:
        if ph.support == "double":
            s = p.sample(0.5 * (ph.t_start_s + ph.t_end_s))
            mid = 0.5 * (s.left_foot_pos_w[0, :2] + s.right_foot_pos_w[0, :2])
            np.testing.assert_allclose(s.com_w[0, :2], mid, atol=1e-12)


def test_speed_ramp_over_several_steps():
    """Ramp steps N_up = 3, N_down = 2: at the same cadence the step lengths along the path are d_SL j / 3
    (j = 1..3), d_SL in cruise, d_SL (n - j) / 2 at the end (then the closing step); the planned CoM
    speed-up peaks at 1.875 v / (N T) (the smoothstep's peak rate over a v / N speed change in one
    period), not the 1.875 v / T of a one-step ramp; the acceleration is continuous across every knot
    (C2) and the CoM ends at rest over the closed stance."""
    r, d = RAMPED.request, RAMPED.request.step_length_m
    share = np.array([1 / 3, 2 / 3, 1, 1, 1, 1, 1, 0.5, 0.0])
    straight = plan(GaitRequest(n_steps=9, ramp_up_steps=3, ramp_down_steps=2), GEO)
    xs = np.array([f.position_w[0] for f in straight.footsteps])
    np.testing.assert_allclose(np.diff(np.r_[0.0, xs]), share * d, atol=1e-12)
    t = np.linspace(straight.t0_s, straight.t_end_s, 20001)
    acc = straight.sample(t).com_acc_w[:, 0]
    one = plan(GaitRequest(n_steps=9), GEO).sample(t).com_acc_w[:, 0]
    period = r.step_period_s
    assert np.abs(one).max() == pytest.approx(1.875 * r.speed_mps / period, rel=1e-3)
    assert acc.max() == pytest.approx(1.875 * r.speed_mps / (3 * period), rel=1e-3)  # speed-up, 3 steps
    assert -acc.min() == pytest.approx(1.875 * r.speed_mps / (2 * period), rel=1e-3)  # slow-down, 2 steps
    ct = straight.com_trajectory
    for tk in ct.knot_times_s:
        a = straight.sample(np.array([tk - 1e-7, tk + 1e-7])).com_acc_w[:, 0]
        assert a[0] == pytest.approx(a[1], abs=1e-4)
    end = straight.sample(straight.t_end_s)
    np.testing.assert_allclose(end.com_vel_w[0], 0.0, atol=1e-12)
    closed = 0.5 * (straight.footsteps[-1].position_w[:2] + straight.footsteps[-2].position_w[:2])
    np.testing.assert_allclose(end.com_w[0, :2], closed, atol=1e-9)


def test_ramp_steps_must_be_positive_integers():
    for bad in (0, 1.5, True):
        with pytest.raises(InvalidParameterError, match="ramp_up_steps"):
            GaitRequest(ramp_up_steps=bad)


def test_turning_yaw_and_side_stepping():
    r = GaitRequest(n_steps=8, turn_rate_rps=0.3)
    p = plan(r, GEO)
    yaws = np.array([f.yaw_rad for f in p.footsteps])
    per_step = r.turn_rate_rps / r.cadence_sps
    np.testing.assert_allclose(np.diff(yaws[:-1]), per_step, atol=1e-12)
    assert yaws[-1] == pytest.approx(yaws[-2])
    # the feet keep the step width across the walking direction at every footstep
    lat = plan(GaitRequest(n_steps=8, lateral_speed_mps=0.1), GEO)
    ys = np.array([f.position_w[1] - (0.085 if f.side == "left" else -0.085) for f in lat.footsteps])
    np.testing.assert_allclose(np.diff(ys[:-1]), 0.1 / GaitRequest().cadence_sps, atol=1e-12)


def test_heel_strike_raises_com_on_landing():
    flat = plan(GaitRequest(n_steps=4), GEO)
    heel = plan(GaitRequest(n_steps=4, heel_strike_pitch_rad=0.3), GEO)
    ds = next(ph for ph in flat.phases[1:-1] if ph.support == "double")
    t = np.linspace(ds.t_start_s, ds.t_end_s, 11)
    dz = heel.sample(t).com_w[:, 2] - flat.sample(t).com_w[:, 2]
    assert dz[0] == pytest.approx(0.0, abs=1e-12) and dz[-1] == pytest.approx(0.0, abs=1e-12)
    assert 0.0 < dz.max() < 2 * 0.1 * math.sin(0.15)  # below the eq. (8) extension of the landing leg


@pytest.mark.parametrize("name", list(PLANS))
def test_zmp_inside_support_polygon(name):
    p = PLANS[name]
    t = np.linspace(p.t0_s, p.t_end_s, 800)
    s = p.sample(t)
    a, b = p.support_halfplanes(t)
    assert a.shape == (800, 8, 2)
    np.testing.assert_allclose(np.linalg.norm(a, axis=2), 1.0, atol=1e-14)
    margin = np.min(b - np.einsum("nkj,nj->nk", a, s.zmp_ref_w), axis=1)
    assert np.all(margin >= -1e-12)
    # in single support the ZMP sits at the sole centre: margin = half the sole width
    single = ~(s.left_in_contact & s.right_in_contact)
    np.testing.assert_allclose(margin[single], 0.5 * GEO.sole_width_m, atol=1e-12)


SIDESTEP = plan(GaitRequest(n_steps=6, lateral_speed_mps=0.05), GEO)


@pytest.mark.parametrize("p", [DEFAULT, SIDESTEP], ids=["default", "sidestep"])
def test_steady_xcom_inside_eq9_bos(p):
    """In every single support from the second to the second-last, the reference XCoM keeps MoS > 0 in the
    eq. (9) BoS (diamond, a = e = d_h/2) of (stance CoP, touchdown CoP); half-plane form = mos() inside.

    Not asserted (a property of the constant-speed reference, reported): at the end of each double support
    the XCoM (v/omega0 = 12 cm ahead of the CoM) passes the leading CoP and leaves the two-CoP BoS by up to
    about 2 cm, the first and closing steps leave it too, and on a 1 m radius turn (0.4 rad/s at 0.4 m/s)
    the outer-stance steps leave it by about 1.3 cm."""
    single = [ph for ph in p.phases if ph.support != "double"]
    t = np.concatenate([np.linspace(ph.t_start_s, ph.t_end_s, 60)[:-1] for ph in single[1:-1]])
    s = p.sample(t)
    m = mos(s.xcom_w, s.cop_left_w, s.cop_right_w, p.bos_params)
    assert np.all(m > 0.0)
    a, b = p.bos_halfplanes(t)
    np.testing.assert_allclose(np.min(b - np.einsum("nkj,nj->nk", a, s.xcom_w), axis=1), m, atol=1e-12)


def test_bad_inputs_name_the_value():
    for kwargs, field in [
        ({"speed_mps": float("nan")}, "speed_mps"),
        ({"speed_mps": -0.1}, "speed_mps"),
        ({"step_length_m": 0.0}, "step_length_m"),
        ({"step_width_m": 0.0}, "step_width_m"),
        ({"step_width_m": -0.1}, "step_width_m"),
        ({"n_steps": 1}, "n_steps"),
        ({"n_steps": 2.5}, "n_steps"),
        ({"double_support_share": 1.0}, "double_support_share"),
        ({"amplitude_law": "magic"}, "amplitude_law"),
        ({"first_swing_side": "middle"}, "first_swing_side"),
        ({"turn_rate_rps": 5.0}, "turn_rate_rps"),
        ({"lateral_speed_mps": 1.0}, "lateral_speed_mps"),
        ({"swing_height_m": -0.01}, "swing_height_m"),
    ]:
        with pytest.raises(InvalidParameterError, match=field) as err:
            GaitRequest(**kwargs)
        assert err.value.name == field
    with pytest.raises(InvalidParameterError, match="leg_length_left_m"):
        WalkerGeometry(leg_length_left_m=0.0)
    with pytest.raises(GeometryError, match="too short"):
        plan(GaitRequest(), WalkerGeometry(leg_length_left_m=0.12, leg_length_right_m=0.12))
    with pytest.raises(GeometryError, match="singular"):
        plan(GaitRequest(speed_mps=0.2, step_length_m=0.1, amplitude_law="literal_unit_speed"), GEO)
    with pytest.raises(GeometryError, match="crossed"):
        plan(GaitRequest(), GEO, left_foot_w=(0, -0.1, 0), right_foot_w=(0, 0.1, 0))
    with pytest.raises(InvalidParameterError, match="left_foot_w"):
        plan(GaitRequest(), GEO, left_foot_w=(0, float("nan"), 0))
    with pytest.raises(InvalidParameterError, match="com_w"):
        plan(GaitRequest(), GEO, com_w=(0, 0))
    with pytest.raises(InvalidParameterError, match="t_s"):
        DEFAULT.sample(float("nan"))
    with pytest.raises(InvalidParameterError, match="n_rows"):
        DEFAULT.support_halfplanes(1.0, n_rows=5)


def test_unsorted_times_and_partial_samplers_agree_with_sample():
    rng = np.random.default_rng(5)
    t = rng.uniform(TURNING.t0_s - 1.0, TURNING.t_end_s + 1.0, 300)
    s = TURNING.sample(t)
    order = np.argsort(t)
    s_sorted = TURNING.sample(t[order])
    np.testing.assert_array_equal(s.com_w[order], s_sorted.com_w)
    np.testing.assert_array_equal(s.left_foot_pos_w[order], s_sorted.left_foot_pos_w)
    np.testing.assert_array_equal(s.phase_index[order], s_sorted.phase_index)
    com, vel, acc = TURNING.sample_com(t)
    np.testing.assert_array_equal(com, s.com_w)
    np.testing.assert_array_equal(vel, s.com_vel_w)
    np.testing.assert_array_equal(acc, s.com_acc_w)
    foot = TURNING.sample_foot("right", t)
    np.testing.assert_array_equal(foot[0], s.right_foot_pos_w)
    np.testing.assert_array_equal(foot[4], s.right_foot_yaw_rate_rps)
    with pytest.raises(InvalidParameterError, match="side"):
        TURNING.sample_foot("middle", 1.0)


def test_swing_follows_eq7_synchrony():
    """Eq. (7) in steady walking: the swing foot passes the stance foot (same AP position) at mid-swing,
    when the CoM is over the stance foot, and never moves backwards; where eq. (7) would move it backwards
    (literal law, A_y = 6.8 cm close to d_SW/2) the plan reports the minimum-jerk fallback."""
    p = DEFAULT
    for j, f in enumerate(p.footsteps[1:-1], start=1):
        assert f.swing_law == "eq7"
        stance = p.footsteps[j - 1]
        mid = 0.5 * (f.t_liftoff_s + f.t_touchdown_s)
        foot = p.sample_foot(f.side, mid)[0][0]
        assert foot[0] == pytest.approx(stance.position_w[0], abs=1e-9)
        t = np.linspace(f.t_liftoff_s, f.t_touchdown_s, 201)
        assert np.all(p.sample_foot(f.side, t)[1][:, 0] >= -1e-12)
    literal = plan(GaitRequest(amplitude_law="literal_unit_speed"), GEO)
    laws = {f.swing_law for f in literal.footsteps}
    assert "minimum_jerk" in laws
    for f in literal.footsteps:
        t = np.linspace(f.t_liftoff_s, f.t_touchdown_s, 201)
        assert np.all(literal.sample_foot(f.side, t)[1][:, 0] >= -1e-12)


def test_measured_com_offset_is_gone_by_first_liftoff():
    """A measured CoM over the first stance foot is blended out over the initial double support, so the CoM
    is on the nominal reference at the first lift-off and eq. (7) applies to the first swing."""
    offset = plan(GaitRequest(n_steps=4), GEO, com_w=(0.0, -0.085, 0.87))
    nominal = plan(GaitRequest(n_steps=4), GEO)
    np.testing.assert_allclose(offset.sample(offset.t0_s).com_w[0], [0.0, -0.085, 0.87], atol=1e-12)
    t = np.linspace(offset.footsteps[0].t_liftoff_s, offset.t_end_s, 200)
    np.testing.assert_allclose(offset.sample(t).com_w, nominal.sample(t).com_w, atol=1e-12)
    assert offset.footsteps[0].swing_law == "eq7"


def test_plan_rejects_soles_that_would_overlap():
    """Robot-like stance 0.17 m apart, but a 0.05 m step width: the soles (0.10 m wide) would overlap."""
    from reference import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="step_width_m"):
        plan(GaitRequest(step_width_m=0.05), WalkerGeometry(), left_foot_w=(0.0, 0.085, 0.0),
             right_foot_w=(0.0, -0.085, 0.0))


def test_lip_amplitude_does_not_overflow_for_very_slow_walks():
    from reference import amplitude_m

    a = amplitude_m("lip_periodic", step_width_m=0.17, speed_mps=1e-6, step_length_m=0.25, omega0_rps=3.3)
    assert a == pytest.approx(0.085, abs=1e-12)  # sech -> 0: the CoM swings all the way to the feet


@pytest.mark.parametrize(
    "kw", [dict(lateral_speed_mps=0.1), dict(lateral_speed_mps=-0.1), dict(turn_rate_rps=0.3)]
)
def test_talos_side_stepping_and_turning_keep_the_soles_apart(kw):
    """The acceptance gaits on Talos' 0.21 x 0.13 m soles plan without an overlap (footholds are offset
    forward by more than a sole length; a swing foot passes the stance foot above the check height)."""
    talos = WalkerGeometry(leg_length_left_m=0.88, leg_length_right_m=0.88, sole_length_m=0.21,
                           sole_width_m=0.13)
    p = plan(GaitRequest(n_steps=10, step_width_m=0.17, **kw), talos)
    assert len(p.footsteps) == 10


def test_minimum_jerk_swing_law():
    """swing_law="minimum_jerk": every swing is the minimum-jerk S(tau) from lift-off to touchdown, so the
    foot's peak horizontal acceleration is 10 / sqrt(3) |d| / T_ss^2 (d its travel), below eq. (7)'s."""
    r = GaitRequest(n_steps=6, swing_law="minimum_jerk")
    p, eq7 = plan(r, GEO), plan(GaitRequest(n_steps=6), GEO)
    assert {f.swing_law for f in p.footsteps} == {"minimum_jerk"}
    f = p.footsteps[2]
    t = np.linspace(f.t_liftoff_s, f.t_touchdown_s, 4001)
    pos, _, acc = p.sample_foot(f.side, t)[:3]
    travel = np.linalg.norm(pos[-1, :2] - pos[0, :2])
    peak = np.linalg.norm(acc[:, :2], axis=1).max()
    swing_s = f.t_touchdown_s - f.t_liftoff_s
    assert peak == pytest.approx(10 / math.sqrt(3) * travel / swing_s**2, rel=1e-4)
    assert peak < np.linalg.norm(eq7.sample_foot(f.side, t)[2][:, :2], axis=1).max()
    with pytest.raises(InvalidParameterError, match="swing_law"):
        GaitRequest(swing_law="cubic")
