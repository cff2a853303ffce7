"""Saddle frame (Appendix A, eq. 1), potential (eqs. 2-4): closed forms, invariances, finite differences."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reference import (
    GRAVITY_MPS2,
    GeometryError,
    InvalidParameterError,
    pendulum_height,
    potential,
    potential_gradient,
    saddle_frame,
    saddle_point_appendix_a,
    ss_to_ts,
    ts_to_ss,
)

coord = st.floats(-1.0, 1.0, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)


def _rigid(points, yaw, shift):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.atleast_2d(points) @ np.array([[c, s], [-s, c]]) + shift


def test_side_by_side_ss_equals_ts():
    """Feet side by side about the origin, equal legs: lambda = 0, saddle at the origin, SS = TS."""
    frame = saddle_frame([0.0, 0.1], [0.0, -0.1], 1.0, 1.0)
    assert frame.lambda_rad == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(frame.origin_w, [0.0, 0.0], atol=1e-15)
    pts = np.random.default_rng(0).uniform(-0.5, 0.5, (50, 2))
    np.testing.assert_allclose(ts_to_ss(pts, frame), pts, atol=1e-15)


def test_notes_check_case_corrected_sign():
    """NOTES.md: CoPs (0, -0.05), (0.6, 0.05), equal legs: corrected y_S0 = 0 (printed form gives -0.1)."""
    x0, y0, _ = saddle_point_appendix_a([0.6, 0.05], [0.0, -0.05], 1.0, 1.0)
    assert (x0, y0) == pytest.approx((0.3, 0.0), abs=1e-12)
    frame = saddle_frame([0.6, 0.05], [0.0, -0.05], 1.0, 1.0)
    np.testing.assert_allclose(frame.origin_w, [0.3, 0.0], atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    xl=coord, xr=coord, yl=st.floats(0.05, 0.4), yr=st.floats(-0.4, -0.05),
    hl=st.floats(0.8, 1.0), hr=st.floats(0.8, 1.0),
)
def test_appendix_a_equals_geometric_saddle(xl, xr, yl, yr, hl, hr):
    """(A.3)-(A.5) with the corrected sign = radical axis on the CoP segment; lambda = atan(m_perp)."""
    if abs(xl - xr) < 1e-3:
        return
    try:
        frame = saddle_frame([xl, yl], [xr, yr], hl, hr)
    except GeometryError:
        return
    x0, y0, m_perp = saddle_point_appendix_a([xl, yl], [xr, yr], hl, hr)
    np.testing.assert_allclose(frame.origin_w, [x0, y0], atol=1e-9 * (1 + abs(m_perp)))
    assert frame.lambda_rad == pytest.approx(math.atan(m_perp), abs=1e-12)
    # equal pendulum heights at the saddle point (A.2)
    h_l = pendulum_height(frame.origin_w, [xl, yl], hl)[0]
    h_r = pendulum_height(frame.origin_w, [xr, yr], hr)[0]
    assert h_l == pytest.approx(h_r, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(x=coord, y=coord, yaw=angle, dh=st.floats(0.002, 0.02))
def test_saddle_moves_toward_shorter_leg(x, y, yaw, dh):
    """Equal legs: midpoint. Shorter left leg: saddle closer to the left CoP (and vice versa)."""
    left = _rigid([0.1, 0.1], yaw, [x, y])[0]
    right = _rigid([-0.1, -0.1], yaw, [x, y])[0]
    mid = 0.5 * (left + right)
    np.testing.assert_allclose(saddle_frame(left, right, 0.9, 0.9).origin_w, mid, atol=1e-12)
    shorter_left = saddle_frame(left, right, 0.9 - dh, 0.9).origin_w
    shorter_right = saddle_frame(left, right, 0.9, 0.9 - dh).origin_w
    assert np.linalg.norm(shorter_left - left) < np.linalg.norm(mid - left)
    assert np.linalg.norm(shorter_right - right) < np.linalg.norm(mid - right)


@settings(max_examples=40, deadline=None)
@given(x=coord, y=coord, yaw=angle, hl=st.floats(0.88, 0.92), hr=st.floats(0.88, 0.92))
def test_transform_round_trip_and_cops_on_y_axis(x, y, yaw, hl, hr):
    left = _rigid([0.2, 0.09], yaw, [x, y])[0]
    right = _rigid([-0.05, -0.09], yaw, [x, y])[0]
    frame = saddle_frame(left, right, hl, hr)
    pts = np.random.default_rng(1).uniform(-1, 1, (20, 2))
    np.testing.assert_allclose(ss_to_ts(ts_to_ss(pts, frame), frame), pts, atol=1e-12)
    cops_ss = ts_to_ss(np.vstack([left, right]), frame)
    np.testing.assert_allclose(cops_ss[:, 0], 0.0, atol=1e-12)
    assert cops_ss[0, 1] > 0 > cops_ss[1, 1]
    np.testing.assert_allclose(cops_ss, np.vstack([frame.cop_left_ss, frame.cop_right_ss]), atol=1e-12)


COPS = (np.array([0.15, 0.09]), np.array([-0.1, -0.08]))


@pytest.mark.parametrize("legs", [(0.9, 0.9), (0.88, 0.9)])
def test_gradient_matches_central_differences_both_sides(legs):
    """grad U (eq. 4) = central FD of U (eq. 2) on each side of the saddle line; FD error O(h^2) ~ 1e-6."""
    rng = np.random.default_rng(2)
    frame = saddle_frame(*COPS, *legs)
    side = rng.choice([-1, 1], 40) * rng.uniform(0.01, 0.1, 40)
    pts_ss = np.column_stack([rng.uniform(-0.2, 0.2, 40), side])
    pts = ss_to_ts(pts_ss, frame)
    grad = potential_gradient(pts, *COPS, *legs, 80.0)
    h = 1e-5
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        fd = (potential(pts + e, *COPS, *legs, 80.0) - potential(pts - e, *COPS, *legs, 80.0)) / (2 * h)
        np.testing.assert_allclose(grad[:, k], fd, rtol=1e-6, atol=1e-5)
    # force points from the active pendulum's CoP outward (gravity pulls away from the top): F . (x - cop) > 0
    force = -grad
    left_side = pts_ss[:, 1] >= 0
    rel = np.where(left_side[:, None], pts - COPS[0], pts - COPS[1])
    assert np.all(np.sum(force * rel, axis=1) > 0)


@pytest.mark.parametrize("legs", [(0.9, 0.9), (0.88, 0.9)])
def test_potential_continuous_across_saddle_line(legs):
    frame = saddle_frame(*COPS, *legs)
    xs = np.linspace(-0.3, 0.3, 25)
    eps = 1e-9
    above = potential(ss_to_ts(np.column_stack([xs, np.full(25, eps)]), frame), *COPS, *legs, 80.0)
    below = potential(ss_to_ts(np.column_stack([xs, np.full(25, -eps)]), frame), *COPS, *legs, 80.0)
    # |dU/dy| <= M g * 0.5 m / 0.8 m, so a 2e-9 m gap moves U by < 1e-8 J
    np.testing.assert_allclose(above, below, atol=1e-8)


def test_potential_closed_form_over_the_cop():
    """Directly above the left CoP, U = M g h_LF."""
    u = potential(COPS[0], *COPS, 0.9, 0.9, 80.0, GRAVITY_MPS2)
    assert u[0] == pytest.approx(80.0 * GRAVITY_MPS2 * 0.9, rel=1e-14)


@settings(max_examples=40, deadline=None)
@given(x=coord, y=coord, yaw=angle, px=st.floats(-0.2, 0.2), py=st.floats(-0.15, 0.15))
def test_potential_invariant_under_rigid_motion(x, y, yaw, px, py):
    legs = (0.88, 0.92)
    u0 = potential([px, py], *COPS, *legs, 70.0)
    moved = [_rigid(c, yaw, [x, y])[0] for c in COPS]
    u1 = potential(_rigid([px, py], yaw, [x, y]), *moved, *legs, 70.0)
    np.testing.assert_allclose(u1, u0, rtol=1e-12)


def test_bad_inputs_raise_named_errors():
    with pytest.raises(GeometryError, match="coincide"):
        saddle_frame([0, 0], [0, 0], 1, 1)
    with pytest.raises(InvalidParameterError, match="leg_length_left_m"):
        saddle_frame([0, 0.1], [0, -0.1], -1.0, 1.0)
    with pytest.raises(InvalidParameterError, match="cop_left_w"):
        saddle_frame([0, math.nan], [0, -0.1], 1.0, 1.0)
    with pytest.raises(GeometryError, match=r"too short|outside"):
        saddle_frame([0, 1.0], [0, -1.0], 0.5, 0.5)
    with pytest.raises(GeometryError, match="out of reach"):
        pendulum_height([[2.0, 0.0]], [0.0, 0.0], 1.0)
    with pytest.raises(InvalidParameterError, match="mass_kg"):
        potential([0, 0], *COPS, 0.9, 0.9, 0.0)
    with pytest.raises(GeometryError, match="outside the CoP segment"):
        saddle_frame(*COPS, 0.8, 0.95)
    with pytest.raises(GeometryError, match="singular"):
        saddle_point_appendix_a([0.0, 0.1], [0.0, -0.1], 1.0, 1.0)
