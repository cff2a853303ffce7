"""Gait laws (eqs. 5, 6, 8) and the swing law (eq. 7): closed forms, the LIP orbit, finite differences."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reference import (
    AMPLITUDE_LAWS,
    GaitRequest,
    GeometryError,
    InvalidParameterError,
    amplitude_m,
    cadence_sps,
    clearance_profile,
    heel_strike_extension_m,
    lip_omega0_rps,
    oscillation_frequency_rps,
    swing_ap_position,
    swing_ap_position_jet,
)


def test_cadence_and_frequency():
    assert cadence_sps(0.4, 0.2) == pytest.approx(2.0)
    assert oscillation_frequency_rps(2.0) == pytest.approx(2 * math.pi)


def test_amplitude_closed_forms():
    kw = dict(step_width_m=0.17, speed_mps=0.4, step_length_m=0.25, omega0_rps=lip_omega0_rps(0.87))
    assert amplitude_m("tangency", **kw) == pytest.approx(0.17 / math.pi)
    assert amplitude_m("literal_unit_speed", **kw) == pytest.approx(0.17 / (2 * math.pi * 0.4))
    t = 0.25 / 0.4
    want = 0.085 * (1 - 1 / math.cosh(0.5 * kw["omega0_rps"] * t))
    assert amplitude_m("lip_periodic", **kw) == pytest.approx(want)


def test_tangency_law_is_tangent_to_cop_segment_at_saddle():
    """Observation (ii): dy/dx of eq. (5) at the saddle crossing equals d_SW / d_SL."""
    v, d_sl, d_sw = 0.4, 0.25, 0.17
    amp = amplitude_m("tangency", step_width_m=d_sw, speed_mps=v, step_length_m=d_sl, omega0_rps=1.0)
    omega = oscillation_frequency_rps(cadence_sps(v, d_sl))
    assert amp * omega / v == pytest.approx(d_sw / d_sl, rel=1e-12)


def test_lip_periodic_amplitude_is_the_lip_orbit():
    """Integrate y'' = omega0^2 (y - p) with the CoP alternating at +-d_SW/2 every T: the periodic orbit
    through y = 0 at the step switch has |y| peaking at A_y = (d_SW/2)(1 - sech(omega0 T/2))."""
    w0, d_sw, period = lip_omega0_rps(0.87), 0.17, 0.625
    amp = amplitude_m("lip_periodic", step_width_m=d_sw, speed_mps=0.4, step_length_m=0.25, omega0_rps=w0)
    ydot0 = -(d_sw / 2) * w0 * math.tanh(w0 * period / 2)  # periodic speed at the switch, heading right
    state = np.array([0.0, ydot0])
    peaks = []
    for k in range(4):
        cop = -d_sw / 2 if k % 2 == 0 else d_sw / 2
        sol = solve_ivp(lambda _t, x, c=cop: [x[1], w0**2 * (x[0] - c)], (0, period), state,
                        rtol=1e-11, atol=1e-13, dense_output=True)
        peaks.append(np.max(np.abs(sol.sol(np.linspace(0, period, 2001))[0])))
        state = sol.y[:, -1]
        assert state[0] == pytest.approx(0.0, abs=1e-8)  # back at the saddle after each step
    np.testing.assert_allclose(peaks, amp, rtol=1e-6)


def test_amplitude_laws_vs_speed():
    """lip_periodic and literal fall with speed (shorter steps in time), tangency does not."""
    def amp(law, v):
        return amplitude_m(law, step_width_m=0.1, speed_mps=v, step_length_m=0.5 * v + 0.3,
                           omega0_rps=lip_omega0_rps(0.95))
    for law in ("lip_periodic", "literal_unit_speed"):
        assert amp(law, 1.6) < amp(law, 0.7)
    assert amp("tangency", 1.6) == amp("tangency", 0.7)
    with pytest.raises(InvalidParameterError, match="amplitude_law"):
        amp("nonsense", 1.0)
    assert set(AMPLITUDE_LAWS) == {"lip_periodic", "tangency", "literal_unit_speed"}


def test_heel_strike_extension_chord():
    """Eq. (8): the chord of a circle of radius d_h over angle theta; small angles: d_h theta."""
    assert heel_strike_extension_m(0.1, math.pi / 3) == pytest.approx(0.1)  # chord at 60 deg = radius
    assert heel_strike_extension_m(0.1, 1e-4) == pytest.approx(1e-5, rel=1e-8)
    assert heel_strike_extension_m(0.1, 0.0) == 0.0
    with pytest.raises(InvalidParameterError, match="d_h_m"):
        heel_strike_extension_m(-0.1, 0.2)


@pytest.mark.parametrize("stance_y", [-0.085, 0.085])
def test_eq7_lands_one_step_ahead_with_com_at_saddle(stance_y):
    """CoM at the saddle midpoint (x_st + d_SL/2, 0): the swing foot is at x_st + d_SL."""
    d_sl, d_sw = 0.25, 0.17
    x = swing_ap_position([[1.0 + d_sl / 2, 0.0]], [1.0, stance_y], d_sw)
    assert x[0] == pytest.approx(1.0 + d_sl, abs=1e-15)
    # CoM above the stance foot in AP: the swing foot passes the stance foot
    x_mid = swing_ap_position([[1.0, 0.3 * stance_y]], [1.0, stance_y], d_sw)
    assert x_mid[0] == pytest.approx(1.0, abs=1e-15)


def test_eq7_singularity_guard():
    with pytest.raises(GeometryError, match="singular"):
        swing_ap_position([[0.1, -0.085]], [0.0, -0.085], 0.17)
    with pytest.raises(InvalidParameterError, match="step_width_m"):
        swing_ap_position([[0.1, 0.0]], [0.0, -0.085], 0.0)


def test_eq7_jet_matches_finite_differences():
    t = np.linspace(0, 0.5, 101)
    h = 1e-6

    def com(tt):
        return np.column_stack([0.4 * tt - 0.1, 0.03 * np.cos(5 * tt + 0.3)])

    def vel(tt):
        return np.column_stack([np.full_like(tt, 0.4), -0.15 * np.sin(5 * tt + 0.3)])

    def acc(tt):
        return np.column_stack([np.zeros_like(tt), -0.75 * np.cos(5 * tt + 0.3)])

    stance = np.array([0.0, -0.085])
    g, dg, ddg = swing_ap_position_jet(com(t), vel(t), acc(t), stance, 0.17)
    np.testing.assert_allclose(g, swing_ap_position(com(t), stance, 0.17), atol=1e-15)
    gp, dgp, _ = swing_ap_position_jet(com(t + h), vel(t + h), acc(t + h), stance, 0.17)
    gm, dgm, _ = swing_ap_position_jet(com(t - h), vel(t - h), acc(t - h), stance, 0.17)
    np.testing.assert_allclose(dg, (gp - gm) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(ddg, (dgp - dgm) / (2 * h), atol=1e-6)


def test_clearance_profile():
    tau = np.linspace(0, 1, 1001)
    z, dz, ddz = clearance_profile(tau, 0.05)
    assert z.max() == pytest.approx(0.05, abs=1e-12)
    assert z[0] == z[-1] == 0.0 and dz[0] == dz[-1] == 0.0 and ddz[0] == ddz[-1] == 0.0
    np.testing.assert_allclose(np.gradient(z, tau)[5:-5], dz[5:-5], atol=1e-5)
    np.testing.assert_allclose(np.gradient(dz, tau)[5:-5], ddz[5:-5], atol=1e-4)


def test_human_data_trends():
    """Against Orendurff et al. 2004 (step length/width assumed, see reference.human_gait):
    lip_periodic ML p-p falls with speed by a ratio close to the measured 7.0/3.9 = 1.8 (tangency: 1.0);
    eq. (3) vertical p-p rises with speed, near the data at 0.7 m/s and overestimated at 1.6 m/s as the
    paper reports; the eq. (8) heel-strike extension lowers it."""
    from reference import compare_with_orendurff

    rows = {(r.law, r.speed_mps): r for r in compare_with_orendurff()}
    lip_ratio = rows["lip_periodic", 0.7].ml_pp_m / rows["lip_periodic", 1.6].ml_pp_m
    assert 1.4 < lip_ratio < 2.2
    assert rows["tangency", 0.7].ml_pp_m == pytest.approx(rows["tangency", 1.6].ml_pp_m, rel=1e-6)
    for law in AMPLITUDE_LAWS:
        r07, r16 = rows[law, 0.7], rows[law, 1.6]
        assert r16.vertical_pp_m > r07.vertical_pp_m
        assert abs(r07.vertical_pp_m - r07.vertical_pp_measured_m) < 0.005
        assert r16.vertical_pp_m > r16.vertical_pp_measured_m
        amp = amplitude_m(law, step_width_m=0.10, speed_mps=0.7, step_length_m=0.47,
                          omega0_rps=lip_omega0_rps(1.0))
        assert r07.ml_pp_m == pytest.approx(2 * amp, rel=1e-3)  # steady state: ML p-p = 2 A_y
    heel = {(r.law, r.speed_mps): r for r in compare_with_orendurff(0.35)}
    assert heel["lip_periodic", 1.6].vertical_pp_m < rows["lip_periodic", 1.6].vertical_pp_m


def test_default_step_length_follows_speed_at_the_default_cadence():
    from reference.request import DEFAULT_CADENCE_SPS, MAX_DEFAULT_STEP_LENGTH_M, MIN_DEFAULT_STEP_LENGTH_M

    for v in (0.05, 0.2, 0.4, 0.48, 0.6, 1.0):
        g = GaitRequest(speed_mps=v)
        expected = min(max(v / DEFAULT_CADENCE_SPS, MIN_DEFAULT_STEP_LENGTH_M), MAX_DEFAULT_STEP_LENGTH_M)
        assert g.step_length_m == pytest.approx(expected, rel=1e-12)
        assert g.cadence_sps == pytest.approx(v / expected, rel=1e-12)
    assert GaitRequest(speed_mps=0.4).cadence_sps == pytest.approx(1.6)
    assert GaitRequest(speed_mps=0.4, step_length_m=0.2).step_length_m == 0.2  # explicit wins
