"""The MuJoCo physics test bed: :class:`Sim` steps the robot under torque control at 1 kHz.

Physics is judged here, never by integrating the controller's desired accelerations. Disturbances:
timed pushes (``xfrc_applied``), model mismatch (mass scale, base CoM offset, floor friction) and
seeded sensor noise on the measured ``q``, ``v``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from reference.errors import InvalidParameterError, SolverError
from reference.validation import check_finite, check_positive
from robots.contacts import ContactReader
from robots.mapping import StateMapping
from robots.model import RobotModel
from robots.mujoco_model import MjBuildConfig, build_mujoco
from robots.state import RobotState

__all__ = ["PhysicsDivergenceError", "Push", "Sim", "SimConfig"]

_DIVERGENCE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


class PhysicsDivergenceError(SolverError):
    """MuJoCo's integration diverged (NaN, inf or huge qpos / qvel / qacc): the state is no longer physics."""


@dataclass(frozen=True)
class SimConfig:
    """Test-bed options (SI units).

    Attributes:
        timestep_s: physics step [s] (1 kHz default).
        joint_damping: viscous damping on every actuated joint [N m s/rad].
        joint_armature: armature (rotor inertia) on every actuated joint [kg m^2].
        friction: sole-floor sliding friction coefficient [-].
        mass_scale: multiplies every body's mass and inertia (model mismatch) [-].
        com_offset_m: (3,) shift of the base body's CoM in the base frame (model mismatch) [m].
        q_noise_std: std of the noise on measured base position [m], base orientation (small
            rotation vector, [rad]) and joint angles [rad].
        v_noise_std: std of the noise on every measured velocity component [m/s or rad/s].
        noise_seed: seed of the noise generator (reset() restarts it).
    """

    timestep_s: float = 1e-3
    joint_damping: float = 0.0
    joint_armature: float = 0.0
    friction: float = 1.0
    mass_scale: float = 1.0
    com_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    q_noise_std: float = 0.0
    v_noise_std: float = 0.0
    noise_seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.noise_seed, bool) or not isinstance(self.noise_seed, int) or self.noise_seed < 0:
            raise InvalidParameterError("noise_seed", self.noise_seed, "an integer >= 0")
        check_positive("mass_scale", self.mass_scale)
        check_finite("com_offset_m", np.asarray(self.com_offset_m, dtype=float))
        if np.shape(self.com_offset_m) != (3,):
            raise InvalidParameterError("com_offset_m", self.com_offset_m, "three numbers [m]")
        check_positive("q_noise_std", self.q_noise_std, allow_zero=True)
        check_positive("v_noise_std", self.v_noise_std, allow_zero=True)
        # timestep, damping, armature and friction are checked by MjBuildConfig.
        self.build_config()

    def build_config(self) -> MjBuildConfig:
        """The MuJoCo model options of this configuration."""
        return MjBuildConfig(
            timestep_s=self.timestep_s,
            joint_damping=self.joint_damping,
            joint_armature=self.joint_armature,
            friction=self.friction,
        )


@dataclass(frozen=True)
class Push:
    """An external force on a body for a time window.

    Attributes:
        force_w: (3,) force in world axes [N].
        point_body_m: (3,) application point in the body frame [m].
        start_s: start time [s]; active on ``[start_s, start_s + duration_s)``.
        duration_s: duration [s].
        body_id: MuJoCo body id.
    """

    force_w: np.ndarray
    point_body_m: np.ndarray
    start_s: float
    duration_s: float
    body_id: int

    def active(self, t_s: float) -> bool:
        """True while ``start_s <= t_s < start_s + duration_s``."""
        return self.start_s <= t_s < self.start_s + self.duration_s


class Sim:
    """MuJoCo simulation of ``robot`` with torque-controlled joints.

    Args:
        robot: the Pinocchio robot; the MuJoCo model is built from its box-sole URDF.
        config: physics, mismatch and noise options.
    """

    def __init__(self, robot: RobotModel, config: SimConfig | None = None) -> None:
        self.robot = robot
        self.config = config if config is not None else SimConfig()
        self.mj = build_mujoco(robot, self.config.build_config())
        self.model = self.mj.model
        self._apply_mismatch()
        self.data = mujoco.MjData(self.model)
        self.mapping = StateMapping(self.mj.qpos_adr, self.mj.dof_adr, robot.nq, robot.nv)
        self._read_contacts = ContactReader(self.mj)
        self._warning_number = self.data.warning.number  # live view of MuJoCo's warning counters
        self._warning_ids = tuple(int(w) for w in _DIVERGENCE_WARNINGS)
        self._pushes: list[Push] = []
        self._revision = 0  # bumped by step() and reset(): the key of the cached true state
        self._cached: tuple[int, float, RobotState] | None = None
        self._rng = np.random.default_rng(self.config.noise_seed)
        self.reset(robot.q_nominal)

    def _apply_mismatch(self) -> None:
        cfg = self.config
        if cfg.mass_scale != 1.0:
            self.model.body_mass[:] *= cfg.mass_scale
            self.model.body_inertia[:] *= cfg.mass_scale
        if any(cfg.com_offset_m):
            self.model.body_ipos[self.mj.base_body_id] += np.asarray(cfg.com_offset_m, dtype=float)
        if cfg.mass_scale != 1.0 or any(cfg.com_offset_m):
            mujoco.mj_setConst(self.model, mujoco.MjData(self.model))

    @property
    def time_s(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    @property
    def timestep_s(self) -> float:
        """Physics step [s]."""
        return float(self.model.opt.timestep)

    def reset(self, q: np.ndarray, v: np.ndarray | None = None) -> RobotState:
        """Set the state (Pinocchio q, v; v defaults to zero), time 0, clear pushes, restart the noise."""
        qpos = self.mapping.qpos_from_q(q)
        v = np.zeros(self.robot.nv) if v is None else v
        qvel = self.mapping.qvel_from_v(q, v)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        self._pushes.clear()
        self._rng = np.random.default_rng(self.config.noise_seed)
        mujoco.mj_forward(self.model, self.data)
        self._revision += 1
        return self.state()

    def push(
        self,
        force_w: np.ndarray,
        point_body_m: np.ndarray = (0.0, 0.0, 0.0),
        start_s: float | None = None,
        duration_s: float | None = None,
        body: str | None = None,
    ) -> Push:
        """Schedule a force ``force_w`` [N] (world axes) at ``point_body_m`` [m] (body frame) on ``body``
        (``None``: the floating base's body, whatever the robot calls it) during ``[start_s, start_s +
        duration_s)`` [s]; ``start_s`` >= 0, ``None`` means now.
        ``duration_s`` is required (it has no sensible default)."""
        force = np.asarray(force_w, dtype=float)
        point = np.asarray(point_body_m, dtype=float)
        if force.shape != (3,) or not np.all(np.isfinite(force)):
            raise InvalidParameterError("force_w", force_w, "three finite numbers [N]")
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise InvalidParameterError("point_body_m", point_body_m, "three finite numbers [m]")
        start_s = self.time_s if start_s is None else start_s
        check_positive("start_s", start_s, allow_zero=True)
        if duration_s is None:
            raise InvalidParameterError("duration_s", duration_s, "a duration > 0 [s]")
        check_positive("duration_s", duration_s)
        body_id = (self.mj.base_body_id if body is None
                   else mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body))
        if body_id < 0:
            names = [self.model.body(i).name for i in range(1, self.model.nbody)]
            raise InvalidParameterError("body", body, f"one of {names}")
        push = Push(force, point, float(start_s), float(duration_s), int(body_id))
        self._pushes.append(push)
        return push

    def _apply_pushes(self) -> None:
        self.data.xfrc_applied[:] = 0.0
        if not self._pushes:
            return
        t = self.time_s
        # time only moves forward until reset() (which clears the list): ended pushes can go
        self._pushes = [p for p in self._pushes if t < p.start_s + p.duration_s]
        for push in self._pushes:
            if not push.active(t):
                continue
            b = push.body_id
            point_w = self.data.xpos[b] + self.data.xmat[b].reshape(3, 3) @ push.point_body_m
            # xfrc_applied acts at the body CoM (xipos): move the force there with its moment.
            self.data.xfrc_applied[b, :3] += push.force_w
            self.data.xfrc_applied[b, 3:] += np.cross(point_w - self.data.xipos[b], push.force_w)

    def step(self, tau: np.ndarray) -> None:
        """Advance one physics step with joint torques ``tau`` (nu,) [N m], Pinocchio actuated order.

        Torques beyond the URDF effort limits are clipped by MuJoCo's ``ctrlrange``.
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.robot.nu,):
            raise InvalidParameterError("tau", tau.shape, f"shape ({self.robot.nu},)")
        # a finite sum means every entry is finite; only an infinite/NaN sum needs the full check
        if not math.isfinite(tau.sum()) and not np.all(np.isfinite(tau)):
            raise InvalidParameterError("tau", tau, "finite torques (no NaN or inf)")
        data = self.data
        self._apply_pushes()
        data.ctrl[:] = tau
        t_s = data.time
        before = self._divergence_count()
        self._revision += 1
        mujoco.mj_step(self.model, data)
        if self._divergence_count() != before:
            # MuJoCo silently resets the state after NaN/huge qpos, qvel or qacc: never hand that on.
            raise PhysicsDivergenceError(
                f"MuJoCo simulation diverged in the step from t = {t_s:.4f} s (NaN, inf or huge "
                f"qpos/qvel/qacc; MuJoCo reset the state); call reset() before stepping again"
            )

    def _divergence_count(self) -> int:
        number = self._warning_number
        a, b, c = self._warning_ids
        return int(number[a]) + int(number[b]) + int(number[c])

    def true_state(self) -> RobotState:
        """The exact state (no sensor noise).

        Computed once per physics step: until the next :meth:`step` or :meth:`reset` (or a change of
        ``data.time``) the same object is returned, so treat its arrays as read-only.
        """
        data = self.data
        cached = self._cached
        if cached is not None and cached[0] == self._revision and cached[1] == data.time:
            return cached[2]
        q = self.mapping.q_from_qpos(data.qpos)
        v = self.mapping.v_from_qvel(q, data.qvel)
        left, right, other = self._read_contacts(data)
        state = RobotState(float(data.time), q, v, left, right, other)
        self._cached = (self._revision, data.time, state)
        return state

    def state(self) -> RobotState:
        """The measured state: :meth:`true_state` plus the configured Gaussian noise on q and v."""
        exact = self.true_state()
        cfg = self.config
        if cfg.q_noise_std == 0.0 and cfg.v_noise_std == 0.0:
            return exact
        q = exact.q.copy()
        v = exact.v.copy()
        if cfg.q_noise_std > 0.0:
            q[:3] += self._rng.normal(0.0, cfg.q_noise_std, 3)
            rot = pin.Quaternion(q[6], q[3], q[4], q[5]).matrix() @ pin.exp3(
                self._rng.normal(0.0, cfg.q_noise_std, 3)
            )
            quat = pin.Quaternion(rot).coeffs()  # x, y, z, w
            q[3:7] = quat
            q[7:] += self._rng.normal(0.0, cfg.q_noise_std, self.robot.nu)
        if cfg.v_noise_std > 0.0:
            v += self._rng.normal(0.0, cfg.v_noise_std, self.robot.nv)
        return RobotState(exact.t_s, q, v, exact.left_wrench, exact.right_wrench, exact.other_contacts)

    def qpos_wxyz(self) -> np.ndarray:
        """Raw MuJoCo qpos (base quaternion w-first), e.g. for a MuJoCo viewer."""
        return np.array(self.data.qpos)
