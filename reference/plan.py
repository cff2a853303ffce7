"""The planned gait and its evaluation: references sampled at any time (Plan.sample), support polygons."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from reference.bos import BosParams, bos_halfplanes_from_cops, xcom
from reference.com_trajectory import ComTrajectory
from reference.errors import GeometryError, InvalidParameterError
from reference.plan_types import ContactPhase, Footstep, FootTrack, PhaseTable, PlanSample
from reference.polynomials import smoothstep5
from reference.request import GaitRequest, WalkerGeometry
from reference.support import hull_halfplanes, sole_corners
from reference.swing import clearance_profile, swing_ap_position_jet

__all__ = ["ContactPhase", "Footstep", "Plan", "PlanSample"]


def _leg_jet(legs, pitch, beta_tau, duration, d_h):
    """Eq. (8) pendulum length l(t) = l0 + 2 d_h sin(theta/2), theta = theta_hs (1 - S(tau)), derivatives."""
    if pitch == 0.0:
        return legs, 0.0, 0.0
    s, ds, dds = beta_tau
    theta = pitch * (1.0 - s)
    dtheta = -pitch * ds / duration
    ddtheta = -pitch * dds / duration**2
    l = legs + 2.0 * d_h * np.sin(0.5 * theta)
    dl = d_h * np.cos(0.5 * theta) * dtheta
    ddl = d_h * (np.cos(0.5 * theta) * ddtheta - 0.5 * np.sin(0.5 * theta) * dtheta**2)
    return l, dl, ddl


def _height_jet(com, vel, acc, foot_xy, leg, dleg, ddleg):
    """Eq. (3) height h = sqrt(l^2 - |c - p|^2) with dh/dt, d2h/dt2 for a fixed CoP and varying l."""
    rx, ry = com[:, 0] - foot_xy[..., 0], com[:, 1] - foot_xy[..., 1]
    vx, vy = vel[:, 0], vel[:, 1]
    r2 = rx * rx + ry * ry
    h2 = leg * leg - r2
    if not h2.min() > 0.0:
        raise GeometryError(
            f"legs too short to reach the stance: CoM {np.sqrt(r2.max()):.3g} m from a CoP with a "
            f"{np.min(leg):.3g} m pendulum"
        )
    h = np.sqrt(h2)
    dh = (leg * dleg - rx * vx - ry * vy) / h
    ddh = (dleg * dleg + leg * ddleg - vx * vx - vy * vy - rx * acc[:, 0] - ry * acc[:, 1] - dh * dh) / h
    return h, dh, ddh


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

    def _relative(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Clamped absolute and relative times, and the sorting order if they are not ascending."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise InvalidParameterError("t_s", t_s, "finite time(s) [s], a scalar or a 1-D array")
        t = np.minimum(np.maximum(t, self.t0_s), self.t_end_s)
        order = None
        if len(t) > 1 and np.any(t[1:] < t[:-1]):
            order = np.argsort(t, kind="stable")
        tr = t - self.t0_s
        return t, (tr if order is None else tr[order]), order

    @staticmethod
    def _unsort(order: np.ndarray | None, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
        if order is None:
            return arrays
        out = []
        for arr in arrays:
            back = np.empty_like(arr)
            back[order] = arr
            out.append(back)
        return tuple(out)

    @staticmethod
    def _runs(bounds: np.ndarray, tr: np.ndarray) -> list[tuple[int, int, int]]:
        """(interval index, lo, hi) of the runs of ascending times tr in [bounds[i], bounds[i+1])."""
        cuts = np.searchsorted(tr, bounds[1:-1], side="left").tolist()
        edges = [0, *cuts, len(tr)]
        return [(i, edges[i], edges[i + 1]) for i in range(len(edges) - 1) if edges[i + 1] > edges[i]]

    def _com(self, tr: np.ndarray, runs) -> tuple[np.ndarray, ...]:
        """CoM jet (N, 3) and the blend weight beta (N,) with its rate.

        In the plane: eq. (5) (ComTrajectory). Height: eq. (3) of the stance pendulum in single support;
        in double support z = (1 - beta) H_a + beta H_b, beta a quintic smoothstep over the phase, H_a, H_b
        the eq. (3) heights of the trailing and leading pendula (the mean of both at the start and end), the
        leading one extended by eq. (8). This smooths eq. (2)'s switch at the saddle line, so z is C2.
        """
        ct = self.com_trajectory
        pt = self.phase_table
        com_xy, vel_xy, acc_xy = ct.evaluate(tr)
        n = len(tr)
        com, com_vel, com_acc = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        com[:, :2], com_vel[:, :2], com_acc[:, :2] = com_xy, vel_xy, acc_xy
        beta, dbeta = np.zeros(n), np.zeros(n)
        d_h = float(self.geometry.d_h_m)
        for p, lo, hi in runs:
            c, v, a = com_xy[lo:hi], vel_xy[lo:hi], acc_xy[lo:hi]
            if not pt.blend[p]:
                k = 0 if pt.w_a[p, 0] > 0.5 else 1
                leg = float(pt.legs_m[p, k])
                z = _height_jet(c, v, a, pt.foot_xy[p, k], leg, 0.0, 0.0)
            else:
                t_a, t_b = pt.bounds_s[p], pt.bounds_s[p + 1]
                dur = t_b - t_a
                s_tau = smoothstep5((tr[lo:hi] - t_a) / dur)
                legs = [
                    _leg_jet(float(pt.legs_m[p, k]), float(pt.hs_pitch_rad[p, k]), s_tau, dur, d_h)
                    for k in range(2)
                ]
                h = [_height_jet(c, v, a, pt.foot_xy[p, k], *legs[k]) for k in range(2)]
                w_a, w_b = pt.w_a[p], pt.w_b[p]
                ha = [w_a[0] * h[0][i] + w_a[1] * h[1][i] for i in range(3)]
                diff = [(w_b[0] - w_a[0]) * h[0][i] + (w_b[1] - w_a[1]) * h[1][i] for i in range(3)]
                bt, dbt, ddbt = s_tau[0], s_tau[1] / dur, s_tau[2] / (dur * dur)
                z = (
                    ha[0] + bt * diff[0],
                    ha[1] + dbt * diff[0] + bt * diff[1],
                    ha[2] + ddbt * diff[0] + 2.0 * dbt * diff[1] + bt * diff[2],
                )
                beta[lo:hi], dbeta[lo:hi] = bt, dbt
            com[lo:hi, 2], com_vel[lo:hi, 2], com_acc[lo:hi, 2] = z
        off = self.com_z_offset_m
        if off != 0.0 and float(tr[0]) < ct.offset_duration_s:
            w, dw, ddw = smoothstep5(tr / ct.offset_duration_s)
            com[:, 2] += (1.0 - w) * off
            com_vel[:, 2] -= dw / ct.offset_duration_s * off
            com_acc[:, 2] -= ddw / ct.offset_duration_s**2 * off
        return com, com_vel, com_acc, beta, dbeta

    def sample_com(self, t_s: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CoM position, velocity, acceleration (N, 3) in TS at t_s [s] (clamped to the plan)."""
        _, tr, order = self._relative(t_s)
        com, vel, acc, _, _ = self._com(tr, self._runs(self.phase_table.bounds_s, tr))
        return self._unsort(order, com, vel, acc)

    def sample_foot(self, side: str, t_s: float | np.ndarray) -> tuple[np.ndarray, ...]:
        """One foot at t_s [s]: position, velocity, acceleration (N, 3) of the sole centre in TS, and
        yaw [rad], yaw rate [rad/s], yaw acceleration [rad/s^2] (N,)."""
        if side not in ("left", "right"):
            raise InvalidParameterError("side", side, "'left' or 'right'")
        _, tr, order = self._relative(t_s)
        return self._unsort(order, *self._foot(0 if side == "left" else 1, tr))

    def sample(self, t_s: float | np.ndarray) -> PlanSample:
        """All references at t_s [s] (vectorised); times outside the plan are clamped (standing)."""
        t, tr, order = self._relative(t_s)
        pt = self.phase_table
        runs = self._runs(pt.bounds_s, tr)
        com, com_vel, com_acc, beta, dbeta = self._com(tr, runs)
        n = len(tr)
        ph = np.empty(n, dtype=int)
        for p, lo, hi in runs:
            ph[lo:hi] = p
        za, zb = pt.zmp_a[ph], pt.zmp_b[ph]
        zmp = za + beta[:, None] * (zb - za)
        zmp_vel = dbeta[:, None] * (zb - za)
        omega0 = np.sqrt(self.geometry.gravity_mps2 / com[:, 2])
        feet = [self._foot(k, tr) for k in range(2)]
        contact = pt.contact[ph]
        fields = self._unsort(
            order, com, com_vel, com_acc, *feet[0], *feet[1], contact[:, 0], contact[:, 1],
            pt.cop_left[ph], pt.cop_right[ph], zmp, zmp_vel, omega0,
            xcom(com[:, :2], com_vel[:, :2], omega0), ph,
        )
        return PlanSample(t, *fields)

    def _foot(self, k: int, tr: np.ndarray):
        track = self.tracks[k]
        n = len(tr)
        pos, vel, acc = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        yaw, dyaw, ddyaw = np.empty(n), np.zeros(n), np.zeros(n)
        delta_all = track.delta_pose
        for i, lo, hi in self._runs(track.bounds_s, tr):
            frm = track.from_pose[i]
            if not track.swing[i]:
                pos[lo:hi, 0], pos[lo:hi, 1], yaw[lo:hi] = frm
                continue
            t_lo = track.bounds_s[i]
            dur = track.bounds_s[i + 1] - t_lo
            tau = (tr[lo:hi] - t_lo) / dur
            q, dq, ddq = smoothstep5(tau)
            if track.eq7[i]:
                g, dg, ddg = self._eq7_jet(track, i, t_lo + q * dur)
                inv_span = 1.0 / (track.g_td[i] - track.g_lo[i])
                prog = (g - track.g_lo[i]) * inv_span
                dprog = dg * dq * inv_span
                ddprog = (ddg * dq * dq + dg * ddq / dur) * inv_span
            else:
                prog, dprog, ddprog = q, dq / dur, ddq / (dur * dur)
            dx, dy, dpsi = delta_all[i]
            pos[lo:hi, 0], pos[lo:hi, 1] = frm[0] + prog * dx, frm[1] + prog * dy
            vel[lo:hi, 0], vel[lo:hi, 1] = dprog * dx, dprog * dy
            acc[lo:hi, 0], acc[lo:hi, 1] = ddprog * dx, ddprog * dy
            z, dz, ddz = clearance_profile(tau, self.request.swing_height_m)
            pos[lo:hi, 2], vel[lo:hi, 2], acc[lo:hi, 2] = z, dz / dur, ddz / (dur * dur)
            yaw[lo:hi] = frm[2] + q * dpsi
            dyaw[lo:hi] = dq * (dpsi / dur)
            ddyaw[lo:hi] = ddq * (dpsi / (dur * dur))
        return pos, vel, acc, yaw, dyaw, ddyaw

    def _eq7_jet(self, track: FootTrack, seg: int, t_rel: np.ndarray):
        """Eq. (7) g(t) = d_SW X/|Y| in the segment's stance foot frame, with time derivatives."""
        com, vel, acc = self.com_trajectory.evaluate(t_rel)
        c, s = float(track.stance_cos[seg]), float(track.stance_sin[seg])
        st = track.stance_pose[seg]

        def local(vx, vy):
            out = np.empty((len(vx), 2))
            out[:, 0] = c * vx + s * vy
            out[:, 1] = c * vy - s * vx
            return out

        return swing_ap_position_jet(
            local(com[:, 0] - st[0], com[:, 1] - st[1]),
            local(vel[:, 0], vel[:, 1]),
            local(acc[:, 0], acc[:, 1]),
            np.zeros(2),
            self.request.step_width_m,
        )

    def _phase_index(self, t_s) -> np.ndarray:
        t, _, _ = self._relative(t_s)
        return self.phase_table.index(t - self.t0_s)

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
        if isinstance(n_rows, bool) or not isinstance(n_rows, (int, np.integer)) or n_rows < 4:
            raise InvalidParameterError("n_rows", n_rows, "an integer >= 4")
        ph = self._phase_index(t_s)
        a, b = self._phase_polygons(n_rows)
        return a[ph], b[ph]

    def bos_halfplanes(
        self, t_s: float | np.ndarray, params: BosParams | None = None, n_rows: int = 8
    ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (9) BoS (reconstruction) of the CoP pair at t_s as ``A x <= b`` in TS (see
        :func:`reference.bos.bos_halfplanes_from_cops`); A (N, n_rows, 2), b (N, n_rows)."""
        ph = self._phase_index(t_s)
        pt = self.phase_table
        params = params or self.bos_params
        key = ("bos", params, int(n_rows))
        if key not in self._cache:
            self._cache[key] = bos_halfplanes_from_cops(pt.cop_left, pt.cop_right, params, n_rows)
        a, b = self._cache[key]
        return a[ph], b[ph]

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
