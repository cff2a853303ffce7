"""The closed-loop walk: saddle-space plan -> MPC (every 10 ms) -> whole-body QP (every tick) -> MuJoCo.

Only measured state (what :meth:`robots.Sim.state` reports, optionally with sensor noise) enters the
controllers; the plan is a reference, never read back as if it were the state.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

import numpy as np
import pinocchio as pin

from controller.mpc import Mpc, MpcSolution, mpc_reference_from_plan
from controller.walk.adaptation import StepAdapter, splice_sample
from controller.walk.config import WalkConfig
from controller.walk.log import WalkLog
from controller.walk.measure import geometry_from_robot, measured_zmp
from controller.walk.references import WbcReferenceTable, time_to_next_liftoff
from controller.walk.replay import footprints
from controller.walk.result import WalkResult
from controller.wbc import Wbc, WbcReference
from reference import Plan, PlanSample, halfplanes_to_polygon, plan
from reference.bos import BosParams, mos
from reference.errors import InvalidParameterError
from robots import RobotModel, RobotState, Sim, VizFrame, WalkViewer, load_robot
from robots.fall import FallDetector

__all__ = ["run_walk"]


#: Simulated-time period of the live viewer's frames [s] (25 Hz; the viewer also rate-limits in wall time).
VIEWER_PERIOD_S = 0.04


def _foot_pose_xy_yaw(data: pin.Data, frame_id: int) -> tuple[float, float, float]:
    oMf = data.oMf[frame_id]
    yaw = float(np.arctan2(oMf.rotation[1, 0], oMf.rotation[0, 0]))
    return float(oMf.translation[0]), float(oMf.translation[1]), yaw


#: A source of adapted footsteps: (time [s], current plan, this period's MPC solution) -> {footstep index:
#: new (x, y) [m], plan frame (the world's x, y)}.
StepTargets = Callable[[float, Plan, MpcSolution], Mapping[int, np.ndarray]]


def run_walk(config: WalkConfig, *, progress: Callable[[str], None] | None = None,
             viewer: WalkViewer | None = None, step_targets: StepTargets | None = None) -> WalkResult:
    """Walk ``config.gait`` with ``config.robot`` in MuJoCo and return the log (nothing is written here).

    With ``config.step_adaptation``, ``step_targets`` (asked at every MPC period, after the solve) moves
    footsteps: the walk is re-planned and the
    swing in progress retargeted (:class:`controller.walk.adaptation.StepAdapter`) from that tick on.
    """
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
    left_liftoff_in = time_to_next_liftoff(the_plan, "left", t_grid)
    right_liftoff_in = time_to_next_liftoff(the_plan, "right", t_grid)
    wbc_table = WbcReferenceTable(S, com_plan_z_w, left_pos, right_pos, left_liftoff_in, right_liftoff_in)
    split["planner"] += time.perf_counter() - c0
    viewer_every = max(1, round(VIEWER_PERIOD_S / dt))
    if viewer is not None:
        viewer.draw_footsteps(footprints(the_plan, robot))
    wbc_refs: dict[int, WbcReference] = {}
    adapter = StepAdapter(the_plan, config.adaptation) if config.step_adaptation else None
    t_adapt = 0.0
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
            if adapter is not None and step_targets is not None:
                c0 = time.perf_counter()
                if adapter.update(k * dt, step_targets(k * dt, adapter.plan, sol)) is not None:
                    the_plan = adapter.plan
                    S = _follow_adaptation(k, S, adapter, wbc_table, ground_z, foot_offset, t_grid)
                t_adapt += time.perf_counter() - c0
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
    split["mpc"] += t_mpc - t_adapt
    split["planner"] += t_adapt
    split["wbc"] += t_wbc
    split["physics"] += t_physics
    split["logging"] += t_logging
    c5 = time.perf_counter()
    _derive_log(log, S, robot, model, data, bos, ground_z, t_grid)
    log.arrays["com_plan_w"][: log.n, 2] += ground_z  # plan frame -> world
    split["logging"] += time.perf_counter() - c5
    return WalkResult(plan=the_plan, log=log.view(), fell=fell, fall_reason=reason, fall_time_s=t_fall,
                      wall_time_s=wall, time_split_s=split, robot=robot, config=config, bos=bos,
                      timestep_s=dt, adaptations=tuple(adapter.history) if adapter is not None else ())


def _follow_adaptation(k: int, S: PlanSample, adapter: StepAdapter, wbc_table: WbcReferenceTable,
                       ground_z: float, foot_offset: np.ndarray, t_grid: np.ndarray) -> PlanSample:
    """The walk's references from tick k on after an adaptation: the tick-grid sample ``S`` spliced with the
    re-planned walk and the retargeted swing, and the WBC table's rows (feet, heights, contacts and lift-off
    times, so the contact ramps follow the new plan) rewritten from it; ``t_grid``: the tick times [s].
    Returns the new sample."""
    S = splice_sample(S, k, adapter)
    t_tail = t_grid[k:]
    wbc_table.replace_from(k, S, S.com_w[k:, 2] + ground_z, S.left_foot_pos_w[k:] + foot_offset,
                           S.right_foot_pos_w[k:] + foot_offset,
                           time_to_next_liftoff(adapter.plan, "left", t_tail),
                           time_to_next_liftoff(adapter.plan, "right", t_tail))
    return S


def _com_and_velocity(model: pin.Model, data: pin.Data, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
    """Measured CoM [m] and its velocity [m/s], world frame, from the state's q and v (copies)."""
    pin.centerOfMass(model, data, state.q, state.v)
    return data.com[0].copy(), data.vcom[0].copy()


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


