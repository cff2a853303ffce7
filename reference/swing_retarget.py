"""Swing retargeting: the rest of a swing re-planned when its touchdown moves mid-swing.

The plan's swing (eq. 7 progress plus the clearance profile, :mod:`reference.swing`) goes from lift-off to
a touchdown fixed when the plan was made. When the touchdown moves (an adapted footstep) while the foot is
in the air, :func:`retarget_swing` plans the remaining motion from the foot's state at the switch time t_s
(position, velocity and acceleration: the current reference, or the measured foot) to the new touchdown:

- horizontally (x, y) and in yaw: one quintic per axis from (p_s, v_s, a_s) at t_s to (p_td, 0, 0) at
  t_td, so the trajectory is C2 at the switch and lands with zero velocity and acceleration;
- vertically: z(t) = z_td + z_c(t) + e(t), with z_c the clearance profile of :func:`reference.swing.
  clearance_profile` over [t_lo, t_td] (the new touchdown time if the timing changed) and e a quintic that
  takes the start error (z_s - z_td - z_c(t_s), and its rates) to (0, 0, 0) at t_td. Started from the
  plan's own swing state with unchanged timing, e = 0 and the height profile, hence the clearance, is the
  plan's exactly; otherwise the correction fades out by touchdown, where z = z_td with zero velocity and
  acceleration;
- optionally (``travel_clearance_m`` h_t > 0; 0 here, 0.02 m in the walk's
  ``StepAdaptationConfig.travel_clearance_m``) a travel clearance on top,
  z_t = r(sigma) (1 - z_c / H) h_t (1 - exp(-|d|^2 / s_t^2)), d the horizontal distance still to travel,
  r the quintic smoothstep from the switch (r = r' = r'' = 0: C2 there) to the touchdown and 1 - z_c / H
  the part of the profile's peak H it is below: a footstep moved late in the swing, where the plan's
  profile is below 1.3 cm (its last 20 %), is not swept sideways along the floor, and mid-swing is kept.
  z_t >= 0, and z_t and its rates vanish as the foot arrives at rest over the target (|d|^2 ~ (t_td - t)^6).

Times are absolute [s]; positions in any fixed frame (the walk uses the world frame of the sole origins).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reference.errors import InvalidParameterError
from reference.polynomials import quintic_coefficients, quintic_eval, smoothstep5
from reference.swing import clearance_profile
from reference.validation import check_finite, check_positive

__all__ = ["MIN_RETARGET_DURATION_S", "RetargetedSwing", "SwingState", "retarget_swing"]

#: Shortest remaining swing that may be retargeted [s]: a quintic over less than this needs accelerations
#: of order (distance / T^2) that no leg gives (10 mm in 20 ms already asks about 150 m/s^2).
MIN_RETARGET_DURATION_S = 0.02


def _vec(name: str, value: object, n: int) -> np.ndarray:
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise InvalidParameterError(name, value, f"a {n}-vector")
    check_finite(name, arr)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class SwingState:
    """A swing foot's state at one instant: sole position (3,) [m], velocity [m/s], acceleration
    [m/s^2], and yaw [rad], yaw rate [rad/s], yaw acceleration [rad/s^2] about z."""

    pos_w: np.ndarray
    vel_w: np.ndarray
    acc_w: np.ndarray
    yaw_rad: float = 0.0
    yaw_rate_rps: float = 0.0
    yaw_acc_rps2: float = 0.0

    def __post_init__(self) -> None:
        for name in ("pos_w", "vel_w", "acc_w"):
            object.__setattr__(self, name, _vec(name, getattr(self, name), 3))
        for name in ("yaw_rad", "yaw_rate_rps", "yaw_acc_rps2"):
            check_finite(name, getattr(self, name))


@dataclass(frozen=True, eq=False)
class RetargetedSwing:
    """The rest of a retargeted swing on [t_switch_s, t_touchdown_s] (see the module docstring).

    Attributes:
        t_switch_s, t_liftoff_s, t_touchdown_s: switch, lift-off and (new) touchdown times [s].
        target_w: touchdown sole position (3,) [m]; target_yaw_rad: touchdown yaw [rad] (unwrapped
            toward the start yaw).
        swing_height_m: peak of the clearance profile over [t_liftoff_s, t_touchdown_s] [m].
        coeffs: quintic coefficients (4, 6) in the time since the switch [s]: x, y, yaw, and the height
            correction e.
        travel_clearance_m: the height h_t [m] added for the horizontal distance still to travel,
            z_t = r (1 - z_c / H) h_t (1 - exp(-|d|^2 / s_t^2)) with d = p_xy(t) - target_xy, r a quintic
            smoothstep 0 -> 1 from the switch to the touchdown, z_c the plan's clearance profile and H its
            peak (:meth:`_travel`; 0: none, the swing as before).
        travel_scale_m: that distance scale s_t [m] (> 0).
    """

    t_switch_s: float
    t_liftoff_s: float
    t_touchdown_s: float
    target_w: np.ndarray
    target_yaw_rad: float
    swing_height_m: float
    coeffs: np.ndarray
    travel_clearance_m: float = 0.0
    travel_scale_m: float = 0.1

    def _travel(self, t: np.ndarray, pos: np.ndarray, vel: np.ndarray, acc: np.ndarray,
                clearance: tuple[np.ndarray, np.ndarray, np.ndarray]
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The travel clearance z_t [m] and its first two time derivatives at times ``t`` (N,) [s] with the
        horizontal states ``pos``, ``vel``, ``acc`` (N, 2) and the plan's clearance profile z_c and its
        rates there (``clearance``): z_t = r(sigma) (1 - z_c / H) h (1 - exp(-q / s^2)), q = |d|^2,
        d = p_xy - target_xy, H the profile's peak, r the quintic smoothstep of sigma = (t - t_switch) /
        (t_td - t_switch) (r, r', r'' = 0 at the switch: the swing there is unchanged, C2). The factor
        1 - z_c / H in [0, 1] leaves mid-swing (z_c = H) as planned and lifts where the profile is low;
        z_t >= 0, and z_t and its rates -> 0 as the foot arrives at rest over the target."""
        d = pos - self.target_w[:2]
        s2 = self.travel_scale_m**2
        q = np.einsum("ij,ij->i", d, d)
        dq = 2.0 * np.einsum("ij,ij->i", d, vel)
        ddq = 2.0 * (np.einsum("ij,ij->i", vel, vel) + np.einsum("ij,ij->i", d, acc))
        g = self.travel_clearance_m * np.exp(-q / s2)
        lift, dlift, ddlift = self.travel_clearance_m - g, g * dq / s2, g * (ddq / s2 - dq * dq / (s2 * s2))
        span = self.t_touchdown_s - self.t_switch_s
        r, dr, ddr = smoothstep5((t - self.t_switch_s) / span)
        dr, ddr = dr / span, ddr / span**2
        if self.swing_height_m > 0.0:  # w = r (1 - z_c / H)
            zc, dzc, ddzc = (c / self.swing_height_m for c in clearance)
            u = 1.0 - zc
            r, dr, ddr = r * u, dr * u - r * dzc, ddr * u - 2.0 * dr * dzc - r * ddzc
        return r * lift, dr * lift + r * dlift, ddr * lift + 2.0 * dr * dlift + r * ddlift

    def _clearance(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Clearance z_c(t) [m] and its first two time derivatives over [t_lo, t_td]."""
        span = self.t_touchdown_s - self.t_liftoff_s
        z, dz, ddz = clearance_profile((t - self.t_liftoff_s) / span, self.swing_height_m)
        return z, dz / span, ddz / span**2

    def sample(self, t_s: float | np.ndarray) -> tuple[np.ndarray, ...]:
        """Position, velocity, acceleration (N, 3) and yaw, yaw rate, yaw acceleration (N,) at t_s [s],
        clamped to [t_switch_s, t_touchdown_s] (after touchdown: the target at rest)."""
        t = np.clip(np.atleast_1d(np.asarray(t_s, dtype=float)), self.t_switch_s, self.t_touchdown_s)
        h = t - self.t_switch_s
        n = t.shape[0]
        pos, vel, acc = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        for axis in (0, 1):
            pos[:, axis], vel[:, axis], acc[:, axis] = quintic_eval(self.coeffs[axis], h)
        zc, dzc, ddzc = self._clearance(t)
        e, de, dde = quintic_eval(self.coeffs[3], h)
        pos[:, 2] = self.target_w[2] + zc + e
        vel[:, 2] = dzc + de
        acc[:, 2] = ddzc + dde
        if self.travel_clearance_m > 0.0:
            zt, dzt, ddzt = self._travel(t, pos[:, :2], vel[:, :2], acc[:, :2], (zc, dzc, ddzc))
            pos[:, 2] += zt
            vel[:, 2] += dzt
            acc[:, 2] += ddzt
        yaw, yaw_rate, yaw_acc = quintic_eval(self.coeffs[2], h)
        return pos, vel, acc, yaw, yaw_rate, yaw_acc


def retarget_swing(
    state: SwingState,
    *,
    t_switch_s: float,
    t_liftoff_s: float,
    t_touchdown_s: float,
    target_w: np.ndarray,
    target_yaw_rad: float,
    swing_height_m: float,
    travel_clearance_m: float = 0.0,
    travel_scale_m: float = 0.1,
) -> RetargetedSwing:
    """Re-plan the rest of a swing from ``state`` at ``t_switch_s`` to the touchdown ``target_w``.

    Args:
        state: the swing foot at the switch (the current reference, or the measured foot).
        t_switch_s: switch time [s], in [t_liftoff_s, t_touchdown_s - MIN_RETARGET_DURATION_S].
        t_liftoff_s: the swing's lift-off time [s] (the clearance profile starts there).
        t_touchdown_s: touchdown time [s] (the plan's, or a new one).
        target_w: touchdown sole position (3,) [m], on the ground (its z is the ground height).
        target_yaw_rad: touchdown yaw [rad].
        swing_height_m: the clearance profile's peak [m] (the plan's ``GaitRequest.swing_height_m``).
        travel_clearance_m, travel_scale_m: the height added for the horizontal distance still to travel
            and its distance scale [m] (:class:`RetargetedSwing`; 0: none).

    Raises:
        InvalidParameterError: non-finite input, or a switch outside the swing or too close to touchdown.
    """
    if not isinstance(state, SwingState):
        raise InvalidParameterError("state", state, "a SwingState")
    for name, value in (("t_switch_s", t_switch_s), ("t_liftoff_s", t_liftoff_s),
                        ("t_touchdown_s", t_touchdown_s), ("target_yaw_rad", target_yaw_rad)):
        check_finite(name, value)
    check_positive("swing_height_m", swing_height_m, allow_zero=True)
    check_positive("travel_clearance_m", travel_clearance_m, allow_zero=True)
    check_positive("travel_scale_m", travel_scale_m)
    target = _vec("target_w", target_w, 3)
    if not t_liftoff_s <= t_switch_s:
        raise InvalidParameterError("t_switch_s", t_switch_s, f">= the lift-off time {t_liftoff_s} s")
    remaining = t_touchdown_s - t_switch_s
    if remaining < MIN_RETARGET_DURATION_S:
        raise InvalidParameterError(
            "t_touchdown_s", t_touchdown_s,
            f"at least {MIN_RETARGET_DURATION_S} s after the switch at {t_switch_s} s",
        )
    # The target yaw unwrapped to the start yaw's branch, so the foot turns the short way.
    yaw_td = state.yaw_rad + math.remainder(float(target_yaw_rad) - state.yaw_rad, 2.0 * math.pi)
    swing = RetargetedSwing(
        t_switch_s=float(t_switch_s), t_liftoff_s=float(t_liftoff_s), t_touchdown_s=float(t_touchdown_s),
        target_w=target, target_yaw_rad=yaw_td, swing_height_m=float(swing_height_m),
        coeffs=np.zeros((4, 6)), travel_clearance_m=float(travel_clearance_m),
        travel_scale_m=float(travel_scale_m),
    )
    zc, dzc, ddzc = swing._clearance(np.array([float(t_switch_s)]))
    p, v, a = state.pos_w, state.vel_w, state.acc_w
    coeffs = np.array([
        quintic_coefficients(p[0], v[0], a[0], target[0], 0.0, 0.0, remaining),
        quintic_coefficients(p[1], v[1], a[1], target[1], 0.0, 0.0, remaining),
        quintic_coefficients(state.yaw_rad, state.yaw_rate_rps, state.yaw_acc_rps2, yaw_td, 0.0, 0.0,
                             remaining),
        quintic_coefficients(p[2] - target[2] - zc[0], v[2] - dzc[0], a[2] - ddzc[0], 0.0, 0.0, 0.0,
                             remaining),
    ])
    coeffs.setflags(write=False)
    object.__setattr__(swing, "coeffs", coeffs)
    return swing
