"""Smooth profiles: the quintic smoothstep, its integral and the quintic Hermite against closed forms and
finite differences."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from reference.polynomials import quintic_coefficients, quintic_eval, smoothstep5, smoothstep5_integral

TAUS = st.lists(st.floats(0.0, 1.0, allow_nan=False), min_size=1, max_size=40).map(np.array)


@settings(max_examples=60, deadline=None)
@given(TAUS)
def test_smoothstep_rates_are_its_derivatives(tau):
    """dS/dtau and d2S/dtau2 equal the exact derivatives of 10 t^3 - 15 t^4 + 6 t^5."""
    s, ds, dds = smoothstep5(tau)
    np.testing.assert_allclose(s, 10 * tau**3 - 15 * tau**4 + 6 * tau**5, atol=1e-12)
    np.testing.assert_allclose(ds, 30 * tau**2 - 60 * tau**3 + 30 * tau**4, atol=1e-12)
    np.testing.assert_allclose(dds, 60 * tau - 180 * tau**2 + 120 * tau**3, atol=1e-12)


def test_smoothstep_integral_is_the_integral():
    """I(tau) = int_0^tau S by the trapezoid rule on a fine grid (error O(h^2) ~ 1e-9), I(1) = 1/2."""
    tau = np.linspace(0.0, 1.0, 20001)
    s = smoothstep5(tau)[0]
    cumulative = np.concatenate(([0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(tau))))
    np.testing.assert_allclose(smoothstep5_integral(tau), cumulative, atol=1e-9)
    assert smoothstep5_integral(np.array([1.0]))[0] == 0.5


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-2.0, 2.0, allow_nan=False), min_size=6, max_size=6),
    st.floats(0.2, 2.0),
)
def test_quintic_meets_its_boundary_conditions(bc, duration_s):
    """The quintic through (p, v, a) at 0 and at T evaluates to them (Horner form, to 1e-9)."""
    c = quintic_coefficients(*bc, duration_s)
    p0, v0, a0 = quintic_eval(c, np.array([0.0]))
    p1, v1, a1 = quintic_eval(c, np.array([duration_s]))
    np.testing.assert_allclose([p0[0], v0[0], a0[0], p1[0], v1[0], a1[0]], bc, atol=1e-9)
