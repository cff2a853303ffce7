"""LIP model of the MPC: exact discretisation, flow derivatives, XCoM dynamics, ZMP projection."""

from __future__ import annotations

import numpy as np
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from controller.mpc.model import lip_flow, lip_rollout, lip_transition, project_into_polygons
from reference.bos import xcom

omegas = st.floats(0.5, 8.0)
durations = st.floats(1e-4, 0.4)


@settings(max_examples=60, deadline=None)
@given(omegas, durations)
def test_transition_equals_matrix_exponential(omega: float, h: float) -> None:
    # augmented continuous system d/dt (c, cd, p) = [[0,1,0],[w^2,0,-w^2],[0,0,0]] (c, cd, p)
    m = np.array([[0.0, 1.0, 0.0], [omega**2, 0.0, -(omega**2)], [0.0, 0.0, 0.0]])
    e = scipy.linalg.expm(m * h)
    a, b = lip_transition(omega, h)
    np.testing.assert_allclose(a, e[:2, :2], rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(b, e[:2, 2], rtol=1e-11, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(omegas, durations, st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_flow_derivatives_are_velocity_and_lip_acceleration(omega: float, h: float, v: list[float]) -> None:
    c0, cd0, p = np.array(v[:2]), np.array(v[2:4]), np.array(v[4:])
    eps = 1e-6
    pos, vel, acc = lip_flow(c0, cd0, p, omega, h)
    pos_p, vel_p, _ = lip_flow(c0, cd0, p, omega, h + eps)
    pos_m, vel_m, _ = lip_flow(c0, cd0, p, omega, h - eps)
    scale = 1.0 + np.abs(pos).max() + np.abs(vel).max() * omega
    np.testing.assert_allclose((pos_p - pos_m) / (2 * eps), vel, atol=1e-6 * scale * omega)
    np.testing.assert_allclose((vel_p - vel_m) / (2 * eps), acc, atol=1e-6 * scale * omega**2)
    np.testing.assert_allclose(acc, omega**2 * (pos - p), rtol=1e-12, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(omegas, durations, st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_xcom_moves_straight_away_from_the_zmp(omega: float, h: float, v: list[float]) -> None:
    """xi_dot = omega (xi - p): xi(h) - p = e^{omega h} (xi(0) - p) (the DCM of the LIP)."""
    c0, cd0, p = np.array(v[:2]), np.array(v[2:4]), np.array(v[4:])
    pos, vel, _ = lip_flow(c0, cd0, p, omega, h)
    np.testing.assert_allclose(xcom(pos, vel, omega) - p, np.exp(omega * h) * (xcom(c0, cd0, omega) - p),
                               atol=1e-10 * (1 + np.exp(omega * h)))


def test_rollout_equals_the_chained_matrix_exponentials() -> None:
    rng = np.random.default_rng(3)
    zmp = rng.normal(size=(7, 2)) * 0.1
    omega = rng.uniform(2.5, 4.0, size=7)
    h = rng.uniform(0.01, 0.1, size=7)
    pos, vel = lip_rollout(np.array([0.1, -0.05]), np.array([0.3, 0.1]), zmp, omega, h)
    x = np.array([[0.1, 0.3], [-0.05, 0.1]])  # per axis (c, c_dot)
    for k in range(7):
        m = np.array([[0.0, 1.0, 0.0], [omega[k] ** 2, 0.0, -omega[k] ** 2], [0.0, 0.0, 0.0]])
        e = scipy.linalg.expm(m * h[k])
        x = np.array([e[:2, :2] @ x[axis] + e[:2, 2] * zmp[k, axis] for axis in range(2)])
        np.testing.assert_allclose(pos[k + 1], x[:, 0], atol=1e-12)
        np.testing.assert_allclose(vel[k + 1], x[:, 1], atol=1e-12)


def test_flow_broadcasts_one_knot_per_row_like_row_by_row_calls() -> None:
    """The walk evaluates the flow for a block of ticks at once, each row with its own knot; the solution
    one tick at a time: both are the same function, row for row."""
    rng = np.random.default_rng(5)
    c, cd, p = rng.normal(size=(3, 9, 2)) * 0.2
    omega, h = rng.uniform(2.5, 4.0, size=9), rng.uniform(0.0, 0.1, size=9)
    rows = lip_flow(c, cd, p, omega, h)
    for i in range(9):
        one = lip_flow(c[i], cd[i], p[i], float(omega[i]), float(h[i]))
        for got, want in zip(rows, one, strict=True):
            assert got[i].shape == want.shape == (2,)
            np.testing.assert_allclose(got[i], want, rtol=1e-15, atol=1e-15)
    # and the XCoM broadcasts the same way: (N, 2|3) with one omega per row
    xi = xcom(np.c_[c, np.ones(9)], np.c_[cd, np.zeros(9)], omega)
    np.testing.assert_allclose(xi, c + cd / omega[:, None], rtol=1e-15)


@settings(max_examples=60, deadline=None)
@given(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(0.02, 0.3), st.floats(0.02, 0.3))
def test_projection_lands_inside_on_the_segment_to_the_interior_point(x: float, y: float, hx: float,
                                                                        hy: float) -> None:
    a = np.array([[[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]])
    b = np.array([[hx, hx, hy, hy]])
    centre = np.zeros((1, 2))
    pt = np.array([[x, y]])
    out = project_into_polygons(pt, a, b, centre)
    assert np.all(a[0] @ out[0] - b[0] <= 1e-12)
    inside = np.all(a[0] @ pt[0] - b[0] <= 0.0)
    if inside:
        np.testing.assert_array_equal(out, pt)
    else:  # on the segment to the centre and on the border
        assert abs(out[0, 0] * y - out[0, 1] * x) < 1e-12
        assert np.max(a[0] @ out[0] - b[0]) > -1e-9
