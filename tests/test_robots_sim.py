"""The MuJoCo test bed: standing, contact wrenches, pushes, falls, mismatch, noise and bad input."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from reference.errors import InvalidParameterError, SolverError
from robots import RobotState, Sim, SimConfig, detect_fall, load_robot, measure_contacts
from robots.contacts import ContactReader
from robots.standing import build_standing_pd

GRAVITY_MPS2 = 9.81  # MuJoCo's default |g|, also Pinocchio's


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


@pytest.fixture(scope="module")
def sim(talos):
    return Sim(talos)


def _run(sim: Sim, robot, duration_s: float, on_step=None) -> RobotState:
    pd = build_standing_pd(robot, timestep_s=sim.timestep_s)
    data = robot.new_data()
    for _ in range(round(duration_s / sim.timestep_s)):
        sim.step(pd.torque(robot, data, sim.true_state()))
        if on_step is not None:
            on_step(sim.true_state())
    return sim.true_state()


def _momentum_w(robot, state: RobotState) -> np.ndarray:
    data = robot.new_data()
    pin.centerOfMass(robot.model, data, state.q, state.v)
    return robot.mass_kg * np.array(data.vcom[0])


def test_sim_defaults(sim, talos) -> None:
    m = sim.model
    assert sim.timestep_s == pytest.approx(1e-3)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert m.nu == talos.nu
    np.testing.assert_allclose(m.actuator_ctrlrange[:, 1], talos.tau_max)
    state = sim.reset(talos.q_nominal)
    np.testing.assert_allclose(state.q, talos.q_nominal, atol=1e-12)
    assert state.t_s == 0.0 and np.all(state.v == 0.0)


def test_standing_holds_and_feet_carry_the_weight(sim, talos) -> None:
    """Half-sitting held 5 s; once settled the two sole wrenches sum to m g within 1 %."""
    sim.reset(talos.q_nominal)
    totals: list[np.ndarray] = []

    def record(state: RobotState) -> None:
        if state.t_s >= 4.5:
            totals.append(state.left_wrench.force_w + state.right_wrench.force_w)
        assert not detect_fall(state, talos).fell

    final = _run(sim, talos, 5.0, record)
    weight = np.array([0.0, 0.0, talos.mass_kg * GRAVITY_MPS2])
    err = np.linalg.norm(np.array(totals) - weight, axis=1) / weight[2]
    assert err.max() < 0.01
    assert final.left_wrench.in_contact and final.right_wrench.in_contact
    assert final.other_contacts == 0
    # each CoP lies inside its sole rectangle, on the floor
    data = talos.new_data()
    pin.framesForwardKinematics(talos.model, data, final.q)
    for wrench, fid in (
        (final.left_wrench, talos.left_sole_frame_id),
        (final.right_wrench, talos.right_sole_frame_id),
    ):
        local = data.oMf[fid].actInv(wrench.cop_w)
        assert abs(local[0] - talos.sole_center_offset_m[0]) <= talos.sole_half_length_m
        assert abs(local[1] - talos.sole_center_offset_m[1]) <= talos.sole_half_width_m
        assert abs(wrench.cop_w[2]) < 2e-3  # contact points lie on the floor up to the penetration
        # the torque about the sole origin is that of the force acting at the CoP
        origin = data.oMf[fid].translation
        np.testing.assert_allclose(
            wrench.torque_w,
            np.cross(wrench.cop_w - origin, wrench.force_w),
            atol=0.05 * abs(wrench.force_w[2]),
        )
    # the posture is held: every joint within 0.03 rad, the base within 1 cm of its start height
    assert np.abs(final.q[7:] - talos.q_nominal[7:]).max() < 0.03
    assert abs(final.q[2] - talos.q_nominal[2]) < 0.01


def test_push_momentum_balance_and_direction(sim, talos) -> None:
    """During a push, Δp = push impulse + measured contact impulse + gravity impulse (momentum theorem).

    The discrete balance is exact for the integrator up to solver tolerance; 1e-3 of the push
    impulse is ample. Friction at the soles takes part of the impulse, the rest moves the robot.
    """
    sim.reset(talos.q_nominal)
    _run(sim, talos, 0.5)
    force_w = np.array([200.0, 0.0, 0.0])
    duration_s = 0.1
    p0 = _momentum_w(talos, sim.true_state())
    sim.push(force_w, start_s=sim.time_s, duration_s=duration_s)
    contact_impulse = np.zeros(3)

    def accumulate(state: RobotState) -> None:
        nonlocal contact_impulse
        contact_impulse = (
            contact_impulse + (state.left_wrench.force_w + state.right_wrench.force_w) * sim.timestep_s
        )

    final = _run(sim, talos, duration_s, accumulate)
    dp = _momentum_w(talos, final) - p0
    impulse = force_w * duration_s
    gravity = np.array([0.0, 0.0, -talos.mass_kg * GRAVITY_MPS2 * duration_s])
    np.testing.assert_allclose(dp, impulse + contact_impulse + gravity, atol=1e-3 * np.linalg.norm(impulse))
    assert dp[0] > 0.5 * impulse[0]  # friction takes some, most moves the robot forward
    assert final.v[0] > 0.1  # the base (still upright) moves in the push direction [m/s]
    assert not detect_fall(final, talos).fell


def test_big_push_makes_it_fall(sim, talos) -> None:
    sim.reset(talos.q_nominal)
    sim.push([1500.0, 0.0, 0.0], start_s=0.2, duration_s=0.2)
    statuses = []
    _run(sim, talos, 2.5, lambda s: statuses.append(detect_fall(s, talos)))
    assert not statuses[100].fell
    assert statuses[-1].fell
    assert "base height" in statuses[-1].reason or "non-sole" in statuses[-1].reason
    assert sim.true_state().q[0] > 0.3  # it fell forwards, the way it was pushed


def test_push_before_start_and_after_end_does_nothing(sim, talos) -> None:
    sim.reset(talos.q_nominal)
    push = sim.push([0.0, 50.0, 0.0], (0.0, 0.0, 0.1), start_s=0.002, duration_s=0.002)
    assert not push.active(0.0015) and push.active(0.002) and push.active(0.0035) and not push.active(0.004)
    sim.step(np.zeros(talos.nu))
    assert np.all(sim.data.xfrc_applied == 0.0)
    sim.step(np.zeros(talos.nu))
    sim.step(np.zeros(talos.nu))
    base = sim.mj.base_body_id
    np.testing.assert_allclose(sim.data.xfrc_applied[base, :3], [0.0, 50.0, 0.0])
    # the moment was computed from the pose before the last step; the base moved < 0.1 mm since
    lever = sim.data.xpos[base] + sim.data.xmat[base].reshape(3, 3) @ [0, 0, 0.1] - sim.data.xipos[base]
    np.testing.assert_allclose(
        sim.data.xfrc_applied[base, 3:], np.cross(lever, [0.0, 50.0, 0.0]), atol=50 * 1e-4
    )
    sim.step(np.zeros(talos.nu))  # t = 0.003 -> 0.004: still active
    sim.step(np.zeros(talos.nu))  # t = 0.004: ended
    assert np.all(sim.data.xfrc_applied == 0.0)


def test_torques_are_clipped_to_urdf_limits(sim, talos) -> None:
    sim.reset(talos.q_nominal)
    sim.step(10.0 * talos.tau_max)
    np.testing.assert_allclose(sim.data.actuator_force, talos.tau_max)


def test_model_mismatch_changes_mass_and_com() -> None:
    robot = load_robot("talos_legs")
    offset = (0.02, -0.01, 0.03)
    sim = Sim(robot, SimConfig(mass_scale=1.1, com_offset_m=offset, friction=0.4))
    base = sim.mj.base_body_id
    assert sim.model.body_subtreemass[base] == pytest.approx(1.1 * robot.mass_kg, rel=1e-9)
    nominal = Sim(robot)
    shift = sim.data.subtree_com[base] - nominal.data.subtree_com[base]
    base_mass = nominal.model.body_mass[base]
    rot = nominal.data.xmat[base].reshape(3, 3)
    np.testing.assert_allclose(shift, rot @ np.array(offset) * base_mass / robot.mass_kg, atol=1e-9)
    assert sim.model.geom_friction[sim.mj.floor_geom_id, 0] == pytest.approx(0.4)


def test_sensor_noise_is_seeded_and_has_the_configured_size(talos) -> None:
    cfg = SimConfig(q_noise_std=0.01, v_noise_std=0.05, noise_seed=7)
    a, b = Sim(talos, cfg), Sim(talos, cfg)
    samples = np.array([a.state().q[7:] - a.true_state().q[7:] for _ in range(200)])
    again = np.array([b.state().q[7:] - b.true_state().q[7:] for _ in range(200)])
    np.testing.assert_array_equal(samples, again)
    # sample std of 6400 N(0, 0.01²) draws is within 5 % of 0.01 with overwhelming probability
    assert np.std(samples) == pytest.approx(0.01, rel=0.05)
    noisy = a.state()
    assert np.linalg.norm(noisy.q[3:7]) == pytest.approx(1.0, abs=1e-12)
    v_err = np.array([a.state().v - a.true_state().v for _ in range(200)])
    assert np.std(v_err) == pytest.approx(0.05, rel=0.05)


def test_bad_input_raises_our_errors(sim, talos) -> None:
    sim.reset(talos.q_nominal)
    with pytest.raises(InvalidParameterError, match="tau"):
        sim.step(np.zeros(talos.nu + 1))
    with pytest.raises(InvalidParameterError, match="tau"):
        sim.step(np.full(talos.nu, np.nan))
    with pytest.raises(InvalidParameterError, match="body"):
        sim.push([1.0, 0.0, 0.0], start_s=0.0, duration_s=0.1, body="tail_link")
    with pytest.raises(InvalidParameterError, match="force_w"):
        sim.push([np.nan, 0.0, 0.0], start_s=0.0, duration_s=0.1)
    with pytest.raises(InvalidParameterError, match="duration_s"):
        sim.push([1.0, 0.0, 0.0], start_s=0.0, duration_s=0.0)
    with pytest.raises(InvalidParameterError, match="duration_s"):
        sim.push([1.0, 0.0, 0.0])
    now = sim.push([1.0, 0.0, 0.0], (0.0, 0.0, 0.0), None, 0.01)  # positional, starting now
    assert now.start_s == sim.time_s and now.duration_s == 0.01
    with pytest.raises(InvalidParameterError, match="q"):
        sim.reset(np.full(talos.nq, np.nan))
    for kwargs, name in (
        ({"timestep_s": -1e-3}, "timestep_s"),
        ({"mass_scale": 0.0}, "mass_scale"),
        ({"q_noise_std": -0.1}, "q_noise_std"),
        ({"friction": np.nan}, "friction"),
        ({"com_offset_m": (0.0, 0.0)}, "com_offset_m"),
    ):
        with pytest.raises(InvalidParameterError, match=name):
            SimConfig(**kwargs)
    with pytest.raises(InvalidParameterError, match="min_base_height_m"):
        detect_fall(sim.true_state(), talos, min_base_height_m=-1.0)


def test_fall_detector_sees_a_robot_lying_on_the_floor(sim, talos) -> None:
    q = talos.q_nominal.copy()
    q[2] = 0.15  # base near the floor, body rotated 90° about y: lying down
    q[3:7] = [0.0, np.sin(np.pi / 4), 0.0, np.cos(np.pi / 4)]
    state = sim.reset(q)
    status = detect_fall(state, talos)
    assert status.fell and "base height" in status.reason
    assert state.other_contacts > 0


def test_contact_wrench_matches_mj_contact_force_reference(sim, talos) -> None:
    """The vectorised reader equals a plain loop over ``mj_contactForce`` (rotated to world, summed)."""
    sim.reset(talos.q_nominal)
    state = _run(sim, talos, 0.2)
    model, data, mj = sim.model, sim.data, sim.mj
    for wrench, geom, body in (
        (state.left_wrench, mj.left_sole_geom_id, mj.left_sole_body_id),
        (state.right_wrench, mj.right_sole_geom_id, mj.right_sole_body_id),
    ):
        force, torque, f6, count = np.zeros(3), np.zeros(3), np.zeros(6), 0
        for i in range(data.ncon):
            con = data.contact[i]
            if geom not in (con.geom1, con.geom2) or mj.floor_geom_id not in (con.geom1, con.geom2):
                continue
            mujoco.mj_contactForce(model, data, i, f6)
            f_w = con.frame.reshape(3, 3).T @ f6[:3] * (1.0 if con.geom2 == geom else -1.0)
            force += f_w
            torque += np.cross(con.pos - data.xpos[body], f_w)
            count += 1
        assert count >= 3  # a flat box on a plane: several corner contacts
        np.testing.assert_allclose(wrench.force_w, force, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(wrench.torque_w, torque, rtol=1e-12, atol=1e-9)
        assert wrench.normal_force_n == pytest.approx(force[2], rel=1e-9)


def test_no_contact_in_the_air(sim, talos) -> None:
    q = talos.q_nominal.copy()
    q[2] += 0.5
    state = sim.reset(q)
    for wrench in (state.left_wrench, state.right_wrench):
        assert not wrench.in_contact and wrench.normal_force_n == 0.0
        assert np.all(np.isnan(wrench.cop_w)) and np.all(wrench.force_w == 0.0)
    assert state.other_contacts == 0
    sim.step(np.zeros(talos.nu))
    after = sim.true_state()
    # free fall for one step: base velocity -g dt in world z (base frame is level), no contact forces
    assert after.v[2] == pytest.approx(-GRAVITY_MPS2 * sim.timestep_s, rel=1e-3)


def test_legs_only_variant_stands() -> None:
    """The welded upper body of talos_legs behaves as one rigid load: standing 2 s, weight on the feet."""
    robot = load_robot("talos_legs")
    sim = Sim(robot)
    final = _run(sim, robot, 2.0)
    assert not detect_fall(final, robot).fell
    total = final.left_wrench.force_w + final.right_wrench.force_w
    assert total[2] == pytest.approx(robot.mass_kg * GRAVITY_MPS2, rel=0.02)
    assert np.abs(final.q[7:] - robot.q_nominal[7:]).max() < 0.03


def test_divergence_is_reported_not_silently_reset(talos) -> None:
    sim = Sim(talos)
    v = np.zeros(talos.nv)
    v[6:] = 1e12  # beyond MuJoCo's "huge value" threshold: it would reset the state on its own
    sim.reset(talos.q_nominal, v)
    with pytest.raises(SolverError, match="diverged"):
        sim.step(np.zeros(talos.nu))
    state = sim.reset(talos.q_nominal)  # usable again after a reset
    sim.step(np.zeros(talos.nu))
    assert sim.time_s == pytest.approx(sim.timestep_s) and state.t_s == 0.0


def _assert_same_wrench(fast, reference, tol: float = 1e-9) -> None:
    assert fast.in_contact == reference.in_contact
    assert fast.normal_force_n == pytest.approx(reference.normal_force_n, rel=0.0, abs=tol)
    np.testing.assert_allclose(fast.force_w, reference.force_w, rtol=0.0, atol=tol)
    np.testing.assert_allclose(fast.torque_w, reference.torque_w, rtol=0.0, atol=tol)
    np.testing.assert_allclose(fast.cop_w, reference.cop_w, rtol=0.0, atol=tol)  # NaN where NaN


def test_fast_contact_reader_equals_the_general_reader_with_one_foot_in_the_air(talos) -> None:
    """Sim's ContactReader equals measure_contacts to 1e-9 at every step of a walking-like sequence:
    double support, the left foot lifted (the PD holds a flexed left hip and knee), set down again."""
    sim = Sim(talos)
    reader = ContactReader(sim.mj)
    assert reader.fast
    stand = build_standing_pd(talos, timestep_s=sim.timestep_s)
    lifted = stand.q_ref.copy()
    names = talos.actuated_joint_names
    lifted[7 + names.index("leg_left_3_joint")] -= 0.3  # hip pitch
    lifted[7 + names.index("leg_left_4_joint")] += 0.6  # knee
    lift = dataclasses.replace(stand, q_ref=lifted)
    data = talos.new_data()
    sim.reset(talos.q_nominal)
    seen = {"both": 0, "right only": 0}
    for k in range(400):
        pd = lift if 50 <= k < 200 else stand
        tau = pd.torque(talos, data, sim.state())
        sim.step(tau)
        fast = reader(sim.data)
        reference = measure_contacts(sim.mj, sim.data)
        _assert_same_wrench(fast[0], reference[0])
        _assert_same_wrench(fast[1], reference[1])
        assert fast[2] == reference[2]
        state = sim.true_state()
        assert state.left_wrench.in_contact == reference[0].in_contact
        np.testing.assert_allclose(state.left_wrench.force_w, reference[0].force_w, rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(state.right_wrench.torque_w, reference[1].torque_w, rtol=0.0, atol=1e-9)
        if reference[0].in_contact and reference[1].in_contact:
            seen["both"] += 1
        elif reference[1].in_contact and not reference[0].in_contact:
            seen["right only"] += 1
    assert seen["both"] > 20 and seen["right only"] > 20, seen  # both phases were exercised


def test_fast_contact_reader_counts_other_geoms_like_the_general_reader(sim, talos) -> None:
    q = talos.q_nominal.copy()
    q[2] = 0.15  # lying on the floor: many non-sole geoms touch it
    q[3:7] = [0.0, np.sin(np.pi / 4), 0.0, np.cos(np.pi / 4)]
    sim.reset(q)
    sim.step(np.zeros(talos.nu))
    fast = ContactReader(sim.mj)(sim.data)
    reference = measure_contacts(sim.mj, sim.data)
    assert fast[2] == reference[2] > 0
    for a, b in zip(fast[:2], reference[:2], strict=True):
        _assert_same_wrench(a, b)


def test_state_is_computed_once_per_step(sim, talos) -> None:
    sim.reset(talos.q_nominal)
    sim.step(np.zeros(talos.nu))
    first = sim.state()
    assert sim.state() is first and sim.true_state() is first  # no noise: the cached state
    sim.step(np.zeros(talos.nu))
    second = sim.state()
    assert second is not first and second.t_s == pytest.approx(2 * sim.timestep_s)
    assert not np.array_equal(second.q, first.q)  # it fell freely a little: a fresh state
    again = sim.reset(talos.q_nominal)
    assert again.t_s == 0.0 and again is not second
