"""Swing retargeting (reference.swing_retarget): C2 at the switch, touchdown at rest, clearance kept."""

from __future__ import annotations

import numpy as np
import pytest

from reference import GaitRequest, WalkerGeometry, plan
from reference.errors import InvalidParameterError
from reference.swing_retarget import MIN_RETARGET_DURATION_S, SwingState, retarget_swing

#: Finite-difference step [s]: the second difference's truncation h^2 snap / 12 (snap <= 1e6 m/s^4) and
#: round-off 4 eps |p| / h^2 (|p| <= 2 m) both stay below 1e-4 m/s^2, far under the 2e-3 m/s^2 tolerance.
H_S = 1e-5


@pytest.fixture(scope="module")
def walk():
    geometry = WalkerGeometry(leg_length_left_m=0.88, leg_length_right_m=0.88, sole_length_m=0.21,
                              sole_width_m=0.13, d_h_m=0.105, mass_kg=90.0, com_height_m=0.88)
    return plan(GaitRequest(speed_mps=0.4, n_steps=6, step_width_m=0.17), geometry)


def _state(the_plan, side: str, t: float) -> SwingState:
    pos, vel, acc, yaw, yaw_rate, yaw_acc = the_plan.sample_foot(side, t)
    return SwingState(pos[0], vel[0], acc[0], float(yaw[0]), float(yaw_rate[0]), float(yaw_acc[0]))


def _switched(the_plan, swing, side: str, t: np.ndarray) -> np.ndarray:
    """The composite swing: the plan before the switch, the retargeted swing from it on (positions)."""
    before = the_plan.sample_foot(side, t)[0]
    after = swing.sample(t)[0]
    return np.where((t < swing.t_switch_s)[:, None], before, after)


def _retarget(the_plan, step_index: int, shift_w, *, fraction=0.4, t_touchdown_s=None, state=None,
              travel_clearance_m=0.0):
    fs = the_plan.footsteps[step_index]
    t_s = fs.t_liftoff_s + fraction * (fs.t_touchdown_s - fs.t_liftoff_s)
    return retarget_swing(
        state if state is not None else _state(the_plan, fs.side, t_s),
        t_switch_s=t_s, t_liftoff_s=fs.t_liftoff_s,
        t_touchdown_s=fs.t_touchdown_s if t_touchdown_s is None else t_touchdown_s,
        target_w=fs.position_w + np.asarray(shift_w, float), target_yaw_rad=fs.yaw_rad,
        swing_height_m=the_plan.request.swing_height_m, travel_clearance_m=travel_clearance_m,
    )


@pytest.mark.parametrize(("t_touchdown_shift_s", "travel_clearance_m"),
                         [(0.0, 0.0), (-0.08, 0.0), (0.1, 0.0), (0.0, 0.05), (0.1, 0.05)])
def test_switch_is_c2_by_finite_differences(walk, t_touchdown_shift_s, travel_clearance_m):
    fs = walk.footsteps[2]
    swing = _retarget(walk, 2, (0.04, 0.06, 0.0), t_touchdown_s=fs.t_touchdown_s + t_touchdown_shift_s,
                      travel_clearance_m=travel_clearance_m)
    t_s = swing.t_switch_s
    p_minus, p_0, p_plus = _switched(walk, swing, fs.side, np.array([t_s - H_S, t_s, t_s + H_S]))
    state = _state(walk, fs.side, t_s)
    # central differences across the switch: velocity and acceleration of both sides must agree
    np.testing.assert_allclose((p_plus - p_minus) / (2 * H_S), state.vel_w, atol=1e-5)
    np.testing.assert_allclose((p_plus - 2 * p_0 + p_minus) / H_S**2, state.acc_w, atol=2e-3)
    # and the retargeted swing's own rates are its position's derivatives
    t = np.linspace(t_s + 0.01, swing.t_touchdown_s - 0.01, 7)
    p_0, p_plus, p_minus = (swing.sample(t + d)[0] for d in (0.0, H_S, -H_S))
    _, vel, acc = swing.sample(t)[:3]
    np.testing.assert_allclose((p_plus - p_minus) / (2 * H_S), vel, atol=1e-5)
    np.testing.assert_allclose((p_plus - 2 * p_0 + p_minus) / H_S**2, acc, atol=2e-3)


def test_an_acceleration_jump_at_the_switch_is_detected(walk):
    """The check above can fail: a switch that drops the acceleration (a C1 re-plan) is caught."""
    fs = walk.footsteps[2]
    t_s = fs.t_liftoff_s + 0.4 * (fs.t_touchdown_s - fs.t_liftoff_s)
    ref = _state(walk, fs.side, t_s)
    assert np.linalg.norm(ref.acc_w) > 1.0  # mid-swing: the foot is accelerating
    c1 = _retarget(walk, 2, (0.04, 0.06, 0.0), state=SwingState(ref.pos_w, ref.vel_w, np.zeros(3)))
    p_minus, p_0, p_plus = _switched(walk, c1, fs.side, np.array([t_s - H_S, t_s, t_s + H_S]))
    error = np.abs((p_plus - 2 * p_0 + p_minus) / H_S**2 - ref.acc_w).max()
    assert error > 0.25 * np.abs(ref.acc_w).max()  # half the jump, seen by the central difference


@pytest.mark.parametrize("travel_clearance_m", [0.0, 0.05])
def test_touchdown_boundary_conditions(walk, travel_clearance_m):
    fs = walk.footsteps[3]
    t_td = fs.t_touchdown_s + 0.05
    swing = _retarget(walk, 3, (-0.03, 0.08, 0.0), t_touchdown_s=t_td, fraction=0.6,
                      travel_clearance_m=travel_clearance_m)
    pos, vel, acc, yaw, yaw_rate, yaw_acc = swing.sample(t_td)
    np.testing.assert_allclose(pos[0], fs.position_w + np.array([-0.03, 0.08, 0.0]), atol=1e-12)
    np.testing.assert_allclose(vel[0], 0.0, atol=1e-10)
    np.testing.assert_allclose(acc[0], 0.0, atol=1e-8)
    assert yaw[0] == pytest.approx(fs.yaw_rad, abs=1e-12)
    assert abs(yaw_rate[0]) < 1e-10 and abs(yaw_acc[0]) < 1e-8
    # after touchdown: at rest on the target
    np.testing.assert_allclose(swing.sample(t_td + 0.2)[0][0], pos[0], atol=1e-12)


def test_clearance_kept_from_the_reference_with_unchanged_timing(walk):
    fs = walk.footsteps[2]
    for fraction in (0.2, 0.5, 0.7):
        swing = _retarget(walk, 2, (0.05, -0.03, 0.0), fraction=fraction)
        t = np.linspace(swing.t_switch_s, fs.t_touchdown_s, 201)
        z_plan = walk.sample_foot(fs.side, t)[0][:, 2]
        np.testing.assert_allclose(swing.sample(t)[0][:, 2], z_plan, atol=1e-12)
    swing = _retarget(walk, 2, (0.05, -0.03, 0.0), fraction=0.2)
    t = np.linspace(swing.t_switch_s, fs.t_touchdown_s, 401)
    assert swing.sample(t)[0][:, 2].max() == pytest.approx(walk.request.swing_height_m, abs=1e-5)


def test_measured_start_is_met_exactly_and_the_height_error_fades(walk):
    fs = walk.footsteps[2]
    t_s = fs.t_liftoff_s + 0.3 * (fs.t_touchdown_s - fs.t_liftoff_s)
    ref = _state(walk, fs.side, t_s)
    measured = SwingState(ref.pos_w + np.array([0.004, -0.003, 0.006]),
                          ref.vel_w + np.array([0.05, 0.02, -0.04]), ref.acc_w + np.array([0.5, -0.3, 1.0]),
                          ref.yaw_rad + 0.01)
    swing = _retarget(walk, 2, (0.02, 0.02, 0.0), state=measured, fraction=0.3)
    pos, vel, acc, yaw = swing.sample(t_s)[:4]
    np.testing.assert_allclose(pos[0], measured.pos_w, atol=1e-12)
    np.testing.assert_allclose(vel[0], measured.vel_w, atol=1e-10)
    np.testing.assert_allclose(acc[0], measured.acc_w, atol=1e-8)
    assert yaw[0] == pytest.approx(measured.yaw_rad, abs=1e-12)
    t = np.linspace(t_s, fs.t_touchdown_s, 301)
    z_err = swing.sample(t)[0][:, 2] - walk.sample_foot(fs.side, t)[0][:, 2]
    # the height error never grows beyond the start error by more than the quintic's overshoot, and is 0
    # at touchdown
    assert np.abs(z_err).max() <= 0.006 * 1.5
    assert abs(z_err[-1]) < 1e-12


def test_travel_clearance_lifts_a_late_sideways_retarget(walk):
    """The README's late outward push (issue 12, ss70): at 75 % of the swing, the footstep moved 0.27 m
    out and the touchdown 75 ms later. The plan's clearance there is 64 h tau^3 (1 - tau)^3 <= 1.3 cm
    (tau >= 0.8 over the move), which let the sole scuff the floor at 2-3 m/s sideways (the walk fell);
    with travel_clearance_m = h_t the foot is lifted by r (1 - z_c / H) h_t (1 - exp(-|d|^2 / s^2)) (r
    from 0 at the switch): at the sideways midpoint (|d| = 0.135 m, 1 - exp(-1.82) = 0.84) it is 1.5 cm
    higher (computed 1.70 cm), and it still lands on the target at rest. Retargeted early (30 % of the
    swing), the peak stays the plan's (z_c = H there: no lift)."""
    fs = walk.footsteps[2]
    t_td = fs.t_touchdown_s + 0.075
    shift = (0.0, 0.27, 0.0)
    plain = _retarget(walk, 2, shift, fraction=0.75, t_touchdown_s=t_td)
    lifted = _retarget(walk, 2, shift, fraction=0.75, t_touchdown_s=t_td, travel_clearance_m=0.05)
    t = np.linspace(plain.t_switch_s, t_td, 2001)
    (p_plain, *_), (p_lifted, *_) = plain.sample(t), lifted.sample(t)
    np.testing.assert_array_equal(p_lifted[:, :2], p_plain[:, :2])  # the same horizontal path
    mid = np.argmin(np.abs(p_plain[:, 1] - (p_plain[0, 1] + 0.5 * (fs.position_w[1] + 0.27 - p_plain[0, 1]))))
    assert p_plain[mid:, 2].max() - fs.position_w[2] < 0.013  # the plan's profile: low from here on
    assert p_lifted[mid, 2] - p_plain[mid, 2] > 0.015
    assert (p_lifted[:, 2] >= p_plain[:, 2] - 1e-6).all()  # never lower than without it (to 1 um)
    end = lifted.sample(t_td)
    np.testing.assert_allclose(end[0][0], fs.position_w + np.array(shift), atol=1e-12)
    np.testing.assert_allclose(end[1][0], 0.0, atol=1e-10)
    np.testing.assert_allclose(end[2][0], 0.0, atol=1e-8)
    early = _retarget(walk, 2, (0.0, 0.1, 0.0), fraction=0.3, travel_clearance_m=0.05)
    t = np.linspace(early.t_switch_s, fs.t_touchdown_s, 2001)
    assert early.sample(t)[0][:, 2].max() - fs.position_w[2] == pytest.approx(walk.request.swing_height_m,
                                                                              abs=1e-4)


def test_yaw_turns_the_short_way(walk):
    fs = walk.footsteps[1]
    t_s = fs.t_liftoff_s + 0.1
    st = SwingState(fs.position_w, np.zeros(3), np.zeros(3), yaw_rad=np.pi - 0.05)
    swing = retarget_swing(st, t_switch_s=t_s, t_liftoff_s=fs.t_liftoff_s, t_touchdown_s=fs.t_touchdown_s,
                           target_w=fs.position_w, target_yaw_rad=-np.pi + 0.05, swing_height_m=0.05)
    yaw = swing.sample(np.linspace(t_s, fs.t_touchdown_s, 50))[3]
    assert np.ptp(yaw) == pytest.approx(0.1, abs=1e-9)


def test_bad_input_raises(walk):
    fs = walk.footsteps[1]
    st = _state(walk, fs.side, fs.t_liftoff_s + 0.1)
    kw = dict(t_liftoff_s=fs.t_liftoff_s, t_touchdown_s=fs.t_touchdown_s, target_w=fs.position_w,
              target_yaw_rad=0.0, swing_height_m=0.05)
    with pytest.raises(InvalidParameterError, match="t_switch_s"):
        retarget_swing(st, t_switch_s=fs.t_liftoff_s - 0.01, **kw)
    with pytest.raises(InvalidParameterError, match="t_touchdown_s"):
        retarget_swing(st, t_switch_s=fs.t_touchdown_s - 0.5 * MIN_RETARGET_DURATION_S, **kw)
    with pytest.raises(InvalidParameterError, match="target_w"):
        retarget_swing(st, t_switch_s=fs.t_liftoff_s + 0.1, **{**kw, "target_w": [0.0, np.nan, 0.0]})
    with pytest.raises(InvalidParameterError, match="pos_w"):
        SwingState([0.0, 0.0], np.zeros(3), np.zeros(3))
    with pytest.raises(InvalidParameterError, match="state"):
        retarget_swing("foot", t_switch_s=fs.t_liftoff_s + 0.1, **kw)
    with pytest.raises(InvalidParameterError, match="travel_clearance_m"):
        retarget_swing(st, t_switch_s=fs.t_liftoff_s + 0.1, **kw, travel_clearance_m=-0.01)
    with pytest.raises(InvalidParameterError, match="travel_scale_m"):
        retarget_swing(st, t_switch_s=fs.t_liftoff_s + 0.1, **kw, travel_clearance_m=0.05, travel_scale_m=0.0)
