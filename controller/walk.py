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

from controller.mpc import Mpc, MpcConfig, MpcSolution, mpc_reference_from_plan
from controller.mpc_model import lip_coefficients
from controller.walk_log import LOG_FIELDS, WalkLog
from controller.walk_replay import write_walk_replay
from controller.walk_summary import WalkSummary, summarize
from controller.wbc import Wbc, WbcConfig, WbcReference
from reference import GaitRequest, Plan, PlanSample, WalkerGeometry, halfplanes_to_polygon, plan
from reference.bos import BosParams, mos
from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive
from robots import (
    Footprint,
    RobotModel,
    RobotState,
    Sim,
    SimConfig,
    VizFrame,
    WalkViewer,
    load_robot,
)
from robots.fall import DEFAULT_MIN_BASE_HEIGHT_M, FallDetector

__all__ = ["PushConfig", "WalkConfig", "WalkResult", "geometry_from_robot", "measured_zmp", "run_walk",
           "save_outputs"]


#: Simulated-time period of the live viewer's frames [s] (25 Hz; the viewer also rate-limits in wall time).
VIEWER_PERIOD_S = 0.04
#: Tolerance on "a multiple of the physics step" for the controller periods [-].
PERIOD_RATIO_TOL = 1e-9


@dataclass(frozen=True)
class PushConfig:
    """A force ``force_w`` [N, world axes] on the base from ``start_s`` [s] for ``duration_s`` [s];
    ``start_s=None`` pushes at the middle of the planned walk."""

    force_w: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start_s: float | None = 0.0
    duration_s: float = 0.1

    def __post_init__(self) -> None:
        check_finite("force_w", self.force_w)
        if np.shape(self.force_w) != (3,):
            raise InvalidParameterError("force_w", self.force_w, "a 3-vector [N]")
        if self.start_s is not None:
            check_positive("start_s", self.start_s, allow_zero=True)
        check_positive("duration_s", self.duration_s)

    @property
    def active(self) -> bool:
        return float(np.linalg.norm(self.force_w)) > 0.0


@dataclass(frozen=True)
class WalkConfig:
    """Everything one walk needs (SI units).

    Attributes:
        robot: robot name (``robots.ROBOT_CONFIGS``). gait, mpc, wbc, sim, push: the parts' configurations.
        bos: eq. 9 BoS shape; None = ``BosParams.from_d_h`` of the robot (d_h = half the sole length).
        mpc_period_s, wbc_period_s: controller periods [s], multiples of ``sim.timestep_s``.
        settle_s: standing time before the plan starts [s]. tail_s: standing time after it ends [s].
        min_base_height_m: fall threshold on the base height above the world origin [m].
    """

    robot: str = "talos"
    gait: GaitRequest = field(default_factory=GaitRequest)
    mpc: MpcConfig = field(default_factory=MpcConfig)
    wbc: WbcConfig = field(default_factory=WbcConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    push: PushConfig = field(default_factory=PushConfig)
    bos: BosParams | None = None
    mpc_period_s: float = 0.01
    wbc_period_s: float = 0.001
    settle_s: float = 0.3
    tail_s: float = 1.0
    min_base_height_m: float = DEFAULT_MIN_BASE_HEIGHT_M

    def __post_init__(self) -> None:
        check_positive("min_base_height_m", self.min_base_height_m)
        check_positive("settle_s", self.settle_s, allow_zero=True)
        check_positive("tail_s", self.tail_s, allow_zero=True)
        for name in ("mpc_period_s", "wbc_period_s"):
            period = getattr(self, name)
            check_positive(name, period)
            ratio = period / self.sim.timestep_s
            if abs(ratio - round(ratio)) > PERIOD_RATIO_TOL or round(ratio) < 1:
                raise InvalidParameterError(name, period, f"a multiple of the physics step "
                                                          f"{self.sim.timestep_s} s")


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


def measured_zmp(wrench_left_w: np.ndarray, wrench_right_w: np.ndarray, sole_left_w: np.ndarray,
                 sole_right_w: np.ndarray, height_m: float, min_normal_force_n: float = 1.0) -> np.ndarray:
    """ZMP (N, 2) on the plane z = ``height_m`` from two sole wrenches, vectorised over N ticks.

    Each wrench (N, 6) is [force [N], torque about the sole frame origin [N m]] in world axes; the sole
    origins are (N, 3). With total force F and moment M about the world origin, the moment about a point
    (0, 0, h) is M' = M - (0, 0, h) x F and the ZMP is (-M'_y / F_z, M'_x / F_z). NaN where F_z is below
    ``min_normal_force_n`` (flight or fall).
    """
    wl, wr = np.atleast_2d(wrench_left_w), np.atleast_2d(wrench_right_w)
    pl, pr = np.atleast_2d(sole_left_w), np.atleast_2d(sole_right_w)
    force = wl[:, :3] + wr[:, :3]
    moment = wl[:, 3:] + np.cross(pl, wl[:, :3]) + wr[:, 3:] + np.cross(pr, wr[:, :3])
    mx = moment[:, 0] + height_m * force[:, 1]
    my = moment[:, 1] - height_m * force[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        zmp = np.c_[-my / force[:, 2], mx / force[:, 2]]
    zmp[force[:, 2] < min_normal_force_n] = np.nan
    return zmp


def run_walk(config: WalkConfig, *, progress: Callable[[str], None] | None = None,
             viewer: WalkViewer | None = None) -> WalkResult:
    """Walk ``config.gait`` with ``config.robot`` in MuJoCo and return the log (nothing is written here)."""
    robot = load_robot(config.robot)
    sim = Sim(robot, config.sim)
    sim.reset(robot.q_nominal.copy())
    model = robot.model
    data = robot.new_data()
    dt = sim.timestep_s
    mpc_every = round(config.mpc_period_s / dt)
    wbc_every = round(config.wbc_period_s / dt)  # the torques are held in between

    # Plan from the measured stance after reset (the feet are where MuJoCo has them); walking starts after
    # settle_s of standing. The plan's frame is the world's shifted down to the ground (its soles on z = 0).
    state = sim.state()
    pin.framesForwardKinematics(model, data, state.q)
    sole_frame_z = 0.5 * (data.oMf[robot.left_sole_frame_id].translation[2]
                          + data.oMf[robot.right_sole_frame_id].translation[2])
    ground_z = sole_frame_z + robot.sole_contact_z_m  # world height of the floor under the soles [m]
    plan_to_world = np.array([0.0, 0.0, ground_z])
    foot_offset = np.array([0.0, 0.0, sole_frame_z])  # plan sole point (on the floor) -> sole frame origin
    com0_plan = pin.centerOfMass(model, data, state.q) - plan_to_world
    left0 = _foot_pose_xy_yaw(data, robot.left_sole_frame_id)
    right0 = _foot_pose_xy_yaw(data, robot.right_sole_frame_id)
    t_walk0 = config.settle_s
    geometry = geometry_from_robot(robot)
    bos = config.bos if config.bos is not None else BosParams.from_d_h(geometry.d_h_m)
    the_plan = plan(config.gait, geometry, left_foot_w=left0, right_foot_w=right0,
                    com_w=com0_plan, t0_s=t_walk0)
    t_end = t_walk0 + the_plan.duration_s + config.tail_s
    n_ticks = int(np.ceil(t_end / dt))

    mpc = Mpc(config.mpc)
    wbc = Wbc(robot, config.wbc)
    fall_detector = FallDetector(robot, config.min_base_height_m)
    if config.push.active:
        push = config.push
        start = push.start_s if push.start_s is not None else t_walk0 + 0.5 * the_plan.duration_s
        sim.push(np.asarray(push.force_w, float), np.zeros(3), start, push.duration_s)

    log = WalkLog(n_max=n_ticks, nq=model.nq, nv=model.nv, nu=model.nv - 6)
    L = log.arrays
    log_q, log_v, log_tau = L["q"], L["v"], L["tau"]
    log_wrench_l, log_wrench_r, log_contact = L["wrench_left_w"], L["wrench_right_w"], L["contact_measured"]
    log_wbc_us, log_wbc_ok = L["wbc_solve_us"], L["wbc_ok"]
    split = dict.fromkeys(("planner", "mpc", "wbc", "physics", "logging"), 0.0)
    t_mpc = t_wbc = t_physics = t_logging = 0.0
    fell, reason, t_fall = False, "", float("nan")
    sol = None
    step_times = [fs.t_touchdown_s for fs in the_plan.footsteps]
    next_step_report = 0
    wall0 = time.perf_counter()
    # The plan is an open-loop reference: sample it once on the tick grid (vectorised), index it per tick.
    c0 = time.perf_counter()
    t_grid = np.arange(n_ticks) * dt
    S = the_plan.sample(t_grid)
    z_acc_min = float(S.com_acc_w[:, 2].min())
    if z_acc_min <= -geometry.gravity_mps2:
        raise InvalidParameterError(
            "speed_mps", config.gait.speed_mps,
            f"a gait whose CoM height (eq. 3, 8) needs z_ddot > -g; at {config.gait.cadence_sps:.3g} steps/s "
            f"the plan asks {z_acc_min:.3g} m/s^2, which only a pulling foot could give: walk slower or take "
            "longer steps",
        )
    com_plan_z_w = S.com_w[:, 2] + ground_z
    left_pos = S.left_foot_pos_w + foot_offset
    right_pos = S.right_foot_pos_w + foot_offset
    left_liftoff_in = _time_to_next_liftoff(the_plan, "left", t_grid)
    right_liftoff_in = _time_to_next_liftoff(the_plan, "right", t_grid)
    wbc_table = _WbcReferenceTable(S, com_plan_z_w, left_pos, right_pos, left_liftoff_in, right_liftoff_in)
    split["planner"] += time.perf_counter() - c0
    viewer_every = max(1, round(VIEWER_PERIOD_S / dt))
    if viewer is not None:
        viewer.draw_footsteps(footprints(the_plan, robot))
    wbc_refs: dict[int, WbcReference] = {}
    for k in range(n_ticks):
        state = sim.state()

        c1 = time.perf_counter()
        if k % mpc_every == 0:
            pin.centerOfMass(model, data, state.q, state.v)
            ref = mpc_reference_from_plan(the_plan, k * dt, config.mpc, bos_params=bos, ground_z_m=0.0)
            sol = mpc.solve(data.com[0][:2].copy(), data.vcom[0][:2].copy(), ref)
            L["mpc_solve_us"][k] = sol.solve_time_us
            L["mpc_ok"][k] = sol.ok
            L["mpc_fallback"][k] = sol.fallback
            block = slice(k, min(k + mpc_every, n_ticks))
            L["zmp_mpc_w"][block] = sol.zmp[0]
            L["mpc_mos_m"][block] = sol.mos_m.min()
            # The whole-body references of every tick until the next solve: the CoM from one vectorised
            # LIP flow of the MPC's solution, the rest from the plan sample, validated at once.
            wbc_refs = wbc_table.references(sol, t_grid, block, wbc_every, L["com_ref_w"])
        c2 = time.perf_counter()
        t_mpc += c2 - c1

        if k % wbc_every == 0:
            cmd = wbc.step(state, wbc_refs[k])
            log_wbc_us[k] = cmd.solve_time_us + cmd.pinocchio_time_us + cmd.assembly_time_us
            log_wbc_ok[k] = cmd.ok
        c3 = time.perf_counter()
        t_wbc += c3 - c2

        sim.step(cmd.tau)
        c4 = time.perf_counter()
        t_physics += c4 - c3

        # measured quantities only (from ``state``); the CoM and the derived ones come after the loop
        log_q[k] = state.q
        log_v[k] = state.v
        log_tau[k] = cmd.tau
        lw, rw = state.left_wrench, state.right_wrench
        log_wrench_l[k, :3] = lw.force_w
        log_wrench_l[k, 3:] = lw.torque_w
        log_wrench_r[k, :3] = rw.force_w
        log_wrench_r[k, 3:] = rw.torque_w
        log_contact[k] = (lw.in_contact, rw.in_contact)
        log.n = k + 1
        t_logging += time.perf_counter() - c4

        status = fall_detector(state)
        if status.fell:
            fell, reason, t_fall = True, status.reason, k * dt
            if progress:
                progress(f"t={t_fall:6.2f} s  FELL: {reason}")
            break
        if progress and next_step_report < len(step_times) and k * dt >= step_times[next_step_report]:
            next_step_report += 1
            com, com_vel = _com_and_velocity(model, data, state)
            xcom = com[:2] + com_vel[:2] / S.omega0_rps[k]
            mos_now = float(mos(xcom[None, :], S.cop_left_w[k], S.cop_right_w[k], bos)[0])
            progress(
                f"step {next_step_report:3d}/{len(step_times)}  t={k * dt:6.2f} s  com_x={com[0]:+.3f} m  "
                f"MoS={mos_now * 100:+5.1f} cm  mpc={sol.solve_time_us:5.0f} us  "
                f"wbc={L['wbc_solve_us'][k - k % wbc_every]:5.0f} us"
            )
        if viewer is not None and k % viewer_every == 0:
            com, com_vel = _com_and_velocity(model, data, state)
            _show_live(viewer, the_plan, bos, k * dt, state.q, com, com[:2] + com_vel[:2] / S.omega0_rps[k],
                       state)
    wall = time.perf_counter() - wall0
    split["mpc"] += t_mpc
    split["wbc"] += t_wbc
    split["physics"] += t_physics
    split["logging"] += t_logging
    c5 = time.perf_counter()
    _derive_log(log, S, robot, model, data, bos, ground_z, t_grid)
    log.arrays["com_plan_w"][: log.n, 2] += ground_z  # plan frame -> world
    split["logging"] += time.perf_counter() - c5
    return WalkResult(plan=the_plan, log=log.view(), fell=fell, fall_reason=reason, fall_time_s=t_fall,
                      wall_time_s=wall, time_split_s=split, robot=robot, config=config, bos=bos,
                      timestep_s=dt)


def _com_and_velocity(model: pin.Model, data: pin.Data, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
    """Measured CoM [m] and its velocity [m/s], world frame, from the state's q and v (copies)."""
    pin.centerOfMass(model, data, state.q, state.v)
    return data.com[0].copy(), data.vcom[0].copy()


def com_references(sol: MpcSolution, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CoM position, velocity, acceleration (N, 2) at the times ``t_s`` [s] from the MPC's exact LIP flow.

    Row for row equal to :meth:`MpcSolution.com_reference_at`: ``lip_flow``'s formula with each time's
    knot k (constant ZMP p_k, omega_k, h = t - t_k), c = p + (c_k - p) cosh(omega h) + c_dot_k sinh(omega
    h) / omega, evaluated for all times at once.
    """
    t_s = np.asarray(t_s, dtype=float)
    k = np.clip(np.searchsorted(sol.t_s, t_s, side="right") - 1, 0, sol.zmp.shape[0] - 1)
    omega = sol.omega_rps[k][:, None]
    h = np.maximum(t_s - sol.t_s[k], 0.0)[:, None]
    ch, sh_w, w_sh, _ = lip_coefficients(omega, h)
    zmp = sol.zmp[k]
    d = sol.com_pos[k] - zmp
    v = sol.com_vel[k]
    pos = zmp + d * ch + v * sh_w
    return pos, d * w_sh + v * ch, omega**2 * (pos - zmp)


def footprints(the_plan: Plan, robot: RobotModel) -> list[Footprint]:
    """The plan's footsteps as sole rectangles for the viewers (left blue, right red)."""
    return [
        Footprint(center_w=np.asarray(fs.position_w, float), yaw_rad=float(fs.yaw_rad), side=fs.side,
                  half_length_m=robot.sole_half_length_m, half_width_m=robot.sole_half_width_m)
        for fs in the_plan.footsteps
    ]


def _show_live(viewer: WalkViewer, the_plan: Plan, bos: BosParams, t: float, q: np.ndarray, com: np.ndarray,
               xcom: np.ndarray, state: RobotState) -> None:
    """One live frame: robot, CoM, XCoM, the eq. 9 BoS of the current CoP pair and the sole forces."""
    A, b = the_plan.bos_halfplanes(t, bos)
    polygon = halfplanes_to_polygon(A[0], b[0])
    points = np.array([state.left_wrench.cop_w, state.right_wrench.cop_w])
    forces = np.array([state.left_wrench.force_w, state.right_wrench.force_w])
    points = np.where(np.isfinite(points), points, com)  # a foot in the air: a zero force at the CoM
    viewer.show(VizFrame(t_s=t, q=q, com_w=com, xcom_w=xcom, bos_polygon_w=polygon if len(polygon) else None,
                         contact_points_w=points, contact_forces_w=forces))


class _WbcReferenceTable:
    """The plan's part of every tick's whole-body reference, packed once as :meth:`WbcReference.from_packed`
    takes it (world frame): CoM height [m] and vertical rates, feet, yaws, contacts, lift-off times."""

    def __init__(self, S: PlanSample, com_plan_z_w: np.ndarray, left_pos_w: np.ndarray,
                 right_pos_w: np.ndarray, left_liftoff_in_s: np.ndarray,
                 right_liftoff_in_s: np.ndarray) -> None:
        n = com_plan_z_w.shape[0]
        columns = {"com_pos_w": np.c_[np.zeros((n, 2)), com_plan_z_w],
                   "com_vel_w": np.c_[np.zeros((n, 2)), S.com_vel_w[:, 2]],
                   "com_acc_w": np.c_[np.zeros((n, 2)), S.com_acc_w[:, 2]],
                   "left_foot_pos_w": left_pos_w, "right_foot_pos_w": right_pos_w,
                   "left_liftoff_in_s": left_liftoff_in_s, "right_liftoff_in_s": right_liftoff_in_s}
        def column(name: str) -> np.ndarray:
            return columns[name] if name in columns else getattr(S, name)

        self.vectors_w = np.stack([column(name) for name in WbcReference.PACKED_VECTORS], axis=1)
        self.scalars = np.stack([column(name) for name in WbcReference.PACKED_SCALARS], axis=1)
        self.contacts = np.stack([np.asarray(S.left_in_contact, dtype=bool),
                                  np.asarray(S.right_in_contact, dtype=bool)], axis=1)

    def references(self, sol: MpcSolution, t_grid: np.ndarray, block: slice, wbc_every: int,
                   log_com_ref_w: np.ndarray) -> dict[int, WbcReference]:
        """The references of the ticks in ``block`` on the WBC period, keyed by tick: the horizontal CoM
        from the exact LIP flow of ``sol`` (also written, with the plan's height, to ``log_com_ref_w``
        [m] for every tick of the block), the rest from the plan."""
        v = self.vectors_w
        v[block, 0, :2], v[block, 1, :2], v[block, 2, :2] = com_references(sol, t_grid[block])
        log_com_ref_w[block] = v[block, 0]
        ticks = np.arange(block.start, block.stop)
        sel = ticks[ticks % wbc_every == 0]
        refs = WbcReference.from_packed(v[sel], self.scalars[sel], self.contacts[sel])
        return dict(zip(sel.tolist(), refs, strict=True))


def _time_to_next_liftoff(the_plan: Plan, side: str, t_s: np.ndarray) -> np.ndarray:
    """Time [s] from each ``t_s`` to the next planned lift-off of ``side`` (inf when none is left)."""
    liftoffs = np.sort([fs.t_liftoff_s for fs in the_plan.footsteps if fs.side == side])
    if liftoffs.size == 0:
        return np.full(t_s.shape, np.inf)
    idx = np.searchsorted(liftoffs, t_s, side="left")
    out = np.full(t_s.shape, np.inf)
    has = idx < liftoffs.size
    out[has] = liftoffs[idx[has]] - t_s[has]
    return out


def _derive_log(log: WalkLog, S: object, robot: RobotModel, model: pin.Model, data: pin.Data,
                bos: BosParams, ground_z: float, t_grid: np.ndarray) -> None:
    """Fill the log's derived fields (plan references, sole positions, ZMP, XCoM, MoS) for the ticks run."""
    n = log.n
    L = log.arrays
    L["t_s"][:n] = t_grid[:n]
    L["com_plan_w"][:n] = S.com_w[:n]
    L["zmp_plan_w"][:n] = S.zmp_ref_w[:n]
    L["left_foot_plan_w"][:n] = S.left_foot_pos_w[:n]
    L["right_foot_plan_w"][:n] = S.right_foot_pos_w[:n]
    L["contact_planned"][:n, 0] = S.left_in_contact[:n]
    L["contact_planned"][:n, 1] = S.right_in_contact[:n]
    for k in range(n):
        pin.centerOfMass(model, data, L["q"][k], L["v"][k])  # the measured CoM the MPC saw
        L["com_w"][k] = data.com[0]
        L["com_vel_w"][k] = data.vcom[0]
        pin.framesForwardKinematics(model, data, L["q"][k])
        L["left_foot_w"][k] = data.oMf[robot.left_sole_frame_id].translation
        L["right_foot_w"][k] = data.oMf[robot.right_sole_frame_id].translation
    L["zmp_w"][:n] = measured_zmp(L["wrench_left_w"][:n], L["wrench_right_w"][:n], L["left_foot_w"][:n],
                                  L["right_foot_w"][:n], ground_z)
    L["xcom_w"][:n] = L["com_w"][:n, :2] + L["com_vel_w"][:n, :2] / S.omega0_rps[:n, None]
    # MoS of the measured XCoM against the planned CoP pair's eq. 9 BoS.
    L["mos_m"][:n] = mos(L["xcom_w"][:n], S.cop_left_w[:n], S.cop_right_w[:n], bos)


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
