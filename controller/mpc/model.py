"""Linear inverted pendulum (LIP) in x and y with a piecewise-constant ZMP, discretised exactly.

Continuous model per axis: c_ddot = omega^2 (c - p), p the ZMP, omega^2 = (g + z_ddot)/z scheduled from the
plan's CoM height. With p held constant over an interval of length h the matrix exponential of
[[0, 1], [omega^2, 0]] gives, exactly,

    c(h)     = p + (c0 - p) cosh(omega h) + c_dot0 / omega sinh(omega h)
    c_dot(h) = (c0 - p) omega sinh(omega h) + c_dot0 cosh(omega h)

The XCoM (Hof) / DCM is xi = c + c_dot / omega (``reference.bos.xcom``); it obeys xi_dot = omega (xi - p).
The coefficients are written once (``lip_coefficients``) and used both with numpy floats and with CasADi
symbols (the QP's transition map), so the QP and the simulator cannot disagree; the flow itself is
evaluated by one function, :func:`lip_flow` (the rollout, ``MpcSolution.com_reference_at`` and the walk's
per-tick CoM references all call it).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

__all__ = ["lip_coefficients", "lip_flow", "lip_rollout", "lip_transition", "project_into_polygons"]


def lip_coefficients(omega: Any, h: Any, *, symbolic: bool = False) -> tuple[Any, Any, Any, Any]:
    """Entries of the exact one-interval LIP map per axis: x+ = A x + B p, x = (c, c_dot).

    Args:
        omega: natural frequency [rad/s] (float, array or CasADi SX).
        h: interval length [s].
        symbolic: use CasADi's cosh/sinh (for SX arguments).

    Returns:
        (ch, sh_over_omega, omega_sh, one_minus_ch) so that
        A = [[ch, sh/omega], [omega sh, ch]] and B = [1 - ch, -omega sh].
    """
    cosh, sinh = (ca.cosh, ca.sinh) if symbolic else (np.cosh, np.sinh)
    ch = cosh(omega * h)
    sh = sinh(omega * h)
    return ch, sh / omega, omega * sh, 1.0 - ch


def lip_transition(omega: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis exact map: returns A (2, 2), B (2,) with (c, c_dot)+ = A (c, c_dot) + B p."""
    ch, sh_w, w_sh, one_m_ch = lip_coefficients(float(omega), float(h))
    return np.array([[ch, sh_w], [w_sh, ch]]), np.array([one_m_ch, -w_sh])


def lip_flow(
    com_pos_w: np.ndarray, com_vel_w: np.ndarray, zmp_w: np.ndarray, omega: float | np.ndarray,
    h: float | np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact LIP solution after time ``h`` [s] with a constant ZMP (x and y at once), the one flow:

        c(h) = p + (c0 - p) cosh(omega h) + c_dot0 sinh(omega h) / omega
        c_dot(h) = (c0 - p) omega sinh(omega h) + c_dot0 cosh(omega h),   c_ddot = omega^2 (c - p)

    Args:
        com_pos_w, com_vel_w: CoM position [m] and velocity [m/s], shape (2,) or (N, 2).
        zmp_w: the constant ZMP [m], shape (2,) or (N, 2).
        omega: natural frequency [rad/s]; scalar or (N,).
        h: elapsed time(s) [s]; scalar or (N,) (broadcast with ``omega``).

    Returns:
        position, velocity, acceleration, each (2,) or (N, 2).
    """
    omega_arr = np.asarray(omega, dtype=float)[..., None]
    ch, sh_w, w_sh, _ = lip_coefficients(omega_arr, np.asarray(h, dtype=float)[..., None])
    zmp = np.asarray(zmp_w, dtype=float)
    d = np.asarray(com_pos_w, dtype=float) - zmp
    v = np.asarray(com_vel_w, dtype=float)
    pos = zmp + d * ch + v * sh_w
    return pos, d * w_sh + v * ch, omega_arr**2 * (pos - zmp)


def lip_rollout(
    com_pos_w: np.ndarray, com_vel_w: np.ndarray, zmp_w: np.ndarray, omega: np.ndarray, h_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Exact LIP states at K+1 knots from (c, c_dot) with ZMP ``zmp_w[k]`` held for ``h_s[k]`` [s]
    (:func:`lip_flow` interval by interval).

    Args:
        com_pos_w, com_vel_w: initial CoM position [m] / velocity [m/s] (2,).
        zmp_w: ZMP per interval (K, 2) [m]; omega: frequency per interval (K,) [rad/s]; h_s: durations (K,).

    Returns:
        positions (K+1, 2) [m], velocities (K+1, 2) [m/s].
    """
    n = zmp_w.shape[0]
    pos = np.empty((n + 1, 2))
    vel = np.empty((n + 1, 2))
    pos[0], vel[0] = com_pos_w, com_vel_w
    for k in range(n):
        pos[k + 1], vel[k + 1], _ = lip_flow(pos[k], vel[k], zmp_w[k], omega[k], h_s[k])
    return pos, vel


def project_into_polygons(
    points_w: np.ndarray, a: np.ndarray, b: np.ndarray, interior_w: np.ndarray
) -> np.ndarray:
    """Pull each point into its polygon {p : a p <= b} along the segment to an interior point.

    Used to remove the solver's tolerance-level ZMP violations (and to keep a ZMP that the soft
    constraint let out physically possible). A point already inside, or whose ``interior_w`` is not
    strictly inside, is returned unchanged.

    Args:
        points_w: (K, 2) [m]; a: (K, R, 2) unit normals; b: (K, R) [m]; interior_w: (K, 2) [m].
    """
    g_pt = np.einsum("krj,kj->kr", a, points_w) - b  # > 0: violated
    out = points_w.copy()
    if not (g_pt > 0.0).any():
        return out
    g_in = np.einsum("krj,kj->kr", a, interior_w) - b
    need = np.any(g_pt > 0.0, axis=1) & np.all(g_in < 0.0, axis=1)
    for k in np.flatnonzero(need):
        viol = g_pt[k] > 0.0
        lam = np.max(g_pt[k, viol] / (g_pt[k, viol] - g_in[k, viol]))
        out[k] = points_w[k] + min(lam * (1.0 + 1e-12), 1.0) * (interior_w[k] - points_w[k])
    return out
