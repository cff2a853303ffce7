"""Eq. (9) BoS / MoS (reconstruction, NOTES.md): border, sign, half-plane form, closed-form extents."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reference import (
    DIAMOND_EDGES,
    BosParams,
    GeometryError,
    InvalidParameterError,
    bos_edges,
    bos_halfplanes_from_cops,
    bos_polygon_vertices,
    mos,
    xcom,
)

LEFT, RIGHT = np.array([0.25, 0.085]), np.array([0.0, -0.085])


def _frame(left, right):
    u_y = (left - right) / np.linalg.norm(left - right)
    return 0.5 * (left + right), np.array([u_y[1], -u_y[0]]), u_y, 0.5 * np.linalg.norm(left - right)


def _border_points(params, left, right, n=200):
    """Exact border points of the superellipse, mapped to TS."""
    centre, u_x, u_y, half = _frame(left, right)
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ex = 2.0 / params.p
    xs = params.a_m * np.sign(np.cos(th)) * np.abs(np.cos(th)) ** ex
    ys = (half + params.e_m) * np.sign(np.sin(th)) * np.abs(np.sin(th)) ** ex
    return centre + xs[:, None] * u_x + ys[:, None] * u_y, (xs, ys)


@pytest.mark.parametrize("p", [1.0, 1.5, 2.0, 3.0])
def test_mos_zero_on_border_positive_inside_negative_outside(p):
    params = BosParams(p=p)
    border, _ = _border_points(params, LEFT, RIGHT)
    centre = 0.5 * (LEFT + RIGHT)
    # polyline approximation for p != 1: chord sagitta < 2e-5 m at these sizes
    tol = 1e-12 if p == 1.0 else 2e-5
    np.testing.assert_allclose(mos(border, LEFT, RIGHT, params), 0.0, atol=tol)
    inside = centre + 0.9 * (border - centre)
    outside = centre + 1.1 * (border - centre)
    assert np.all(mos(inside, LEFT, RIGHT, params) > 0)
    assert np.all(mos(outside, LEFT, RIGHT, params) < 0)
    # centre to border: diamond a b / sqrt(a^2 + b^2) (edge foot), ellipse with a < b: a (co-vertex)
    bb = 0.5 * np.linalg.norm(LEFT - RIGHT) + params.e_m
    closed = {1.0: params.a_m * bb / math.hypot(params.a_m, bb), 2.0: params.a_m}
    if p in closed:
        assert mos(centre, LEFT, RIGHT, params)[0] == pytest.approx(closed[p], abs=tol)


def test_diamond_mos_equals_halfplane_form_inside_exactly():
    """Inside a convex polygon, the distance to the border is the smallest edge-line distance."""
    rng = np.random.default_rng(3)
    pts = 0.5 * (LEFT + RIGHT) + rng.uniform(-0.2, 0.2, (2000, 2))
    a, b = bos_halfplanes_from_cops(LEFT, RIGHT, BosParams(), n_rows=8)
    hp = np.min(b[0] - pts @ a[0].T, axis=1)
    m = mos(pts, LEFT, RIGHT)
    inside = m > 0
    assert inside.sum() > 100
    np.testing.assert_allclose(hp[inside], m[inside], atol=1e-14)
    assert np.all(hp[~inside] <= 1e-14)
    # outside, |half-plane violation| is a lower bound of the true distance
    assert np.all(-hp[~inside] <= -m[~inside] + 1e-14)


def test_ellipse_polygon_is_inscribed_within_sagitta_bound():
    """p = 2, 16-gon inscribed: 0 <= MoS - halfplane MoS <= max sagitta of its chords (+ polyline error)."""
    params = BosParams(p=2.0)
    n_rows = 16
    a, b = bos_halfplanes_from_cops(LEFT, RIGHT, params, n_rows=n_rows)
    half = 0.5 * np.linalg.norm(LEFT - RIGHT)
    verts = bos_polygon_vertices(params, half, n_rows)
    # sagitta bound: chord length^2 * max curvature / 8, curvature of an ellipse <= b / a^2
    chords = np.linalg.norm(np.roll(verts, -1, axis=0) - verts, axis=1)
    bb = half + params.e_m
    sagitta = np.max(chords) ** 2 * (bb / params.a_m**2) / 8
    rng = np.random.default_rng(4)
    pts = 0.5 * (LEFT + RIGHT) + rng.uniform(-0.2, 0.2, (3000, 2))
    m = mos(pts, LEFT, RIGHT, params)
    hp = np.min(b[0] - pts @ a[0].T, axis=1)
    inside_poly = hp > 0
    assert np.all(m[inside_poly] >= hp[inside_poly] - 2e-5)
    assert np.all(m[inside_poly] - hp[inside_poly] <= sagitta + 2e-5)


@pytest.mark.parametrize("yaw", [0.0, 0.4, -1.0, 2.5])
def test_extents_match_closed_forms(yaw):
    """TS extents of the BoS: diamond max(a|cos l|, b|sin l|), ellipse sqrt(a^2 cos^2 l + b^2 sin^2 l)."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    left, right = rot @ LEFT, rot @ RIGHT
    centre, u_x, _, half = _frame(left, right)
    lam = math.atan2(u_x[1], u_x[0])
    for p in (1.0, 2.0):
        params = BosParams(p=p)
        bb = half + params.e_m
        border, _ = _border_points(params, left, right, n=20000)
        ext_x = np.max(border[:, 0]) - centre[0]
        ext_y = np.max(border[:, 1]) - centre[1]
        if p == 1.0:
            want_x = max(params.a_m * abs(math.cos(lam)), bb * abs(math.sin(lam)))
            want_y = max(params.a_m * abs(math.sin(lam)), bb * abs(math.cos(lam)))
        else:
            want_x = math.hypot(params.a_m * math.cos(lam), bb * math.sin(lam))
            want_y = math.hypot(params.a_m * math.sin(lam), bb * math.cos(lam))
        assert ext_x == pytest.approx(want_x, rel=1e-6)
        assert ext_y == pytest.approx(want_y, rel=1e-6)
        # the extreme points are on the border (MoS = 0), points beyond them are outside
        far = centre + np.array([want_x + 1e-4, 0.0])
        assert mos(far, left, right, params)[0] < 0


def test_side_by_side_extents_reproduce_notes_claims():
    """a = e = d_h/2 = 5 cm. Side by side at 0.1 m: ML extent 2b = d_SW + 2e = 0.2 m, AP extent 2a = 0.1 m."""
    params = BosParams.from_d_h(0.10)
    left, right = np.array([0.0, 0.05]), np.array([0.0, -0.05])
    a, _ = bos_halfplanes_from_cops(left, right, params, n_rows=4)
    assert mos([0.0, 0.1 - 1e-9], left, right, params)[0] == pytest.approx(0.0, abs=1e-8)
    assert mos([0.05, 0.0], left, right, params)[0] == pytest.approx(0.0, abs=1e-15)
    # walking posture with a 0.8 m step (NOTES.md claims)
    left, right = np.array([0.8, 0.05]), np.array([0.0, -0.05])
    border, _ = _border_points(params, left, right, n=20000)
    assert 0.8 <= np.ptp(border[:, 0]) <= 1.0  # McAndrew Young et al.: 0.8-1.0 m
    assert 0.10 <= np.ptp(border[:, 1]) <= 0.15  # McAndrew Young et al.: 0.10-0.15 m
    assert a.shape == (1, 4, 2)


@settings(max_examples=50, deadline=None)
@given(
    x=st.floats(-2, 2), y=st.floats(-2, 2), yaw=st.floats(-math.pi, math.pi),
    px=st.floats(-0.3, 0.3), py=st.floats(-0.3, 0.3), p=st.sampled_from([1.0, 2.0]),
)
def test_mos_invariant_under_rigid_motion(x, y, yaw, px, py, p):
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    shift = np.array([x, y])
    params = BosParams(p=p)
    m0 = mos([px, py], LEFT, RIGHT, params)
    m1 = mos(rot @ [px, py] + shift, rot @ LEFT + shift, rot @ RIGHT + shift, params)
    np.testing.assert_allclose(m1, m0, atol=1e-12)


def test_halfplanes_fixed_rows_unit_norm_and_batched():
    lefts = np.array([[0.25, 0.085], [0.0, 0.085], [0.3, 0.2]])
    rights = np.array([[0.0, -0.085], [0.0, -0.085], [0.1, -0.05]])
    for p in (1.0, 2.0):
        a, b = bos_halfplanes_from_cops(lefts, rights, BosParams(p=p), n_rows=8)
        assert a.shape == (3, 8, 2) and b.shape == (3, 8)
        np.testing.assert_allclose(np.linalg.norm(a, axis=2), 1.0, atol=1e-14)
        # the CoPs are inside (their MoS is e along y_SS)
        for k in range(3):
            assert np.all(b[k] - a[k] @ lefts[k] >= -1e-14)


def test_xcom_closed_form():
    xi = xcom([[0.1, 0.0, 0.9]], [[0.4, -0.1, 0.0]], 3.0)
    np.testing.assert_allclose(xi, [[0.1 + 0.4 / 3, -0.1 / 3]], atol=1e-15)


def test_bad_bos_inputs():
    with pytest.raises(InvalidParameterError, match="p"):
        BosParams(p=0.5)
    with pytest.raises(InvalidParameterError, match="a_m"):
        BosParams(a_m=0.0)
    with pytest.raises(InvalidParameterError, match="e_m"):
        BosParams(e_m=float("nan"))
    with pytest.raises(GeometryError, match="coincide"):
        mos([0, 0], [0.1, 0.1], [0.1, 0.1])
    with pytest.raises(InvalidParameterError, match="points_w"):
        mos([[0, 0, 0]], LEFT, RIGHT)
    with pytest.raises(InvalidParameterError, match="n_rows"):
        bos_halfplanes_from_cops(LEFT, RIGHT, n_rows=3)
    with pytest.raises(InvalidParameterError, match="omega0_rps"):
        xcom([0, 0], [0, 0], 0.0)
    with pytest.raises(InvalidParameterError, match="omega0_rps"):
        xcom([[0, 0], [0, 0]], [[0, 0], [0, 0]], [3.0, float("nan")])
    with pytest.raises(InvalidParameterError, match="com_vel_w"):
        xcom([0, 0], [0, float("inf")], 3.0)


@pytest.mark.parametrize("legs", [(0.87, 0.87), (0.86, 0.88)])
def test_mos_same_in_ss_and_ts(legs):
    """Eq. (9) is written in SS; evaluating it on SS points with the SS CoPs gives the TS MoS (eq. 1)."""
    from reference import saddle_frame, ts_to_ss

    frame = saddle_frame(LEFT, RIGHT, *legs)
    pts = np.random.default_rng(6).uniform(-0.2, 0.4, (500, 2))
    for p in (1.0, 2.0):
        m_ts = mos(pts, LEFT, RIGHT, BosParams(p=p))
        m_ss = mos(ts_to_ss(pts, frame), frame.cop_left_ss, frame.cop_right_ss, BosParams(p=p))
        np.testing.assert_allclose(m_ss, m_ts, atol=1e-12)


def _edge_distances(edges, params, left, right, points):
    """(n, R) signed distances of ``points`` beyond each edge, the formula of ``reference.bos.bos_edges``."""
    centre, u_x, u_y, half = _frame(left, right)
    b = half + params.e_m
    r = points - centre
    across, along = r @ u_x, r @ u_y
    al, be, ga = edges.T
    return (al * across[:, None] / params.a_m + be * along[:, None] / b - ga) / np.sqrt(
        al**2 / params.a_m**2 + be**2 / b**2)


@settings(max_examples=60, deadline=None)
@given(p=st.floats(1.0, 4.0), n_rows=st.sampled_from([4, 6, 8, 10, 12, 16, 32]),
       a=st.floats(0.02, 0.1), e=st.floats(0.02, 0.1),
       lx=st.floats(-0.4, 0.4), ly=st.floats(0.05, 0.4), seed=st.integers(0, 2**16))
def test_bos_edges_are_the_inscribed_polygons_halfplanes(p, n_rows, a, e, lx, ly, seed):
    """The a- and b-free edge constants (alpha, beta, gamma) of ``bos_edges`` give the same signed edge
    distances as ``bos_halfplanes_from_cops``' unit rows (to 1e-12 m; the diamond: 4 edges whatever
    n_rows, DIAMOND_EDGES); the polygon is inscribed, so inside it its MoS -max g never exceeds the
    exact MoS (to the 1e-5 m of the exact MoS' polyline for p > 1)."""
    params = BosParams(p=p, a_m=a, e_m=e)
    left, right = np.array([lx, ly]), np.array([0.0, -0.05])
    edges = bos_edges(params, n_rows)
    if p == 1.0:
        np.testing.assert_array_equal(edges, DIAMOND_EDGES)
    assert edges.shape == (4 if p == 1.0 else n_rows, 3)
    rng = np.random.default_rng(seed)  # points far out, and within the inradius of the diamond, inside
    pts = 0.5 * (left + right) + np.vstack([rng.uniform(-0.5, 0.5, (25, 2)),
                                            rng.uniform(-0.35, 0.35, (25, 2)) * min(a, e)])
    g = _edge_distances(edges, params, left, right, pts)
    a_w, b_w = bos_halfplanes_from_cops(left, right, params, max(n_rows, 4))
    want = pts @ a_w[0].T - b_w[0]
    # the diamond's rows are padded by repetition (the first 4 are its edges)
    np.testing.assert_allclose(np.sort(g, axis=1), np.sort(want[:, : g.shape[1]], axis=1), rtol=0, atol=1e-12)
    inside = g.max(axis=1) <= 0.0  # there -max g is the distance to the polygon's border
    assert inside[25:].all()  # the diamond, inside every polygon here (4 | n_rows: its tips; else 2 tips
    # and a, b over the axes), holds the disc of radius min(a, b) / sqrt(2) > 0.35 sqrt(2) min(a, e)
    assert np.all(-g.max(axis=1)[inside] <= mos(pts[inside], left, right, params) + 2e-5)


def test_octagon_of_the_ellipse_is_fatter_than_the_diamond_at_the_cops():
    """Why p = 2 (README, eq. 9): side by side (SS = TS, Talos: a = e = 5.25 cm, feet 0.17 m apart), the
    paper builds the BoS from the AP range of the XCoM over each foot (d_h), but the diamond is only
    a e / b = 2.0 cm wide (AP, each way) over a CoP; the ellipse is a sqrt(1 - ((b - e) / b)^2) = 4.1 cm
    and its inscribed octagon (the MPC's 8 rows) 3.9 cm; none exceeds a = d_h / 2."""
    a = e = 0.0525
    left, right = np.array([0.0, 0.085]), np.array([0.0, -0.085])
    b = 0.085 + e
    probe = np.array([[x, 0.085] for x in np.linspace(0.0, 0.06, 6001)])  # forward of the left CoP

    def half_width(params, n_rows):
        g = _edge_distances(bos_edges(params, n_rows), params, left, right, probe).max(axis=1)
        return probe[np.flatnonzero(g <= 0.0)[-1], 0]

    diamond = half_width(BosParams(p=1.0, a_m=a, e_m=e), 4)
    assert diamond == pytest.approx(a * e / b, abs=2e-5)
    assert diamond == pytest.approx(0.0200, abs=1e-4)
    ellipse = a * math.sqrt(1.0 - ((b - e) / b) ** 2)
    assert ellipse == pytest.approx(0.0413, abs=1e-4)
    assert half_width(BosParams(p=2.0, a_m=a, e_m=e), 64) == pytest.approx(ellipse, abs=2e-4)
    octagon = half_width(BosParams(p=2.0, a_m=a, e_m=e), 8)
    assert diamond < octagon < ellipse < a
    # on the edge from the tip (a, 0) to the vertex (a, b) / sqrt(2), at y_SS = b - e
    assert octagon == pytest.approx(a - (a - a / math.sqrt(2.0)) * (b - e) / (b / math.sqrt(2.0)), abs=2e-5)
    assert octagon == pytest.approx(0.0391, abs=1e-4)
