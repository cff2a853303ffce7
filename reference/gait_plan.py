"""The planned gait and its evaluation: references sampled at any time (Plan.sample), support polygons."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from reference import _kernels as K
from reference.bos import BosParams, bos_halfplanes_from_cops, mos, xcom
from reference.com_offset import ComOffset
from reference.com_trajectory import ComTrajectory
from reference.errors import GeometryError, InvalidParameterError
from reference.plan_types import ContactPhase, Footstep, FootTrack, PhaseTable, PlanSample
from reference.request import GaitRequest, WalkerGeometry
from reference.support import hull_halfplanes, sole_corners
from reference.swing import SINGULAR_ML_DISTANCE_M

__all__ = ["ComZmpSample", "ContactPhase", "Footstep", "Plan", "PlanSample"]


def _check_n_rows(n_rows) -> None:
    if isinstance(n_rows, bool) or not isinstance(n_rows, (int, np.integer)) or n_rows < 4:
        raise InvalidParameterError("n_rows", n_rows, "an integer >= 4")


@dataclass(frozen=True, eq=False)
class _Tables:
    """Per-phase and per-segment constants of the compiled kernels (reference._kernels), built once per
    plan: phase (P, 15) and seg (S_l + S_r, 16) as laid out there; zmp (P, 4): zmp_a, zmp_b - zmp_a;
    contact (P, 2); cops (P, 4) left, right; cop_yaw (P, 2) their feet's yaws; track_bounds of each foot's
    segments, its rows at seg[track_offset[k]:]."""

    bounds: np.ndarray
    phase: np.ndarray
    zmp: np.ndarray
    contact: np.ndarray
    cops: np.ndarray
    cop_yaw: np.ndarray
    track_bounds: tuple[np.ndarray, np.ndarray]
    track_offset: tuple[int, int]
    seg: np.ndarray

    @classmethod
    def build(cls, pt: PhaseTable, tracks: tuple[FootTrack, FootTrack]) -> _Tables:
        phase = np.column_stack([
            pt.bounds_s[:-1], np.diff(pt.bounds_s), pt.blend.astype(float), pt.foot_xy[:, :, 0],
            pt.foot_xy[:, :, 1], pt.legs_m, pt.hs_pitch_rad, pt.w_a, pt.w_b - pt.w_a,
        ])
        segs = [
            np.column_stack([
                tr.bounds_s[:-1], np.diff(tr.bounds_s), tr.swing.astype(float), tr.eq7.astype(float),
                tr.from_pose, tr.delta_pose, tr.g_lo, 1.0 / (tr.g_td - tr.g_lo), tr.stance_pose[:, :2],
                tr.stance_cos, tr.stance_sin,
            ])
            for tr in tracks
        ]
        return cls(
            bounds=np.ascontiguousarray(pt.bounds_s, dtype=np.float64),
            phase=np.ascontiguousarray(phase, dtype=np.float64),
            zmp=np.hstack([pt.zmp_a, pt.zmp_b - pt.zmp_a]),
            contact=pt.contact,
            cops=np.hstack([pt.cop_left, pt.cop_right]),
            cop_yaw=np.asarray(pt.cop_yaw, dtype=float),
            track_bounds=tuple(np.ascontiguousarray(tr.bounds_s, dtype=np.float64) for tr in tracks),
            track_offset=(0, len(segs[0])),
            seg=np.ascontiguousarray(np.vstack(segs), dtype=np.float64),
        )


class ComZmpSample(NamedTuple):
    """:meth:`Plan.sample_com_zmp` at N times (TS frame): t_s (N,) [s]; com_w, com_vel_w, com_acc_w (N, 3)
    [m, m/s, m/s^2]; zmp_ref_w (N, 2) [m]; phase_index (N,) into Plan.phases."""

    t_s: np.ndarray
    com_w: np.ndarray
    com_vel_w: np.ndarray
    com_acc_w: np.ndarray
    zmp_ref_w: np.ndarray
    phase_index: np.ndarray


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned walk from standing to standing. Build with :func:`reference.plan`.

    Attributes:
        request, geometry: what was planned, for whom.
        footsteps: the n_steps planned footsteps in order.
        initial_stance: the given feet at t0 as (left, right) footsteps.
        phases: contact phases tiling [t0_s, t0_s + duration_s].
        t0_s, duration_s: start time and length of the plan [s].
        cadence_sps: omega_step [steps/s]; step_period_s: 1 / cadence [s].
        amplitude_m: A_y of eq. (5) [m]; omega_rps: pi * cadence [rad/s].
        bos_params: default eq. (9) BoS shape (a = e = d_h / 2, diamond).
        com_offset: the horizontal CoM offset a re-plan added to eq. (5) (:func:`reference.replan_steps`),
            None for a plan from :func:`reference.plan`.
        height_offset: the horizontal offset from eq. (5) of the CoM at which the eq. (3) heights are
            evaluated, when it is not ``com_offset``: a re-plan's feet displacement, which the CoM
            reference follows only in part (:func:`reference.replan_steps`). None: ``com_offset``.
    """

    request: GaitRequest
    geometry: WalkerGeometry
    footsteps: tuple[Footstep, ...]
    initial_stance: tuple[Footstep, Footstep]
    phases: tuple[ContactPhase, ...]
    t0_s: float
    duration_s: float
    cadence_sps: float
    step_period_s: float
    amplitude_m: float
    omega_rps: float
    bos_params: BosParams
    com_trajectory: ComTrajectory = field(repr=False)
    phase_table: PhaseTable = field(repr=False)
    tracks: tuple[FootTrack, FootTrack] = field(repr=False)  # (left, right)
    com_z_offset_m: float = field(default=0.0, repr=False)
    com_offset: ComOffset | None = field(default=None, repr=False)
    height_offset: ComOffset | None = field(default=None, repr=False)
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def t_end_s(self) -> float:
        """End of the plan [s]."""
        return self.t0_s + self.duration_s

    @property
    def memo(self) -> dict:
        """Results that depend only on their inputs (a step's eq. (7) profile, a phase's support polygon),
        shared by this plan and its re-plans (:func:`reference.replan_steps`); do not modify."""
        return self._cache.setdefault("memo", {})

    @cached_property
    def _tables(self) -> _Tables:
        """Gather tables of :meth:`sample`, built on first use (plan() samples the whole plan once)."""
        return _Tables.build(self.phase_table, self.tracks)

    def _times(self, t_s) -> tuple[np.ndarray, np.ndarray]:
        """Validated times clamped to the plan (N,) [s] and the same relative to t0 (C-contiguous) [s]."""
        t0, t1 = self.t0_s, self.t_end_s
        if isinstance(t_s, (float, int)):
            t = float(t_s)
            if not math.isfinite(t):
                raise InvalidParameterError("t_s", t_s, "finite time(s) [s], a scalar or a 1-D array")
            t = min(max(t, t0), t1)
            return np.array([t]), np.array([t - t0])
        try:
            t = np.asarray(t_s, dtype=float)
        except (TypeError, ValueError) as err:
            raise InvalidParameterError("t_s", t_s, "finite time(s) [s], a scalar or a 1-D array") from err
        if t.ndim == 0:
            t = t.reshape(1)
        if t.ndim != 1 or len(t) == 0:
            raise InvalidParameterError("t_s", t_s, "finite time(s) [s], a scalar or a non-empty 1-D array")
        lo, hi = float(t.min()), float(t.max())  # nan if any is
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise InvalidParameterError("t_s", t_s, "finite time(s) [s], a scalar or a 1-D array")
        if lo < t0 or hi > t1:
            t = np.minimum(np.maximum(t, t0), t1)
        return t, t - t0

    def _phases_at(self, tr: np.ndarray) -> np.ndarray:
        """Contact phase index (N,) of relative times tr in [0, duration_s] (a phase is [start, end))."""
        tb = self._tables
        p = np.searchsorted(tb.bounds, tr, side="right") - 1
        return np.minimum(p, len(tb.phase) - 1, out=p)

    def _com(self, tr: np.ndarray) -> tuple[np.ndarray, ...]:
        """CoM jet (3, N, 3) [position, velocity, acceleration] x time x [x, y, z], the ZMP blend beta and
        its rate (N,) and the phase index (N,) at relative times tr (N,) in [0, duration_s] [s].

        In the plane: eq. (5) (ComTrajectory), plus a re-plan's ``com_offset``. Height: eq. (3) of the
        stance pendulum in single support, of the CoM placed by ``height_offset`` when given (the eq. (5)
        CoM moved with the feet, see :func:`reference.replan_steps`);
        in double support z = (1 - beta) H_a + beta H_b, beta a quintic smoothstep over the phase, H_a, H_b
        the eq. (3) heights of the trailing and leading pendula (the mean of both at the start and end), the
        leading one extended by eq. (8). This smooths eq. (2)'s switch at the saddle line, so z is C2.
        Both by compiled kernels (:func:`reference._kernels.com_planar_jet`, :func:`~reference._kernels.
        height_jet`).

        Raises:
            GeometryError: a pendulum cannot reach the CoM (legs too short).
        """
        tb = self._tables
        n = len(tr)
        xy = self.com_trajectory.jet(tr)
        xy_height = xy
        if self.height_offset is not None and self.height_offset is not self.com_offset:
            xy_height = xy + self.height_offset.jet(tr)
        if self.com_offset is not None:
            xy += self.com_offset.jet(tr)
        jet = np.empty((3, n, 3))
        beta, dbeta = np.empty(n), np.empty(n)
        p = np.empty(n, dtype=np.intp)
        min_h2, max_r2, min_leg = K.height_jet(
            tr, xy_height, tb.bounds, tb.phase, float(self.geometry.d_h_m), float(self.com_z_offset_m),
            float(self.com_trajectory.offset_duration_s), jet, beta, dbeta, p,
        )
        if xy_height is not xy:  # the kernel wrote the height's CoM into the planar part
            jet[:, :, :2] = xy.transpose(0, 2, 1)
        if not min_h2 > 0.0:
            raise GeometryError(
                f"legs too short to reach the stance: CoM {math.sqrt(max_r2):.3g} m from a CoP with a "
                f"{min_leg:.3g} m pendulum"
            )
        return jet, beta, dbeta, p

    def _foot(self, k: int, tr: np.ndarray) -> tuple[np.ndarray, ...]:
        """Foot k (0 left, 1 right) at relative times tr (N,) [s]: sole centre position, velocity,
        acceleration (N, 3) in TS and yaw, yaw rate, yaw acceleration (N,), by the compiled eq. (7)
        kernel :func:`reference._kernels.foot_jet`: a stationary foot is its pose, a swing foot follows
        the clearance profile in z and, in xy, eq. (7)'s AP progress g = d_SW X/|Y| (stance foot frame, see
        :func:`reference.swing.swing_ap_position_jet`) at the smoothstep-warped time t_lo + S(tau) T,
        normalised (g - g_lo)/(g_td - g_lo), or the minimum-jerk S(tau) itself (the fallback law).

        Raises:
            GeometryError: eq. (7) is singular (the CoM level with the stance CoP in ML).
        """
        tb = self._tables
        n = len(tr)
        pos = np.empty((3, n, 3))
        yaw = np.empty((3, n))
        min_y = K.foot_jet(
            tr, tb.track_bounds[k], tb.track_offset[k], tb.seg, float(self.request.swing_height_m),
            float(self.request.step_width_m), SINGULAR_ML_DISTANCE_M, self.com_trajectory.kernel_params,
            pos, yaw,
        )
        if min_y < SINGULAR_ML_DISTANCE_M:
            raise GeometryError(
                f"eq. (7) is singular: the CoM comes within {min_y:.2e} m of the stance CoP in ML "
                f"(guard {SINGULAR_ML_DISTANCE_M} m); the ML amplitude must stay below half the step "
                "width"
            )
        return pos[0], pos[1], pos[2], yaw[0], yaw[1], yaw[2]

    def sample_com(self, t_s: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CoM position, velocity, acceleration (N, 3) in TS at t_s [s] (clamped to the plan)."""
        _, tr = self._times(t_s)
        jet = self._com(tr)[0]
        return jet[0], jet[1], jet[2]

    def sample_foot(self, side: str, t_s: float | np.ndarray) -> tuple[np.ndarray, ...]:
        """One foot at t_s [s]: position, velocity, acceleration (N, 3) of the sole centre in TS, and
        yaw [rad], yaw rate [rad/s], yaw acceleration [rad/s^2] (N,)."""
        if side not in ("left", "right"):
            raise InvalidParameterError("side", side, "'left' or 'right'")
        _, tr = self._times(t_s)
        return self._foot(0 if side == "left" else 1, tr)

    def sample(self, t_s: float | np.ndarray) -> PlanSample:
        """All references at t_s [s] (vectorised); times outside the plan are clamped (standing)."""
        t, com, beta, dbeta, p, tr = self._sample_core(t_s)
        left, right = self._foot(0, tr), self._foot(1, tr)
        zmp_ref, zmp_vel = self._zmp_ref(p, beta, dbeta)
        omega0 = np.sqrt(self.geometry.gravity_mps2 / com[0, :, 2])
        tb = self._tables
        contact = tb.contact[p]
        cops = tb.cops[p]
        return PlanSample(
            t, com[0], com[1], com[2], *left, *right,
            contact[:, 0], contact[:, 1], cops[:, :2], cops[:, 2:], zmp_ref, zmp_vel, omega0,
            xcom(com[0], com[1], omega0, validate=False),  # the plan's own heights (> 0)
            p, tb.cop_yaw[p],
        )

    def _sample_core(self, t_s) -> tuple:
        """What :meth:`sample` and :meth:`sample_com_zmp` share: times (N,) [s] (owned by the sample), CoM
        jet (3, N, 3), ZMP blend beta and its rate (N,), phase index (N,), relative times (N,) [s]."""
        t, tr = self._times(t_s)
        if isinstance(t_s, np.ndarray) and np.may_share_memory(t, t_s):
            t = t.copy()  # the sample owns its times
        com, beta, dbeta, p = self._com(tr)
        return t, com, beta, dbeta, p, tr

    def _zmp_ref(self, p: np.ndarray, beta: np.ndarray, dbeta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ZMP reference (N, 2) [m] and its rate [m/s] of phases p with blend beta, beta'."""
        zmp = self._tables.zmp[p]
        return zmp[:, :2] + beta[:, None] * zmp[:, 2:], dbeta[:, None] * zmp[:, 2:]

    def _phase_index(self, t_s) -> np.ndarray:
        return self._phases_at(self._times(t_s)[1])

    def _phase_polygons(self, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
        key = ("support", int(n_rows))
        if key not in self._cache:
            self._cache[key] = self._build_phase_polygons(int(n_rows))
        return self._cache[key]

    def _build_phase_polygons(self, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
        return self._support_rows(n_rows, range(len(self.phase_table.blend)))

    def _support_rows(self, n_rows: int, phases) -> tuple[np.ndarray, np.ndarray]:
        """Support polygons of the ``phases`` (indices), each built once in :attr:`memo`: A (N, n_rows, 2),
        b (N, n_rows)."""
        pt = self.phase_table
        geo = self.geometry
        memo = self.memo  # shared with re-plans: most phases do not change
        a_all, b_all = [], []
        for p in phases:
            key = ("support", n_rows, pt.foot_xy[p].tobytes(), pt.foot_yaw[p].tobytes(),
                   pt.contact[p].tobytes())
            if key not in memo:
                corners = [
                    sole_corners(pt.foot_xy[p, k], pt.foot_yaw[p, k], geo.sole_length_m, geo.sole_width_m)
                    for k in range(2)
                    if pt.contact[p, k]
                ]
                memo[key] = hull_halfplanes(np.vstack(corners), n_rows)
            a, b = memo[key]
            a_all.append(a)
            b_all.append(b)
        return np.array(a_all).reshape(-1, n_rows, 2), np.array(b_all).reshape(-1, n_rows)

    def support_halfplanes(self, t_s: float | np.ndarray, n_rows: int = 8) -> tuple[np.ndarray, np.ndarray]:
        """ZMP support polygon at t_s as ``A x <= b`` in TS: A (N, n_rows, 2), b (N, n_rows).

        The sole rectangle of the stance foot, or the convex hull of both soles in double support; rows
        have unit norm (``b - A x`` is a distance [m]) and are padded with repeated (redundant) rows.
        """
        _check_n_rows(n_rows)
        ph = self._phase_index(t_s)
        a, b = self._phase_polygons(n_rows)
        return a[ph], b[ph]

    def bos_halfplanes(
        self, t_s: float | np.ndarray, params: BosParams | None = None, n_rows: int = 8
    ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (9) BoS (reconstruction) of the CoP pair at t_s as ``A x <= b`` in TS (see
        :func:`reference.bos.bos_halfplanes_from_cops`); A (N, n_rows, 2), b (N, n_rows)."""
        ph = self._phase_index(t_s)
        a, b = self._bos_tables(params, n_rows)
        return a[ph], b[ph]

    def sample_with_halfplanes(
        self, t_s: float | np.ndarray, *, n_support_rows: int = 8, bos_params: BosParams | None = None,
        n_bos_rows: int = 8,
    ) -> tuple[PlanSample, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`sample`, :meth:`support_halfplanes` (n_support_rows) and :meth:`bos_halfplanes`
        (bos_params, n_bos_rows) at the same times t_s [s], the times validated and the phases looked up
        once (what the MPC asks for at its knots). Returns (sample, support A, b, BoS A, b)."""
        _check_n_rows(n_support_rows)
        sup_a, sup_b = self._phase_polygons(n_support_rows)
        bos_a, bos_b = self._bos_tables(bos_params, n_bos_rows)
        s = self.sample(t_s)
        ph = s.phase_index
        return s, sup_a[ph], sup_b[ph], bos_a[ph], bos_b[ph]

    def sample_com_zmp(self, t_s: float | np.ndarray) -> ComZmpSample:
        """Only the CoM jet, the ZMP reference and the phase index of :meth:`sample` at t_s [s], without the
        feet (the same numbers, bit for bit; what the MPC needs with :meth:`phase_halfplanes`)."""
        t, com, beta, dbeta, p, _ = self._sample_core(t_s)
        zmp_ref, _ = self._zmp_ref(p, beta, dbeta)
        return ComZmpSample(t, com[0], com[1], com[2], zmp_ref, p)

    def phase_halfplanes(
        self, *, n_support_rows: int = 8, bos_params: BosParams | None = None, n_bos_rows: int = 8
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The support polygon and the eq. (9) BoS of every contact phase as ``A x <= b`` in TS (the rows
        that :meth:`support_halfplanes` and :meth:`bos_halfplanes` pick by phase index): support A
        (P, n_support_rows, 2), b (P, n_support_rows), BoS A (P, n_bos_rows, 2), b (P, n_bos_rows).
        Built once per row count and params; do not modify them."""
        _check_n_rows(n_support_rows)
        sup_a, sup_b = self._phase_polygons(n_support_rows)
        bos_a, bos_b = self._bos_tables(bos_params, n_bos_rows)
        return sup_a, sup_b, bos_a, bos_b

    def phase_halfplanes_of(
        self, phases: np.ndarray, *, n_support_rows: int = 8, bos_params: BosParams | None = None,
        n_bos_rows: int = 8,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The rows of :meth:`phase_halfplanes` of the contact phases ``phases`` (indices into
        :attr:`phases`) only, the same numbers bit for bit, built without the others (a re-plan's
        consumer that needs the phases of one horizon: ``controller.mpc.from_plan``)."""
        _check_n_rows(n_support_rows)
        _check_n_rows(n_bos_rows)
        idx = np.asarray(phases, dtype=np.int64).reshape(-1)
        n_phases = len(self.phase_table.blend)
        if idx.size and not (0 <= idx.min() and idx.max() < n_phases):
            raise InvalidParameterError("phases", phases, f"indices in [0, {n_phases - 1}]")
        sup_a, sup_b = self._support_rows(int(n_support_rows), idx.tolist())
        bos_a, bos_b = self._bos_rows(bos_params, int(n_bos_rows), idx.tolist())
        return sup_a, sup_b, bos_a, bos_b

    def _bos_tables(self, params: BosParams | None, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (9) BoS half-planes of every phase's CoP pair, built once per (params, row count)."""
        key = ("bos", params or self.bos_params, int(n_rows))
        if key not in self._cache:
            self._cache[key] = self._bos_rows(params, int(n_rows), range(len(self.phase_table.cop_left)))
        return self._cache[key]

    def _bos_rows(self, params: BosParams | None, n_rows: int, phases) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (9) BoS half-planes of the ``phases`` (indices): each phase's rows are those of its CoP pair,
        kept in :attr:`memo` (shared with re-plans, whose phases before the re-plan keep their CoPs): the
        pairs not seen yet are computed in one :func:`reference.bos.bos_halfplanes_from_cops` call.
        A (N, n_rows, 2), b (N, n_rows)."""
        pt = self.phase_table
        params = params or self.bos_params
        memo = self.memo
        keys = [("bos", params, n_rows, pt.cop_left[p].tobytes(), pt.cop_right[p].tobytes(),
                 pt.cop_yaw[p].tobytes()) for p in phases]
        new = [j for j, k in enumerate(keys) if k not in memo]
        if new:
            sel = [phases[j] for j in new]
            a_new, b_new = bos_halfplanes_from_cops(pt.cop_left[sel], pt.cop_right[sel], params, n_rows,
                                                    pt.cop_yaw[sel, 0], pt.cop_yaw[sel, 1])
            for i, j in enumerate(new):
                memo[keys[j]] = a_new[i], b_new[i]
        return (np.array([memo[k][0] for k in keys]).reshape(-1, n_rows, 2),
                np.array([memo[k][1] for k in keys]).reshape(-1, n_rows))

    def liftoff_mos_m(self, step: int = 0) -> float:
        """Eq. (9) MoS [m] of the plan's XCoM at the lift-off of footstep ``step`` (0-based), against the
        BoS of the single support that begins there (stance CoP and the touchdown), positive inside."""
        fs = self.footsteps[step]
        at_lo = self.sample(fs.t_liftoff_s)
        in_ss = self.sample(0.5 * (fs.t_liftoff_s + fs.t_touchdown_s))
        return float(mos(at_lo.xcom_w, in_ss.cop_left_w, in_ss.cop_right_w, self.bos_params,
                         in_ss.cop_yaw_rad[:, 0], in_ss.cop_yaw_rad[:, 1])[0])

    def summary(self) -> str:
        """Human-readable table of the plan."""
        r = self.request
        lines = [
            f"saddlewalk plan: {r.n_steps} steps, v = {r.speed_mps} m/s, d_SL = {r.step_length_m} m, "
            f"d_SW = {r.step_width_m} m, DS share = {r.double_support_share}",
            f"cadence omega_step = {self.cadence_sps:.3f} steps/s ({60 * self.cadence_sps:.1f} steps/min), "
            f"step period {self.step_period_s:.3f} s, omega = {self.omega_rps:.3f} rad/s",
            f"A_y ({r.amplitude_law}) = {100 * self.amplitude_m:.2f} cm, duration {self.duration_s:.3f} s",
            f"start lean {100 * self.com_trajectory.lean_m:.2f} cm: the XCoM "
            f"{100 * self.liftoff_mos_m():+.2f} cm inside the eq. (9) BoS at the first lift-off "
            f"(asked: {r.start_liftoff_mos_m} m)",
            f"{'#':>3} {'side':>5} {'x [m]':>8} {'y [m]':>8} {'yaw [deg]':>9} {'liftoff [s]':>11} "
            f"{'touchdown [s]':>13} {'swing':>12}",
        ]
        for i, f in enumerate(self.footsteps, start=1):
            lines.append(
                f"{i:>3} {f.side:>5} {f.position_w[0]:8.3f} {f.position_w[1]:8.3f} "
                f"{np.degrees(f.yaw_rad):9.2f} {f.t_liftoff_s:11.3f} {f.t_touchdown_s:13.3f} "
                f"{f.swing_law:>12}"
            )
        return "\n".join(lines)
