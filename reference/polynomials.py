"""Smooth time profiles with exact derivatives: quintic smoothstep, its integral, quintic Hermite.

Array forms. The planner builds its quintics here (:func:`quintic_coefficients`); the per-sample kernels
(reference._kernels) evaluate the same profiles one scalar at a time, and the tests check them against these.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "quintic_coefficients",
    "quintic_eval",
    "smoothstep5",
    "smoothstep5_integral",
]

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
