"""The compiled kernels (reference._kernels) agree with a straightforward numpy evaluation of the same
equations on random inputs: eq. (3)/(8) pendulum heights, eq. (5) planar CoM, eq. (7) swing progress; the
rates agree with central finite differences."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reference import GaitRequest, WalkerGeometry, plan
from reference import _kernels as K
from reference.com_trajectory import ComTrajectory, WalkingPath
from reference.polynomials import quintic_eval, smoothstep5, smoothstep5_integral
from reference.swing import SINGULAR_ML_DISTANCE_M, clearance_profile, swing_ap_position

FD_STEP_S = 1e-3
# fourth-order central differences: truncation ~ h^4 f^(5)/30, h^4 f^(6)/90 (smooth f; times are kept 4 h
# away from the C2 junctions of the trajectory) and rounding ~ eps |f| / h, ~ 5 eps |f| / h^2
FD_VEL_TOL, FD_ACC_TOL = 1e-7, 1e-5


def _fd(f, t):
    """Fourth-order central first and second differences of f (times -> (..., N)) at times t."""
    h = FD_STEP_S
    f2, f1, f0, fm1, fm2 = f(t + 2.0 * h), f(t + h), f(t), f(t - h), f(t - 2.0 * h)
    first = (8.0 * (f1 - fm1) - (f2 - fm2)) / (12.0 * h)
    return first, (16.0 * (f1 + fm1) - 30.0 * f0 - f2 - fm2) / (12.0 * h * h)


def _away_from_junctions(traj, t):
    """Times t (N,) at least 4 FD steps from the trajectory's C2 junctions (ramps, apexes, offset, end)."""
    junctions = np.concatenate([traj.knot_times_s, [
        traj.first_apex_s, traj.last_apex_s, traj.offset_duration_s, traj.end_s, 0.0,
    ]])
    return np.abs(t[:, None] - junctions[None, :]).min(axis=1) > 4.0 * FD_STEP_S


# --- eq. (3) / (8): height jet of one or two pendula -------------------------------------------------------

def _planar_path(t, c):
    """An analytic planar CoM jet (3, 2, N): x = c0 + c1 t + c2 sin(t), y = c3 + c4 cos(1.3 t)."""
    jet = np.empty((3, 2, len(t)))
    w = 1.3
    jet[0, 0], jet[0, 1] = c[0] + c[1] * t + c[2] * np.sin(t), c[3] + c[4] * np.cos(w * t)
    jet[1, 0], jet[1, 1] = c[1] + c[2] * np.cos(t), -w * c[4] * np.sin(w * t)
    jet[2, 0], jet[2, 1] = -c[2] * np.sin(t), -w * w * c[4] * np.cos(w * t)
    return jet


def _height_numpy(t, c, row, d_h):
    """z(t) = sum_k (w_a + beta dw)_k sqrt(l_k^2 - r_k^2), l_k = l0_k + 2 d_h sin(theta_k/2), theta_k =
    pitch_k (1 - S), beta = blend S, S the smoothstep of the phase's tau: eq. (3) and (8) written out."""
    xy = _planar_path(t, c)[0]
    s = smoothstep5((t - row[0]) / row[1])[0]
    z = np.zeros_like(t)
    for k in range(2):
        leg = row[7 + k] + 2.0 * d_h * np.sin(0.5 * row[9 + k] * (1.0 - s))
        r2 = (xy[0] - row[3 + k]) ** 2 + (xy[1] - row[5 + k]) ** 2
        z += (row[11 + k] + row[2] * s * row[13 + k]) * np.sqrt(leg**2 - r2)
    return z


weights = st.sampled_from([(1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (1.0, 0.0, -1.0, 1.0),
                           (0.0, 1.0, 1.0, -1.0), (0.5, 0.5, 0.0, 0.0)])
unit = st.floats(-1.0, 1.0)


@settings(max_examples=40, deadline=None)
@given(
    c=st.tuples(unit, unit, unit, unit, unit), feet=st.tuples(unit, unit, unit, unit),
    legs=st.tuples(st.floats(0.8, 1.0), st.floats(0.8, 1.0)),
    pitch=st.tuples(st.floats(0.0, 0.4), st.floats(0.0, 0.4)),
    w=weights, blend=st.sampled_from([0.0, 1.0]), dur=st.floats(0.1, 1.0),
)
def test_height_kernel_is_eq3_with_eq8_and_its_rates(c, feet, legs, pitch, w, blend, dur):
    c = 0.2 * np.array(c)  # CoM within ~0.4 m of the feet: reachable by the legs
    row = np.array([0.0, dur, blend, *(0.1 * np.array(feet)), *legs, *pitch, *w])
    d_h = 0.1
    t = np.linspace(0.2 * dur, 0.8 * dur, 7)
    n = len(t)
    jet, beta, dbeta, p = np.empty((3, n, 3)), np.empty(n), np.empty(n), np.empty(n, dtype=np.intp)
    min_h2, _, _ = K.height_jet(t, _planar_path(t, c), np.array([0.0, dur]), row[None, :].copy(), d_h, 0.0,
                                1.0, jet, beta, dbeta, p)
    assert min_h2 > 0.0 and (p == 0).all()
    z = _height_numpy(t, c, row, d_h)
    np.testing.assert_allclose(jet[0, :, 2], z, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(jet[:, :, :2], _planar_path(t, c).transpose(0, 2, 1), rtol=0.0, atol=0.0)
    dz, ddz = _fd(lambda tt: _height_numpy(tt, c, row, d_h), t)
    np.testing.assert_allclose(jet[1, :, 2], dz, rtol=0.0, atol=FD_VEL_TOL)
    np.testing.assert_allclose(jet[2, :, 2], ddz, rtol=0.0, atol=FD_ACC_TOL)
    np.testing.assert_allclose(beta, blend * smoothstep5(t / dur)[0], rtol=0.0, atol=1e-12)


def test_height_kernel_reports_an_unreachable_com_as_nan_and_its_extremes():
    row = np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.9, 0.9, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    t = np.array([0.5])
    xy = np.zeros((3, 2, 1))
    xy[0, 0, 0] = 1.0  # 1 m from the foot with a 0.9 m leg
    jet, beta, dbeta, p = np.empty((3, 1, 3)), np.empty(1), np.empty(1), np.empty(1, dtype=np.intp)
    min_h2, max_r2, min_leg = K.height_jet(t, xy, np.array([0.0, 1.0]), row[None, :].copy(), 0.1, 0.0,
                                           1.0, jet, beta, dbeta, p)
    assert min_h2 == pytest.approx(0.81 - 1.0, abs=1e-15)
    assert max_r2 == pytest.approx(1.0, abs=1e-15) and min_leg == 0.9
    assert np.isnan(jet[:, 0, 2]).all()


# --- eq. (5): planar CoM jet on a curved, side-stepping path with an initial offset ------------------------

def _trajectory(curvature_pm, lateral_per_m, offset, ramp_steps=(1, 1)):
    path = WalkingPath(np.array([0.3, -0.2]), 0.4, curvature_pm, lateral_per_m)
    return ComTrajectory.build(
        path=path, speed_mps=0.4, step_period_s=0.6, first_apex_s=0.9, n_steps=5, end_s=4.2, apex_m=0.04,
        offset_w=np.array(offset), offset_duration_s=0.7, ramp_up_steps=ramp_steps[0],
        ramp_down_steps=ramp_steps[1],
    )


def _progress_numpy(traj, t):
    """s(t): between knots k and k+1 (T apart) the speed v_k + (v_k+1 - v_k) S(tau), integrated step by step
    from rest (np.cumsum of the knots' exact increments T (v_k + v_k+1) / 2), written out independently of
    the kernel's packed layout; with one ramp step each way: v T I(tau) up, v t cruise, the mirror down."""
    v_k, dt = traj.knot_speeds_mps, traj.knot_dt_s
    u = (t - traj.knot0_s) / dt
    k = np.clip(np.floor(u).astype(int), 0, len(v_k) - 2)
    tau = np.clip(u - k, 0.0, 1.0)
    s_k = np.concatenate([[0.0], np.cumsum(0.5 * dt * (v_k[1:] + v_k[:-1]))])
    return s_k[k] + dt * (v_k[k] * tau + (v_k[k + 1] - v_k[k]) * smoothstep5_integral(tau))


def _planar_numpy(traj, t):
    """c(t) = P(s(t)) + y(t) N(s(t)) with s the ramped progress and y eq. (5) / the quintics, written out
    with WalkingPath.point, smoothstep5_integral and quintic_eval; plus the blended-out offset."""
    s = _progress_numpy(traj, t)
    y = traj.apex_m * np.cos(traj.omega_rps * (t - traj.first_apex_s))
    before, after = t < traj.first_apex_s, t > traj.last_apex_s
    y[before] = quintic_eval(traj.y_start_coeffs, np.maximum(t[before], 0.0))[0]
    y[after] = quintic_eval(traj.y_end_coeffs, np.minimum(t[after], traj.end_s) - traj.last_apex_s)[0]
    pos = traj.path.point(s)[0] + y[:, None] * traj.path.frames(s)[1]
    pos += (1.0 - smoothstep5(t / traj.offset_duration_s)[0])[:, None] * traj.offset_w
    return pos.T


@settings(max_examples=25, deadline=None)
@given(
    curvature_pm=st.sampled_from([0.0, 0.5, -1.2]), lateral_per_m=st.floats(-0.2, 0.2),
    offset=st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05)), t0=st.floats(0.0, 4.0),
    ramp_steps=st.sampled_from([(1, 1), (3, 2), (4, 4)]),
)
def test_planar_kernel_is_eq5_on_the_path_and_its_rates(curvature_pm, lateral_per_m, offset, t0, ramp_steps):
    traj = _trajectory(curvature_pm, lateral_per_m, offset, ramp_steps)
    t = t0 + np.linspace(-0.05, 0.05, 5)
    t = t[_away_from_junctions(traj, t)]
    assert len(t) >= 2
    jet = traj.jet(t)
    np.testing.assert_allclose(jet[0], _planar_numpy(traj, t), rtol=0.0, atol=1e-12)
    vel, acc = _fd(lambda tt: _planar_numpy(traj, tt), t)
    np.testing.assert_allclose(jet[1], vel, rtol=0.0, atol=FD_VEL_TOL)
    np.testing.assert_allclose(jet[2], acc, rtol=0.0, atol=FD_ACC_TOL)


# --- eq. (7): swing foot ------------------------------------------------------------------------------------

PLANS = {
    "default": plan(GaitRequest(), WalkerGeometry()),
    "turning_sidestep": plan(
        GaitRequest(n_steps=5, turn_rate_rps=0.4, lateral_speed_mps=0.05), WalkerGeometry()
    ),
}


def _foot_numpy(p, k, tr):
    """Sole xy and z of foot k at relative times tr inside its eq. (7) swing segments: from + q (to - from),
    q = (g - g_lo)/(g_td - g_lo), g from reference.swing.swing_ap_position of the CoM in the stance frame
    at t_lo + S(tau) T; z = clearance_profile(tau)."""
    track = p.tracks[k]
    j = np.searchsorted(track.bounds_s, tr, side="right") - 1
    t_lo, dur = track.bounds_s[j], np.diff(track.bounds_s)[j]
    tau = (tr - t_lo) / dur
    com = p.com_trajectory.evaluate(t_lo + smoothstep5(tau)[0] * dur)[0]
    st_xy, yaw = track.stance_pose[j, :2], track.stance_pose[j, 2]
    rel = com - st_xy
    loc = np.stack([np.cos(yaw) * rel[:, 0] + np.sin(yaw) * rel[:, 1],
                    -np.sin(yaw) * rel[:, 0] + np.cos(yaw) * rel[:, 1]], axis=1)
    g = swing_ap_position(loc, [0.0, 0.0], p.request.step_width_m)
    q = (g - track.g_lo[j]) / (track.g_td[j] - track.g_lo[j])
    xy = track.from_pose[j, :2] + q[:, None] * track.delta_pose[j, :2]
    z = clearance_profile(tau, p.request.swing_height_m)[0]
    return np.column_stack([xy, z]).T


@pytest.mark.parametrize("name", list(PLANS))
def test_foot_kernel_is_eq7_in_the_stance_frame_and_its_rates(name):
    p = PLANS[name]
    rng = np.random.default_rng(3)
    n_checked = 0
    for k, side in enumerate(("left", "right")):
        track = p.tracks[k]
        for j in np.flatnonzero(track.eq7):
            lo, hi = track.bounds_s[j], track.bounds_s[j + 1]
            tr = np.sort(rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo), 6))
            t_w = lo + smoothstep5((tr - lo) / (hi - lo))[0] * (hi - lo)  # eq. (7)'s warped CoM times
            tr = tr[_away_from_junctions(p.com_trajectory, t_w) & _away_from_junctions(p.com_trajectory, tr)]
            pos, vel, acc = p.sample_foot(side, p.t0_s + tr)[:3]
            np.testing.assert_allclose(pos.T, _foot_numpy(p, k, tr), rtol=0.0, atol=1e-12)
            dpos, ddpos = _fd(lambda tt, k=k: _foot_numpy(p, k, tt), tr)
            np.testing.assert_allclose(vel.T, dpos, rtol=0.0, atol=FD_VEL_TOL)
            np.testing.assert_allclose(acc.T, ddpos, rtol=0.0, atol=FD_ACC_TOL)
            n_checked += len(tr)
    assert n_checked >= 3 * p.request.n_steps


def test_foot_kernel_reports_the_eq7_singularity():
    p = PLANS["default"]
    tb = p._tables
    j = int(np.flatnonzero(p.tracks[0].eq7)[0])
    lo, hi = p.tracks[0].bounds_s[j:j + 2]
    tr = np.array([0.5 * (lo + hi)])  # mid-swing: warped time t_lo + S(1/2) T = the same time
    seg = tb.seg.copy()
    seg[j, 12:16] = [*p.com_trajectory.jet(tr)[0, :, 0], 1.0, 0.0]  # the stance CoP under the CoM, no yaw
    pos, yaw = np.empty((3, 1, 3)), np.empty((3, 1))
    min_y = K.foot_jet(tr, tb.track_bounds[0], 0, seg, 0.05, 0.2, SINGULAR_ML_DISTANCE_M,
                       p.com_trajectory.kernel_params, pos, yaw)
    assert min_y < 1e-12
    assert np.isnan(pos[:, 0, :2]).all() and np.isfinite(pos[:, 0, 2]).all()
