"""Whole-body QP judged in the MuJoCo test bed (robots.Sim): standing, CoM sway, one foot, push.

Every number is measured from the simulator's state (CoM from Pinocchio on MuJoCo's q), never from the QP's
own accelerations.
"""

from __future__ import annotations

import numpy as np
import pytest
from wbc_scenarios import ComSinusoid, run_closed_loop, standing_pose, standing_reference

from controller.wbc import Wbc, WbcConfig
from robots import Sim, SimConfig, detect_fall, load_robot

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def robot():
    return load_robot("talos")


@pytest.fixture(scope="module")
def pose(robot):
    return standing_pose(robot)


def _run(robot, reference_at, duration_s, *, push=None):
    sim = Sim(robot, SimConfig(timestep_s=1e-3))
    sim.reset(robot.q_nominal)
    if push is not None:
        sim.push(push, start_s=1.0, duration_s=0.1)
    wbc = Wbc(robot, WbcConfig())
    return run_closed_loop(
        robot, sim, wbc, reference_at, duration_s, fall_check=lambda s: detect_fall(s, robot).fell
    )


def _max_displacement(p: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(p - p[0], axis=1)))


def _max_slip(foot_w: np.ndarray) -> float:
    """Largest horizontal displacement of a sole-frame origin from its start [m] (vertical motion of a
    loaded foot is the soft contact's penetration, checked separately)."""
    return float(np.max(np.linalg.norm((foot_w - foot_w[0])[:, :2], axis=1)))


def _standing(pose):
    """The constant standing reference, as a function of time (built once: the WBC does not change it)."""
    ref = standing_reference(pose)
    return lambda t: ref


def test_stands_ten_seconds_without_drift_or_slip(robot, pose):
    res = _run(robot, _standing(pose), 10.0)
    assert not res.fell and res.t_s[-1] >= 9.99
    assert res.n_failures == 0
    assert _max_displacement(res.base_w) < 5e-3
    for foot in (res.left_foot_w, res.right_foot_w):
        assert _max_slip(foot) < 1e-3
        assert np.ptp(foot[:, 2]) < 2e-3  # settling into MuJoCo's soft contact, no more
    assert np.all(res.left_in_contact) and np.all(res.right_in_contact)
    assert np.max(res.dynamics_residual) < 1e-6


@pytest.mark.parametrize(("amplitude_m", "axis"), [(0.05, 1), (0.03, 2)], ids=["lateral", "vertical"])
def test_tracks_com_sinusoid_within_10_mm(robot, pose, amplitude_m, axis):
    """A 0.5 Hz CoM sinusoid, after its 1 s envelope one full period at the full amplitude (its crest at
    1.5 s and its trough at 2.5 s), tracked to 10 mm with the soles in place."""
    sway = ComSinusoid(amplitude_m, 0.5, axis=axis, ramp_s=1.0)
    res = _run(robot, lambda t: standing_reference(pose, com_offset=sway.sample(t)), 3.0)
    assert not res.fell and res.n_failures == 0
    # the reference really moved by the full amplitude after the envelope
    offsets = res.com_ref_w[res.t_s > 1.0, axis] - pose.com_w[axis]
    assert offsets.max() > 0.95 * amplitude_m and offsets.min() < -0.95 * amplitude_m
    assert res.com_error_m.max() < 10e-3
    # MuJoCo's soft contact lets a loaded sole creep ~1 mm over a +-5 cm sway (1 mm is the standing
    # criterion, asserted above); a real slide would be centimetres.
    assert _max_slip(res.left_foot_w) < 2e-3 and _max_slip(res.right_foot_w) < 2e-3


def test_balances_on_one_foot_for_five_seconds(robot, pose):
    """Shift the CoM over the right sole, unload and lift the left foot 5 cm, hold for 5 s."""
    shift_s, lift_s, lift_m, hold_s = 1.5, 0.5, 0.05, 5.0
    dy = pose.right_foot_w[1] - pose.com_w[1]
    liftoff_s = shift_s + 0.1

    def reference_at(t):
        e = min(1.0, t / shift_s)
        pos = dy * e * e * (3 - 2 * e)
        vel = dy * 6 * e * (1 - e) / shift_s
        acc = dy * (6 - 12 * e) / shift_s**2 if t < shift_s else 0.0
        lift = lift_m * min(1.0, max(0.0, t - liftoff_s) / lift_s)
        offset = (np.array([0.0, pos, 0.0]), np.array([0.0, vel, 0.0]), np.array([0.0, acc, 0.0]))
        return standing_reference(pose, com_offset=offset, left_contact=t < liftoff_s, left_foot_lift_m=lift)

    res = _run(robot, reference_at, liftoff_s + lift_s + hold_s)
    assert not res.fell and res.n_failures == 0
    hold = res.t_s > liftoff_s + lift_s
    assert hold.sum() * 1e-3 >= hold_s - 0.01
    assert not np.any(res.left_in_contact[hold])
    settled = res.t_s > liftoff_s + lift_s + 0.5  # the swing task has no velocity feed-forward here
    np.testing.assert_allclose(res.left_foot_w[settled, 2] - pose.left_foot_w[2], lift_m, atol=2e-3)
    assert np.all(res.right_in_contact)
    assert _max_slip(res.right_foot_w) < 1e-3
    assert res.com_error_m.max() < 10e-3


@pytest.mark.parametrize("direction", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], ids=["forward", "lateral"])
def test_push_40n_for_100ms_does_not_topple(robot, pose, direction):
    res = _run(robot, _standing(pose), 3.0, push=40.0 * np.array(direction))
    assert not res.fell and res.t_s[-1] >= 2.99
    assert np.all(res.left_in_contact[-500:]) and np.all(res.right_in_contact[-500:])
    # the push is felt (the CoM moves) and rejected (the CoM comes back)
    assert res.com_error_m.max() > 1e-4
    assert res.com_error_m[-1] < 2e-3


def _lift_and_lower(pose, *, liftoff_s, touchdown_s, lift_m=0.03, move_s=0.3, shift_s=1.0):
    """CoM over the right foot, left foot up by lift_m between liftoff and touchdown, then back down."""
    dy = pose.right_foot_w[1] - pose.com_w[1]

    def reference_at(t):
        e = min(1.0, t / shift_s)
        pos, vel = dy * e * e * (3 - 2 * e), dy * 6 * e * (1 - e) / shift_s
        acc = dy * (6 - 12 * e) / shift_s**2 if t < shift_s else 0.0
        up = min(1.0, max(0.0, t - liftoff_s) / move_s)
        down = min(1.0, max(0.0, t - (touchdown_s - move_s)) / move_s)
        offset = (np.array([0.0, pos, 0.0]), np.array([0.0, vel, 0.0]), np.array([0.0, acc, 0.0]))
        in_contact = t < liftoff_s or t >= touchdown_s
        return standing_reference(
            pose, com_offset=offset, left_contact=in_contact, left_foot_lift_m=lift_m * (up - down)
        )

    return reference_at


def _torque_jump_at_liftoff(robot, pose, ramp_s):
    liftoff_s = 1.2
    sim = Sim(robot, SimConfig(timestep_s=1e-3))
    sim.reset(robot.q_nominal)
    wbc = Wbc(robot, WbcConfig(contact_ramp_s=ramp_s))
    res = run_closed_loop(robot, sim, wbc, _lift_and_lower(pose, liftoff_s=liftoff_s, touchdown_s=10.0),
                          liftoff_s + 0.15)  # the window and 50 ms more
    assert not res.fell and res.n_failures == 0
    window = (res.t_s > liftoff_s - 0.01) & (res.t_s < liftoff_s + 0.1)
    return float(np.max(np.abs(np.diff(res.tau[window], axis=0)))), res


def test_liftoff_ramp_removes_the_torque_jump(robot, pose):
    """Unloading over 30 ms instead of one tick: the largest per-tick torque change at lift-off shrinks."""
    jump_ramped, res = _torque_jump_at_liftoff(robot, pose, 0.03)
    jump_abrupt, _ = _torque_jump_at_liftoff(robot, pose, 1e-3)
    # the left foot's load really went 1 -> 0 along the ramp, in about 30 steps of 1/30
    load = res.load[:, 0]
    assert load[0] == 1.0 and load[-1] == 0.0
    assert np.max(np.abs(np.diff(load))) <= 1e-3 / 0.03 + 1e-9
    assert jump_ramped < 0.5 * jump_abrupt


def test_foot_put_back_down_becomes_a_contact_again(robot, pose):
    """Touchdown from the measured contact: the lowered foot is captured, reloaded, and holds weight."""
    liftoff_s, touchdown_s = 1.2, 2.2
    res = _run(robot, _lift_and_lower(pose, liftoff_s=liftoff_s, touchdown_s=touchdown_s), 3.5)
    assert not res.fell and res.n_failures == 0
    airborne = (res.t_s > liftoff_s + 0.2) & (res.t_s < touchdown_s - 0.2)
    assert not np.any(res.left_in_contact[airborne])
    after = res.t_s > touchdown_s + 0.5
    assert np.all(res.left_in_contact[after]) and np.all(res.load[after, 0] == 1.0)
    # the foot landed where it took off (no slide on touchdown)
    lifted_from = res.left_foot_w[res.t_s < liftoff_s][-1]
    np.testing.assert_allclose(res.left_foot_w[after][-1, :2], lifted_from[:2], atol=3e-3)
