"""The BoS that holds the soles (``reference.bos``, README "the soles' hull"): the convex hull of eq. 9's
superellipse and a sole rectangle about each CoP. Closed forms, the superset and Lipschitz properties of its
MoS, and its 6 rows (``bos_halfplanes_from_cops``): the hull exactly where the soles share a yaw and eq. 9
lies inside them, around it otherwise."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reference import InvalidParameterError, halfplanes_to_polygon, sole_corners
from reference.bos import (
    HULL_ROWS,
    BosParams,
    bos_halfplanes_from_cops,
    bos_hull_vertices,
    mos,
)

#: Talos' BoS: the ellipse of a = e = d_h / 2 and the 0.21 x 0.13 m soles less 1 cm a side
TALOS = BosParams(p=2.0, a_m=0.0525, e_m=0.0525, sole_length_m=0.19, sole_width_m=0.11)
EQ9 = BosParams(p=2.0, a_m=0.0525, e_m=0.0525)


def test_side_by_side_soles_give_the_rectangle_in_closed_form():
    """Feet side by side (yaw 0, CoPs at y = +-w): the hull is the rectangle |x| <= l/2,
    |y| <= w + s/2 (eq. 9's ellipse, a < l/2 and b = w + e < w + s/2, lies inside), so the MoS of a point
    inside is its distance to the nearest side, and of a point ahead of the toes minus that distance."""
    w = 0.1
    left, right = np.array([0.0, w]), np.array([0.0, -w])
    pts = np.array([[0.0, 0.0], [0.05, 0.02], [-0.08, 0.1], [0.0, 0.15], [0.15, 0.0], [0.0, -0.2]])
    want = np.array([0.095, 0.045, 0.015, 0.005, -0.055, -0.045])
    got = mos(pts, left, right, TALOS, 0.0, 0.0)
    np.testing.assert_allclose(got, want, atol=1e-12)
    a, b = bos_halfplanes_from_cops(left, right, TALOS, 8, 0.0, 0.0)
    np.testing.assert_allclose((b[0][None, :] - pts @ a[0].T).min(axis=1)[:4], want[:4], atol=1e-12)


def test_stride_hull_is_the_hexagon_of_two_translated_soles():
    """Single support of a straight walk (same yaw, touchdown 0.3 m ahead and 0.2 m across): the hull is
    the Minkowski sum of the sole and the stride segment, a hexagon; its vertices are the 6 sole corners
    that are not inside (hand-listed) and its rows give it exactly (the stride's two edges have the
    normals across the CoP pair, the sole's four the feet's)."""
    stance, touchdown = np.array([0.0, -0.1]), np.array([0.3, 0.1])
    verts = bos_hull_vertices(touchdown, stance, TALOS, 0.0, 0.0)
    want = {(0.395, 0.155), (0.205, 0.155), (-0.095, -0.045), (-0.095, -0.155), (0.095, -0.155),
            (0.395, 0.045)}
    assert {tuple(np.round(v, 12)) for v in verts} == want
    a, b = bos_halfplanes_from_cops(touchdown, stance, TALOS, 8, 0.0, 0.0)
    poly = halfplanes_to_polygon(a[0], b[0])
    assert {tuple(np.round(v, 9)) for v in poly} == want


@settings(max_examples=80, deadline=None)
@given(x=st.floats(-0.5, 0.8), y=st.floats(-0.5, 0.5), lx=st.floats(-0.2, 0.4), ly=st.floats(0.05, 0.35),
       yaw_l=st.floats(-0.6, 0.6), yaw_r=st.floats(-0.6, 0.6), p=st.sampled_from([1.0, 2.0, 3.0]))
def test_hull_mos_contains_eq9_and_the_soles_and_is_one_lipschitz(x, y, lx, ly, yaw_l, yaw_r, p):
    """For any pair and yaws: the hull's MoS is >= eq. 9's alone (a superset) and >= 0 at every sole
    corner and within 1e-12 of 0 on the hull's own vertices; it is 1-Lipschitz (a signed distance), and
    the 6 rows hold the hull (every vertex inside them to 1e-12, the rows' MoS >= the hull's)."""
    params = BosParams(p=p, a_m=0.0525, e_m=0.0525, sole_length_m=0.19, sole_width_m=0.11)
    eq9 = BosParams(p=p, a_m=0.0525, e_m=0.0525)
    left, right = np.array([lx, ly]), np.array([0.0, -0.1])
    pt = np.array([[x, y]])
    hull = mos(pt, left, right, params, yaw_l, yaw_r)[0]
    assert hull >= mos(pt, left, right, eq9)[0] - 1e-12
    corners = np.vstack([sole_corners(left, yaw_l, 0.19, 0.11), sole_corners(right, yaw_r, 0.19, 0.11)])
    assert np.all(mos(corners, left, right, params, yaw_l, yaw_r) >= -1e-12)
    verts = bos_hull_vertices(left, right, params, yaw_l, yaw_r)
    np.testing.assert_allclose(mos(verts, left, right, params, yaw_l, yaw_r), 0.0, atol=1e-12)
    step = np.array([[3e-3, -4e-3]])  # 5 mm
    moved = mos(pt + step, left, right, params, yaw_l, yaw_r)[0]
    assert abs(moved - hull) <= 5e-3 + 1e-12
    a, b = bos_halfplanes_from_cops(left, right, params, HULL_ROWS, yaw_l, yaw_r)
    assert np.all(verts @ a[0].T <= b[0] + 1e-12)
    assert (b[0] - a[0] @ pt[0]).min() >= hull - 1e-12


def test_rows_are_the_hull_with_equal_yaws_and_a_bounded_superset_when_turning():
    """With the two feet at one yaw the 6 rows (padded to 8) are the hull itself (the rows' MoS equals the
    hull's inside it, 1e-12, over a grid); turning 0.3 rad between the feet they hold it with an excess (the
    rows' vertices' distance outside the hull) of at most 3 cm (measured 2.8 cm)."""
    rng = np.random.default_rng(3)
    for yaw in (0.0, 0.4, -1.2):
        rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        left, right = rot @ np.array([0.3, 0.1]), rot @ np.array([0.0, -0.1])
        a, b = bos_halfplanes_from_cops(left, right, TALOS, 8, yaw, yaw)
        pts = rng.uniform(-0.3, 0.5, (4000, 2)) @ rot.T
        exact = mos(pts, left, right, TALOS, yaw, yaw)
        rows = (b[0][None, :] - pts @ a[0].T).min(axis=1)
        inside = exact > 0
        assert inside.sum() > 200
        np.testing.assert_allclose(rows[inside], exact[inside], atol=1e-12)
    a, b = bos_halfplanes_from_cops(np.array([0.3, 0.1]), np.array([0.0, -0.1]), TALOS, 8, 0.2, -0.1)
    poly = halfplanes_to_polygon(a[0], b[0])
    excess = -mos(poly, np.array([0.3, 0.1]), np.array([0.0, -0.1]), TALOS, 0.2, -0.1)
    assert 0.0 < excess.max() <= 0.03


def test_talos_ellipse_lies_inside_its_soles_hull():
    """Talos' eq. 9 ellipse adds nothing to the hull of its inset soles for any stance geometry: the
    ellipse's half-width a = 5.25 cm and its extension e beyond a CoP are below the soles' inset
    half-width (5.5 cm), so the hull with and without the ellipse have the same MoS (1e-12)."""
    soles_only = BosParams(p=2.0, a_m=1e-6, e_m=1e-6, sole_length_m=0.19, sole_width_m=0.11)
    rng = np.random.default_rng(5)
    for _ in range(20):
        left = np.array([rng.uniform(-0.3, 0.4), rng.uniform(0.05, 0.3)])
        yl, yr = rng.uniform(-0.4, 0.4, 2)
        pts = rng.uniform(-0.5, 0.6, (200, 2))
        np.testing.assert_allclose(mos(pts, left, [0.0, -0.1], TALOS, yl, yr),
                                   mos(pts, left, [0.0, -0.1], soles_only, yl, yr), atol=1e-12)


def test_soles_bos_bad_inputs_name_the_value():
    with pytest.raises(InvalidParameterError, match="sole_width_m"):
        BosParams(sole_length_m=0.2)
    with pytest.raises(InvalidParameterError, match="sole_length_m"):
        BosParams(sole_length_m=-0.1, sole_width_m=0.1)
    with pytest.raises(InvalidParameterError, match="yaw_left_rad"):
        mos(np.zeros((1, 2)), [0.0, 0.1], [0.0, -0.1], TALOS)
    with pytest.raises(InvalidParameterError, match="yaw_right_rad"):
        mos(np.zeros((1, 2)), [0.0, 0.1], [0.0, -0.1], TALOS, 0.0, np.nan)
    with pytest.raises(InvalidParameterError, match="n_rows"):
        bos_halfplanes_from_cops([0.0, 0.1], [0.0, -0.1], TALOS, 4, 0.0, 0.0)  # fewer than its 6
    assert not EQ9.has_soles and TALOS.has_soles
