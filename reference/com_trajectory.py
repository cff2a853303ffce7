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

import numpy as np

from reference.polynomials import quintic_coefficients, quintic_eval, smoothstep5, smoothstep5_integral

__all__ = ["ComTrajectory", "WalkingPath"]


@dataclass(frozen=True)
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
        psi = self.heading(s)
        tan = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
        nor = np.stack([-np.sin(psi), np.cos(psi)], axis=-1)
        return tan, nor

    def point(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """P(s), dP/ds, d2P/ds2, each (N, 2) [m, -, 1/m]."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        k, lam = self.curvature_pm, self.lateral_per_m
        along = s * np.sinc(k * s / np.pi)  # sin(k s)/k
        across = s * np.sin(0.5 * k * s) * np.sinc(0.5 * k * s / np.pi)  # (1 - cos(k s))/k
        c0, s0 = np.cos(self.yaw0_rad), np.sin(self.yaw0_rad)
        base = self.origin_w + np.stack([c0 * along - s0 * across, s0 * along + c0 * across], axis=-1)
        tan, nor = self.frames(s)
        ell = lam * s
        pos = base + ell[:, None] * nor
        d1 = (1.0 - k * ell)[:, None] * tan + lam * nor
        d2 = -2.0 * k * lam * tan + (k * (1.0 - k * ell))[:, None] * nor
        return pos, d1, d2


@dataclass(frozen=True)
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

    def progress(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length s(t) [m] and its first two derivatives."""
        t = np.asarray(t, dtype=float)
        v, tr = self.speed_mps, self.ramp_duration_s
        tau_up = (t - self.ramp_up_start_s) / tr
        tau_dn = (t - self.ramp_down_start_s) / tr
        su, dsu, _ = smoothstep5(tau_up)
        sd, dsd, _ = smoothstep5(tau_dn)
        cruise = np.clip(t, self.ramp_up_start_s + tr, self.ramp_down_start_s) - (self.ramp_up_start_s + tr)
        s = v * tr * smoothstep5_integral(tau_up) + v * cruise
        s = s + v * tr * (np.clip(tau_dn, 0.0, 1.0) - smoothstep5_integral(tau_dn))
        ds = v * (su - sd)
        dds = v * (dsu - dsd) / tr
        return s, ds, dds

    def lateral(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """y(t) along the path normal [m] (eq. 5 between the first and last apexes) and derivatives."""
        t = np.asarray(t, dtype=float)
        w = self.omega_rps
        ph = w * (t - self.first_apex_s)
        y = self.apex_m * np.cos(ph)
        dy = -w * self.apex_m * np.sin(ph)
        ddy = -(w**2) * y
        before = t < self.first_apex_s
        after = t > self.last_apex_s
        if np.any(before):
            yb = quintic_eval(self.y_start_coeffs, np.clip(t[before], 0.0, None))
            y[before], dy[before], ddy[before] = yb
        if np.any(after):
            tl = np.clip(t[after], None, self.end_s) - self.last_apex_s
            ya = quintic_eval(self.y_end_coeffs, tl)
            y[after], dy[after], ddy[after] = ya
        return y, dy, ddy

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CoM (x, y) in TS, velocity and acceleration, each (N, 2), at times t (N,) relative to t0 [s]."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.end_s)
        s, ds, dds = self.progress(t)
        y, dy, ddy = self.lateral(t)
        pos, d1, d2 = self.path.point(s)
        tan, nor = self.frames_at(s)
        k = self.path.curvature_pm
        com = pos + y[:, None] * nor
        vel = d1 * ds[:, None] + dy[:, None] * nor - (k * y * ds)[:, None] * tan
        acc = (
            d2 * (ds**2)[:, None]
            + d1 * dds[:, None]
            + (ddy - k**2 * y * ds**2)[:, None] * nor
            - (k * (2.0 * dy * ds + y * dds))[:, None] * tan
        )
        w, dw, ddw = smoothstep5(t / self.offset_duration_s)
        com = com + (1.0 - w)[:, None] * self.offset_w
        vel = vel - (dw / self.offset_duration_s)[:, None] * self.offset_w
        acc = acc - (ddw / self.offset_duration_s**2)[:, None] * self.offset_w
        return com, vel, acc

    def frames_at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Path tangent and normal (N, 2) at arc length s."""
        return self.path.frames(s)
