"""Static Ruiz equilibration of the whole-body QP, computed once and applied in place every tick.

OSQP's own scaling re-runs its Ruiz iterations inside every ``update(Px=..., Ax=...)`` (unscale, update,
rescale), which costs as much as the factorisation on this problem. The QP's magnitudes (masses, lever
arms, gains) do not change from tick to tick, so one equilibration at start-up serves all ticks: with
``D`` (variables), ``E`` (constraints) and cost factor ``c``

    P~ = c D P D,  q~ = c D q,  A~ = E A D,  l~ = E l,  u~ = E u,  and  x = D x~.

The per-entry factors of the fixed CSC pattern are precomputed, so scaling costs two vector products.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["QpScaling", "ruiz_scaling"]

_MIN_NORM = 1e-4
_MAX_FACTOR = 1e4


@dataclass(frozen=True)
class QpScaling:
    """Diagonal scaling ``D`` (n,), ``E`` (m,) and cost factor ``c`` of a QP."""

    d: np.ndarray
    e: np.ndarray
    c: float

    def entry_factors(
        self, p_rows: np.ndarray, p_cols: np.ndarray, a_rows: np.ndarray, a_cols: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Factors multiplying the stored entries of P and A (same order as the entries)."""
        return self.c * self.d[p_rows] * self.d[p_cols], self.e[a_rows] * self.d[a_cols]


def _inv_sqrt_norm(norms: np.ndarray) -> np.ndarray:
    norms = np.where(norms < _MIN_NORM, 1.0, norms)
    return np.clip(1.0 / np.sqrt(norms), 1.0 / _MAX_FACTOR, _MAX_FACTOR)


def ruiz_scaling(p_full: np.ndarray, q: np.ndarray, a: np.ndarray, *, iterations: int = 15) -> QpScaling:
    """Ruiz equilibration of the KKT matrix ``[[P, A^T], [A, 0]]`` (infinity norms), then a cost factor.

    Args:
        p_full: (n, n) symmetric cost matrix (both triangles).
        q: (n,) linear cost.
        a: (m, n) constraint matrix.
        iterations: Ruiz passes.
    """
    n, m = p_full.shape[0], a.shape[0]
    d, e = np.ones(n), np.ones(m)
    p, aa = np.abs(p_full).copy(), np.abs(a).copy()
    for _ in range(iterations):
        col_norm = np.maximum(p.max(axis=0), aa.max(axis=0) if m else 0.0)
        row_norm = aa.max(axis=1) if n else np.zeros(m)
        dd, de = _inv_sqrt_norm(col_norm), _inv_sqrt_norm(row_norm)
        d *= dd
        e *= de
        p = dd[:, None] * p * dd[None, :]
        aa = de[:, None] * aa * dd[None, :]
    mean_p = float(np.mean(p.max(axis=0)))
    q_norm = float(np.max(np.abs(d * q))) if n else 0.0
    c = 1.0 / max(mean_p, q_norm, _MIN_NORM)
    c = float(np.clip(c, 1.0 / _MAX_FACTOR, _MAX_FACTOR))
    return QpScaling(d=d, e=e, c=c)
