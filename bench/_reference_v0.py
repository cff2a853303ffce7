"""Frozen copy of the reference planner's evaluation code before the speed work (commit 7aaed5c).

Not part of the package: ``bench/reference.py`` times it against the optimised ``reference.Plan`` in the
same run, and ``tests/test_reference_fast.py`` checks that both give the same references to 1e-12. Build
one from a plan with :func:`from_plan` (the plan's data tables are shared, the evaluation is the old one).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from reference.bos import BosParams, bos_halfplanes_from_cops, xcom
from reference.com_trajectory import WalkingPath
from reference.errors import GeometryError, InvalidParameterError
from reference.plan_types import ContactPhase, Footstep, FootTrack, PhaseTable, PlanSample
from reference.request import GaitRequest, WalkerGeometry
from reference.support import hull_halfplanes, sole_corners
from reference.validation import as_points, check_positive

__all__ = ["ComTrajectoryV0", "PlanV0", "from_plan"]



def smoothstep5(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """S(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1] (clamped) and dS/dtau, d2S/dtau2.

    S(0) = 0, S(1) = 1 with zero first and second derivatives at both ends.
    """
    t = np.minimum(np.maximum(tau, 0.0), 1.0)
    t2 = t * t
    u = 1.0 - t
    s = t2 * t * (10.0 - 15.0 * t + 6.0 * t2)
    tu = t * u
    ds = 30.0 * tu * tu
    dds = 60.0 * tu * (u - t)
    return s, ds, dds


def smoothstep5_integral(tau: np.ndarray) -> np.ndarray:
    """I(tau) = integral_0^tau S = 2.5 tau^4 - 3 tau^5 + tau^6 for tau in [0, 1]; I(1) = 1/2."""
    t = np.minimum(np.maximum(tau, 0.0), 1.0)
    t2 = t * t
    return t2 * t2 * (2.5 - 3.0 * t + t2)


def quintic_coefficients(
    p0: float, v0: float, a0: float, p1: float, v1: float, a1: float, duration_s: float
) -> np.ndarray:
    """Coefficients c[0..5] of p(t) = sum c_k t^k meeting position, velocity, acceleration at t = 0, T."""
    t = duration_s
    rows = np.array(
        [
            [1, 0, 0, 0, 0, 0],
            [0, 1, 0, 0, 0, 0],
            [0, 0, 2, 0, 0, 0],
            [1, t, t**2, t**3, t**4, t**5],
            [0, 1, 2 * t, 3 * t**2, 4 * t**3, 5 * t**4],
            [0, 0, 2, 6 * t, 12 * t**2, 20 * t**3],
        ],
        dtype=float,
    )
    return np.linalg.solve(rows, np.array([p0, v0, a0, p1, v1, a1], dtype=float))


def quintic_eval(coeffs: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration of the quintic ``coeffs`` at times t [s]."""
    t = np.asarray(t, dtype=float)
    c = coeffs
    p = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))))
    v = c[1] + t * (2 * c[2] + t * (3 * c[3] + t * (4 * c[4] + t * 5 * c[5])))
    a = 2 * c[2] + t * (6 * c[3] + t * (12 * c[4] + t * 20 * c[5]))
    return p, v, a


SINGULAR_ML_DISTANCE_M = 1e-3
"""Eq. (7) is singular when the CoM is level with the stance CoP in ML; closer than this raises."""


def _ml_distance(com_y: np.ndarray, stance_y: float) -> np.ndarray:
    dy = com_y - stance_y
    if np.any(np.abs(dy) < SINGULAR_ML_DISTANCE_M):
        raise GeometryError(
            f"eq. (7) is singular: the CoM comes within {np.min(np.abs(dy)):.2e} m of the stance CoP in ML "
            f"(guard {SINGULAR_ML_DISTANCE_M} m); the ML amplitude must stay below half the step width"
        )
    return np.abs(dy)


def swing_ap_position(com_xy: np.ndarray, stance_cop_xy: np.ndarray, step_width_m: float) -> np.ndarray:
    """AP position of the swing foot's CoP, eq. (7), in a frame whose x is the walking direction [m].

    ``x_swing = x_stance + d_SW / m_S//``, with ``m_S// = d_ML / d_AP`` the slope of the segment from the
    STANCE CoP to the CoM (not between the two CoPs, NOTES.md): the swing foot stays on the line from the
    stance CoP through the CoM, at ML distance d_SW. With the CoM at the saddle midpoint it lands one step
    length ahead of the stance foot.

    Args:
        com_xy: CoM positions (N, 2) [m], walking frame.
        stance_cop_xy: stance extrapolated CoP (2,) [m], same frame.
        step_width_m: d_SW [m].

    Raises:
        GeometryError: at the singularity y_CoM = y_stance.
    """
    com = as_points("com_xy", com_xy)
    st = as_points("stance_cop_xy", stance_cop_xy)[0]
    check_positive("step_width_m", step_width_m)
    return st[0] + step_width_m * (com[:, 0] - st[0]) / _ml_distance(com[:, 1], st[1])


def swing_ap_position_jet(
    com_xy: np.ndarray,
    com_vel_xy: np.ndarray,
    com_acc_xy: np.ndarray,
    stance_cop_xy: np.ndarray,
    step_width_m: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (7) with its first and second time derivatives, from the CoM position, velocity, acceleration.

    With X = x_CoM - x_st and Y = |y_CoM - y_st|: g = d_SW X / Y, g' = d_SW (X'Y - XY')/Y^2,
    g'' = d_SW (X''/Y - 2X'Y'/Y^2 - XY''/Y^2 + 2XY'^2/Y^3). Returns (x, x_dot, x_ddot) [m, m/s, m/s^2].
    """
    st = np.asarray(stance_cop_xy, dtype=float)
    com = np.asarray(com_xy, dtype=float)
    vel = np.asarray(com_vel_xy, dtype=float)
    acc = np.asarray(com_acc_xy, dtype=float)
    rel_y = com[:, 1] - st[1]
    y = _ml_distance(com[:, 1], st[1])
    sign = rel_y / y
    x = com[:, 0] - st[0]
    dx, ddx = vel[:, 0], acc[:, 0]
    dy, ddy = sign * vel[:, 1], sign * acc[:, 1]
    d = step_width_m
    inv_y = 1.0 / y
    g = d * x * inv_y
    dg_y = (dx - x * dy * inv_y) * inv_y  # (X'Y - XY')/Y^2
    ddg = d * (ddx - 2.0 * dy * dg_y - x * ddy * inv_y) * inv_y
    return st[0] + g, d * dg_y, ddg


def clearance_profile(tau: np.ndarray, swing_height_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Swing-foot height z(tau) = 64 h tau^3 (1 - tau)^3 for tau in [0, 1] and dz/dtau, d2z/dtau2 [m].

    Peaks at h for tau = 1/2; position, velocity and acceleration are zero at lift-off and touchdown, so
    the foot lands with zero vertical velocity.
    """
    t = np.minimum(np.maximum(tau, 0.0), 1.0)
    u = 1.0 - t
    k = 64.0 * swing_height_m
    tu = t * u
    tu2 = tu * tu
    z = k * tu2 * tu
    dz = 3.0 * k * tu2 * (u - t)
    ddz = 6.0 * k * tu * (u * u - 3.0 * tu + t * t)
    return z, dz, ddz


@dataclass(frozen=True, eq=False)
class ComTrajectoryV0:
    """Horizontal CoM reference c(t) in TS with exact velocity and acceleration; times relative to t0.

    Attributes:
        path: the walking path.
        speed_mps: v in steady walking [m/s].
        ramp_up_start_s, ramp_down_start_s: start of the speed ramps [s]; each lasts ramp_duration_s.
        ramp_duration_s: one step period [s].
        y_start_coeffs, y_end_coeffs: quintics of y before the first apex / after the last one.
        first_apex_s, last_apex_s, end_s: times of the first and last apexes and of the end of motion [s].
        apex_m: signed y at the first apex (+A_y toward a left stance foot) [m].
        omega_rps: eq. (5) frequency [rad/s].
        offset_w: initial CoM offset from the nominal start (2,) [m], blended out over offset_duration_s.
        offset_duration_s: blending time of the offset [s].
    """

    path: WalkingPath
    speed_mps: float
    ramp_up_start_s: float
    ramp_down_start_s: float
    ramp_duration_s: float
    y_start_coeffs: np.ndarray
    y_end_coeffs: np.ndarray
    first_apex_s: float
    last_apex_s: float
    end_s: float
    apex_m: float
    omega_rps: float
    offset_w: np.ndarray
    offset_duration_s: float

    @classmethod
    def build(
        cls,
        *,
        path: WalkingPath,
        speed_mps: float,
        step_period_s: float,
        first_apex_s: float,
        n_steps: int,
        end_s: float,
        apex_m: float,
        offset_w: np.ndarray,
        offset_duration_s: float,
    ) -> ComTrajectoryV0:
        """Assemble the pieces; the first apex is at mid single support of step 1 [s]."""
        omega = np.pi / step_period_s
        last_apex = first_apex_s + (n_steps - 1) * step_period_s
        apex_last = apex_m * np.cos(omega * (last_apex - first_apex_s))
        y_start = quintic_coefficients(0.0, 0.0, 0.0, apex_m, 0.0, -(omega**2) * apex_m, first_apex_s)
        y_end = quintic_coefficients(
            apex_last, 0.0, -(omega**2) * apex_last, 0.0, 0.0, 0.0, end_s - last_apex
        )
        return cls(
            path=path,
            speed_mps=speed_mps,
            ramp_up_start_s=first_apex_s - 0.5 * step_period_s,
            ramp_down_start_s=last_apex - 0.5 * step_period_s,
            ramp_duration_s=step_period_s,
            y_start_coeffs=y_start,
            y_end_coeffs=y_end,
            first_apex_s=first_apex_s,
            last_apex_s=last_apex,
            end_s=end_s,
            apex_m=apex_m,
            omega_rps=omega,
            offset_w=np.asarray(offset_w, dtype=float),
            offset_duration_s=offset_duration_s,
        )

    @property
    def final_progress_m(self) -> float:
        """Arc length at rest after the stop [m]."""
        return self.speed_mps * (self.ramp_down_start_s - self.ramp_up_start_s)

    def progress(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length s(t) [m] and its first two derivatives; t (N,) relative to t0 [s]."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        v, tr = self.speed_mps, self.ramp_duration_s
        up, dn = self.ramp_up_start_s, self.ramp_down_start_s
        tmin, tmax = float(t.min()), float(t.max())
        cruise_lo = up + tr
        s = v * (np.minimum(np.maximum(t, cruise_lo), dn) - cruise_lo)
        ds = np.zeros_like(t)
        dds = np.zeros_like(t)
        if tmin < cruise_lo and tmax > up:  # inside the ramp up: v tr I(tau), v S(tau), v S'(tau)/tr
            tau = (t - up) / tr
            sv, dsv, _ = smoothstep5(tau)
            s += v * tr * smoothstep5_integral(tau)
            ds += v * sv
            dds += v * dsv / tr
        elif tmin >= cruise_lo:
            s += 0.5 * v * tr
            ds += v
        if tmax > dn:  # ramp down: v tr (tau - I(tau)), v (1 - S(tau)), -v S'(tau)/tr
            tau = (t - dn) / tr
            sv, dsv, _ = smoothstep5(tau)
            s += v * tr * (np.minimum(np.maximum(tau, 0.0), 1.0) - smoothstep5_integral(tau))
            ds -= v * sv
            dds -= v * dsv / tr
        return s, ds, dds

    def lateral(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """y(t) along the path normal [m] (eq. 5 between the first and last apexes) and derivatives."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        w = self.omega_rps
        ph = w * (t - self.first_apex_s)
        y = self.apex_m * np.cos(ph)
        dy = -w * self.apex_m * np.sin(ph)
        ddy = -(w**2) * y
        if float(t.min()) < self.first_apex_s:
            before = t < self.first_apex_s
            y[before], dy[before], ddy[before] = quintic_eval(self.y_start_coeffs, np.maximum(t[before], 0.0))
        if float(t.max()) > self.last_apex_s:
            after = t > self.last_apex_s
            tl = np.minimum(t[after], self.end_s) - self.last_apex_s
            y[after], dy[after], ddy[after] = quintic_eval(self.y_end_coeffs, tl)
        return y, dy, ddy

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CoM (x, y) in TS, velocity and acceleration, each (N, 2), at times t (N,) relative to t0 [s].

        With the path tangent T and normal N at s(t), l = lateral_per_m s and y the eq. (5) lateral term:
        c = B(s) + (l + y) N, c_dot = [(1 - k l) s_dot - k y s_dot] T + [lam s_dot + y_dot] N, and
        c_ddot = [-2 k lam s_dot^2 + (1 - k l) s_ddot - k (2 y_dot s_dot + y s_ddot)] T
                 + [k (1 - k l) s_dot^2 + lam s_ddot + y_ddot - k^2 y s_dot^2] N,
        using dT/ds = k N and dN/ds = -k T.
        """
        t = np.minimum(np.maximum(np.atleast_1d(np.asarray(t, dtype=float)), 0.0), self.end_s)
        s, ds, dds = self.progress(t)
        y, dy, ddy = self.lateral(t)
        path = self.path
        k, lam = path.curvature_pm, path.lateral_per_m
        ell = lam * s
        ox, oy = float(path.origin_w[0]), float(path.origin_w[1])
        c0, s0 = np.cos(path.yaw0_rad), np.sin(path.yaw0_rad)
        if k == 0.0:
            c, sn = c0, s0
            bx, by = ox + c0 * s, oy + s0 * s
            vel_t, vel_n = ds, lam * ds + dy
            acc_t, acc_n = dds, lam * dds + ddy
        else:
            psi = path.yaw0_rad + k * s
            c, sn = np.cos(psi), np.sin(psi)
            along = np.sin(k * s) / k
            across = (1.0 - np.cos(k * s)) / k
            bx = ox + c0 * along - s0 * across
            by = oy + s0 * along + c0 * across
            one_kl = 1.0 - k * ell
            ds2 = ds * ds
            vel_t = (one_kl - k * y) * ds
            vel_n = lam * ds + dy
            acc_t = -2.0 * k * lam * ds2 + one_kl * dds - k * (2.0 * dy * ds + y * dds)
            acc_n = k * one_kl * ds2 + lam * dds + ddy - k * k * y * ds2
        off_n = ell + y
        n = len(t)
        com, vel, acc = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
        com[:, 0] = bx - sn * off_n
        com[:, 1] = by + c * off_n
        vel[:, 0] = c * vel_t - sn * vel_n
        vel[:, 1] = sn * vel_t + c * vel_n
        acc[:, 0] = c * acc_t - sn * acc_n
        acc[:, 1] = sn * acc_t + c * acc_n
        if float(t[0]) < self.offset_duration_s or float(t.min()) < self.offset_duration_s:
            if np.any(self.offset_w != 0.0):
                w, dw, ddw = smoothstep5(t / self.offset_duration_s)
                com += (1.0 - w)[:, None] * self.offset_w
                vel -= (dw / self.offset_duration_s)[:, None] * self.offset_w
                acc -= (ddw / self.offset_duration_s**2)[:, None] * self.offset_w
        return com, vel, acc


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
class PlanV0:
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
    com_trajectory: ComTrajectoryV0 = field(repr=False)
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


def from_plan(p) -> PlanV0:
    """The old evaluation over the data of ``p`` (a ``reference.Plan``)."""
    ct = p.com_trajectory
    ct0 = ComTrajectoryV0(**{f.name: getattr(ct, f.name) for f in fields(ComTrajectoryV0)})
    kw = {f.name: getattr(p, f.name) for f in fields(PlanV0) if f.name != "_cache"}
    kw["com_trajectory"] = ct0
    return PlanV0(**kw)
