"""The closed-loop walk: saddle-space plan -> MPC (every 10 ms) -> whole-body QP (every tick) -> MuJoCo.

Only measured state (what :meth:`robots.Sim.state` reports, optionally with sensor noise) enters the
controllers; the plan is a reference, never read back as if it were the state.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from controller.mpc import Mpc, MpcConfig, mpc_reference_from_plan
from controller.walk_log import LOG_FIELDS, WalkLog
from controller.walk_replay import write_walk_replay
from controller.walk_summary import WalkSummary, summarize
from controller.wbc import Wbc, WbcConfig, WbcReference
from reference import GaitRequest, Plan, WalkerGeometry, plan
from reference.bos import BosParams, mos
from reference.errors import InvalidParameterError
from reference.validation import check_positive
from robots import RobotModel, Sim, SimConfig, detect_fall, load_robot
from robots.meshcat_frames import VizFrame

__all__ = ["PushConfig", "WalkConfig", "WalkResult", "geometry_from_robot", "run_walk"]


@dataclass(frozen=True)
class PushConfig:
    """An external force on the base: ``force_w`` [N] in world axes, from ``start_s`` for ``duration_s``."""

    force_w: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start_s: float = 0.0
    duration_s: float = 0.1

    @property
    def active(self) -> bool:
        return float(np.linalg.norm(self.force_w)) > 0.0


@dataclass(frozen=True)
class WalkConfig:
    """Everything one walk needs. Durations in seconds; the MPC period must be a multiple of the tick."""

    robot: str = "talos"
    gait: GaitRequest = field(default_factory=GaitRequest)
    mpc: MpcConfig = field(default_factory=MpcConfig)
    wbc: WbcConfig = field(default_factory=WbcConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    push: PushConfig = field(default_factory=PushConfig)
    bos: BosParams | None = None
    mpc_period_s: float = 0.01
    settle_s: float = 0.3
    tail_s: float = 1.0
    min_base_height_m: float = 0.6

    def __post_init__(self) -> None:
        check_positive("mpc_period_s", self.mpc_period_s)
        check_positive("settle_s", self.settle_s, allow_zero=True)
        check_positive("tail_s", self.tail_s, allow_zero=True)
        ratio = self.mpc_period_s / self.sim.timestep_s
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise InvalidParameterError(
                "mpc_period_s", self.mpc_period_s, f"a multiple of the physics step {self.sim.timestep_s} s"
            )


@dataclass(frozen=True)
class WalkResult:
    """What a walk produced: the plan, the trimmed per-tick log, the fall status and the time split."""

    plan: Plan
    log: dict[str, np.ndarray]
    fell: bool
    fall_reason: str
    fall_time_s: float
    wall_time_s: float
    time_split_s: dict[str, float]
    robot: RobotModel
    config: WalkConfig
    bos: BosParams
    timestep_s: float


def geometry_from_robot(robot: RobotModel) -> WalkerGeometry:
    """Pendulum lengths = nominal CoM height above the soles; d_h = half the sole length (eq. 8 note)."""
    sole_length = 2.0 * robot.sole_half_length_m
    return WalkerGeometry(
        leg_length_left_m=robot.com_height_m,
        leg_length_right_m=robot.com_height_m,
        sole_length_m=sole_length,
        sole_width_m=2.0 * robot.sole_half_width_m,
        d_h_m=0.5 * sole_length,
        mass_kg=robot.mass_kg,
        com_height_m=robot.com_height_m,
    )


def _foot_pose_xy_yaw(data: pin.Data, frame_id: int) -> tuple[float, float, float]:
    oMf = data.oMf[frame_id]
    yaw = float(np.arctan2(oMf.rotation[1, 0], oMf.rotation[0, 0]))
    return float(oMf.translation[0]), float(oMf.translation[1]), yaw


def _measured_zmp(left: np.ndarray, right: np.ndarray, p_left: np.ndarray, p_right: np.ndarray,
                  height_m: float) -> np.ndarray:
    """ZMP on the plane z = height_m from two sole wrenches (force, torque about the sole origin; world)."""
    force = left[:3] + right[:3]
    moment = left[3:] + np.cross(p_left, left[:3]) + right[3:] + np.cross(p_right, right[:3])
    if force[2] < 1.0:  # no meaningful support force (flight or fall)
        return np.full(2, np.nan)
    mx = moment[0] + height_m * force[1]
    my = moment[1] - height_m * force[0]
    return np.array([-my / force[2], mx / force[2]])


def run_walk(config: WalkConfig, *, progress: Callable[[str], None] | None = None,
             viewer: object | None = None) -> WalkResult:
    """Walk ``config.gait`` with ``config.robot`` in MuJoCo and return the log (nothing is written here)."""
    robot = load_robot(config.robot)
    sim = Sim(robot, config.sim)
    sim.reset(robot.q_nominal.copy())
    model = robot.model
    data = robot.new_data()
    dt = sim.timestep_s
    mpc_every = round(config.mpc_period_s / dt)

    # Plan from the measured stance at the end of the settle phase (the feet are where MuJoCo has them).
    state = sim.state()
    pin.framesForwardKinematics(model, data, state.q)
    com0 = pin.centerOfMass(model, data, state.q)
    left0 = _foot_pose_xy_yaw(data, robot.left_sole_frame_id)
    right0 = _foot_pose_xy_yaw(data, robot.right_sole_frame_id)
    t_walk0 = config.settle_s
    geometry = geometry_from_robot(robot)
    bos = config.bos if config.bos is not None else BosParams.from_d_h(geometry.d_h_m)
    the_plan = plan(config.gait, geometry, left_foot_w=left0, right_foot_w=right0,
                    com_w=com0, t0_s=t_walk0)
    t_end = t_walk0 + the_plan.duration_s + config.tail_s
    n_ticks = int(np.ceil(t_end / dt))
    # The plan's feet live on the ground plane z = 0; the sole frames sit this far above the ground.
    sole_frame_z = 0.5 * (data.oMf[robot.left_sole_frame_id].translation[2]
                          + data.oMf[robot.right_sole_frame_id].translation[2])
    ground_z = sole_frame_z + robot.sole_contact_z_m
    foot_offset = np.array([0.0, 0.0, sole_frame_z])

    mpc = Mpc(config.mpc)
    wbc = Wbc(robot, config.wbc)
    if config.push.active:
        push = config.push
        sim.push(np.asarray(push.force_w, float), np.zeros(3), push.start_s, push.duration_s)

    log = WalkLog(n_max=n_ticks, nq=model.nq, nv=model.nv, nu=model.nv - 6)
    split = dict.fromkeys(("planner", "mpc", "wbc", "physics", "logging"), 0.0)
    fell, reason, t_fall = False, "", float("nan")
    sol = None
    step_times = [fs.t_touchdown_s for fs in the_plan.footsteps]
    next_step_report = 0
    wall0 = time.perf_counter()
    # The plan is an open-loop reference: sample it once on the tick grid (vectorised), index it per tick.
    c0 = time.perf_counter()
    S = the_plan.sample(np.arange(n_ticks) * dt)
    split["planner"] += time.perf_counter() - c0
    left_pos = S.left_foot_pos_w + foot_offset
    right_pos = S.right_foot_pos_w + foot_offset
    for k in range(n_ticks):
        t = k * dt
        state = sim.state()
        q, v = state.q, state.v

        c1 = time.perf_counter()
        pin.centerOfMass(model, data, q, v)
        com, com_vel = data.com[0].copy(), data.vcom[0].copy()
        mpc_us, mpc_ok = np.nan, np.nan
        if k % mpc_every == 0:
            ref = mpc_reference_from_plan(the_plan, t, config.mpc, bos_params=bos, ground_z_m=ground_z)
            sol = mpc.solve(com[:2], com_vel[:2], ref)
            mpc_us, mpc_ok = sol.solve_time_us, float(sol.ok)
        c2 = time.perf_counter()
        split["mpc"] += c2 - c1

        c_xy, cd_xy, cdd_xy = sol.com_reference_at(t)
        com_ref = np.array([c_xy[0], c_xy[1], S.com_w[k, 2]])
        ref_w = WbcReference(
            com_pos_w=com_ref,
            com_vel_w=np.array([cd_xy[0], cd_xy[1], S.com_vel_w[k, 2]]),
            com_acc_w=np.array([cdd_xy[0], cdd_xy[1], S.com_acc_w[k, 2]]),
            left_foot_pos_w=left_pos[k], left_foot_vel_w=S.left_foot_vel_w[k],
            left_foot_acc_w=S.left_foot_acc_w[k], left_foot_yaw_rad=float(S.left_foot_yaw_rad[k]),
            left_foot_yaw_rate_rps=float(S.left_foot_yaw_rate_rps[k]),
            right_foot_pos_w=right_pos[k], right_foot_vel_w=S.right_foot_vel_w[k],
            right_foot_acc_w=S.right_foot_acc_w[k], right_foot_yaw_rad=float(S.right_foot_yaw_rad[k]),
            right_foot_yaw_rate_rps=float(S.right_foot_yaw_rate_rps[k]),
            left_contact=bool(S.left_in_contact[k]), right_contact=bool(S.right_in_contact[k]),
        )
        cmd = wbc.step(state, ref_w)
        c3 = time.perf_counter()
        split["wbc"] += c3 - c2

        sim.step(cmd.tau)
        c4 = time.perf_counter()
        split["physics"] += c4 - c3

        # Logging: measured quantities only from `state`.
        pin.framesForwardKinematics(model, data, q)
        p_l = data.oMf[robot.left_sole_frame_id].translation.copy()
        p_r = data.oMf[robot.right_sole_frame_id].translation.copy()
        wl = np.concatenate([state.left_wrench.force_w, state.left_wrench.torque_w])
        wr = np.concatenate([state.right_wrench.force_w, state.right_wrench.torque_w])
        xcom = com[:2] + com_vel[:2] / S.omega0_rps[k]
        log.record(
            t_s=t, q=q, v=v, com_w=com, com_vel_w=com_vel, com_plan_w=S.com_w[k], com_ref_w=com_ref,
            zmp_w=_measured_zmp(wl, wr, p_l, p_r, ground_z), zmp_mpc_w=sol.zmp[0], zmp_plan_w=S.zmp_ref_w[k],
            xcom_w=xcom, mpc_mos_m=float(np.nanmin(sol.mos_m)),
            wrench_left_w=wl, wrench_right_w=wr,
            contact_measured=(state.left_wrench.in_contact, state.right_wrench.in_contact),
            contact_planned=(S.left_in_contact[k], S.right_in_contact[k]),
            left_foot_w=p_l, right_foot_w=p_r, left_foot_plan_w=S.left_foot_pos_w[k],
            right_foot_plan_w=S.right_foot_pos_w[k], tau=cmd.tau,
            wbc_solve_us=cmd.solve_time_us + cmd.pinocchio_time_us + cmd.assembly_time_us,
            wbc_ok=float(cmd.ok), mpc_solve_us=mpc_us, mpc_ok=mpc_ok,
        )
        split["logging"] += time.perf_counter() - c4

        status = detect_fall(state, robot, min_base_height_m=config.min_base_height_m)
        if status.fell:
            fell, reason, t_fall = True, status.reason, t
            if progress:
                progress(f"t={t:6.2f} s  FELL: {reason}")
            break
        if progress and next_step_report < len(step_times) and t >= step_times[next_step_report]:
            next_step_report += 1
            mos_now = float(mos(xcom[None, :], S.cop_left_w[k], S.cop_right_w[k], bos)[0])
            progress(
                f"step {next_step_report:3d}/{len(step_times)}  t={t:6.2f} s  com_x={com[0]:+.3f} m  "
                f"MoS={mos_now * 100:+5.1f} cm  mpc={sol.solve_time_us:5.0f} us  "
                f"wbc={cmd.solve_time_us:5.0f} us"
            )
        if viewer is not None and k % 20 == 0:
            viewer.show(VizFrame(t_s=t, q=q, com_w=com, xcom_w=xcom))
    # MoS of the measured XCoM against the planned CoP pair's eq. 9 BoS, batched over the ticks run.
    c5 = time.perf_counter()
    n = log.n
    log.arrays["mos_m"][:n] = mos(log.arrays["xcom_w"][:n], S.cop_left_w[:n], S.cop_right_w[:n], bos)
    split["logging"] += time.perf_counter() - c5
    wall = time.perf_counter() - wall0
    return WalkResult(plan=the_plan, log=log.view(), fell=fell, fall_reason=reason, fall_time_s=t_fall,
                      wall_time_s=wall, time_split_s=split, robot=robot, config=config, bos=bos,
                      timestep_s=dt)


def save_outputs(result: WalkResult, out_dir: Path, *, summary: WalkSummary | None = None,
                 replay: bool = True) -> dict[str, Path]:
    """Write log.npz, summary.json, walk.png and (unless ``replay=False``) replay.html; return their paths."""
    from controller.walk_plots import plot_walk

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = summary if summary is not None else summarize(result)
    paths: dict[str, Path] = {}
    footsteps = np.array([[*fs.position_w, fs.yaw_rad, fs.t_liftoff_s, fs.t_touchdown_s,
                           1.0 if fs.side == "left" else -1.0] for fs in result.plan.footsteps])
    paths["log"] = _save_log(result, out_dir / "log.npz", footsteps)
    paths["summary"] = out_dir / "summary.json"
    paths["summary"].write_text(summary.to_json())
    paths["plot"] = plot_walk(result, out_dir / "walk.png")
    if replay:
        paths["replay"] = write_walk_replay(result, out_dir / "replay.html")
    return paths


def _save_log(result: WalkResult, path: Path, footsteps: np.ndarray) -> Path:
    arrays = {k: np.asarray(v) for k, v in result.log.items()}
    descriptions = np.array([f"{k}: {d}" for k, (_, d) in LOG_FIELDS.items()])
    np.savez_compressed(path, **arrays, field_descriptions=descriptions,
                        footsteps=footsteps,
                        footsteps_columns=np.array(["x_w", "y_w", "z_w", "yaw_rad", "t_liftoff_s",
                                                    "t_touchdown_s", "side(+1 left, -1 right)"]))
    return path
