"""Unit facts of the walk's post-processing: measured ZMP, polygon recovery, slip, log."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controller.walk import measured_zmp
from controller.walk.log import LOG_FIELDS, WalkLog
from controller.walk.references import time_to_next_liftoff
from controller.walk.summary import foot_slip_per_stance
from reference import halfplanes_to_polygon


@given(
    x=st.floats(-1, 1), y=st.floats(-1, 1), fz=st.floats(50, 1000), fx=st.floats(-50, 50),
    split=st.floats(0.0, 1.0), h=st.floats(-0.01, 0.01),
)
@settings(max_examples=60, deadline=None)
def test_measured_zmp_recovers_point_of_application(x, y, fz, fx, split, h):
    """Forces applied at points on the plane z = h, no torque about those points: the ZMP is their
    normal-force-weighted mean; a horizontal force applied in the plane does not move it."""
    p_left = np.array([x, y + 0.1, h])
    p_right = np.array([x + 0.2, y - 0.1, h])
    f_left = np.array([fx, 0.0, split * fz])
    f_right = np.array([0.0, -fx, (1 - split) * fz])
    w_left = np.concatenate([f_left, np.zeros(3)])
    w_right = np.concatenate([f_right, np.zeros(3)])
    zmp = measured_zmp(w_left, w_right, p_left, p_right, h)[0]
    expected = split * p_left[:2] + (1 - split) * p_right[:2]
    np.testing.assert_allclose(zmp, expected, atol=1e-9)


def test_measured_zmp_nan_without_support():
    z = measured_zmp(np.zeros(6), np.zeros(6), np.zeros(3), np.zeros(3), 0.0)
    assert np.all(np.isnan(z))


@given(n=st.integers(3, 12), r=st.floats(0.05, 2.0), cx=st.floats(-3, 3), cy=st.floats(-3, 3),
       phase=st.floats(0, 2 * np.pi))
@settings(max_examples=50, deadline=None)
def test_halfplanes_to_polygon_recovers_regular_polygon(n, r, cx, cy, phase):
    ang = phase + 2 * np.pi * np.arange(n) / n
    verts = np.c_[cx + r * np.cos(ang), cy + r * np.sin(ang)]
    nxt = np.roll(verts, -1, axis=0)
    edge = nxt - verts
    normal = np.c_[edge[:, 1], -edge[:, 0]]  # outward for counter-clockwise vertices
    A = np.vstack([normal, np.zeros((2, 2))])  # two padding rows
    b = np.concatenate([np.einsum("ij,ij->i", normal, verts), np.ones(2)])
    poly = halfplanes_to_polygon(A, b)
    assert poly.shape == (n, 2)
    # Same vertex set (order may start elsewhere): every recovered vertex is one of the true ones.
    d = np.linalg.norm(poly[:, None, :] - verts[None, :, :], axis=2).min(axis=1)
    assert d.max() < 1e-7 * max(1.0, r)


def test_foot_slip_measures_drift_after_landing():
    t = np.arange(0, 1.0, 1e-3)
    planned = (t >= 0.2) & (t < 0.8)
    foot = np.zeros((t.size, 3))
    # The foot slides 4 mm along x at constant speed during the stance, after the anchor delay.
    slide = np.clip((t - 0.3) / 0.4, 0, 1) * 0.004
    foot[:, 0] = np.where(planned, slide, 0.5)
    slips = foot_slip_per_stance(t, foot, planned, planned)
    assert slips.shape == (1,)
    assert slips[0] == pytest.approx(0.004, abs=1e-9)


def test_walk_log_preallocates_every_field_grows_and_trims_to_ticks_run():
    log = WalkLog(capacity=5, nq=3, nv=2, nu=1)
    assert set(log.arrays) == set(LOG_FIELDS)
    assert log.arrays["q"].shape == (5, 3) and log.arrays["tau"].shape == (5, 1)
    assert np.all(np.isnan(log.arrays["v"]))  # never silently zero
    log.arrays["t_s"][:2] = [0.0, 0.001]
    log.n = 2
    view = log.view()
    np.testing.assert_array_equal(view["t_s"], [0.0, 0.001])
    assert all(a.shape[0] == 2 for a in view.values())
    log.reserve(3)  # within capacity: nothing moves
    assert log.capacity == 5
    log.reserve(9)
    assert log.capacity == 9 and all(a.shape[0] == 9 for a in log.arrays.values())
    np.testing.assert_array_equal(log.arrays["t_s"][:2], [0.0, 0.001])  # rows kept
    assert np.all(np.isnan(log.arrays["t_s"][2:]))  # new rows NaN


def test_time_to_next_liftoff_counts_down_to_each_planned_liftoff():
    from reference import GaitRequest, plan

    p = plan(GaitRequest(n_steps=4), _geometry())
    t = np.linspace(0.0, p.t_end_s + 1.0, 2001)
    left = time_to_next_liftoff(p, "left", t)
    liftoffs = sorted(fs.t_liftoff_s for fs in p.footsteps if fs.side == "left")
    for tl in liftoffs:
        before = (t < tl) & (t > tl - 0.05)
        np.testing.assert_allclose(left[before], tl - t[before], atol=1e-12)
    assert np.all(np.isinf(left[t > liftoffs[-1]]))
    assert np.all(left[np.isfinite(left)] >= 0.0)


def _geometry():
    from reference import WalkerGeometry

    return WalkerGeometry()


def test_halfplanes_to_polygon_inverts_hull_halfplanes_of_the_plan_bos():
    """The BoS half-planes the MPC uses, turned back into a polygon, contain the CoPs (their diamond tips
    lie beyond them along y_SS by e)."""
    from reference import BosParams, bos_halfplanes_from_cops

    params = BosParams(p=1.0, a_m=0.05, e_m=0.05)
    cl, cr = np.array([0.3, 0.1]), np.array([0.0, -0.1])
    A, b = bos_halfplanes_from_cops(cl, cr, params, n_rows=8)
    poly = halfplanes_to_polygon(A[0], b[0])
    assert len(poly) == 4  # a diamond
    for cop in (cl, cr):
        assert np.all(A[0] @ cop <= b[0] + 1e-12)
    # The tip beyond the left CoP is e away from it.
    tip = poly[np.argmax(poly @ (cl - cr))]
    assert np.linalg.norm(tip - cl) == pytest.approx(params.e_m, abs=1e-9)


def test_com_references_equal_the_solution_at_each_time():
    from controller.mpc import Mpc, MpcConfig, mpc_reference_from_plan
    from controller.walk.references import com_references
    from reference import GaitRequest, WalkerGeometry, plan

    p = plan(GaitRequest(n_steps=4), WalkerGeometry())
    cfg = MpcConfig()
    for t0 in (0.0, 0.95, 1.337):  # standing, near a switch, off the 0.1 s grid
        s = p.sample(t0)
        ref = mpc_reference_from_plan(p, t0, cfg.problem)
        sol = Mpc(cfg).solve(s.com_w[0, :2] + 0.01, s.com_vel_w[0, :2], ref)
        # one control period, and 0.35 s across several knot intervals (each with its own ZMP and omega)
        t = t0 + np.r_[np.arange(10) * 1e-3, np.linspace(0.0, 0.35, 37)]
        assert np.unique(np.searchsorted(sol.t_s, t, side="right")).size >= 3
        pos, vel, acc = com_references(sol, t)
        for i, ti in enumerate(t):
            one = sol.com_reference_at(ti)
            np.testing.assert_allclose(pos[i], one.pos_w, atol=1e-12)
            np.testing.assert_allclose(vel[i], one.vel_w, atol=1e-12)
            np.testing.assert_allclose(acc[i], one.acc_w, atol=1e-12)


@pytest.mark.parametrize("field", ["mpc_period_s", "wbc_period_s"])
@pytest.mark.parametrize("bad", [0.0, -0.001, 0.0015, float("nan")])
def test_walk_config_periods_must_be_positive_multiples_of_the_physics_step(field, bad):
    from controller.walk import WalkConfig
    from reference import InvalidParameterError

    with pytest.raises(InvalidParameterError, match=field):
        WalkConfig(**{field: bad})
