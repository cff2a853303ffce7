"""The planned gait and its evaluation: references sampled at any time (Plan.sample), support polygons."""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from reference.bos import BosParams, bos_halfplanes_from_cops
from reference.com_trajectory import ComTrajectory
from reference.errors import GeometryError, InvalidParameterError
from reference.plan_types import ContactPhase, Footstep, FootTrack, PhaseTable, PlanSample
from reference.polynomials import CLEARANCE_JET_COEFFS, SMOOTHSTEP5_JET_COEFFS, powers, smoothstep5
from reference.request import GaitRequest, WalkerGeometry
from reference.support import hull_halfplanes, sole_corners
from reference.swing import SINGULAR_ML_DISTANCE_M

__all__ = ["ComZmpSample", "ContactPhase", "Footstep", "Plan", "PlanSample"]


def _runs(
    bounds: list[float], last: int, tr: np.ndarray, lo: float, hi: float
) -> list[tuple[int, int, int]] | None:
    """The intervals [bounds[i], bounds[i + 1]) (i <= last; later times belong to the last) of the relative
    times tr (least lo, greatest hi) as slices (i, first, end) of tr: one interval (any order), or two
    adjacent ones when tr is sorted (the usual case of a step or of MPC knots within a phase); None
    otherwise (then the rows are gathered per time)."""
    n = len(tr)
    if n == 0:
        return None
    a = min(bisect_right(bounds, lo) - 1, last)
    b = min(bisect_right(bounds, hi) - 1, last)
    if a == b:
        return [(a, 0, n)]
    if b != a + 1 or not bool((tr[1:] >= tr[:-1]).all()):
        return None
    k = int(np.searchsorted(tr, bounds[b]))
    return [(a, 0, k), (b, k, n)]


def _check_n_rows(n_rows) -> None:
    if isinstance(n_rows, bool) or not isinstance(n_rows, (int, np.integer)) or n_rows < 4:
        raise InvalidParameterError("n_rows", n_rows, "an integer >= 4")


def _run_index(runs: list[tuple[int, int, int]], n: int) -> np.ndarray:
    """Interval index (N,) of each time from :func:`_runs`."""
    p = np.empty(n, dtype=np.intp)
    for i, i0, i1 in runs:
        p[i0:i1] = i
    return p


def _seg_poly(seg: np.ndarray, swing_height_m: float) -> np.ndarray:
    """Rows (12, 7) in powers of a foot segment's tau (seg: a _Tables.seg row): clearance z and yaw jets
    (position, rate, acceleration), the eq. (7) time t_lo + S T with its rates S', S''/T, and the
    minimum-jerk progress S with its time derivatives; a stationary segment: its yaw and t_lo only."""
    rows = np.zeros((12, 7))
    rows[3, 0], rows[6, 0] = seg[6], seg[0]
    if not seg[2]:
        return rows
    dur = seg[1]
    rate = np.array([[1.0], [1.0 / dur], [1.0 / (dur * dur)]])
    jet = SMOOTHSTEP5_JET_COEFFS * rate  # S and its time derivatives
    rows[0:3] = swing_height_m * CLEARANCE_JET_COEFFS * rate
    rows[3:6] += seg[9] * jet
    rows[6] += dur * jet[0]
    rows[7] = SMOOTHSTEP5_JET_COEFFS[1]
    rows[8] = SMOOTHSTEP5_JET_COEFFS[2] / dur
    rows[9:12] = jet
    return rows


@dataclass(frozen=True, eq=False)
class _Tables:
    """Per-phase and per-segment constants gathered by Plan.sample, built once per plan.

    phase (P, 15): t_a, duration, blend (0/1), foot x (2), foot y (2), legs (2), eq. (8) pitch (2),
    w_a (2), w_b - w_a (2); zmp (P, 4): zmp_a, zmp_b - zmp_a. seg (S_l + S_r, 18): t_lo, duration, swing
    (0/1), eq7 (0/1), from x, y, yaw, delta x, y, yaw, g_lo, 1/(g_td - g_lo), stance x, y, cos, sin yaw,
    then yaw delta / duration and / duration^2.
    """

    bounds: np.ndarray
    last_phase: int
    phase: np.ndarray
    zmp: np.ndarray
    contact: np.ndarray
    cops: np.ndarray  # (P, 4) left, right
    heel_strike: bool
    track_bounds: tuple[np.ndarray, np.ndarray]
    track_last: tuple[int, int]
    track_offset: tuple[int, int]
    seg: np.ndarray
    any_eq7: bool
    phase_t: np.ndarray  # phase.T, rows gathered by phase index
    seg_t: np.ndarray  # seg.T
    bounds_list: list[float]  # bounds, for bisect
    track_bounds_list: tuple[list[float], list[float]]
    phase_rows: list[tuple[float, ...]]  # phase rows as floats, for one-phase evaluation
    phase_poly: np.ndarray  # (P, 3, 6) per phase: S, dS/dt, d2S/dt2 of its tau in powers of tau
    seg_rows: list[tuple[float, ...]]
    seg_poly: np.ndarray  # (S_l + S_r, 12, 7) per segment, see _seg_poly
    seg_rot: np.ndarray  # (S_l + S_r, 2, 2) world -> stance foot frame rotation

    @classmethod
    def build(cls, pt: PhaseTable, tracks: tuple[FootTrack, FootTrack], swing_height_m: float) -> _Tables:
        dur = np.diff(pt.bounds_s)
        phase = np.column_stack([
            pt.bounds_s[:-1], dur, pt.blend.astype(float), pt.foot_xy[:, :, 0], pt.foot_xy[:, :, 1],
            pt.legs_m, pt.hs_pitch_rad, pt.w_a, pt.w_b - pt.w_a,
        ])
        segs = []
        for tr in tracks:
            d = tr.delta_pose
            seg_dur = np.diff(tr.bounds_s)
            with np.errstate(divide="ignore", invalid="ignore"):  # zero-length segments are never looked up
                yaw_rate = np.where(seg_dur > 0.0, d[:, 2] / seg_dur, 0.0)
                yaw_acc = np.where(seg_dur > 0.0, d[:, 2] / (seg_dur * seg_dur), 0.0)
            segs.append(np.column_stack([
                tr.bounds_s[:-1], seg_dur, tr.swing.astype(float), tr.eq7.astype(float), tr.from_pose, d,
                tr.g_lo, 1.0 / (tr.g_td - tr.g_lo), tr.stance_pose[:, :2], tr.stance_cos, tr.stance_sin,
                yaw_rate, yaw_acc,
            ]))
        n_left = len(segs[0])
        seg = np.vstack(segs)
        with np.errstate(divide="ignore"):  # zero-length phases are never looked up
            rates = np.stack([np.ones_like(dur), dur, dur * dur], axis=1)[:, :, None]
            phase_poly = SMOOTHSTEP5_JET_COEFFS[None, :, :6] / rates
        return cls(
            bounds=pt.bounds_s,
            last_phase=len(pt.blend) - 1,
            phase=phase,
            zmp=np.hstack([pt.zmp_a, pt.zmp_b - pt.zmp_a]),
            contact=pt.contact,
            cops=np.hstack([pt.cop_left, pt.cop_right]),
            heel_strike=bool(np.any(pt.hs_pitch_rad != 0.0)),
            track_bounds=(tracks[0].bounds_s, tracks[1].bounds_s),
            track_last=(n_left - 1, len(segs[1]) - 1),
            track_offset=(0, n_left),
            seg=seg,
            phase_t=np.ascontiguousarray(phase.T),
            seg_t=np.ascontiguousarray(seg.T),
            any_eq7=bool(tracks[0].eq7.any() or tracks[1].eq7.any()),
            bounds_list=pt.bounds_s.tolist(),
            track_bounds_list=(tracks[0].bounds_s.tolist(), tracks[1].bounds_s.tolist()),
            phase_rows=[tuple(row) for row in phase.tolist()],
            phase_poly=phase_poly,
            seg_rows=[tuple(row) for row in seg.tolist()],
            seg_poly=np.array([_seg_poly(row, swing_height_m) for row in seg]),
            seg_rot=np.array([[[c, sn], [-sn, c]] for c, sn in seg[:, 14:16]]),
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
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def t_end_s(self) -> float:
        """End of the plan [s]."""
        return self.t0_s + self.duration_s

    @cached_property
    def _tables(self) -> _Tables:
        """Gather tables of :meth:`sample`, built on first use (plan() samples the whole plan once)."""
        return _Tables.build(self.phase_table, self.tracks, self.request.swing_height_m)

    def _times(self, t_s) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Validated times clamped to the plan (N,) [s], the same relative to t0 [s], and the least and the
        greatest relative time [s]."""
        t0, t1 = self.t0_s, self.t_end_s
        if isinstance(t_s, (float, int)):
            t = float(t_s)
            if not math.isfinite(t):
                raise InvalidParameterError("t_s", t_s, "finite time(s) [s], a scalar or a 1-D array")
            t = min(max(t, t0), t1)
            rel = t - t0
            return np.array([t]), np.array([rel]), rel, rel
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
            lo, hi = min(max(lo, t0), t1), min(max(hi, t0), t1)
        return t, t - t0, lo - t0, hi - t0

    def _phases_at(self, tr: np.ndarray) -> np.ndarray:
        """Contact phase index (N,) of relative times tr in [0, duration_s] (a phase is [start, end))."""
        tb = self._tables
        p = np.searchsorted(tb.bounds, tr, side="right") - 1
        return np.minimum(p, tb.last_phase, out=p)

    def _com_z(
        self, tr: np.ndarray, xy: np.ndarray, runs: list[tuple[int, int, int]] | None, p: np.ndarray | None,
        t_min: float,
    ) -> tuple[np.ndarray, ...]:
        """CoM height jet (3, N) and the blend weight beta (N,) with its rate, given the planar jet xy.

        In the plane: eq. (5) (ComTrajectory). Height: eq. (3) of the stance pendulum in single support;
        in double support z = (1 - beta) H_a + beta H_b, beta a quintic smoothstep over the phase, H_a, H_b
        the eq. (3) heights of the trailing and leading pendula (the mean of both at the start and end), the
        leading one extended by eq. (8). This smooths eq. (2)'s switch at the saddle line, so z is C2.
        With ``runs`` (times in one or two phases, :func:`_runs`) each phase is evaluated on its slice with
        its own constants: one pendulum in single support, the smoothstep only where a phase blends or
        extends a leg. Otherwise (phase index p) the phase rows are gathered per time and both pendula are
        evaluated everywhere (in single support both hold the stance one, weights 1, 0).
        """
        tb = self._tables
        n = len(tr)
        if runs is None:
            g = tb.phase_t[:, p]
            tau = powers((tr - g[0]) / g[1], 5)
            sj = np.matmul(tb.phase_poly[p], tau.T[:, :, None])[:, :, 0].T  # S and its time derivatives
            pitch = g[9:11] if tb.heel_strike else None
            z = self._height(xy, g[3:5], g[5:7], g[7:9], pitch, g[11:13], g[13:15], g[2], sj, None)
            beta, dbeta = sj[0] * g[2], sj[1] * g[2]
        else:
            z = np.empty((3, n))
            beta, dbeta = np.zeros(n), np.zeros(n)
            for ph, i0, i1 in runs:
                row, sl = tb.phase_rows[ph], slice(i0, i1)
                sj = None
                if row[2] or row[9] or row[10]:
                    sj = tb.phase_poly[ph] @ powers((tr[sl] - row[0]) / row[1], 5)
                legs = [k for k in (0, 1) if row[11 + k] or row[13 + k]]
                if len(legs) == 1 and not row[2] and row[11 + legs[0]] == 1.0:  # one pendulum, weight 1
                    k = legs[0]
                    self._height(xy[:, :, sl], row[3 + k], row[5 + k], row[7 + k], row[9 + k] or None,
                                 None, None, 0.0, sj, z[:, sl])
                    continue
                col = tb.phase_t[:, ph:ph + 1]
                pitch = col[9:11] if row[9] or row[10] else None
                z[:, sl] = self._height(xy[:, :, sl], col[3:5], col[5:7], col[7:9], pitch, row[11:13],
                                        row[13:15], row[2], sj, None)
                if row[2]:
                    beta[sl], dbeta[sl] = sj[0] * row[2], sj[1] * row[2]
        off, dur_off = self.com_z_offset_m, self.com_trajectory.offset_duration_s
        if off != 0.0 and t_min < dur_off:
            w, dw, ddw = smoothstep5(tr / dur_off)
            z[0] += (1.0 - w) * off
            z[1] -= dw / dur_off * off
            z[2] -= ddw / dur_off**2 * off
        return z, beta, dbeta

    def _height(self, xy, fx, fy, leg, pitch, w_a, dw, blend, sj, out: np.ndarray | None) -> np.ndarray:
        """Eq. (3) heights h, h', h'' of pendula at feet (fx, fy) with legs ``leg`` (eq. (8) extension by
        ``pitch`` (1 - S) when given; sj: S and its time derivatives), weighted (3, M): w_a . h + beta
        (w_b - w_a) . h, beta = blend S. Two pendula: fx ... as (2, M) or (2, 1) arrays, w_a, dw pairs;
        one (weight 1, no blend): floats, w_a = dw = None, written to ``out`` (3, M)."""
        x, y, vx, vy, ax, ay = xy[0, 0], xy[0, 1], xy[1, 0], xy[1, 1], xy[2, 0], xy[2, 1]
        m = len(x)
        hj = out if w_a is None else np.empty((3, 2, m))  # h, h', h'' of the pendula
        rx, ry = x - fx, y - fy
        r2 = rx * rx + ry * ry
        neg_vv = -(vx * vx) - vy * vy
        if pitch is not None:  # eq. (8): l = l0 + 2 d_h sin(theta/2), theta = theta_hs (1 - S(tau))
            d_h = float(self.geometry.d_h_m)
            theta = pitch * (1.0 - sj[0])
            dtheta = -pitch * sj[1]
            ddtheta = -pitch * sj[2]
            sin_h, cos_h = np.sin(0.5 * theta), np.cos(0.5 * theta)
            leg = leg + 2.0 * d_h * sin_h
            dleg = d_h * cos_h * dtheta
            ddleg = d_h * (cos_h * ddtheta - 0.5 * sin_h * dtheta**2)
            h2 = leg * leg - r2
            self._check_reach(h2, r2, leg)
            h = np.sqrt(h2, out=hj[0])
            dh = np.divide(leg * dleg - rx * vx - ry * vy, h, out=hj[1])
            np.divide(dleg * dleg + leg * ddleg + neg_vv - rx * ax - ry * ay - dh * dh, h, out=hj[2])
        else:  # eq. (3) with a constant leg
            h2 = leg * leg - r2
            self._check_reach(h2, r2, leg)
            h = np.sqrt(h2, out=hj[0])
            dh = np.divide(-(rx * vx) - ry * vy, h, out=hj[1])
            np.divide(neg_vv - rx * ax - ry * ay - dh * dh, h, out=hj[2])
        if w_a is None:
            return hj
        z = w_a[0] * hj[:, 0] + w_a[1] * hj[:, 1]  # w_a . h: (3, M)
        diff = dw[0] * hj[:, 0] + dw[1] * hj[:, 1]  # (w_b - w_a) . h
        if sj is None:
            return z
        beta, dbeta, ddbeta = sj[0] * blend, sj[1] * blend, sj[2] * blend
        z += beta * diff
        z[1] += dbeta * diff[0]
        z[2] += ddbeta * diff[0] + 2.0 * dbeta * diff[1]
        return z

    @staticmethod
    def _check_reach(h2: np.ndarray, r2: np.ndarray, leg: np.ndarray) -> None:
        if not h2.min() > 0.0:
            raise GeometryError(
                f"legs too short to reach the stance: CoM {np.sqrt(r2.max()):.3g} m from a CoP with a "
                f"{np.min(leg):.3g} m pendulum"
            )

    def _com_jet(
        self, tr: np.ndarray, xy: np.ndarray, runs: list[tuple[int, int, int]] | None, p: np.ndarray | None,
        t_min: float,
    ) -> tuple[np.ndarray, ...]:
        """CoM jet (3, N, 3) [position, velocity, acceleration] from the planar jet xy (3, 2, N)."""
        z, beta, dbeta = self._com_z(tr, xy, runs, p, t_min)
        jet = np.empty((3, len(tr), 3))
        jet[:, :, :2] = xy.transpose(0, 2, 1)
        jet[:, :, 2] = z
        return jet, beta, dbeta

    def sample_com(self, t_s: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CoM position, velocity, acceleration (N, 3) in TS at t_s [s] (clamped to the plan)."""
        _, tr, lo, hi = self._times(t_s)
        tb = self._tables
        runs = _runs(tb.bounds_list, tb.last_phase, tr, lo, hi)
        p = self._phases_at(tr) if runs is None else None
        jet, _, _ = self._com_jet(tr, self.com_trajectory.jet(tr), runs, p, lo)
        return jet[0], jet[1], jet[2]

    def sample_foot(self, side: str, t_s: float | np.ndarray) -> tuple[np.ndarray, ...]:
        """One foot at t_s [s]: position, velocity, acceleration (N, 3) of the sole centre in TS, and
        yaw [rad], yaw rate [rad/s], yaw acceleration [rad/s^2] (N,)."""
        if side not in ("left", "right"):
            raise InvalidParameterError("side", side, "'left' or 'right'")
        _, tr, lo, hi = self._times(t_s)
        k = 0 if side == "left" else 1
        runs = self._foot_runs(k, tr, lo, hi)
        if runs is not None:
            return self._foot_lean(tr, runs)
        swing = self._swing_timing(tr, (k,))
        com_w = self.com_trajectory.jet(self._eq7_times(swing[1])) if self._tables.any_eq7 else None
        return self._feet(swing, com_w, len(tr))[0]

    def sample(self, t_s: float | np.ndarray) -> PlanSample:
        """All references at t_s [s] (vectorised); times outside the plan are clamped (standing)."""
        t, com, beta, dbeta, p, feet = self._sample_core(t_s, feet=True)
        left, right = feet
        zmp_ref, zmp_vel = self._zmp_ref(p, beta, dbeta)
        omega0 = np.sqrt(self.geometry.gravity_mps2 / com[0, :, 2])
        tb = self._tables
        contact = tb.contact[p]
        cops = tb.cops[p]
        return PlanSample(
            t, com[0], com[1], com[2], *left, *right,
            contact[:, 0], contact[:, 1], cops[:, :2], cops[:, 2:], zmp_ref, zmp_vel, omega0,
            com[0, :, :2] + com[1, :, :2] / omega0[:, None],  # XCoM, reference.bos.xcom
            p,
        )

    def _sample_core(self, t_s, *, feet: bool) -> tuple:
        """What :meth:`sample` computes before assembling it: times (N,), CoM jet (3, N, 3), ZMP blend
        beta and its rate (N,), phase index (N,) and (feet=True) both feet's :meth:`_feet` tuples (else
        None). The CoM is evaluated the same way with or without the feet (bit-identical results)."""
        t, tr, lo, hi = self._times(t_s)
        if isinstance(t_s, np.ndarray) and np.may_share_memory(t, t_s):
            t = t.copy()  # the sample owns its times
        n = len(tr)
        tb = self._tables
        runs = _runs(tb.bounds_list, tb.last_phase, tr, lo, hi)
        foot_runs = [self._foot_runs(k, tr, lo, hi) for k in (0, 1)] if runs is not None else [None]
        sides = None
        if runs is not None and foot_runs[0] is not None and foot_runs[1] is not None:
            p = _run_index(runs, n)
            xy = self.com_trajectory.jet(tr)
            if feet:
                sides = [self._foot_lean(tr, r) for r in foot_runs]
        else:
            runs = None
            p = self._phases_at(tr)
            swing = self._swing_timing(tr, (0, 1)) if feet or tb.any_eq7 else None
            if tb.any_eq7:  # one CoM evaluation for the sample times and both feet's eq. (7) times
                xy = self.com_trajectory.jet(np.concatenate((tr, self._eq7_times(swing[1]))))
                com_w = xy[:, :, n:]
                xy = xy[:, :, :n]
            else:
                xy, com_w = self.com_trajectory.jet(tr), None
            if feet:
                sides = self._feet(swing, com_w, n)
        com, beta, dbeta = self._com_jet(tr, xy, runs, p, lo)
        return t, com, beta, dbeta, p, sides

    def _zmp_ref(self, p: np.ndarray, beta: np.ndarray, dbeta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ZMP reference (N, 2) [m] and its rate [m/s] of phases p with blend beta, beta'."""
        zmp = self._tables.zmp[p]
        return zmp[:, :2] + beta[:, None] * zmp[:, 2:], dbeta[:, None] * zmp[:, 2:]

    def _foot_runs(self, k: int, tr: np.ndarray, lo: float, hi: float) -> list[tuple[int, int, int]] | None:
        """:func:`_runs` of foot k's segments, as rows of _Tables.seg."""
        tb = self._tables
        runs = _runs(tb.track_bounds_list[k], tb.track_last[k], tr, lo, hi)
        off = tb.track_offset[k]
        return None if runs is None else [(off + j, i0, i1) for j, i0, i1 in runs]

    def _foot_lean(self, tr: np.ndarray, runs: list[tuple[int, int, int]]) -> tuple[np.ndarray, ...]:
        """One foot over one or two of its segments (:meth:`_foot_runs`), each with its own constants: a
        stationary foot is its pose, a swing :meth:`_foot_rows` of one product of the segment's polynomial
        rows (_Tables.seg_poly) with the powers of its tau."""
        tb = self._tables
        n = len(tr)
        out = np.empty((3, n, 3))  # [pos, vel, acc] x time x [x, y, z]
        yaw = np.empty((3, n))
        for j, i0, i1 in runs:
            g = tb.seg_rows[j]
            sl = slice(i0, i1)
            if g[2] == 0.0:  # stationary: from = to
                out[:, sl] = 0.0
                out[0, sl, 0] = g[4]
                out[0, sl, 1] = g[5]
                yaw[0, sl] = g[6]
                yaw[1:, sl] = 0.0
                continue
            rows = tb.seg_poly[j] @ powers((tr[sl] - g[0]) / g[1], 6)
            yaw[:, sl] = rows[3:6]
            t_w = rows[6] if g[0] + g[1] <= self.com_trajectory.end_s else None
            com_w = self.com_trajectory.jet(self._eq7_times(rows, t_w)) if g[3] else None
            self._foot_rows(g, rows, com_w, True if g[3] else None, out[:, sl])
        return out[0], out[1], out[2], yaw[0], yaw[1], yaw[2]

    def _eq7_times(self, rows: np.ndarray, t_w: np.ndarray | None = None) -> np.ndarray:
        """The eq. (7) evaluation times t_lo + q T of polynomial rows, clamped to the CoM motion [s] (t_w:
        already known not to need it)."""
        return np.minimum(rows[6], self.com_trajectory.end_s) if t_w is None else t_w

    def _swing_timing(self, tr: np.ndarray, feet: tuple[int, ...]) -> tuple[np.ndarray, ...]:
        """Segment rows g (18, F N) of each (foot, time), feet stacked along the last axis, their
        polynomial rows (12, F N) (_Tables.seg_poly) at the segment's tau, and the segment indices."""
        tb = self._tables
        parts = []
        for k in feet:
            i = np.searchsorted(tb.track_bounds[k], tr, side="right")
            np.minimum(i, tb.track_last[k] + 1, out=i)
            i += tb.track_offset[k] - 1
            parts.append(i)
        idx = parts[0] if len(parts) == 1 else np.concatenate(parts)
        trf = tr if len(feet) == 1 else np.concatenate((tr, tr))
        g = tb.seg_t[:, idx]
        v = powers((trf - g[0]) / g[1], 6)
        return g, np.matmul(tb.seg_poly[idx], v.T[:, :, None])[:, :, 0].T, idx

    def _feet(self, swing: tuple[np.ndarray, ...], com_w: np.ndarray | None, n: int) -> list[tuple]:
        """Per foot: position, velocity, acceleration (N, 3), yaw, yaw rate, yaw acceleration (N,), from
        :meth:`_swing_timing` of F feet (see :meth:`_foot_rows`)."""
        g, rows, idx = swing
        m = rows.shape[1]
        out = np.empty((3, m, 3))  # [pos, vel, acc] x (foot, time) x [x, y, z]
        if com_w is None:
            self._foot_rows(g, rows, None, None, out)
        else:
            self._foot_rows(g, rows, com_w, g[3] > 0.0, out, self._tables.seg_rot[idx])
        yaw = rows[3:6]
        return [
            (out[0, lo:lo + n], out[1, lo:lo + n], out[2, lo:lo + n], yaw[0, lo:lo + n], yaw[1, lo:lo + n],
             yaw[2, lo:lo + n])
            for lo in range(0, m, n)
        ]

    def _foot_rows(
        self, g, rows: np.ndarray, com_w: np.ndarray | None, e7, out: np.ndarray,
        rot: np.ndarray | None = None,
    ) -> None:
        """Writes the sole position, velocity, acceleration out (3, M, 3) from segment rows g (columns of
        _Tables.seg: arrays, or the floats of one segment) and their polynomial rows (12, M).

        Swing: xy = from + progress (to - from), progress the eq. (7) g(t) = d_SW X/|Y| (stance foot
        frame, see :func:`reference.swing.swing_ap_position_jet`) at the smoothstep-warped time
        t_lo + q(tau) T, normalised (g - g_lo)/(g_td - g_lo), where e7 (True: all rows; a mask; None: none;
        com_w (3, 2, M) the CoM planar jet at the warped times, overwritten; rot (M, 2, 2) the stance frame
        rotations of a mask), else q itself (minimum jerk); z the clearance profile.
        """
        prog, dprog, ddprog = rows[9], rows[10], rows[11]
        if e7 is not None:  # the CoM jet in the stance foot frame: X = R (c - stance), in place
            if e7 is True:
                com_w[0, 0] -= g[12]
                com_w[0, 1] -= g[13]
                loc = np.matmul(np.array([[g[14], g[15]], [-g[15], g[14]]]), com_w)  # (3, 2, M)
                x, y_rel, dx, dyr, ddx, ddyr = (loc[k, i] for k in range(3) for i in range(2))
            else:
                com_w[0] -= g[12:14]
                loc = np.matmul(rot, com_w.transpose(2, 1, 0))  # (M, 2, 3)
                x, y_rel, dx, dyr, ddx, ddyr = (loc[:, i, k] for k in range(3) for i in range(2))
            gx, dg, ddg = self._eq7_jet(x, y_rel, dx, dyr, ddx, ddyr, None if e7 is True else e7)
            w1, w2, inv_span = rows[7], rows[8], g[11]  # warped time rates, 1 / (g_td - g_lo)
            e7_prog = (gx - g[10]) * inv_span
            e7_dprog = dg * w1 * inv_span
            e7_ddprog = (ddg * w1 * w1 + dg * w2) * inv_span
            if e7 is True:
                prog, dprog, ddprog = e7_prog, e7_dprog, e7_ddprog
            else:
                prog = np.where(e7, e7_prog, prog)
                dprog = np.where(e7, e7_dprog, dprog)
                ddprog = np.where(e7, e7_ddprog, ddprog)
        for i in range(2):
            delta = g[7 + i]
            out[0, :, i] = g[4 + i] + prog * delta
            out[1, :, i] = dprog * delta
            out[2, :, i] = ddprog * delta
        out[:, :, 2] = rows[:3]

    def _eq7_jet(self, x, y_rel, dx, dyr, ddx, ddyr, e7: np.ndarray | None) -> tuple[np.ndarray, ...]:
        """Eq. (7) g = d_SW X / |Y| and its rates from the CoM jet in the stance frame (X, Y), at the rows
        e7 (all when None; others get Y = 1), as :func:`reference.swing.swing_ap_position_jet`."""
        if e7 is None and float(y_rel.min()) >= SINGULAR_ML_DISTANCE_M:  # CoM left of the stance: sign +1
            y, dy, ddy = y_rel, dyr, ddyr
        elif e7 is None and float(y_rel.max()) <= -SINGULAR_ML_DISTANCE_M:  # right of it: sign -1
            y, dy, ddy = -y_rel, -dyr, -ddyr
        else:
            y = np.abs(y_rel) if e7 is None else np.where(e7, np.abs(y_rel), 1.0)
            if y.min() < SINGULAR_ML_DISTANCE_M:
                raise GeometryError(
                    f"eq. (7) is singular: the CoM comes within {y.min():.2e} m of the stance CoP in ML "
                    f"(guard {SINGULAR_ML_DISTANCE_M} m); the ML amplitude must stay below half the step "
                    "width"
                )
            sign = y_rel / y
            dy, ddy = sign * dyr, sign * ddyr
        d = self.request.step_width_m
        inv_y = 1.0 / y
        gx = d * x * inv_y
        dg_y = (dx - x * dy * inv_y) * inv_y
        ddg = d * (ddx - 2.0 * dy * dg_y - x * ddy * inv_y) * inv_y
        return gx, d * dg_y, ddg

    def _phase_index(self, t_s) -> np.ndarray:
        _, tr, lo, hi = self._times(t_s)
        tb = self._tables
        runs = _runs(tb.bounds_list, tb.last_phase, tr, lo, hi)
        return self._phases_at(tr) if runs is None else _run_index(runs, len(tr))

    def _phase_polygons(self, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
        key = ("support", int(n_rows))
        if key not in self._cache:
            self._cache[key] = self._build_phase_polygons(int(n_rows))
        return self._cache[key]

    def _build_phase_polygons(self, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
        pt = self.phase_table
        geo = self.geometry
        a_all, b_all = [], []
        for p in range(len(pt.blend)):
            corners = [
                sole_corners(pt.foot_xy[p, k], pt.foot_yaw[p, k], geo.sole_length_m, geo.sole_width_m)
                for k in range(2)
                if pt.contact[p, k]
            ]
            a, b = hull_halfplanes(np.vstack(corners), n_rows)
            a_all.append(a)
            b_all.append(b)
        return np.array(a_all), np.array(b_all)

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
        t, com, beta, dbeta, p, _ = self._sample_core(t_s, feet=False)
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

    def _bos_tables(self, params: BosParams | None, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (9) BoS half-planes of every phase's CoP pair, built once per (params, row count)."""
        pt = self.phase_table
        params = params or self.bos_params
        key = ("bos", params, int(n_rows))
        if key not in self._cache:
            self._cache[key] = bos_halfplanes_from_cops(pt.cop_left, pt.cop_right, params, n_rows)
        return self._cache[key]

    def summary(self) -> str:
        """Human-readable table of the plan."""
        r = self.request
        lines = [
            f"saddlewalk plan: {r.n_steps} steps, v = {r.speed_mps} m/s, d_SL = {r.step_length_m} m, "
            f"d_SW = {r.step_width_m} m, DS share = {r.double_support_share}",
            f"cadence omega_step = {self.cadence_sps:.3f} steps/s ({60 * self.cadence_sps:.1f} steps/min), "
            f"step period {self.step_period_s:.3f} s, omega = {self.omega_rps:.3f} rad/s",
            f"A_y ({r.amplitude_law}) = {100 * self.amplitude_m:.2f} cm, duration {self.duration_s:.3f} s",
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
