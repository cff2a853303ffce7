"""The planned gait: footsteps, contact phases, and references sampled at any time (Plan.sample)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from reference.bos import BosParams, bos_halfplanes_from_cops, xcom
from reference.com_trajectory import ComTrajectory
from reference.errors import GeometryError, InvalidParameterError
from reference.polynomials import smoothstep5
from reference.request import GaitRequest, WalkerGeometry
from reference.support import hull_halfplanes, sole_corners
from reference.swing import clearance_profile, swing_ap_position_jet

__all__ = ["ContactPhase", "Footstep", "Plan", "PlanSample"]


@dataclass(frozen=True)
class Footstep:
    """One footstep (foot frame at the sole centre, on the ground).

    Attributes:
        side: "left" or "right".
        position_w: sole centre (x, y, z) in TS [m].
        yaw_rad: foot yaw about z [rad].
        t_liftoff_s, t_touchdown_s: swing start and end [s] (equal for the initial stance).
        swing_law: "eq7" (AP progress of eq. 7) or "minimum_jerk" (reported fallback when eq. 7 is not
            monotone for this step), "" for the initial stance.
    """

    side: str
    position_w: np.ndarray
    yaw_rad: float
    t_liftoff_s: float
    t_touchdown_s: float
    swing_law: str = "eq7"


@dataclass(frozen=True)
class ContactPhase:
    """A contact phase [t_start_s, t_end_s) with support "double", "left" or "right"."""

    t_start_s: float
    t_end_s: float
    support: str


@dataclass(frozen=True)
class PlanSample:
    """References at N times (leading axis N; a scalar time gives N = 1). TS frame, SI units.

    com_w, com_vel_w, com_acc_w: (N, 3) [m, m/s, m/s^2]. *_foot_pos_w/_vel_w/_acc_w: sole centre (N, 3).
    *_foot_yaw_rad, *_foot_yaw_rate_rps, *_foot_yaw_acc_rps2: (N,). *_in_contact: (N,) bool.
    cop_left_w, cop_right_w: (N, 2) the extrapolated CoP pair whose eq. (9) BoS applies (in single support
    the swing side's CoP is its planned touchdown point). zmp_ref_w, zmp_ref_vel_w: (N, 2) a ZMP reference
    at the stance foot in single support, moving smoothly across double support. omega0_rps: (N,)
    sqrt(g / z_CoM). xcom_w: (N, 2) com + com_vel / omega0. phase_index: (N,) index into Plan.phases.
    """

    t_s: np.ndarray
    com_w: np.ndarray
    com_vel_w: np.ndarray
    com_acc_w: np.ndarray
    left_foot_pos_w: np.ndarray
    left_foot_vel_w: np.ndarray
    left_foot_acc_w: np.ndarray
    left_foot_yaw_rad: np.ndarray
    left_foot_yaw_rate_rps: np.ndarray
    left_foot_yaw_acc_rps2: np.ndarray
    right_foot_pos_w: np.ndarray
    right_foot_vel_w: np.ndarray
    right_foot_acc_w: np.ndarray
    right_foot_yaw_rad: np.ndarray
    right_foot_yaw_rate_rps: np.ndarray
    right_foot_yaw_acc_rps2: np.ndarray
    left_in_contact: np.ndarray
    right_in_contact: np.ndarray
    cop_left_w: np.ndarray
    cop_right_w: np.ndarray
    zmp_ref_w: np.ndarray
    zmp_ref_vel_w: np.ndarray
    omega0_rps: np.ndarray
    xcom_w: np.ndarray
    phase_index: np.ndarray


@dataclass(frozen=True)
class PhaseTable:
    """Per-phase data (one row per contact phase); "left"/"right" columns are the two pendula.

    Heights: z = (1 - beta) (w_a . h) + beta (w_b . h), h = (h_left, h_right) from eq. (3) with the foot
    positions foot_xy and leg lengths legs_m (+ the eq. (8) extension hs_pitch_rad on a landing leg),
    beta = smoothstep over the phase where blend is True. The ZMP blends zmp_a -> zmp_b with the same beta.
    """

    bounds_s: np.ndarray  # (P + 1,) relative to t0
    blend: np.ndarray  # (P,) bool
    foot_xy: np.ndarray  # (P, 2, 2) [left, right]
    foot_yaw: np.ndarray  # (P, 2)
    legs_m: np.ndarray  # (P, 2)
    hs_pitch_rad: np.ndarray  # (P, 2)
    w_a: np.ndarray  # (P, 2)
    w_b: np.ndarray  # (P, 2)
    zmp_a: np.ndarray  # (P, 2)
    zmp_b: np.ndarray  # (P, 2)
    cop_left: np.ndarray  # (P, 2)
    cop_right: np.ndarray  # (P, 2)
    contact: np.ndarray  # (P, 2) bool

    def index(self, t_rel: np.ndarray) -> np.ndarray:
        """Phase index of each relative time."""
        idx = np.searchsorted(self.bounds_s, t_rel, side="right") - 1
        return np.clip(idx, 0, len(self.blend) - 1)


@dataclass(frozen=True)
class FootTrack:
    """One foot's segments: stationary (from = to) or swing (eq. 7 progress + clearance), relative times."""

    bounds_s: np.ndarray  # (S + 1,)
    from_pose: np.ndarray  # (S, 3) x, y, yaw
    to_pose: np.ndarray  # (S, 3)
    swing: np.ndarray  # (S,) bool
    eq7: np.ndarray  # (S,) bool
    stance_pose: np.ndarray  # (S, 3)
    g_lo: np.ndarray  # (S,) eq. (7) value at lift-off [m]
    g_td: np.ndarray  # (S,) eq. (7) value at touchdown [m]


def _leg_jet(legs, pitch, beta_tau, duration, d_h):
    """Eq. (8) pendulum length l(t) = l0 + 2 d_h sin(theta/2), theta = theta_hs (1 - S(tau)), derivatives."""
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
    r = com - foot_xy
    h2 = leg**2 - np.sum(r * r, axis=1)
    if np.any(h2 <= 0.0):
        raise GeometryError(
            f"legs too short to reach the stance: CoM {np.sum(r * r, axis=1).max() ** 0.5:.3g} m from a "
            f"CoP with a {leg.min():.3g} m pendulum"
        )
    h = np.sqrt(h2)
    dh = (leg * dleg - np.sum(r * vel, axis=1)) / h
    ddh = (dleg**2 + leg * ddleg - np.sum(vel * vel, axis=1) - np.sum(r * acc, axis=1) - dh**2) / h
    return h, dh, ddh


@dataclass(frozen=True)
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

    @property
    def t_end_s(self) -> float:
        """End of the plan [s]."""
        return self.t0_s + self.duration_s

    def _relative(self, t_s) -> tuple[np.ndarray, np.ndarray]:
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise InvalidParameterError("t_s", t_s, "finite time(s) [s], a scalar or a 1-D array")
        t = np.clip(t, self.t0_s, self.t_end_s)
        return t, t - self.t0_s

    def sample(self, t_s: float | np.ndarray) -> PlanSample:
        """All references at t_s [s] (vectorised); times outside the plan are clamped (standing)."""
        t, tr = self._relative(t_s)
        ct = self.com_trajectory
        pt = self.phase_table
        com_xy, vel_xy, acc_xy = ct.evaluate(tr)
        ph = pt.index(tr)
        start = pt.bounds_s[ph]
        dur = pt.bounds_s[ph + 1] - start
        tau = (tr - start) / dur
        s_tau = smoothstep5(tau)
        blend = pt.blend[ph]
        beta = np.where(blend, s_tau[0], 0.0)
        dbeta = np.where(blend, s_tau[1] / dur, 0.0)
        ddbeta = np.where(blend, s_tau[2] / dur**2, 0.0)
        d_h = float(self.geometry.d_h_m)
        h = []
        for k in range(2):
            leg = _leg_jet(pt.legs_m[ph, k], pt.hs_pitch_rad[ph, k], s_tau, dur, d_h)
            h.append(_height_jet(com_xy, vel_xy, acc_xy, pt.foot_xy[ph, k], *leg))
        hs = [np.stack([h[0][i], h[1][i]], axis=1) for i in range(3)]  # value, rate, acc, (N, 2)
        w_a, w_b = pt.w_a[ph], pt.w_b[ph]
        ha = [np.sum(w_a * x, axis=1) for x in hs]
        hb = [np.sum(w_b * x, axis=1) for x in hs]
        diff = [hb[i] - ha[i] for i in range(3)]
        z = ha[0] + beta * diff[0]
        dz = ha[1] + dbeta * diff[0] + beta * diff[1]
        ddz = ha[2] + ddbeta * diff[0] + 2.0 * dbeta * diff[1] + beta * diff[2]
        w, dw, ddw = smoothstep5(tr / ct.offset_duration_s)
        off = self.com_z_offset_m
        z = z + (1.0 - w) * off
        dz = dz - dw / ct.offset_duration_s * off
        ddz = ddz - ddw / ct.offset_duration_s**2 * off
        com = np.column_stack([com_xy, z])
        com_vel = np.column_stack([vel_xy, dz])
        com_acc = np.column_stack([acc_xy, ddz])
        zmp = pt.zmp_a[ph] + beta[:, None] * (pt.zmp_b[ph] - pt.zmp_a[ph])
        zmp_vel = dbeta[:, None] * (pt.zmp_b[ph] - pt.zmp_a[ph])
        omega0 = np.sqrt(self.geometry.gravity_mps2 / z)
        feet = [self._foot(k, tr) for k in range(2)]
        contact = pt.contact[ph]
        return PlanSample(
            t_s=t,
            com_w=com,
            com_vel_w=com_vel,
            com_acc_w=com_acc,
            left_foot_pos_w=feet[0][0],
            left_foot_vel_w=feet[0][1],
            left_foot_acc_w=feet[0][2],
            left_foot_yaw_rad=feet[0][3],
            left_foot_yaw_rate_rps=feet[0][4],
            left_foot_yaw_acc_rps2=feet[0][5],
            right_foot_pos_w=feet[1][0],
            right_foot_vel_w=feet[1][1],
            right_foot_acc_w=feet[1][2],
            right_foot_yaw_rad=feet[1][3],
            right_foot_yaw_rate_rps=feet[1][4],
            right_foot_yaw_acc_rps2=feet[1][5],
            left_in_contact=contact[:, 0].copy(),
            right_in_contact=contact[:, 1].copy(),
            cop_left_w=pt.cop_left[ph],
            cop_right_w=pt.cop_right[ph],
            zmp_ref_w=zmp,
            zmp_ref_vel_w=zmp_vel,
            omega0_rps=omega0,
            xcom_w=xcom(com_xy, vel_xy, omega0),
            phase_index=ph,
        )

    def _foot(self, k: int, tr: np.ndarray):
        track = self.tracks[k]
        n = len(tr)
        seg = np.clip(np.searchsorted(track.bounds_s, tr, side="right") - 1, 0, len(track.swing) - 1)
        pose = track.from_pose[seg].copy()
        pos = np.column_stack([pose[:, :2], np.zeros(n)])
        vel = np.zeros((n, 3))
        acc = np.zeros((n, 3))
        yaw = pose[:, 2]
        dyaw = np.zeros(n)
        ddyaw = np.zeros(n)
        sw = track.swing[seg]
        if np.any(sw):
            i = seg[sw]
            t_lo, t_td = track.bounds_s[i], track.bounds_s[i + 1]
            dur = t_td - t_lo
            tau = (tr[sw] - t_lo) / dur
            q, dq, ddq = smoothstep5(tau)
            prog, dprog, ddprog = q, dq / dur, ddq / dur**2
            eq7 = track.eq7[i]
            if np.any(eq7):
                j = i[eq7]
                t_warp = t_lo[eq7] + q[eq7] * dur[eq7]
                g, dg, ddg = self._eq7_jet(track.stance_pose[j], t_warp)
                span = track.g_td[j] - track.g_lo[j]
                prog = prog.copy()
                dprog = dprog.copy()
                ddprog = ddprog.copy()
                prog[eq7] = (g - track.g_lo[j]) / span
                dprog[eq7] = dg * dq[eq7] / span
                ddprog[eq7] = (ddg * dq[eq7] ** 2 + dg * ddq[eq7] / dur[eq7]) / span
            delta = track.to_pose[i] - track.from_pose[i]
            delta[:, 2] = np.angle(np.exp(1j * delta[:, 2]))
            pos[sw, :2] = track.from_pose[i, :2] + prog[:, None] * delta[:, :2]
            vel[sw, :2] = dprog[:, None] * delta[:, :2]
            acc[sw, :2] = ddprog[:, None] * delta[:, :2]
            z, dz, ddz = clearance_profile(tau, self.request.swing_height_m)
            pos[sw, 2], vel[sw, 2], acc[sw, 2] = z, dz / dur, ddz / dur**2
            yaw = yaw.copy()
            yaw[sw] = track.from_pose[i, 2] + q * delta[:, 2]
            dyaw[sw] = dq / dur * delta[:, 2]
            ddyaw[sw] = ddq / dur**2 * delta[:, 2]
        return pos, vel, acc, yaw, dyaw, ddyaw

    def _eq7_jet(self, stance_pose: np.ndarray, t_rel: np.ndarray):
        """Eq. (7) g(t) = d_SW X/|Y| in each stance foot's frame, with time derivatives."""
        com, vel, acc = self.com_trajectory.evaluate(t_rel)
        c, s = np.cos(stance_pose[:, 2]), np.sin(stance_pose[:, 2])

        def local(v):
            return np.column_stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]])

        g, dg, ddg = swing_ap_position_jet(
            local(com - stance_pose[:, :2]), local(vel), local(acc), np.zeros(2), self.request.step_width_m
        )
        return g, dg, ddg

    def _phase_polygons(self, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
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
        _, tr = self._relative(t_s)
        ph = self.phase_table.index(tr)
        a, b = self._phase_polygons(n_rows)
        return a[ph], b[ph]

    def bos_halfplanes(
        self, t_s: float | np.ndarray, params: BosParams | None = None, n_rows: int = 8
    ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (9) BoS (reconstruction) of the CoP pair at t_s as ``A x <= b`` in TS (see
        :func:`reference.bos.bos_halfplanes_from_cops`); A (N, n_rows, 2), b (N, n_rows)."""
        _, tr = self._relative(t_s)
        ph = self.phase_table.index(tr)
        pt = self.phase_table
        a, b = bos_halfplanes_from_cops(pt.cop_left, pt.cop_right, params or self.bos_params, n_rows)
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
