"""The closed-loop walk: saddle-space plan -> MPC (every 10 ms) -> whole-body QP (every tick) -> MuJoCo.

:class:`Walk` runs parts it is given (:class:`WalkParts`: robot, sim, plan, MPC, WBC, fall detector; built
by :func:`controller.walk.build.build_walk`). Each tick: read the measured state; at an MPC period, call
the hooks (which may :meth:`Walk.replace_plan`), solve the MPC and derive the whole-body references of
the period's ticks; at a WBC period, solve the whole-body QP; step the physics; log. Only measured state
(what :meth:`robots.Sim.state` reports, optionally with sensor noise) enters the controllers; the plan is
a reference, never read back as if it were the state.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pinocchio as pin

from controller.mpc import Mpc, MpcSolution, mpc_reference_from_plan
from controller.walk.config import WalkConfig
from controller.walk.frames import PlanStart, PlanToWorld
from controller.walk.log import WalkLog
from controller.walk.measure import fill_measured_fields
from controller.walk.references import PlanTrack
from controller.walk.replay import footprints
from controller.walk.result import WalkResult
from controller.wbc import Wbc, WbcCommand, WbcReference
from reference import Plan, WalkerGeometry, halfplanes_to_polygon
from reference.bos import BosParams, mos, xcom
from reference.errors import InvalidParameterError
from robots import RobotModel, RobotState, Sim, VizFrame, WalkViewer
from robots.fall import FallDetector

__all__ = ["MpcPeriodHook", "Walk", "WalkParts"]


#: Simulated-time period of the live viewer's frames [s] (25 Hz; the viewer also rate-limits in wall time).
VIEWER_PERIOD_S = 0.04

_SPLIT_KEYS = ("planner", "mpc", "wbc", "physics", "logging")


@dataclass(frozen=True)
class WalkParts:
    """What a walk is made of (see :func:`controller.walk.build.build_walk`).

    Attributes:
        config: the walk's configuration. robot: the controller's model. sim: the physics, reset to the
            start. start: the plan frame and the stance the first plan starts from. geometry: the walker
            as the planner sees it. plan: the first plan. bos: eq. 9 BoS shape. mpc, wbc: the
            controllers. fall_detector: the stop test.
    """

    config: WalkConfig
    robot: RobotModel
    sim: Sim
    start: PlanStart
    geometry: WalkerGeometry
    plan: Plan
    bos: BosParams
    mpc: Mpc
    wbc: Wbc
    fall_detector: FallDetector

    @property
    def frame(self) -> PlanToWorld:
        """Where the plan's frame sits in the world."""
        return self.start.frame


class MpcPeriodHook(Protocol):
    """Called at the start of every MPC period, before the MPC solves, with the measured state at ``tick``;
    it may call ``walk.replace_plan(...)`` (e.g. to move footsteps)."""

    def __call__(self, walk: Walk, tick: int, state: RobotState) -> None: ...


class Walk:
    """One closed-loop walk of :class:`WalkParts`; :meth:`run` it once.

    Args:
        parts: the robot, sim, plan and controllers.
        hooks: called at every MPC period (see :class:`MpcPeriodHook`).
    """

    def __init__(self, parts: WalkParts, hooks: Sequence[MpcPeriodHook] = ()) -> None:
        self.parts = parts
        self.hooks = tuple(hooks)
        cfg, sim = parts.config, parts.sim
        self.dt_s = sim.timestep_s
        self.mpc_every = round(cfg.mpc_period_s / self.dt_s)
        self.wbc_every = round(cfg.wbc_period_s / self.dt_s)  # the torques are held in between
        self.tick = 0
        self.split_s = dict.fromkeys(_SPLIT_KEYS, 0.0)
        self.log = WalkLog(capacity=0, nq=parts.robot.nq, nv=parts.robot.nv, nu=parts.robot.nu)
        self._data = parts.robot.new_data()
        self._sol: MpcSolution | None = None
        self._wbc_refs: dict[int, WbcReference] = {}
        self._ran = False
        self.track: PlanTrack
        self.replace_plan(parts.plan)

    # -- the plan ----------------------------------------------------------------------------------
    @property
    def plan(self) -> Plan:
        """The plan being followed."""
        return self.track.plan

    @property
    def n_ticks(self) -> int:
        """Ticks of the walk with the current plan (its end plus ``config.tail_s`` of standing)."""
        return self.track.tick_end

    def replace_plan(self, new_plan: Plan) -> None:
        """Follow ``new_plan`` (in the same plan frame) from the current tick on; call it between MPC periods
        (from a hook, or before :meth:`run`). The walk then ends ``config.tail_s`` after ``new_plan``."""
        if not isinstance(new_plan, Plan):
            raise InvalidParameterError("new_plan", type(new_plan).__name__, "a reference.Plan")
        if self.tick % self.mpc_every:
            raise InvalidParameterError("tick", self.tick, f"an MPC period boundary (a multiple of "
                                                           f"{self.mpc_every} ticks)")
        c0 = time.perf_counter()
        t_end = new_plan.t0_s + new_plan.duration_s + self.parts.config.tail_s
        n_end = max(int(np.ceil(t_end / self.dt_s)), self.tick + 1)
        self.track = PlanTrack(new_plan, self.parts.frame, self.tick, n_end - self.tick, self.dt_s)
        self.log.reserve(n_end)
        _write_plan_fields(self.log, self.track)
        self.split_s["planner"] += time.perf_counter() - c0

    # -- the loop ----------------------------------------------------------------------------------
    def run(self, *, progress: Callable[[str], None] | None = None,
            viewer: WalkViewer | None = None) -> WalkResult:
        """Walk to the end of the plan (or a fall) and return the log (nothing is written here)."""
        if self._ran:
            raise InvalidParameterError("walk", "already run", "a new Walk (build_walk) for each run")
        self._ran = True
        parts = self.parts
        sim, wbc, fall_detector = parts.sim, parts.wbc, parts.fall_detector
        split = self.split_s
        reporter = _StepReporter(progress, self)
        viewer_every = max(1, round(VIEWER_PERIOD_S / self.dt_s))
        if viewer is not None:
            viewer.draw_footsteps(footprints(self.plan, parts.robot))
        fell, reason, t_fall = False, "", float("nan")
        cmd: WbcCommand | None = None
        wall0 = time.perf_counter()
        while self.tick < self.n_ticks:
            k = self.tick
            state = sim.state()
            c1 = time.perf_counter()
            if k % self.mpc_every == 0:
                self._mpc_period(k, state)
            c2 = time.perf_counter()
            if k % self.wbc_every == 0:
                cmd = wbc.step(state, self._wbc_refs[k])
                self.log.arrays["wbc_solve_us"][k] = (cmd.solve_time_us + cmd.pinocchio_time_us
                                                      + cmd.assembly_time_us)
                self.log.arrays["wbc_ok"][k] = cmd.ok
            c3 = time.perf_counter()
            sim.step(cmd.tau)
            c4 = time.perf_counter()
            self._record(k, state, cmd)
            c5 = time.perf_counter()
            split["mpc"] += c2 - c1
            split["wbc"] += c3 - c2
            split["physics"] += c4 - c3
            split["logging"] += c5 - c4
            self.tick = k + 1

            status = fall_detector(state)
            if status.fell:
                fell, reason, t_fall = True, status.reason, k * self.dt_s
                if progress:
                    progress(f"t={t_fall:6.2f} s  FELL: {reason}")
                break
            reporter(k, state)
            if viewer is not None and k % viewer_every == 0:
                self._show_live(viewer, k, state)
        wall = time.perf_counter() - wall0
        c6 = time.perf_counter()
        fill_measured_fields(self.log, parts.robot, parts.frame.ground_z_w_m, parts.bos)
        split["logging"] += time.perf_counter() - c6
        return WalkResult(plan=self.plan, log=self.log.view(), fell=fell, fall_reason=reason,
                          fall_time_s=t_fall, wall_time_s=wall, time_split_s=dict(split), robot=parts.robot,
                          config=parts.config, bos=parts.bos, timestep_s=self.dt_s)

    def _mpc_period(self, k: int, state: RobotState) -> None:
        """Hooks, then the MPC solve from the measured CoM and the whole-body references of the period."""
        for hook in self.hooks:
            hook(self, k, state)
        parts, L = self.parts, self.log.arrays
        data = self._data
        pin.centerOfMass(parts.robot.model, data, state.q, state.v)
        ref = mpc_reference_from_plan(self.plan, k * self.dt_s, parts.config.mpc.problem,
                                      bos_params=parts.bos, ground_z_m=0.0)
        sol = parts.mpc.solve(data.com[0][:2].copy(), data.vcom[0][:2].copy(), ref)
        self._sol = sol
        L["mpc_solve_us"][k] = sol.solve_time_us
        L["mpc_ok"][k] = sol.ok
        L["mpc_fallback"][k] = sol.fallback
        ticks = range(k, min(k + self.mpc_every, self.n_ticks))
        block = slice(ticks.start, ticks.stop)
        L["zmp_mpc_w"][block] = sol.zmp[0]
        L["mpc_mos_m"][block] = sol.mos_m.min()
        # The whole-body references of every tick until the next solve: the CoM from one vectorised LIP
        # flow of the MPC's solution, the rest from the plan's track, validated at once.
        self._wbc_refs, L["com_ref_w"][block] = self.track.wbc_references(sol, ticks, self.wbc_every)

    def _record(self, k: int, state: RobotState, cmd: WbcCommand) -> None:
        """Measured quantities only (from ``state``); the CoM and the derived ones come after the loop."""
        L = self.log.arrays
        L["q"][k] = state.q
        L["v"][k] = state.v
        L["tau"][k] = cmd.tau
        lw, rw = state.left_wrench, state.right_wrench
        wl, wr = L["wrench_left_w"], L["wrench_right_w"]
        wl[k, :3] = lw.force_w
        wl[k, 3:] = lw.torque_w
        wr[k, :3] = rw.force_w
        wr[k, 3:] = rw.torque_w
        L["contact_measured"][k] = (lw.in_contact, rw.in_contact)
        self.log.n = k + 1

    def measured_com(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """Measured CoM [m] and its velocity [m/s], world frame, from the state's q and v (copies)."""
        pin.centerOfMass(self.parts.robot.model, self._data, state.q, state.v)
        return self._data.com[0].copy(), self._data.vcom[0].copy()

    def _show_live(self, viewer: WalkViewer, k: int, state: RobotState) -> None:
        """One live frame: robot, CoM, XCoM, the eq. 9 BoS of the current CoP pair and the sole forces."""
        com, com_vel = self.measured_com(state)
        t = k * self.dt_s
        A, b = self.plan.bos_halfplanes(t, self.parts.bos)
        polygon = halfplanes_to_polygon(A[0], b[0])
        points = np.array([state.left_wrench.cop_w, state.right_wrench.cop_w])
        forces = np.array([state.left_wrench.force_w, state.right_wrench.force_w])
        points = np.where(np.isfinite(points), points, com)  # a foot in the air: a zero force at the CoM
        viewer.show(VizFrame(t_s=t, q=state.q, com_w=com,
                             xcom_w=xcom(com, com_vel, self.log.arrays["omega0_plan_rps"][k]),
                             bos_polygon_w=polygon if len(polygon) else None,
                             contact_points_w=points, contact_forces_w=forces))


class _StepReporter:
    """A progress line at each planned touchdown: step, time, CoM x, measured MoS, last solve times."""

    def __init__(self, progress: Callable[[str], None] | None, walk: Walk) -> None:
        self.progress = progress
        self.walk = walk
        self.reported = 0

    def __call__(self, k: int, state: RobotState) -> None:
        if self.progress is None:
            return
        walk = self.walk
        steps = walk.plan.footsteps
        t = k * walk.dt_s
        if self.reported >= len(steps) or t < steps[self.reported].t_touchdown_s:
            return
        self.reported += 1
        L = walk.log.arrays
        com, com_vel = walk.measured_com(state)
        xcom_w = xcom(com, com_vel, L["omega0_plan_rps"][k])
        mos_now = float(mos(xcom_w[None, :], L["cop_left_plan_w"][k], L["cop_right_plan_w"][k],
                            walk.parts.bos)[0])
        mpc_us = walk._sol.solve_time_us if walk._sol is not None else math.nan
        self.progress(
            f"step {self.reported:3d}/{len(steps)}  t={t:6.2f} s  com_x={com[0]:+.3f} m  "
            f"MoS={mos_now * 100:+5.1f} cm  mpc={mpc_us:5.0f} us  "
            f"wbc={L['wbc_solve_us'][k - k % walk.wbc_every]:5.0f} us"
        )


def _write_plan_fields(log: WalkLog, track: PlanTrack) -> None:
    """The plan's references in the log rows of ``track``'s ticks (world frame)."""
    L, S = log.arrays, track.sample
    rows = slice(track.tick0, track.tick_end)
    L["t_s"][rows] = track.t_s
    L["com_plan_w"][rows] = track.com_w
    L["zmp_plan_w"][rows] = S.zmp_ref_w
    L["left_foot_plan_w"][rows] = track.left_sole_w
    L["right_foot_plan_w"][rows] = track.right_sole_w
    L["contact_planned"][rows, 0] = S.left_in_contact
    L["contact_planned"][rows, 1] = S.right_in_contact
    L["cop_left_plan_w"][rows] = S.cop_left_w
    L["cop_right_plan_w"][rows] = S.cop_right_w
    L["omega0_plan_rps"][rows] = S.omega0_rps
