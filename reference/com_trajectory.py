"""Horizontal CoM reference, eq. (5), generalised to start/stop, turning and side-stepping.

In steady straight walking this is exactly eq. (5): x = v t along the walking direction and
y = A_y cos(omega t + phi), omega = pi omega_step, with the apex over each stance foot at mid single
support and the saddle crossing (y = 0) at mid double support. The generalisations, all C2:

- a walking path with heading psi(s) = psi0 + kappa s (kappa = turn_rate / v, constant curvature) and a
  side-stepping offset l(s) = (v_lat / v) s along the path normal n(s); eq. (5)'s y is measured along n;
- progress s(t): a speed given at the mid double supports (knots one step period T apart, the first in
  the initial double support half a double support before the first lift-off) and a quintic smoothstep
  between two knots (:func:`progress_knot_speeds_mps`): 0 at the first knot, v_j = v min(1, j / N_up,
  (n - j) / N_down) at knot j, 0 at knot n. The footstep j is v_j T ahead of footstep j - 1 (the step
  length d_SL v_j / v, growing to d_SL over the first N_up steps and shrinking over the last N_down: the
  request's ramp steps), and between two knots the CoM covers T (v_j-1 + v_j) / 2, so it crosses every
  saddle midpoint at mid double support. N_up = N_down = 1 is one smoothstep ramp 0 -> v over the first
  step period and its mirror over the last (each covering half a step length);
- y(t): quintic from rest at the midpoint to the first apex (matching the cosine's position, velocity and
  acceleration there), the cosine between the first and last apexes, and a quintic back to rest;
- an optional initial offset (the measured CoM) blended out with a quintic smoothstep over the start;
- an optional forward lean at the start (``GaitRequest.start_liftoff_mos_m``): A B((t - t_a) / D) added to
  s(t), B(tau) = 64 tau^3 (1 - tau)^3 a bump with zero value, slope and curvature at both ends, over a window
  that ends at the second knot (the first saddle crossing), so the footsteps, the knots and everything after
  the first step are unchanged. It gives the CoM forward speed before the first lift-off, where eq. (5)'s
  start from rest has none: see :func:`reference.planner.plan`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from reference import _kernels as K
from reference.polynomials import quintic_coefficients

__all__ = ["ComTrajectory", "WalkingPath", "progress_knot_speeds_mps"]


def progress_knot_speeds_mps(speed_mps: float, n_steps: int, ramp_up_steps: int, ramp_down_steps: int
                             ) -> np.ndarray:
    """Speeds [m/s] at the n_steps + 1 progress knots (mid double supports, the first in the initial double
    support, the last in the final one): v_0 = v_n = 0 and v_j = v min(1, j / ramp_up_steps, (n - j) /
    ramp_down_steps). Step j's length is v_j T (T the step period), the n-th closing the stance; a walk too
    short for both ramps peaks below v."""
    j = np.arange(n_steps + 1, dtype=float)
    share = np.minimum(np.minimum(j / ramp_up_steps, (n_steps - j) / ramp_down_steps), 1.0)
    share[0] = share[-1] = 0.0
    return speed_mps * share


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
        knot0_s: the first progress knot [s] (mid of the initial double support's last T_ds, where the
            speed-up starts); knot_dt_s: the knot spacing, one step period [s].
        knot_speeds_mps: path speed at the knots (K,) [m/s] (:func:`progress_knot_speeds_mps`);
        knot_progress_m: arc length at the knots (K,) [m].
        y_start_coeffs, y_end_coeffs: quintics of y before the first apex / after the last one.
        first_apex_s, last_apex_s, end_s: times of the first and last apexes and of the end of motion [s].
        apex_m: signed y at the first apex (+A_y toward a left stance foot) [m].
        omega_rps: eq. (5) frequency [rad/s].
        offset_w: initial CoM offset from the nominal start (2,) [m], blended out over offset_duration_s.
        offset_duration_s: blending time of the offset [s].
        lean_m: height A of the start's forward lean along the path [m] (0: none).
        lean_start_s, lean_duration_s: its window [t_a, t_a + D] [s].
    """

    path: WalkingPath
    speed_mps: float
    knot0_s: float
    knot_dt_s: float
    knot_speeds_mps: np.ndarray
    knot_progress_m: np.ndarray
    y_start_coeffs: np.ndarray
    y_end_coeffs: np.ndarray
    first_apex_s: float
    last_apex_s: float
    end_s: float
    apex_m: float
    omega_rps: float
    offset_w: np.ndarray
    offset_duration_s: float
    lean_m: float = 0.0
    lean_start_s: float = 0.0
    lean_duration_s: float = 1.0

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
        ramp_up_steps: int = 1,
        ramp_down_steps: int = 1,
    ) -> ComTrajectory:
        """Assemble the pieces; the first apex is at mid single support of step 1 [s]; the progress knots
        are the mid double supports (:func:`progress_knot_speeds_mps` with the ramp steps)."""
        omega = np.pi / step_period_s
        speeds = progress_knot_speeds_mps(speed_mps, n_steps, ramp_up_steps, ramp_down_steps)
        progress = np.concatenate([[0.0], np.cumsum(0.5 * step_period_s * (speeds[1:] + speeds[:-1]))])
        last_apex = first_apex_s + (n_steps - 1) * step_period_s
        apex_last = apex_m * np.cos(omega * (last_apex - first_apex_s))
        y_start = quintic_coefficients(0.0, 0.0, 0.0, apex_m, 0.0, -(omega**2) * apex_m, first_apex_s)
        y_end = quintic_coefficients(
            apex_last, 0.0, -(omega**2) * apex_last, 0.0, 0.0, 0.0, end_s - last_apex
        )
        return cls(
            path=path,
            speed_mps=speed_mps,
            knot0_s=first_apex_s - 0.5 * step_period_s,
            knot_dt_s=step_period_s,
            knot_speeds_mps=speeds,
            knot_progress_m=progress,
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
        return float(self.knot_progress_m[-1])

    @property
    def knot_times_s(self) -> np.ndarray:
        """Times of the progress knots (K,) [s]: where the path speed's smoothsteps join."""
        return self.knot0_s + self.knot_dt_s * np.arange(len(self.knot_speeds_mps))

    @cached_property
    def kernel_params(self) -> np.ndarray:
        """The trajectory packed for the compiled kernels (reference._kernels, ``P_*`` layout), built once."""
        path = self.path
        n_knots = len(self.knot_speeds_mps)
        prm = np.zeros(K.COM_PRM_SIZE + 2 * n_knots)
        prm[K.P_KNOT0], prm[K.P_KNOT_DT], prm[K.P_N_KNOTS] = self.knot0_s, self.knot_dt_s, n_knots
        prm[K.COM_PRM_SIZE:K.COM_PRM_SIZE + n_knots] = self.knot_speeds_mps
        prm[K.COM_PRM_SIZE + n_knots:] = self.knot_progress_m
        prm[K.P_FIRST_APEX], prm[K.P_LAST_APEX] = self.first_apex_s, self.last_apex_s
        prm[K.P_END] = self.end_s
        prm[K.P_APEX], prm[K.P_OMEGA] = self.apex_m, self.omega_rps
        prm[K.P_OX], prm[K.P_OY] = path.origin_w[0], path.origin_w[1]
        prm[K.P_C0], prm[K.P_S0], prm[K.P_YAW0] = np.cos(path.yaw0_rad), np.sin(path.yaw0_rad), path.yaw0_rad
        prm[K.P_CURV], prm[K.P_LAT] = path.curvature_pm, path.lateral_per_m
        prm[K.P_HAS_OFFSET] = float(np.any(self.offset_w != 0.0))
        prm[K.P_OFF_X], prm[K.P_OFF_Y] = self.offset_w[0], self.offset_w[1]
        prm[K.P_OFF_DUR] = self.offset_duration_s
        prm[K.P_Y_START:K.P_Y_START + 6] = self.y_start_coeffs
        prm[K.P_Y_END:K.P_Y_END + 6] = self.y_end_coeffs
        prm[K.P_LEAN_AMP], prm[K.P_LEAN_T0] = self.lean_m, self.lean_start_s
        prm[K.P_LEAN_DUR] = self.lean_duration_s
        return prm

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

    def progress(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Path progress s(t) [m], its speed [m/s] and acceleration [m/s^2], each (N,), at times t (N,)
        relative to t0 [s] (the knots' smoothsteps plus the start's lean)."""
        t = np.minimum(np.maximum(np.atleast_1d(np.asarray(t, dtype=float)), 0.0), self.end_s)
        out = np.empty((3, len(t)))
        K.progress_jet(np.ascontiguousarray(t), self.kernel_params, out)
        return out[0], out[1], out[2]

    def jet(self, t: np.ndarray) -> np.ndarray:
        """:meth:`evaluate` as one (3, 2, N) array [position, velocity, acceleration] x [x, y] x time, for a
        1-D float array t already clamped to [0, end_s] (internal fast path: no checks), by the compiled
        eq. (5) kernel :func:`reference._kernels.com_planar_jet`."""
        out = np.empty((3, 2, len(t)))
        K.com_planar_jet(np.ascontiguousarray(t, dtype=np.float64), self.kernel_params, out)
        return out
