"""The closed-loop walk: saddle-space plan -> MPC (every 10 ms) -> whole-body QP (every tick) -> MuJoCo.

:class:`Walk` runs parts it is given (:class:`WalkParts`: robot, sim, plan, MPC, WBC, fall detector; built
by :func:`controller.walk.build.build_walk`). Each tick: read the measured state; at an MPC period, call
the hooks (which may :meth:`Walk.replace_plan`), solve the MPC and derive the whole-body references of
the period's ticks; at a WBC period, solve the whole-body QP; step the physics; log. Only measured state
(what :meth:`robots.Sim.state` reports, optionally with sensor noise) enters the controllers; the plan is
a reference, never read back as if it were the state.
"""

from __future__ import annotations

import contextlib
import logging
import math
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np
import pinocchio as pin

from controller.mpc import Mpc, MpcReference, MpcSolution, mpc_reference_from_plan
from controller.walk.config import WalkConfig
from controller.walk.degradation import DegradationMonitor
from controller.walk.frames import PlanStart, PlanToWorld
from controller.walk.log import WalkLog
from controller.walk.measure import fill_measured_fields
from controller.walk.references import PlanTrack
from controller.walk.replay import footprints
from controller.walk.result import WalkResult
from controller.wbc import Wbc, WbcCommand, WbcReference
from reference import Plan, RetargetedSwing, WalkerGeometry, halfplanes_to_polygon
from reference.bos import BosParams, mos, xcom
from reference.errors import InvalidParameterError
from robots import RobotModel, RobotState, Sim, VizFrame
from robots.fall import FallDetector
from robots.sim import PhysicsDivergenceError

if TYPE_CHECKING:  # meshcat is imported only where a viewer is drawn (robots.__getattr__)
    from robots import WalkViewer

__all__ = ["MpcPeriodHook", "MpcReferenceHook", "Walk", "WalkParts"]


#: Simulated-time period of the live viewer's frames [s] (25 Hz; the viewer also rate-limits in wall time).
VIEWER_PERIOD_S = 0.04

_SPLIT_KEYS = ("planner", "mpc", "wbc", "physics", "logging")

_LOG = logging.getLogger("controller.walk")


class _Stop(NamedTuple):
    status: str
    reason: str
    time_s: float


class _DropRecords(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return False


@contextlib.contextmanager
def _quiet_mpc_fallback_warnings() -> Iterator[None]:
    """The MPC warns at every failed solve; in a walk the DegradationMonitor reports them, rate-limited."""
    logger, flt = logging.getLogger("controller.mpc.mpc"), _DropRecords()
    logger.addFilter(flt)
    try:
        yield
    finally:
        logger.removeFilter(flt)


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


class MpcReferenceHook(Protocol):
    """Called with the MPC's reference of the period at ``tick`` (built from the plan) before the solve;
    returns the reference to solve (e.g. with the footstep cost targets set)."""

    def __call__(self, walk: Walk, tick: int, ref: MpcReference) -> MpcReference: ...


class Walk:
    """One closed-loop walk of :class:`WalkParts`; :meth:`run` it once.

    Args:
        parts: the robot, sim, plan and controllers.
        hooks: called at every MPC period (see :class:`MpcPeriodHook`).
        reference_hooks: applied in order to every MPC reference (see :class:`MpcReferenceHook`).
    """

    def __init__(self, parts: WalkParts, hooks: Sequence[MpcPeriodHook] = (),
                 reference_hooks: Sequence[MpcReferenceHook] = ()) -> None:
        self.parts = parts
        self.hooks = tuple(hooks)
        self.reference_hooks = tuple(reference_hooks)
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
        self._stage = "start"
        self._degradation = DegradationMonitor(_LOG.warning, parts.config.max_held_wbc_ticks)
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

    @property
    def solution(self) -> MpcSolution | None:
        """The last MPC solution (None before the first solve)."""
        return self._sol

    def replace_plan(self, new_plan: Plan, swings: Sequence[tuple[str, RetargetedSwing]] = ()) -> None:
        """Follow ``new_plan`` (in the same plan frame) from the current tick on; call it between MPC periods
        (from a hook, or before :meth:`run`). The walk then ends ``config.tail_s`` after ``new_plan``.
        ``swings``: (side, retargeted swing) the feet follow instead of the plan over their windows
        (step adaptation, :mod:`controller.walk.adaptation`)."""
        if not isinstance(new_plan, Plan):
            raise InvalidParameterError("new_plan", type(new_plan).__name__, "a reference.Plan")
        if self.tick % self.mpc_every:
            raise InvalidParameterError("tick", self.tick, f"an MPC period boundary (a multiple of "
                                                           f"{self.mpc_every} ticks)")
        c0 = time.perf_counter()
        t_end = new_plan.t0_s + new_plan.duration_s + self.parts.config.tail_s
        n_end = max(int(np.ceil(t_end / self.dt_s)), self.tick + 1)
        self.log.reserve(n_end)  # before the track, which writes its plan fields into the log's rows
        self.track = PlanTrack(new_plan, self.parts.frame, self.tick, n_end - self.tick, self.dt_s, swings,
                               log=self.log)
        self.split_s["planner"] += time.perf_counter() - c0

    # -- the loop ----------------------------------------------------------------------------------
    def run(self, *, progress: Callable[[str], None] | None = None,
            viewer: WalkViewer | None = None, notify: Callable[[str], None] | None = None) -> WalkResult:
        """Walk to the end of the plan and return the log (nothing is written here).

        The walk stops early, keeping the log of every completed tick, when the robot falls (judged on
        the true state), on SIGINT / ``KeyboardInterrupt`` (``interrupted``), when the physics diverges or
        its state turns non-finite (``diverged``), when a component raises or the whole-body QP holds its
        command for ``config.max_held_wbc_ticks`` solves in a row (``controller_error``).

        Args:
            progress: receives a line per step (and the fall).
            viewer: a live viewer, updated every :data:`VIEWER_PERIOD_S` of simulated time.
            notify: receives degradation notices (held WBC commands, MPC fallbacks), rate-limited in
                simulated time; default: the ``controller.walk`` logger's warnings.
        """
        if self._ran:
            raise InvalidParameterError("walk", "already run", "a new Walk (build_walk) for each run")
        self._ran = True
        parts = self.parts
        split = self.split_s
        self._degradation = DegradationMonitor(notify if notify is not None else _LOG.warning,
                                               parts.config.max_held_wbc_ticks)
        reporter = _StepReporter(progress, self)
        self._viewer_every = max(1, round(VIEWER_PERIOD_S / self.dt_s))
        if viewer is not None:
            viewer.draw_footsteps(footprints(self.plan, parts.robot))
        stop = _Stop("completed", "", math.nan)
        trace = ""
        wall0 = time.perf_counter()
        with _quiet_mpc_fallback_warnings():
            try:
                stop = self._loop(reporter, viewer)
            except KeyboardInterrupt as err:
                stop = _Stop("interrupted", str(err) or "SIGINT (Ctrl-C)", self.tick * self.dt_s)
            except PhysicsDivergenceError as err:
                stop, trace = _Stop("diverged", str(err), self.tick * self.dt_s), traceback.format_exc()
            except Exception as err:  # any component: report it with the log so far, never lose the walk
                stop = _Stop("controller_error", f"{self._stage}: {type(err).__name__}: {err}",
                             self.tick * self.dt_s)
                trace = traceback.format_exc()
        wall = time.perf_counter() - wall0
        if stop.status == "fell" and progress:
            progress(f"t={stop.time_s:6.2f} s  FELL: {stop.reason}")
        self._degradation.flush(self.tick * self.dt_s)
        c6 = time.perf_counter()
        fill_measured_fields(self.log, parts.robot, parts.frame.ground_z_w_m, parts.bos)
        split["logging"] += time.perf_counter() - c6
        return WalkResult(plan=self.plan, log=self.log.view(), status=stop.status, reason=stop.reason,
                          stop_time_s=stop.time_s, wall_time_s=wall, time_split_s=dict(split),
                          robot=parts.robot, config=parts.config, bos=parts.bos, timestep_s=self.dt_s,
                          error_traceback=trace)

    def _loop(self, reporter: _StepReporter, viewer: WalkViewer | None) -> _Stop:
        """The ticks; returns how the walk stopped (exceptions are the caller's)."""
        parts = self.parts
        sim, wbc, fall_detector = parts.sim, parts.wbc, parts.fall_detector
        degradation = self._degradation
        noisy = parts.config.sim.q_noise_std > 0.0 or parts.config.sim.v_noise_std > 0.0
        cmd: WbcCommand | None = None
        t_mpc = t_wbc = t_physics = t_logging = 0.0  # added to the split however the loop ends
        mpc_every, wbc_every = self.mpc_every, self.wbc_every
        n_ticks = self.n_ticks  # changes only with the plan, i.e. in an MPC period's hooks
        try:
            while self.tick < n_ticks:
                k = self.tick
                self._stage = "state"
                state = sim.state()
                # NaN, inf, or huge enough to overflow (np.add.reduce: ndarray.sum without its Python wrapper)
                if not math.isfinite(np.add.reduce(state.q) + np.add.reduce(state.v)):
                    return _Stop("diverged", f"non-finite measured state at t = {k * self.dt_s:.3f} s",
                                 k * self.dt_s)
                c1 = time.perf_counter()
                if k % mpc_every == 0:
                    c1 += self._mpc_period(k, state)  # the hooks' time is the planner's, not the MPC's
                    n_ticks = self.n_ticks
                c2 = time.perf_counter()
                if k % wbc_every == 0:
                    self._stage = "whole-body QP"
                    cmd = wbc.step(state, self._wbc_refs[k])
                    L = self.log.arrays
                    L["wbc_solve_us"][k] = cmd.solve_time_us + cmd.pinocchio_time_us + cmd.assembly_time_us
                    L["wbc_ok"][k] = cmd.ok
                    if degradation.wbc_tick(cmd.ok, k * self.dt_s):
                        return _Stop("controller_error", degradation.held_reason(), k * self.dt_s)
                c3 = time.perf_counter()
                self._stage = "physics"
                sim.step(cmd.tau)
                c4 = time.perf_counter()
                self._stage = "log"
                self._record(k, state, cmd)
                c5 = time.perf_counter()
                t_mpc += c2 - c1
                t_wbc += c3 - c2
                t_physics += c4 - c3
                t_logging += c5 - c4
                self.tick = k + 1

                # the fall is judged on the truth, not on the noisy sensors
                status = fall_detector(sim.true_state() if noisy else state)
                if status.fell:
                    return _Stop("fell", status.reason, k * self.dt_s)
                self._stage = "progress"
                reporter(k, state)
                if viewer is not None and k % self._viewer_every == 0:
                    self._stage = "viewer"
                    self._show_live(viewer, k, state)
            return _Stop("completed", "", math.nan)
        finally:
            split = self.split_s
            split["mpc"] += t_mpc
            split["wbc"] += t_wbc
            split["physics"] += t_physics
            split["logging"] += t_logging

    def _mpc_period(self, k: int, state: RobotState) -> float:
        """Hooks, then the MPC solve from the measured CoM and the whole-body references of the period.
        Returns the hooks' wall time [s], added to the ``"planner"`` split (what they do is re-planning:
        step adaptation; a :meth:`replace_plan` among them is not counted twice)."""
        self._stage = "hook"
        h0, planner_s = time.perf_counter(), self.split_s["planner"]
        for hook in self.hooks:
            hook(self, k, state)
        hooks_s = time.perf_counter() - h0
        self.split_s["planner"] = planner_s + hooks_s
        self._stage = "MPC"
        parts, L = self.parts, self.log.arrays
        data = self._data
        pin.centerOfMass(parts.robot.model, data, state.q, state.v)
        ref = mpc_reference_from_plan(self.plan, k * self.dt_s, parts.config.mpc.problem,
                                      bos_params=parts.bos, ground_z_m=0.0)
        for reference_hook in self.reference_hooks:
            ref = reference_hook(self, k, ref)
        sol = parts.mpc.solve(data.com[0][:2].copy(), data.vcom[0][:2].copy(), ref)
        self._sol = sol
        self._degradation.mpc_solve(sol.fallback, k * self.dt_s)
        L["mpc_solve_us"][k] = sol.solve_time_us
        L["mpc_ok"][k] = sol.ok
        L["mpc_fallback"][k] = sol.fallback
        ticks = range(k, min(k + self.mpc_every, self.n_ticks))
        block = slice(ticks.start, ticks.stop)
        L["zmp_mpc_w"][block] = sol.zmp[0]
        L["mpc_mos_m"][block] = sol.mos_m.min()
        # The whole-body references of every tick until the next solve: the CoM from one vectorised LIP
        # flow of the MPC's solution, the rest from the plan's track, validated at once.
        self._stage = "whole-body references"
        self._wbc_refs, L["com_ref_w"][block] = self.track.wbc_references(sol, ticks, self.wbc_every)
        return hooks_s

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
                            walk.parts.bos, *L["cop_yaw_plan_rad"][k])[0])
        mpc_us = walk._sol.solve_time_us if walk._sol is not None else math.nan
        self.progress(
            f"step {self.reported:3d}/{len(steps)}  t={t:6.2f} s  com_x={com[0]:+.3f} m  "
            f"MoS={mos_now * 100:+5.1f} cm  mpc={mpc_us:5.0f} us  "
            f"wbc={L['wbc_solve_us'][k - k % walk.wbc_every]:5.0f} us"
        )

