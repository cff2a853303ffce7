"""Standing test-bed scenarios for the whole-body QP: references and a closed loop in ``robots.Sim``.

Shared by the tests and ``bench/wbc.py`` so that both judge the same motions. The physics is MuJoCo's:
everything recorded here is measured from the simulator's state, never from the QP's own accelerations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from controller.wbc import Wbc
from controller.wbc.types import WbcReference
from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive

__all__ = [
    "ClosedLoopResult",
    "ComSinusoid",
    "StandingPose",
    "run_closed_loop",
    "standing_pose",
    "standing_reference",
]


@dataclass(frozen=True)
class StandingPose:
    """CoM and sole-frame origins at the robot's nominal posture (world frame) [m]."""

    com_w: np.ndarray
    left_foot_w: np.ndarray
    right_foot_w: np.ndarray


def standing_pose(robot) -> StandingPose:
    """:class:`StandingPose` of ``robot.q_nominal``."""
    data = robot.new_data()
    q = np.asarray(robot.q_nominal, dtype=float)
    pin.framesForwardKinematics(robot.model, data, q)
    com = pin.centerOfMass(robot.model, data, q)
    return StandingPose(
        com_w=com.copy(),
        left_foot_w=data.oMf[robot.left_sole_frame_id].translation.copy(),
        right_foot_w=data.oMf[robot.right_sole_frame_id].translation.copy(),
    )


def _smoothstep(x: float) -> tuple[float, float, float]:
    """Quintic 10x^3 - 15x^4 + 6x^5 on [0, 1] and its first two derivatives in x."""
    if x <= 0.0:
        return 0.0, 0.0, 0.0
    if x >= 1.0:
        return 1.0, 0.0, 0.0
    return (
        x**3 * (10 - 15 * x + 6 * x**2),
        30 * x**2 * (1 - x) ** 2,
        60 * x * (1 - x) * (1 - 2 * x),
    )


@dataclass(frozen=True)
class ComSinusoid:
    """CoM offset ``A e(t) sin(2 pi f t)`` along one world axis; ``e`` is a quintic envelope over ``ramp_s``.

    Attributes:
        amplitude_m: A [m]. frequency_hz: f [Hz]. axis: 0 (x), 1 (y) or 2 (z).
        ramp_s: duration of the envelope's rise from 0 to 1 [s] (0: no envelope).
    """

    amplitude_m: float
    frequency_hz: float
    axis: int = 1
    ramp_s: float = 1.0

    def __post_init__(self) -> None:
        check_finite("amplitude_m", self.amplitude_m)
        check_positive("frequency_hz", self.frequency_hz)
        check_positive("ramp_s", self.ramp_s, allow_zero=True)
        if self.axis not in (0, 1, 2):
            raise InvalidParameterError("axis", self.axis, "0, 1 or 2")

    def sample(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Offset [m], velocity [m/s] and acceleration [m/s^2] at ``t_s`` [s]."""
        w = 2.0 * np.pi * self.frequency_hz
        s, sd, sdd = np.sin(w * t_s), w * np.cos(w * t_s), -w * w * np.sin(w * t_s)
        if self.ramp_s > 0.0:
            e, ed, edd = _smoothstep(t_s / self.ramp_s)
            ed, edd = ed / self.ramp_s, edd / self.ramp_s**2
        else:
            e, ed, edd = 1.0, 0.0, 0.0
        out = np.zeros((3, 3))
        out[:, self.axis] = self.amplitude_m * np.array(
            [e * s, ed * s + e * sd, edd * s + 2 * ed * sd + e * sdd]
        )
        return out[0], out[1], out[2]


def standing_reference(
    pose: StandingPose,
    *,
    com_offset: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    left_contact: bool = True,
    right_contact: bool = True,
    left_foot_lift_m: float = 0.0,
    right_foot_lift_m: float = 0.0,
) -> WbcReference:
    """Reference holding the nominal stance, with an optional CoM offset (pos, vel, acc) and lifted feet."""
    pos, vel, acc = com_offset if com_offset is not None else (np.zeros(3),) * 3
    up = np.array([0.0, 0.0, 1.0])
    return WbcReference(
        com_pos_w=pose.com_w + pos,
        com_vel_w=vel,
        com_acc_w=acc,
        left_foot_pos_w=pose.left_foot_w + left_foot_lift_m * up,
        right_foot_pos_w=pose.right_foot_w + right_foot_lift_m * up,
        left_contact=left_contact,
        right_contact=right_contact,
    )


@dataclass(frozen=True)
class ClosedLoopResult:
    """Measured trajectories of a closed-loop run (N ticks; world frame; from the simulator's state).

    Attributes:
        t_s: (N,) time [s]. com_w, com_ref_w: (N, 3) measured and reference CoM [m].
        base_w: (N, 3) base position [m]. left_foot_w, right_foot_w: (N, 3) sole-frame origins [m].
        left_in_contact, right_in_contact: (N,) measured contact flags.
        tick_us: (N, 3) Pinocchio, assembly and solve time per tick [us]. ok: (N,) solve succeeded.
        tau: (N, nu) commanded torques [N m]. load: (N, 2) left and right force-bound ramp factors [-].
        dynamics_residual: (N,) per tick [N, N m]. fell: the fall detector fired; then the run stopped.
        n_failures: failed solves. frames_w: (N, k, 3) origins of the ``record_frame_ids`` frames [m].
    """

    t_s: np.ndarray
    com_w: np.ndarray
    com_ref_w: np.ndarray
    base_w: np.ndarray
    left_foot_w: np.ndarray
    right_foot_w: np.ndarray
    left_in_contact: np.ndarray
    right_in_contact: np.ndarray
    tick_us: np.ndarray
    ok: np.ndarray
    tau: np.ndarray
    load: np.ndarray
    dynamics_residual: np.ndarray
    fell: bool
    n_failures: int
    frames_w: np.ndarray

    @property
    def com_error_m(self) -> np.ndarray:
        """(N,) Euclidean CoM tracking error [m]."""
        return np.linalg.norm(self.com_w - self.com_ref_w, axis=1)


def run_closed_loop(
    robot,
    sim,
    wbc: Wbc,
    reference_at: Callable[[float], WbcReference],
    duration_s: float,
    *,
    fall_check: Callable[[object], bool] | None = None,
    record_frame_ids: tuple[int, ...] = (),
) -> ClosedLoopResult:
    """Step ``sim`` with ``wbc`` for ``duration_s`` [s] from its current state, one QP per physics step.

    Args:
        robot: the ``robots.RobotModel``. sim: a ``robots.Sim``. wbc: the controller.
        reference_at: reference at time t [s].
        duration_s: run length [s].
        fall_check: returns True when the state counts as a fall (stops the run).
        record_frame_ids: Pinocchio frames whose origins are recorded (``ClosedLoopResult.frames_w``).
    """
    check_positive("duration_s", duration_s)
    model, data = robot.model, robot.new_data()
    n = round(duration_s / sim.timestep_s)
    rec = {k: np.zeros((n, 3)) for k in ("com", "ref", "base", "lf", "rf", "tick")}
    flags = np.zeros((n, 3), dtype=bool)
    residual = np.zeros(n)
    t = np.zeros(n)
    taus = np.zeros((n, robot.nv - 6))
    loads = np.zeros((n, 2))
    frames = np.zeros((n, len(record_frame_ids), 3))
    state = sim.state()
    fell = False
    k = 0
    for k in range(n):
        ref = reference_at(state.t_s)
        cmd = wbc.step(state, ref)
        pin.framesForwardKinematics(model, data, state.q)
        t[k] = state.t_s
        rec["com"][k] = pin.centerOfMass(model, data, state.q)
        rec["ref"][k] = ref.com_pos_w
        rec["base"][k] = state.q[:3]
        rec["lf"][k] = data.oMf[robot.left_sole_frame_id].translation
        rec["rf"][k] = data.oMf[robot.right_sole_frame_id].translation
        for i, fid in enumerate(record_frame_ids):
            frames[k, i] = data.oMf[fid].translation
        rec["tick"][k] = (cmd.pinocchio_time_us, cmd.assembly_time_us, cmd.solve_time_us)
        flags[k] = (state.left_wrench.in_contact, state.right_wrench.in_contact, cmd.ok)
        residual[k] = cmd.dynamics_residual
        taus[k] = cmd.tau
        loads[k] = (cmd.left_load, cmd.right_load)
        sim.step(cmd.tau)
        state = sim.state()
        if fall_check is not None and fall_check(state):
            fell = True
            break
    m = k + 1
    return ClosedLoopResult(
        t_s=t[:m],
        com_w=rec["com"][:m],
        com_ref_w=rec["ref"][:m],
        base_w=rec["base"][:m],
        left_foot_w=rec["lf"][:m],
        right_foot_w=rec["rf"][:m],
        left_in_contact=flags[:m, 0],
        right_in_contact=flags[:m, 1],
        tick_us=rec["tick"][:m],
        ok=flags[:m, 2],
        tau=taus[:m],
        load=loads[:m],
        dynamics_residual=residual[:m],
        fell=fell,
        n_failures=wbc.n_failures,
        frames_w=frames[:m],
    )
