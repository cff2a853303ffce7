"""plan(request, geometry) -> Plan: footsteps, contact phases and the eq. (5)/(7)/(8) references.

Timeline (T = d_SL / v, T_ds = share T, T_ss = T - T_ds): an initial double support (weight shift,
default one period), then steps j = 1..n each with a single support of T_ss followed by a double support
of T_ds, the last one replaced by the final double support (default one period) that brings the CoM back
to the midpoint of the closed stance at rest. Footsteps along the path at arc length j d_SL
(j = 1..n-1) with the default single-step ramps; with ``ramp_up_steps`` N the first N steps grow as
d_SL j / N (and the last ``ramp_down_steps`` shrink alike) at the same cadence, the CoM's speed ramping
with them (:mod:`reference.com_trajectory`); the n-th footstep closes the stance beside footstep n-1.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from reference import _kernels as _K
from reference.bos import BosParams, mos
from reference.com_offset import ComOffset
from reference.com_trajectory import ComTrajectory, WalkingPath, progress_knot_speeds_mps
from reference.errors import GeometryError, InfeasibleGaitError, InvalidParameterError
from reference.gait_laws import amplitude_m, lip_omega0_rps
from reference.gait_plan import Plan
from reference.pendulum_potential import pendulum_height
from reference.plan_types import ContactPhase, Footstep, FootTrack, PhaseTable
from reference.request import GaitRequest, WalkerGeometry
from reference.swing import SINGULAR_ML_DISTANCE_M, swing_ap_position
from reference.validation import check_finite

__all__ = ["assemble_plan", "footstep_pose_on_path", "plan", "planned_duration_s", "side_of_step",
           "start_lean"]

_EQ7_GRID = 65
_EQ7_MIN_ML_DISTANCE_M = 5.0 * SINGULAR_ML_DISTANCE_M
_VALIDATION_DT_S = 0.005
_SIDE_SIGN = {"left": 1.0, "right": -1.0}

#: Path curvature [1/m] below which the path is taken as straight (radius > 1e9 m: under 5 um off a
#: straight line over 100 m).
STRAIGHT_CURVATURE_PM = 1e-9

#: Start lean (:func:`start_lean`): the window's lead before the lift-off, as a share of the lift-off to
#: knot time, tau / (1 - tau) at the bump's steepest point tau = (3 - sqrt 3) / 6; the scan's points over
#: [0, half a step]; the refinements of the first crossing, each a grid of 64 intervals over the last
#: (64^-3 of a scan interval: under 0.01 um for a 0.25 m step); the bisection's halvings of the backward
#: motion's cap and the samples of the window it checks.
_LEAN_LEAD = (3.0 - math.sqrt(3.0)) / (3.0 + math.sqrt(3.0))
_LEAN_SCAN = 48
_LEAN_REFINEMENTS = 3
_LEAN_REFINE_POINTS = 64
_LEAN_BISECTIONS = 40
_LEAN_CHECK_SAMPLES = 401

#: Highest cadence [steps/s] plan() accepts (humans sprint at about 5; the eq. (5) polynomials overflow
#: long before a request like 1e300 m/s is refused by physics).
MAX_CADENCE_SPS = 20.0

#: Height [m] below which a sole counts as on the ground for the overlap check (a swing foot above it
#: clears the other sole).
FOOT_OVERLAP_CHECK_HEIGHT_M = 0.01


def _pose(name: str, value, default) -> np.ndarray:
    if value is None:
        return np.asarray(default, dtype=float)
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (3,):
        raise InvalidParameterError(name, value, "(x [m], y [m], yaw [rad])")
    check_finite(name, arr)
    return arr


def _onehot(side: str) -> np.ndarray:
    return np.array([1.0, 0.0]) if side == "left" else np.array([0.0, 1.0])


def planned_duration_s(request: GaitRequest) -> float:
    """Duration [s] of the plan of ``request`` (as :attr:`Plan.duration_s`), without planning: the initial
    double support, n - 1 step periods, the last single support and the final double support."""
    period = request.step_period_s
    t_init = request.start_duration_s if request.start_duration_s is not None else period
    t_fin = request.stop_duration_s if request.stop_duration_s is not None else period
    return t_init + (request.n_steps - 1) * period + (1.0 - request.double_support_share) * period + t_fin


def plan(
    request: GaitRequest,
    geometry: WalkerGeometry,
    *,
    left_foot_w: np.ndarray | None = None,
    right_foot_w: np.ndarray | None = None,
    com_w: np.ndarray | None = None,
    t0_s: float = 0.0,
    require_feasible_com: bool = True,
) -> Plan:
    """Plan a walk from the given stance to standing.

    Args:
        request: the gait.
        geometry: the walker.
        left_foot_w, right_foot_w: initial feet (x [m], y [m], yaw [rad]) in TS, e.g. the robot's measured
            soles; default side by side at y = +-d_SW/2 around the origin, yaw 0.
        com_w: initial CoM (3,) in TS [m], with the soles on the plane z = 0 (subtract the ground height
            of a robot's world frame first); its offset from the nominal start (midpoint, eq. (3) height)
            is blended out over the initial double support. Default: the nominal start.
        t0_s: start time [s].
        require_feasible_com: refuse a CoM height that would have to fall faster than g (a robot that
            walks it needs feet that pull); False for kinematic studies of the model (e.g. human speeds).

    Raises:
        InvalidParameterError: bad inputs, naming the value.
        GeometryError: legs too short for the stance, crossed or coincident feet.
        InfeasibleGaitError: (an InvalidParameterError and a GeometryError) an infeasible gait, naming
            the request field with a hint: eq. (7) singular (A_y >= d_SW / 2: ``step_length_m``), a CoM
            that would have to fall faster than g (``speed_mps`` or ``step_width_m``). Soles that would
            overlap raise an InvalidParameterError naming ``step_width_m``.
    """
    if not isinstance(request, GaitRequest):
        raise InvalidParameterError("request", request, "a GaitRequest")
    if not isinstance(geometry, WalkerGeometry):
        raise InvalidParameterError("geometry", geometry, "a WalkerGeometry")
    check_finite("t0_s", t0_s)
    r, geo = request, geometry
    half_w = 0.5 * r.step_width_m
    left0 = _pose("left_foot_w", left_foot_w, (0.0, half_w, 0.0))
    right0 = _pose("right_foot_w", right_foot_w, (0.0, -half_w, 0.0))
    yaw0 = math.atan2(math.sin(left0[2]) + math.sin(right0[2]), math.cos(left0[2]) + math.cos(right0[2]))
    mid0 = 0.5 * (left0[:2] + right0[:2])
    lateral_gap = float(np.dot(left0[:2] - right0[:2], [-math.sin(yaw0), math.cos(yaw0)]))
    if lateral_gap < geo.sole_width_m:
        raise GeometryError(
            f"initial feet crossed or overlapping: left foot {lateral_gap:.3g} m left of the right foot "
            f"(need >= sole_width = {geo.sole_width_m} m)"
        )

    leg = min(geo.leg_length_left_m, geo.leg_length_right_m)
    for field, reach_m in (("step_width_m", 0.5 * r.step_width_m), ("step_length_m", 0.5 * r.step_length_m)):
        if reach_m >= leg:
            raise InfeasibleGaitError(field, getattr(r, field),
                                      f"half of it < the legs' length {leg:.3g} m (legs too short: a CoM "
                                      "midway between the feet could not reach them)")
    if r.cadence_sps > MAX_CADENCE_SPS:
        raise InfeasibleGaitError(
            "speed_mps", r.speed_mps,
            f"a cadence speed_mps / step_length_m <= {MAX_CADENCE_SPS:g} steps/s (it is {r.cadence_sps:.4g} "
            f"with step_length_m = {r.step_length_m:.4g} m): lower the speed or lengthen the step")
    period = r.step_period_s
    t_ds = r.double_support_share * period
    t_ss = period - t_ds
    t_init = r.start_duration_s if r.start_duration_s is not None else period
    t_fin = r.stop_duration_s if r.stop_duration_s is not None else period
    for name, value in (("start_duration_s", t_init), ("stop_duration_s", t_fin)):
        if value < 0.5 * t_ds:
            raise InvalidParameterError(name, value, f">= half a double support ({0.5 * t_ds:.3g} s)")

    omega0 = lip_omega0_rps(float(geo.com_height_m), geo.gravity_mps2)
    amp = amplitude_m(
        r.amplitude_law,
        step_width_m=r.step_width_m,
        speed_mps=r.speed_mps,
        step_length_m=r.step_length_m,
        omega0_rps=omega0,
    )
    if amp >= half_w - SINGULAR_ML_DISTANCE_M:
        # the literal law's amplitude falls with speed only; the LIP law's grows with the step period
        field = "speed_mps" if r.amplitude_law == "literal_unit_speed" else "step_length_m"
        raise InfeasibleGaitError(
            field, getattr(r, field),
            f"a CoM sway that stays inside the stance: A_y = {amp:.4g} m ({r.amplitude_law}, "
            f"{r.step_period_s:.3g} s per step) reaches step_width_m / 2 = {half_w} m, so the CoM would "
            "cross the stance CoP and eq. (7) is singular: shorten the step (step_length_m), raise the speed "
            "(speed_mps) or widen the stance (step_width_m)"
        )

    n = r.n_steps

    def side_of(j: int) -> str:
        return side_of_step(r, j)

    curvature = r.turn_rate_rps / r.speed_mps
    if abs(curvature) < STRAIGHT_CURVATURE_PM:
        curvature = 0.0  # the arc formulas (sin(k s)/k) lose precision for tiny k; the path is straight
    path = WalkingPath(
        origin_w=mid0,
        yaw0_rad=yaw0,
        curvature_pm=curvature,
        lateral_per_m=r.lateral_speed_mps / r.speed_mps,
    )
    poses: dict[int, np.ndarray] = {
        -1: left0 if r.first_swing_side == "left" else right0,
        0: right0 if r.first_swing_side == "left" else left0,
    }
    # footstep j is v_j T ahead of j - 1 (d_SL at full speed; shorter in the ramps), the n-th beside n - 1
    knot_speeds = progress_knot_speeds_mps(r.speed_mps, n, r.ramp_up_steps, r.ramp_down_steps)
    arcs = np.cumsum(period * knot_speeds[:n])
    for j in range(1, n + 1):
        poses[j] = footstep_pose_on_path(path, float(arcs[min(j, n - 1)]), side_of(j), half_w)

    lo = {j: t_init + (j - 1) * period for j in range(1, n + 1)}
    td = {j: lo[j] + t_ss for j in range(1, n + 1)}
    end = td[n] + t_fin

    legs = np.array([geo.leg_length_left_m, geo.leg_length_right_m])
    if com_w is None:
        com0 = np.array([mid0[0], mid0[1], np.nan])
    else:
        com0 = np.asarray(com_w, dtype=float).reshape(-1)
        if com0.shape != (3,):
            raise InvalidParameterError("com_w", com_w, "(x, y, z) [m]")
        check_finite("com_w", com0)
    # eq. (3) height at the start, mean of the two pendula (the initial double support starts from it)
    z_start = float(
        np.mean([pendulum_height(com0[:2], p[:2], legs[k])[0] for k, p in enumerate((left0, right0))])
    )
    offset_xy = com0[:2] - mid0
    offset_z = 0.0 if com_w is None else float(com0[2] - z_start)

    com_traj = ComTrajectory.build(
        path=path,
        speed_mps=r.speed_mps,
        step_period_s=period,
        first_apex_s=t_init + 0.5 * t_ss,
        n_steps=n,
        end_s=end,
        apex_m=_SIDE_SIGN[side_of(0)] * amp,
        offset_w=offset_xy,
        offset_duration_s=t_init,
        ramp_up_steps=r.ramp_up_steps,
        ramp_down_steps=r.ramp_down_steps,
    )

    def assemble(traj: ComTrajectory) -> Plan:
        return assemble_plan(r, geo, poses, lo, td, end, traj, amplitude_m=amp, com_z_offset_m=offset_z,
                             t0_s=t0_s, require_feasible_com=require_feasible_com)

    first = assemble(com_traj)
    if r.start_liftoff_mos_m is None:
        return first
    margin = float(r.start_liftoff_mos_m)
    widest = first.bos_params.a_m  # the diamond's half-width: no point is that far inside it
    if margin >= widest:
        raise InfeasibleGaitError("start_liftoff_mos_m", margin,
                                  f"a margin < the eq. (9) BoS half-width a = {widest:.3g} m")
    lean = start_lean(first, margin)
    if lean is com_traj:
        return first
    try:
        return assemble(lean)
    except InfeasibleGaitError as err:  # the lean's speed asks more of eq. (3) than the start from rest
        raise InfeasibleGaitError(
            "start_liftoff_mos_m", margin,
            f"a start lean the gait allows ({100 * lean.lean_m:.3g} cm forward: {err}); lower it, or None "
            "(--start-mos off) for the start from rest") from err


def start_lean(first: Plan, margin_m: float) -> ComTrajectory:
    """The CoM trajectory of ``first`` with the least forward lean A >= 0 that puts the plan's XCoM
    ``margin_m`` inside the eq. (9) BoS of the first single support at its lift-off (the request's
    ``start_liftoff_mos_m``); the trajectory itself when it already is (A = 0).

    Eq. (5) starts the walk from rest, so at the first lift-off the CoM has no forward speed and its XCoM,
    a few cm toward the stance foot, lies beside the narrow stance end of the diamond spanned by the stance
    CoP and the first touchdown (Talos at 0.4 m/s: MoS -1.7 cm; every later lift-off has +0.6 cm). The lean
    is A B((t - t_a) / D) added to the path progress (:mod:`reference.com_trajectory`), over a window that
    ends at the second progress knot (mid double support after the first step) and starts before the
    lift-off at t_a = t_lo - 0.268 (knot - t_lo), so that the lift-off falls where the bump's slope B' is
    largest (tau = (3 - sqrt 3) / 6): the lean gives the most forward speed at the lift-off for the least
    displacement, and is gone, with its speed and acceleration, when the CoM crosses the first saddle
    midpoint. The margin is a function of A along a line of XCoMs: the least A is found by a scan over
    [0, half a step] and three finer grids about the first crossing (the XCoM's omega0 held at the
    unleaned plan's; the lean changes the eq. (3) height at the lift-off by well under a millimetre).

    Best effort where the margin cannot be had (a wide stance with a long double support): the lean of the
    scan with the largest margin, and never more than keeps the CoM moving forward along the path (the
    progress speed v(t) + A B'(tau) / D is linear in A at each t, so the leans that keep it >= 0 are an
    interval [0, A_max], found by bisection). The lean and the margin it gives are in
    :meth:`Plan.summary`.
    """
    traj = first.com_trajectory
    knots = traj.knot_times_s
    fs = first.footsteps[0]
    t_lo = fs.t_liftoff_s - first.t0_s
    knot_s = float(knots[1])
    t_a = max(0.0, t_lo - _LEAN_LEAD * (knot_s - t_lo))
    duration = knot_s - t_a
    at_lo = first.sample(first.t0_s + t_lo)
    in_ss = first.sample(first.t0_s + 0.5 * (t_lo + fs.t_touchdown_s - first.t0_s))  # the first SS's pair
    cop_l, cop_r, omega0 = in_ss.cop_left_w, in_ss.cop_right_w, float(at_lo.omega0_rps[0])
    yaw_l, yaw_r = in_ss.cop_yaw_rad[:, 0], in_ss.cop_yaw_rad[:, 1]
    t_eval = np.array([t_lo])
    window = np.linspace(t_a, knot_s, _LEAN_CHECK_SAMPLES)

    def leaned(lean_m: float) -> ComTrajectory:
        return replace(traj, lean_m=lean_m, lean_start_s=t_a, lean_duration_s=duration)

    prm = leaned(0.0).kernel_params.copy()
    jet = np.empty((3, 2, 1))

    def traj_xcoms(leans: np.ndarray) -> np.ndarray:
        """XCoMs (N, 2) of the trajectory at the lift-off with each lean (the compiled eq. (5) kernel on a
        copy of the packed trajectory, its lean height changed)."""
        out = np.empty((len(leans), 2))
        for i, lean_m in enumerate(leans):
            prm[_K.P_LEAN_AMP] = lean_m
            _K.com_planar_jet(t_eval, prm, jet)
            out[i] = jet[0, :, 0] + jet[1, :, 0] / omega0
        return out

    shift = at_lo.xcom_w[0] - traj_xcoms(np.zeros(1))[0]  # what the plan adds (offsets): constant in A

    def margins_of(leans: np.ndarray) -> np.ndarray:
        return mos(traj_xcoms(leans) + shift, cop_l, cop_r, first.bos_params, yaw_l, yaw_r)

    def forward(lean_m: float) -> bool:
        return bool(leaned(lean_m).progress(window)[1].min() >= 0.0)

    if margins_of(np.zeros(1))[0] >= margin_m:
        return traj
    leans = np.linspace(0.0, 0.5 * first.request.step_length_m, _LEAN_SCAN + 1)
    margins = margins_of(leans)
    hit = np.flatnonzero(margins >= margin_m)
    if hit.size:
        lo_m, hi_m = float(leans[hit[0] - 1]), float(leans[hit[0]])
        for _ in range(_LEAN_REFINEMENTS):  # the first crossing, to (1 / 64)^3 of a scan interval
            grid = np.linspace(lo_m, hi_m, _LEAN_REFINE_POINTS + 1)
            j = int(np.flatnonzero(margins_of(grid) >= margin_m)[0])  # grid[0] misses, grid[-1] gives it
            lo_m, hi_m = float(grid[j - 1]), float(grid[j])
        lean = hi_m
    else:
        lean = float(leans[int(np.argmax(margins))])
    if not forward(lean):
        lo_m, hi_m = 0.0, lean
        for _ in range(_LEAN_BISECTIONS):
            mid = 0.5 * (lo_m + hi_m)
            lo_m, hi_m = (mid, hi_m) if forward(mid) else (lo_m, mid)
        lean = lo_m
    return traj if lean == 0.0 else leaned(lean)


def footstep_pose_on_path(path: WalkingPath, arc_m: float, side: str, half_width_m: float) -> np.ndarray:
    """A footstep's pose ``[x, y, yaw]`` [m, rad]: on the walking path at arc length ``arc_m``, half the step
    width to its ``side`` along the path's normal, yawed along the path (how :func:`plan` places them)."""
    pos, _, _ = path.point(np.array([arc_m]))
    _, nor = path.frames(np.array([arc_m]))
    xy = pos[0] + _SIDE_SIGN[side] * half_width_m * nor[0]
    return np.array([xy[0], xy[1], float(path.heading(arc_m))])


def side_of_step(request: GaitRequest, j: int) -> str:
    """Side of footstep j (1..n; -1 and 0 are the initial stance's first-swing and other foot)."""
    first = request.first_swing_side
    return first if j % 2 == 1 else ("right" if first == "left" else "left")


def assemble_plan(
    request: GaitRequest,
    geometry: WalkerGeometry,
    poses: dict[int, np.ndarray],
    lo: dict[int, float],
    td: dict[int, float],
    end: float,
    com_traj: ComTrajectory,
    *,
    amplitude_m: float,
    com_z_offset_m: float,
    t0_s: float,
    com_offset: ComOffset | None = None,
    height_offset: ComOffset | None = None,
    require_feasible_com: bool = True,
    memo: dict | None = None,
) -> Plan:
    """The plan of given footsteps and timeline: contact phases, foot tracks and the checks of :func:`plan`.

    Args:
        poses: footstep poses (x [m], y [m], yaw [rad]) by index j: -1, 0 the initial stance (first swing
            side, other side), 1..n the footsteps.
        lo, td: lift-off and touchdown of footstep j, relative to t0_s [s]; end: the plan's duration [s].
        com_traj: the eq. (5) CoM reference; com_offset: an added CoM offset (a re-plan's), or None;
            height_offset: the offset of the CoM the eq. (3) heights are evaluated at, if not com_offset
            (:attr:`Plan.height_offset`).
        amplitude_m, com_z_offset_m, t0_s: as :class:`Plan` holds them.
        require_feasible_com: as :func:`plan`.
        memo: results that depend only on their inputs (a step's eq. (7) profile, a phase's support
            polygon), shared by a plan and its re-plans (same request, geometry and CoM trajectory).

    Raises:
        GeometryError, InvalidParameterError: as :func:`plan` (legs too short, soles overlapping, a CoM
            that would have to fall faster than g).
    """
    r, geo = request, geometry
    legs = np.array([geo.leg_length_left_m, geo.leg_length_right_m])
    n = r.n_steps

    def side_of(j: int) -> str:
        return side_of_step(r, j)

    phases, table = _phase_table(r, geo, poses, side_of, lo, td, end, legs)
    memo = {} if memo is None else memo
    tracks = tuple(_foot_track(side, r, com_traj, poses, side_of, lo, td, end, memo)
                   for side in ("left", "right"))
    footsteps = tuple(
        Footstep(
            side=side_of(j),
            position_w=np.array([poses[j][0], poses[j][1], 0.0]),
            yaw_rad=float(poses[j][2]),
            t_liftoff_s=t0_s + lo[j],
            t_touchdown_s=t0_s + td[j],
            swing_law=_swing_law(tracks[0 if side_of(j) == "left" else 1], lo[j]),
        )
        for j in range(1, n + 1)
    )
    initial = tuple(
        Footstep(side=s, position_w=np.array([p[0], p[1], 0.0]), yaw_rad=float(p[2]),
                 t_liftoff_s=t0_s, t_touchdown_s=t0_s, swing_law="")
        for s, p in sorted(((side_of(-1), poses[-1]), (side_of(0), poses[0])), key=lambda pair: pair[0])
    )
    result = Plan(
        request=r,
        geometry=geo,
        footsteps=footsteps,
        initial_stance=initial,
        phases=tuple(ContactPhase(t0_s + a, t0_s + b, s) for a, b, s in phases),
        t0_s=float(t0_s),
        duration_s=float(end),
        cadence_sps=r.cadence_sps,
        step_period_s=r.step_period_s,
        amplitude_m=amplitude_m,
        omega_rps=math.pi * r.cadence_sps,
        bos_params=BosParams.from_d_h(float(geo.d_h_m)),
        com_trajectory=com_traj,
        phase_table=table,
        tracks=tracks,
        com_z_offset_m=com_z_offset_m,
        com_offset=com_offset,
        height_offset=height_offset,
        _cache={"memo": memo},
    )
    # Reach check over the whole plan: raises GeometryError if a contact leg cannot reach the CoM.
    try:
        check = result.sample(np.linspace(t0_s, t0_s + end, int(end / _VALIDATION_DT_S) + 2))
    except GeometryError as err:
        # the reach is lost sideways (a wide stance) or forward (long steps): name the larger one
        field = "step_width_m" if r.step_width_m >= r.step_length_m else "step_length_m"
        raise InfeasibleGaitError(field, getattr(r, field),
                                  f"a gait the legs can reach ({err}): narrow the stance or shorten the "
                                  "step") from err
    _check_feet_apart(check, r, geo)
    if require_feasible_com:
        _check_com_falls_slower_than_gravity(check, r, geo)
    return result


def _check_com_falls_slower_than_gravity(s, r: GaitRequest, geo: WalkerGeometry) -> None:
    """The CoM height of eqs. (3) and (8) never asks z_ddot <= -g (only feet pulling on the floor could).

    Over a stance leg of length L the pendulum height z = sqrt(L^2 - r^2) falls at about |c_dot|^2 / L as
    the CoM passes at speed |c_dot|: too fast a gait, or too short legs for the stance. The error names the
    request field whose motion dominates there: forward (``speed_mps``) or sideways (``step_width_m``).
    """
    z_acc = s.com_acc_w[:, 2]
    k = int(np.argmin(z_acc))
    if z_acc[k] > -geo.gravity_mps2:
        return
    yaw = 0.5 * (s.left_foot_yaw_rad[k] + s.right_foot_yaw_rad[k])
    vel = s.com_vel_w[k, :2]
    forward = abs(vel[0] * math.cos(yaw) + vel[1] * math.sin(yaw))
    sideways = abs(-vel[0] * math.sin(yaw) + vel[1] * math.cos(yaw))
    where = (f"at t = {s.t_s[k]:.3g} s the CoM height (eq. 3, legs {geo.leg_length_left_m:.3g} / "
             f"{geo.leg_length_right_m:.3g} m) needs z_ddot = {z_acc[k]:.3g} m/s^2 < -g = "
             f"{-geo.gravity_mps2:.3g} m/s^2, which only a foot pulling on the floor could give")
    if sideways > forward:
        raise InfeasibleGaitError(
            "step_width_m", r.step_width_m,
            f"a stance the CoM can sway across under gravity ({where}; the sideways CoM speed "
            f"{sideways:.3g} m/s dominates): narrow the stance or walk with longer legs")
    heel = " or lower heel_strike_pitch_rad (eq. 8)" if r.heel_strike_pitch_rad else ""
    raise InfeasibleGaitError(
        "speed_mps", r.speed_mps,
        f"a gait whose CoM falls slower than g ({where}; at {r.cadence_sps:.3g} steps/s, CoM speed "
        f"{forward:.3g} m/s): lower the speed or shorten the step{heel}")


def _check_feet_apart(s, r: GaitRequest, geo: WalkerGeometry) -> None:
    """The sole rectangles never overlap in plan view while both are near the ground, and the left foot stays
    left of the right one.

    Separating-axis test of the two oriented rectangles (sole_length x sole_width) at every sampled time with
    both soles below :data:`FOOT_OVERLAP_CHECK_HEIGHT_M` (a swing foot higher than that passes over).
    """
    low = (s.left_foot_pos_w[:, 2] < FOOT_OVERLAP_CHECK_HEIGHT_M) & (s.right_foot_pos_w[:, 2]
                                                                     < FOOT_OVERLAP_CHECK_HEIGHT_M)
    d = s.left_foot_pos_w[:, :2] - s.right_foot_pos_w[:, :2]
    axes = [np.c_[np.cos(y), np.sin(y)] for y in (s.left_foot_yaw_rad, s.right_foot_yaw_rad)]
    axes += [np.c_[-a[:, 1], a[:, 0]] for a in axes]  # each sole's x and y axis
    hl, hw = 0.5 * geo.sole_length_m, 0.5 * geo.sole_width_m
    separated = np.zeros(len(d), dtype=bool)
    for u in axes:
        radius = sum(hl * np.abs(np.einsum("ij,ij->i", ax, u)) + hw * np.abs(np.einsum("ij,ij->i", ay, u))
                     for ax, ay in ((axes[0], axes[2]), (axes[1], axes[3])))
        separated |= np.abs(np.einsum("ij,ij->i", d, u)) >= radius
    yaw = np.arctan2(np.sin(s.left_foot_yaw_rad) + np.sin(s.right_foot_yaw_rad),
                     np.cos(s.left_foot_yaw_rad) + np.cos(s.right_foot_yaw_rad))
    gap = np.einsum("ij,ij->i", d, np.c_[-np.sin(yaw), np.cos(yaw)])
    bad = (~separated & low) | (gap <= 0.0)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise InvalidParameterError(
            "step_width_m", r.step_width_m,
            f"feet whose soles never overlap or cross (at t = {s.t_s[k]:.3g} s the soles, "
            f"{geo.sole_length_m} x {geo.sole_width_m} m, are {gap[k]:.3g} m apart sideways with lateral "
            f"speed {r.lateral_speed_mps} m/s)",
        )


def _phase_table(r, geo, poses, side_of, lo, td, end, legs):
    n = r.n_steps
    rows = []  # (t_a, t_b, support, blend, feet {side: pose}, w_a, w_b, zmp_a, zmp_b, cops, hs_side)
    start_feet = {side_of(-1): poses[-1], side_of(0): poses[0]}
    mid = 0.5 * (poses[-1][:2] + poses[0][:2])
    st0 = poses[0][:2]
    rows.append((0.0, lo[1], "double", True, start_feet, np.array([0.5, 0.5]), _onehot(side_of(0)),
                 mid, st0, start_feet, None))
    for j in range(1, n + 1):
        stance_side = side_of(j - 1)
        stance = poses[j - 1]
        feet = {"left": stance, "right": stance}
        cops = {stance_side: stance, side_of(j): poses[j]}
        w = _onehot(stance_side)
        rows.append((lo[j], td[j], stance_side, False, feet, w, w, stance[:2], stance[:2], cops, None))
        both = {stance_side: stance, side_of(j): poses[j]}
        if j < n:
            rows.append((td[j], lo[j + 1], "double", True, both, w, _onehot(side_of(j)), stance[:2],
                         poses[j][:2], both, side_of(j)))
        else:
            final_mid = 0.5 * (stance[:2] + poses[j][:2])
            rows.append((td[j], end, "double", True, both, w, np.array([0.5, 0.5]), stance[:2], final_mid,
                         both, side_of(j)))
    sides = ("left", "right")
    table = PhaseTable(
        bounds_s=np.array([row[0] for row in rows] + [end]),
        blend=np.array([row[3] for row in rows]),
        foot_xy=np.array([[row[4][s][:2] for s in sides] for row in rows]),
        foot_yaw=np.array([[row[4][s][2] for s in sides] for row in rows]),
        legs_m=np.tile(legs, (len(rows), 1)),
        hs_pitch_rad=np.array([[r.heel_strike_pitch_rad if row[10] == s else 0.0 for s in sides]
                               for row in rows]),
        w_a=np.array([row[5] for row in rows]),
        w_b=np.array([row[6] for row in rows]),
        zmp_a=np.array([row[7] for row in rows]),
        zmp_b=np.array([row[8] for row in rows]),
        cop_left=np.array([row[9]["left"][:2] for row in rows]),
        cop_right=np.array([row[9]["right"][:2] for row in rows]),
        cop_yaw=np.array([[row[9][s][2] for s in sides] for row in rows]),
        contact=np.array([[row[2] in ("double", s) for s in sides] for row in rows]),
    )
    # In single support the swing side's pendulum is unused (weight 0); give it the stance leg's length
    # so that its (ignored) height stays real.
    for p, row in enumerate(rows):
        if row[2] != "double":
            table.legs_m[p, :] = legs[0 if row[2] == "left" else 1]
    phases = [(row[0], row[1], row[2]) for row in rows]
    return phases, table


def _foot_track(side, r, com_traj, poses, side_of, lo, td, end, memo: dict) -> FootTrack:
    n = r.n_steps
    steps = [j for j in range(1, n + 1) if side_of(j) == side]
    current = -1 if side_of(-1) == side else 0
    bounds, frm, to, swing, eq7, stance, g_lo, g_td = [0.0], [], [], [], [], [], [], []
    for j in steps:
        bounds += [lo[j], td[j]]
        frm += [poses[current], poses[current]]
        to += [poses[current], poses[j]]
        swing += [False, True]
        key = ("eq7", *poses[j - 1], *poses[current], *poses[j], lo[j], td[j])
        if key not in memo:
            memo[key] = _eq7_profile(r, com_traj, poses[j - 1], poses[current], poses[j], lo[j], td[j])
        ok, g0, g1 = memo[key]
        eq7 += [False, ok]
        stance += [poses[j - 1], poses[j - 1]]
        g_lo += [0.0, g0]
        g_td += [1.0, g1]
        current = j
    bounds.append(end)
    frm.append(poses[current])
    to.append(poses[current])
    swing.append(False)
    eq7.append(False)
    stance.append(poses[current])
    g_lo.append(0.0)
    g_td.append(1.0)
    # Zero-length first segment (a foot that swings at t = 0) is harmless: searchsorted skips it.
    return FootTrack(
        bounds_s=np.array(bounds),
        from_pose=np.array(frm),
        to_pose=np.array(to),
        swing=np.array(swing),
        eq7=np.array(eq7),
        stance_pose=np.array(stance),
        g_lo=np.array(g_lo),
        g_td=np.array(g_td),
    )


def _eq7_profile(r, com_traj, stance, start, target, t_lo, t_td) -> tuple[bool, float, float]:
    """Eq. (7) over one swing in the stance foot's frame; use it if its progress is monotone.

    Returns (use_eq7, g at lift-off, g at touchdown). Eq. (7) alone gives the swing foot a non-zero speed
    at lift-off and touchdown and, with a double-support share, does not start at the lift-off position;
    the plan therefore uses its normalised progress (g - g_lo)/(g_td - g_lo), time-warped by a quintic
    smoothstep (zero speed and acceleration at both ends), along the segment from lift-off to touchdown.
    """
    if r.swing_law == "minimum_jerk":
        return False, 0.0, 1.0
    t = np.linspace(t_lo, t_td, _EQ7_GRID)
    com, _, _ = com_traj.evaluate(t)
    c, s = math.cos(stance[2]), math.sin(stance[2])
    rel = com - stance[:2]
    local = np.column_stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]])
    if np.min(np.abs(local[:, 1])) < _EQ7_MIN_ML_DISTANCE_M:
        return False, 0.0, 1.0  # near eq. (7)'s singularity (e.g. a measured CoM over the stance foot)
    g = swing_ap_position(local, np.zeros(2), r.step_width_m)
    span = g[-1] - g[0]
    along = abs(float(np.dot(target[:2] - start[:2], [c, s])))
    if span <= 0.25 * along or span <= 1e-9:
        return False, 0.0, 1.0
    if np.any(np.diff(g) < 0.0):  # the foot would move backwards (A_y close to d_SW/2): report a fallback
        return False, 0.0, 1.0
    return True, float(g[0]), float(g[-1])


def _swing_law(track: FootTrack, t_lo: float) -> str:
    k = int(np.searchsorted(track.bounds_s, t_lo, side="right") - 1)
    return "eq7" if track.eq7[k] else "minimum_jerk"
