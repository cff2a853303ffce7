"""Whole-body QP tasks as objects: the layout follows the list, the closed-form posture equals its rows,
bad lists are refused, and a new task (a hand position) is one class and one list entry, judged in MuJoCo."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pinocchio as pin
import pytest
from wbc_scenarios import run_closed_loop, standing_pose, standing_reference

from controller.wbc import Wbc, WbcConfig
from controller.wbc.tasks import (
    ComTask,
    ContactTask,
    FootContacts,
    OrientationTask,
    PdRows,
    PostureTask,
    SwingFootTask,
    WbcTask,
    default_tasks,
)
from reference.errors import InvalidParameterError, RobotModelError
from robots import ContactWrench, RobotState, Sim, SimConfig, detect_fall, load_robot


@dataclass(frozen=True, kw_only=True, eq=False)
class HandPositionTask(WbcTask):
    """Position of a hand frame's origin toward a fixed world point [m/s^2] (the whole new task)."""

    frame: str
    target_w: np.ndarray
    n_rows: ClassVar[int] = 3

    @property
    def frames(self) -> tuple[str, ...]:
        return (self.frame,)

    def rows(self, terms, ref, feet: FootContacts) -> PdRows:
        f = terms.frames[self.frame]
        return PdRows(
            f.jacobian_lwa[:3],
            self.target_w - f.placement_w.translation,
            -f.velocity_lwa[:3],
            None,
            f.drift_classical_lwa[:3],
        )


@pytest.fixture(scope="module")
def robot():
    return load_robot("talos")


@pytest.fixture(scope="module")
def pose(robot):
    return standing_pose(robot)


def _state(robot, seed: int) -> RobotState:
    rng = np.random.default_rng(seed)
    q = pin.integrate(robot.model, robot.q_nominal, rng.normal(scale=0.05, size=robot.nv))
    contact = dataclasses.replace(ContactWrench.zero(), in_contact=True, normal_force_n=400.0)
    return RobotState(0.0, q, rng.normal(scale=0.2, size=robot.nv), contact, contact, 0)


def _problem(robot, pose, tasks, seed=0):
    ref = standing_reference(pose, com_offset=(np.array([0.01, -0.02, 0.0]), np.zeros(3), np.zeros(3)))
    wbc = Wbc(robot, tasks=tasks)
    return wbc, wbc.build_problem(_state(robot, seed), ref)


def _hand_position(robot, q) -> np.ndarray:
    data = robot.new_data()
    fid = robot.model.getFrameId(robot.config.left_hand_frame)
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[fid].translation.copy()


@pytest.mark.parametrize("seed", [0, 1])
def test_closed_form_posture_is_the_qp_of_its_stacked_rows(robot, pose, seed):
    """P_jj += w, q_j -= w a_des in the kernel equals stacking J = [0 | I] into T'T (to rounding)."""
    tasks = default_tasks(robot)
    stacked = tuple(
        dataclasses.replace(t, closed_form=False) if isinstance(t, PostureTask) else t for t in tasks
    )
    _, closed = _problem(robot, pose, tasks, seed)
    _, rows = _problem(robot, pose, stacked, seed)
    p_c, p_r = closed.P.toarray(), rows.P.toarray()
    assert np.abs(p_c).max() > 0
    np.testing.assert_allclose(p_r, p_c, rtol=0, atol=1e-12 * np.abs(p_c).max())
    np.testing.assert_allclose(rows.q, closed.q, rtol=0, atol=1e-12 * np.abs(closed.q).max())
    for name in ("l", "u"):
        np.testing.assert_array_equal(getattr(rows, name), getattr(closed, name))
    np.testing.assert_array_equal(rows.A.toarray(), closed.A.toarray())


def test_task_order_does_not_change_the_qp(robot, pose):
    """Offsets come from the list: the reversed list gives the same QP (the cost sum reordered: rounding)."""
    tasks = default_tasks(robot)
    _, forward = _problem(robot, pose, tasks)
    _, backward = _problem(robot, pose, tuple(reversed(tasks)))
    np.testing.assert_array_equal(backward.A.toarray(), forward.A.toarray())
    np.testing.assert_array_equal(backward.l, forward.l)
    np.testing.assert_array_equal(backward.u, forward.u)
    p = forward.P.toarray()
    np.testing.assert_allclose(backward.P.toarray(), p, rtol=0, atol=1e-12 * np.abs(p).max())
    np.testing.assert_allclose(backward.q, forward.q, rtol=0, atol=1e-12 * np.abs(forward.q).max())


def test_an_added_cost_task_adds_exactly_its_weighted_rows(robot, pose):
    """A hand task inserted in the middle: P gains w J'J, q gains -w J'b, every constraint row is unchanged
    (the stance rows moved down the stack and were found there)."""
    tasks = default_tasks(robot)
    target = _hand_position(robot, robot.q_nominal) + np.array([0.05, 0.0, 0.05])
    hand = HandPositionTask(
        frame=robot.config.left_hand_frame, target_w=target, weight=2.0, kp=100.0, kd=20.0
    )
    wbc, with_hand = _problem(robot, pose, (*tasks[:3], hand, *tasks[3:]))
    _, without = _problem(robot, pose, tasks)
    np.testing.assert_array_equal(with_hand.A.toarray(), without.A.toarray())
    np.testing.assert_array_equal(with_hand.l, without.l)
    np.testing.assert_array_equal(with_hand.u, without.u)
    # the hand's rows, from Pinocchio directly at the same state
    state = _state(robot, 0)
    model, data = robot.model, robot.new_data()
    fid = model.getFrameId(robot.config.left_hand_frame)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    jac = pin.computeFrameJacobian(model, robot.new_data(), state.q, fid, lwa)[:3]
    pin.forwardKinematics(model, data, state.q, state.v, np.zeros(robot.nv))
    pin.updateFramePlacements(model, data)
    vel = pin.getFrameVelocity(model, data, fid, lwa).linear
    drift = pin.getFrameClassicalAcceleration(model, data, fid, lwa).linear
    b = 100.0 * (target - data.oMf[fid].translation) - 20.0 * vel - drift
    nv = robot.nv
    d_p = with_hand.P.toarray() - without.P.toarray()
    scale = np.abs(without.P.toarray()).max()
    np.testing.assert_allclose(np.triu(d_p[:nv, :nv]), np.triu(2.0 * jac.T @ jac), rtol=0, atol=1e-10 * scale)
    assert np.all(d_p[nv:] == 0.0) and np.all(d_p[:, nv:] == 0.0)
    np.testing.assert_allclose(
        with_hand.q[:nv] - without.q[:nv], -2.0 * jac.T @ b, rtol=0, atol=1e-9 * np.abs(without.q).max()
    )
    assert wbc.layout.n_constraints == Wbc(robot).layout.n_constraints


def test_bad_task_lists_are_refused_by_name(robot):
    tasks = default_tasks(robot)
    contacts = [t for t in tasks if isinstance(t, ContactTask)]
    others = [t for t in tasks if not isinstance(t, ContactTask)]
    with pytest.raises(InvalidParameterError, match="exactly one contact task per sole"):
        Wbc(robot, tasks=[*others, contacts[1]])  # no left sole
    with pytest.raises(InvalidParameterError, match="exactly one contact task per sole"):
        Wbc(robot, tasks=[*tasks, contacts[0]])  # the left sole twice
    with pytest.raises(InvalidParameterError, match="WbcTask"):
        Wbc(robot, tasks=[*tasks, "posture"])
    posture = next(t for t in tasks if isinstance(t, PostureTask))
    with pytest.raises(InvalidParameterError, match="at most one closed-form PostureTask"):
        Wbc(robot, tasks=[*tasks, posture])
    with pytest.raises(InvalidParameterError, match=r"PostureTask\.q_nominal"):
        Wbc(robot, tasks=[*others[:-1], dataclasses.replace(posture, q_nominal=np.zeros(3)), *contacts])
    with pytest.raises(RobotModelError, match="no_such_frame"):
        Wbc(robot, tasks=[*tasks, OrientationTask(frame="no_such_frame", weight=1.0, kp=1.0, kd=1.0)])
    with pytest.raises(InvalidParameterError) as err:
        Wbc(robot, tasks=tasks, torso_frame=robot.config.torso_frame)
    assert err.value.name == "torso_frame"
    with pytest.raises(InvalidParameterError) as err:
        ComTask(weight=-1.0, kp=1.0, kd=1.0)
    assert err.value.name == "ComTask.weight"
    with pytest.raises(InvalidParameterError) as err:
        SwingFootTask(side="middle", weight=1.0, kp=1.0, kd=1.0, late_touchdown_descent_mps=0.1)
    assert err.value.name == "SwingFootTask.side"


def _stand_with(robot, pose, extra: tuple[WbcTask, ...], duration_s: float):
    sim = Sim(robot, SimConfig(timestep_s=1e-3))
    sim.reset(robot.q_nominal)
    cfg = WbcConfig()
    wbc = Wbc(robot, cfg, tasks=[*default_tasks(robot, cfg), *extra])
    hand_id = robot.model.getFrameId(robot.config.left_hand_frame)
    return run_closed_loop(
        robot, sim, wbc, lambda t: standing_reference(pose), duration_s,
        fall_check=lambda s: detect_fall(s, robot).fell, record_frame_ids=(hand_id,),
    )  # fmt: skip


@pytest.mark.slow
def test_added_hand_task_moves_the_hand_in_mujoco_and_the_robot_keeps_standing(robot, pose):
    """Left hand target 5 cm forward and 5 cm up (7.1 cm) from half-sitting: with the task the measured hand
    is within 1 cm of it from 1.5 s on (a critically damped PD, kp = 100, kd = 20, settles in ~0.6 s; the
    posture task's pull leaves a steady offset that scales as 1/weight: measured 0.85 mm at weight 10,
    6.8 mm at weight 1); without it the hand stays put (6.8 cm off); either way both soles stay on the
    floor without slipping and the CoM stays on its reference."""
    offset = np.array([0.05, 0.0, 0.05])
    start = _hand_position(robot, robot.q_nominal)
    hand = HandPositionTask(
        frame=robot.config.left_hand_frame, target_w=start + offset, weight=10.0, kp=100.0, kd=20.0
    )
    for extra in ((hand,), ()):
        res = _stand_with(robot, pose, extra, 2.0)
        assert not res.fell and res.n_failures == 0 and res.t_s[-1] >= 1.99
        assert np.all(res.left_in_contact) and np.all(res.right_in_contact)
        for foot in (res.left_foot_w, res.right_foot_w):
            assert np.max(np.linalg.norm((foot - foot[0])[:, :2], axis=1)) < 1e-3
        assert res.com_error_m.max() < 5e-3
        error = np.linalg.norm(res.frames_w[:, 0] - (start + offset), axis=1)
        late = res.t_s >= 1.5
        if extra:
            assert error[late].max() < 1e-2
            assert error[0] > 0.07  # it really had to move
        else:
            assert error[late].min() > 0.05
