"""Horizontal CoM reference, eq. (5), generalised to start/stop, turning and side-stepping.

In steady straight walking this is exactly eq. (5): x = v t along the walking direction and
y = A_y cos(omega t + phi), omega = pi omega_step, with the apex over each stance foot at mid single
support and the saddle crossing (y = 0) at mid double support. The generalisations, all C2:

- a walking path with heading psi(s) = psi0 + kappa s (kappa = turn_rate / v, constant curvature) and a
  side-stepping offset l(s) = (v_lat / v) s along the path normal n(s); eq. (5)'s y is measured along n;
- progress s(t): a quintic-smoothstep speed ramp 0 -> v over one step period centred on the first
  mid-stance, constant v, and the mirror ramp to rest centred on the last mid-stance; the ramps cover
  half a step length each, so the CoM crosses every saddle midpoint at mid double support;
- y(t): quintic from rest at the midpoint to the first apex (matching the cosine's position, velocity and
  acceleration there), the cosine between the first and last apexes, and a quintic back to rest;
- an optional initial offset (the measured CoM) blended out with a quintic smoothstep over the start.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from reference.polynomials import (
    SMOOTHSTEP5_JET_COEFFS,
    powers,
    quintic_coefficients,
    quintic_jet_coeffs,
    smoothstep5,
)

__all__ = ["ComTrajectory", "WalkingPath"]


@dataclass(frozen=True, eq=False)
class WalkingPath:
    """Constant-curvature path with a linear lateral offset, parameterised by arc length s [m].

    P(s) = B(s) + l(s) n(s), B an arc of curvature kappa [1/m] from origin_w with heading yaw0_rad,
    l(s) = lateral_per_m * s [m/m], n the left normal.
    """

    origin_w: np.ndarray
    yaw0_rad: float
    curvature_pm: float
    lateral_per_m: float

    def heading(self, s: np.ndarray) -> np.ndarray:
        """psi(s) = psi0 + kappa s [rad]."""
        return self.yaw0_rad + self.curvature_pm * np.asarray(s, dtype=float)

    def frames(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unit tangent and left normal (N, 2) at s."""
        psi = self.heading(np.atleast_1d(s))
        c, sn = np.cos(psi), np.sin(psi)
        tan = np.empty((len(psi), 2))
        tan[:, 0], tan[:, 1] = c, sn
        nor = np.empty((len(psi), 2))
        nor[:, 0], nor[:, 1] = -sn, c
        return tan, nor

    def point(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """P(s), dP/ds, d2P/ds2, each (N, 2) [m, -, 1/m]."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        k, lam = self.curvature_pm, self.lateral_per_m
        tan, nor = self.frames(s)
        if k == 0.0:
            t0, n0 = tan[0], nor[0]
            pos = self.origin_w + s[:, None] * (t0 + lam * n0)
            d1 = np.broadcast_to(t0 + lam * n0, pos.shape)
            return pos, d1, np.zeros_like(pos)
        along = s * np.sinc(k * s / np.pi)  # sin(k s)/k
        across = s * np.sin(0.5 * k * s) * np.sinc(0.5 * k * s / np.pi)  # (1 - cos(k s))/k
        c0, s0 = np.cos(self.yaw0_rad), np.sin(self.yaw0_rad)
        ell = lam * s
        pos = np.empty((len(s), 2))
        pos[:, 0] = self.origin_w[0] + c0 * along - s0 * across
        pos[:, 1] = self.origin_w[1] + s0 * along + c0 * across
        pos += ell[:, None] * nor
        d1 = (1.0 - k * ell)[:, None] * tan + lam * nor
        d2 = -2.0 * k * lam * tan + (k * (1.0 - k * ell))[:, None] * nor
        return pos, d1, d2


@dataclass(frozen=True, eq=False)
class ComTrajectory:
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
    ) -> ComTrajectory:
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

    @cached_property
    def _jets(self) -> tuple[np.ndarray, ...]:
        """Coefficient jets (3, 7) in powers of the ramp tau of v tr I(tau), v S, v S'/tr (ramp up) and of
        -v tr I(tau), -v S, -v S'/tr (ramp down, without its v tr tau term), and (3, 6) in powers of time
        of the two lateral quintics."""
        v, tr = self.speed_mps, self.ramp_duration_s
        up = np.zeros((3, 7))
        up[0, 4:] = v * tr * np.array([2.5, -3.0, 1.0])  # I(tau) = 2.5 tau^4 - 3 tau^5 + tau^6
        up[1] = v * SMOOTHSTEP5_JET_COEFFS[0]
        up[2] = v * SMOOTHSTEP5_JET_COEFFS[1] / tr
        return up, -up, quintic_jet_coeffs(self.y_start_coeffs), quintic_jet_coeffs(self.y_end_coeffs)

    def progress(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length s(t) [m] and its first two derivatives; t (N,) relative to t0 [s]."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        v, tr = self.speed_mps, self.ramp_duration_s
        up, dn = self.ramp_up_start_s, self.ramp_down_start_s
        tmin, tmax = float(t.min()), float(t.max())
        cruise_lo = up + tr
        s = v * (np.minimum(np.maximum(t, cruise_lo), dn) - cruise_lo)
        if tmin < cruise_lo and tmax > up:  # inside the ramp up: v tr I(tau), v S(tau), v S'(tau)/tr
            jet = self._jets[0] @ powers(np.minimum(np.maximum((t - up) / tr, 0.0), 1.0), 6)
            s += jet[0]
            ds, dds = jet[1], jet[2]
        elif tmin >= cruise_lo:
            s += 0.5 * v * tr
            ds, dds = np.full_like(t, v), np.zeros_like(t)
        else:
            ds, dds = np.zeros_like(t), np.zeros_like(t)
        if tmax > dn:  # ramp down: v tr (tau - I(tau)), v (1 - S(tau)), -v S'(tau)/tr
            tau = np.minimum(np.maximum((t - dn) / tr, 0.0), 1.0)
            jet = self._jets[1] @ powers(tau, 6)
            s += v * tr * tau + jet[0]
            ds += jet[1]
            dds += jet[2]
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
            y[before], dy[before], ddy[before] = self._jets[2] @ powers(np.maximum(t[before], 0.0), 5)
        if float(t.max()) > self.last_apex_s:
            after = t > self.last_apex_s
            tl = np.minimum(t[after], self.end_s) - self.last_apex_s
            y[after], dy[after], ddy[after] = self._jets[3] @ powers(tl, 5)
        return y, dy, ddy

    @cached_property
    def _consts(self) -> tuple[float, ...]:
        """Per-trajectory constants of :meth:`evaluate`, computed once."""
        path = self.path
        return (
            float(path.origin_w[0]), float(path.origin_w[1]), float(np.cos(path.yaw0_rad)),
            float(np.sin(path.yaw0_rad)), bool(np.any(self.offset_w != 0.0)),
        )

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CoM (x, y) in TS, velocity and acceleration, each (N, 2), at times t (N,) relative to t0 [s].

        With the path tangent T and normal N at s(t), l = lateral_per_m s and y the eq. (5) lateral term:
        c = B(s) + (l + y) N, c_dot = [(1 - k l) s_dot - k y s_dot] T + [lam s_dot + y_dot] N, and
        c_ddot = [-2 k lam s_dot^2 + (1 - k l) s_ddot - k (2 y_dot s_dot + y s_ddot)] T
                 + [k (1 - k l) s_dot^2 + lam s_ddot + y_ddot - k^2 y s_dot^2] N,
        using dT/ds = k N and dN/ds = -k T.
        """
        t = np.minimum(np.maximum(np.atleast_1d(np.asarray(t, dtype=float)), 0.0), self.end_s)
        jet = self.jet(t).transpose(0, 2, 1).copy()
        return jet[0], jet[1], jet[2]

    @cached_property
    def _steady(self) -> tuple[float, float, np.ndarray] | None:
        """Steady straight walking (constant speed, eq. 5's cosine, no offset left): its window [lo, hi]
        [s] and the (6, 4) map M from the basis [1, t, cos ph, sin ph], ph = omega (t - first_apex), to
        the planar jet rows (x, y, vx, vy, ax, ay); None on a curved path."""
        path = self.path
        if path.curvature_pm != 0.0:
            return None
        ox, oy, c0, s0, has_offset = self._consts
        v, lam, a, w = self.speed_mps, path.lateral_per_m, self.apex_m, self.omega_rps
        cruise_lo = self.ramp_up_start_s + self.ramp_duration_s
        lo = max(cruise_lo, self.first_apex_s, self.offset_duration_s if has_offset else 0.0)
        hi = min(self.ramp_down_start_s, self.last_apex_s)
        # s = v t + s_c; c = o + s T0 + (lam s + y) N0 with T0 = (c0, s0), N0 = (-s0, c0), y = A cos ph
        s_c = 0.5 * v * self.ramp_duration_s - v * cruise_lo
        tx, ty = c0 - s0 * lam, s0 + c0 * lam
        m = np.array([
            [ox + tx * s_c, tx * v, -s0 * a, 0.0],
            [oy + ty * s_c, ty * v, c0 * a, 0.0],
            [tx * v, 0.0, 0.0, s0 * w * a],
            [ty * v, 0.0, 0.0, -c0 * w * a],
            [0.0, 0.0, s0 * w * w * a, 0.0],
            [0.0, 0.0, -c0 * w * w * a, 0.0],
        ])
        return lo, hi, m

    def jet(self, t: np.ndarray) -> np.ndarray:
        """:meth:`evaluate` as one (3, 2, N) array [position, velocity, acceleration] x [x, y] x time, for a
        1-D float array t already clamped to [0, end_s] (internal fast path: no conversion, no checks).

        In steady straight walking (the usual case) the jet is one (6, 4) x (4, N) product, see _steady."""
        steady = self._steady
        if steady is not None and len(t) and steady[0] <= float(t.min()) and float(t.max()) <= steady[1]:
            basis = np.empty((4, len(t)))
            basis[0] = 1.0
            basis[1] = t
            ph = np.multiply(t, self.omega_rps, out=basis[3])
            ph -= self.omega_rps * self.first_apex_s
            np.cos(ph, out=basis[2])
            np.sin(ph, out=basis[3])
            return (steady[2] @ basis).reshape(3, 2, len(t))
        s, ds, dds = self.progress(t)
        y, dy, ddy = self.lateral(t)
        path = self.path
        k, lam = path.curvature_pm, path.lateral_per_m
        ox, oy, c0, s0, has_offset = self._consts
        ell = lam * s
        off_n = ell + y
        out = np.empty((3, 2, len(t)))
        if k == 0.0:
            c, sn = c0, s0
            vel_n = lam * ds + dy
            acc_n = lam * dds + ddy
            out[0, 0] = ox + c0 * s - sn * off_n
            out[0, 1] = oy + s0 * s + c * off_n
            out[1, 0] = c * ds - sn * vel_n
            out[1, 1] = sn * ds + c * vel_n
            out[2, 0] = c * dds - sn * acc_n
            out[2, 1] = sn * dds + c * acc_n
        else:
            psi = path.yaw0_rad + k * s
            c, sn = np.cos(psi), np.sin(psi)
            along = np.sin(k * s) / k
            across = (1.0 - np.cos(k * s)) / k
            one_kl = 1.0 - k * ell
            ds2 = ds * ds
            vel_t = (one_kl - k * y) * ds
            vel_n = lam * ds + dy
            acc_t = -2.0 * k * lam * ds2 + one_kl * dds - k * (2.0 * dy * ds + y * dds)
            acc_n = k * one_kl * ds2 + lam * dds + ddy - k * k * y * ds2
            out[0, 0] = ox + c0 * along - s0 * across - sn * off_n
            out[0, 1] = oy + s0 * along + c0 * across + c * off_n
            out[1, 0] = c * vel_t - sn * vel_n
            out[1, 1] = sn * vel_t + c * vel_n
            out[2, 0] = c * acc_t - sn * acc_n
            out[2, 1] = sn * acc_t + c * acc_n
        if has_offset and float(t.min()) < self.offset_duration_s:
            w, dw, ddw = smoothstep5(t / self.offset_duration_s)
            od = self.offset_duration_s
            for i in range(2):
                off = float(self.offset_w[i])
                out[0, i] += (1.0 - w) * off
                out[1, i] -= (dw / od) * off
                out[2, i] -= (ddw / od**2) * off
        return out
