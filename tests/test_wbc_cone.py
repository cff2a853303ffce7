"""Contact wrench cone of a rectangular sole = the wrenches four corner friction pyramids can produce."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from controller.wbc.cone import cone_violation, rectangle_wrench_cone
from reference.errors import InvalidParameterError


def _corner_generators(half_x: float, half_y: float, mu: float, center: np.ndarray) -> np.ndarray:
    """(6, 16) wrenches about the sole origin of the 4 edges of each corner's pyramid |fx|, |fy| <= mu fz."""
    cols = []
    for sx in (1, -1):
        for sy in (1, -1):
            p = center + np.array([sx * half_x, sy * half_y, 0.0])
            for fx, fy in ((mu, mu), (-mu, mu), (mu, -mu), (-mu, -mu)):
                f = np.array([fx, fy, 1.0])
                cols.append(np.concatenate((f, np.cross(p, f))))
    return np.array(cols).T


def _generated_by_corners(gen: np.ndarray, wrench: np.ndarray) -> bool:
    """LP feasibility: wrench = gen @ lam with lam >= 0."""
    res = linprog(np.zeros(gen.shape[1]), A_eq=gen, b_eq=wrench, bounds=(0, None), method="highs")
    return res.status == 0


sizes = st.floats(0.03, 0.15)
mus = st.floats(0.2, 1.0)
offsets = st.floats(-0.02, 0.02)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(sizes, sizes, mus, offsets, offsets, st.floats(-0.01, 0.0), st.integers(0, 2**31 - 1))
def test_cone_equals_span_of_corner_pyramids(hx, hy, mu, cx, cy, cz, seed):
    """U w <= 0 exactly for the positive combinations of the corner pyramids' edges (Caron et al. 2015)."""
    rng = np.random.default_rng(seed)
    center = np.array([cx, cy, cz])
    u_mat = rectangle_wrench_cone(hx, hy, mu, center_offset_m=center)
    gen = _corner_generators(hx, hy, mu, center)
    # inside: random non-negative combinations
    for _ in range(5):
        w = gen @ rng.exponential(size=gen.shape[1])
        assert cone_violation(u_mat, w) <= 1e-9 * np.linalg.norm(w)
    # random wrenches with fz > 0: the two membership tests agree (boundary cases skipped)
    for _ in range(10):
        w = rng.normal(size=6) * np.array([0.5, 0.5, 0.0, hy, hx, 0.05])
        w[2] = 1.0
        margin = float(np.max(u_mat @ w))
        if abs(margin) < 1e-6:
            continue
        assert (margin < 0) == _generated_by_corners(gen, w)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(sizes, sizes, mus, st.floats(0.0, 0.02))
def test_cop_and_friction_bounds_of_the_cone(hx, hy, mu, margin):
    """A pure normal force is inside iff its CoP is in the rectangle shrunk by the margin; friction at mu."""
    if margin >= min(hx, hy):
        return
    u_mat = rectangle_wrench_cone(hx, hy, mu, cop_margin_m=margin)
    fz = 100.0
    for px, py, inside in (
        (hx - margin - 1e-4, 0.0, True),
        (hx - margin + 1e-4, 0.0, False),
        (0.0, -(hy - margin) + 1e-4, True),
        (0.0, -(hy - margin) - 1e-4, False),
    ):
        w = np.array([0.0, 0.0, fz, py * fz, -px * fz, 0.0])  # torque of fz at (px, py)
        assert (cone_violation(u_mat, w) == 0.0) == inside
    assert cone_violation(u_mat, np.array([0.99 * mu * fz, 0, fz, 0, 0, 0])) == 0.0
    assert cone_violation(u_mat, np.array([0, 1.01 * mu * fz, fz, 0, 0, 0])) > 0.0
    assert cone_violation(u_mat, np.array([0, 0, -1.0, 0, 0, 0])) > 0.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"half_length_m": 0.0}, "half_length_m"),
        ({"half_width_m": -0.1}, "half_width_m"),
        ({"friction_coefficient": float("nan")}, "friction_coefficient"),
        ({"cop_margin_m": 0.07}, "cop_margin_m"),
        ({"center_offset_m": (0.0,)}, "center_offset_m"),
        ({"center_offset_m": (0.0, float("inf"))}, "center_offset_m"),
    ],
)
def test_cone_rejects_bad_input(kwargs, name):
    args = {"half_length_m": 0.1, "half_width_m": 0.065, "friction_coefficient": 0.5} | kwargs
    extra = {k: args.pop(k) for k in ("cop_margin_m", "center_offset_m") if k in args}
    with pytest.raises(InvalidParameterError) as err:
        rectangle_wrench_cone(
            args["half_length_m"], args["half_width_m"], args["friction_coefficient"], **extra
        )
    assert err.value.name == name
