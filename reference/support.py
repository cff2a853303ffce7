"""ZMP support polygon: sole rectangles and the convex hull of the feet in contact, as half-planes."""

from __future__ import annotations

import numpy as np

from reference.errors import InvalidParameterError

__all__ = ["convex_hull", "halfplanes_to_polygon", "hull_halfplanes", "sole_corners"]


def sole_corners(center_w: np.ndarray, yaw_rad: float, length_m: float, width_m: float) -> np.ndarray:
    """Corners (4, 2) in TS [m] of a sole rectangle centred at center_w (x, y), rotated by yaw_rad."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float) * [0.5 * length_m, 0.5 * width_m]
    return np.asarray(center_w, dtype=float)[:2] + half @ np.array([[c, s], [-s, c]])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain) of points (M, 2), collinear points removed."""
    pts = sorted(map(tuple, np.asarray(points, dtype=float)))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def hull_halfplanes(points: np.ndarray, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Convex hull of points as ``A x <= b`` with unit-norm rows, padded to n_rows by repeating rows.

    ``b - A x`` is the distance to each edge line; its minimum is the distance to the border inside.

    Raises:
        InvalidParameterError: if the hull has more edges than n_rows.
    """
    hull = convex_hull(points)
    edges = np.roll(hull, -1, axis=0) - hull
    if len(hull) > n_rows:
        raise InvalidParameterError(
            "n_rows", n_rows, f"an integer >= {len(hull)} (edges of the support hull)"
        )
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offsets = np.sum(normals * hull, axis=1)
    idx = np.arange(n_rows) % len(hull)
    return normals[idx], offsets[idx]


def halfplanes_to_polygon(A: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Vertices (M, 2), counter-clockwise, of the bounded convex polygon ``{x : A x <= b}`` (for drawing).

    The inverse of :func:`hull_halfplanes`: rows with ``A = 0`` (padding) are ignored; the vertices are the
    pairwise line intersections that satisfy every half-plane to ``tol`` (relative), ordered by
    :func:`convex_hull`. Returns an empty (0, 2) array when fewer than three such points exist.
    """
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float)
    keep = np.linalg.norm(A, axis=1) > 1e-12
    A, b = A[keep], b[keep]
    i, j = np.triu_indices(len(A), k=1)
    M = np.stack([A[i], A[j]], axis=1)  # (P, 2, 2)
    det = np.linalg.det(M)
    ok = np.abs(det) > 1e-12
    if not np.any(ok):
        return np.zeros((0, 2))
    x = np.linalg.solve(M[ok], np.stack([b[i[ok]], b[j[ok]]], axis=1)[..., None])[..., 0]
    inside = np.all(x @ A.T <= b + tol * (1.0 + np.abs(b)), axis=1)
    pts = x[inside]
    if len(pts) < 3:
        return np.zeros((0, 2))
    return convex_hull(np.unique(np.round(pts, 12), axis=0))
