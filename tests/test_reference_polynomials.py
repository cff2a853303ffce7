"""The coefficient form of the smooth profiles (one product with the powers of tau) equals the closed form."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from reference.polynomials import (
    CLEARANCE_JET_COEFFS,
    SMOOTHSTEP5_JET_COEFFS,
    powers,
    quintic_eval,
    quintic_jet_coeffs,
    smoothstep5,
)
from reference.swing import clearance_profile

TAUS = st.lists(st.floats(0.0, 1.0, allow_nan=False), min_size=1, max_size=40).map(np.array)


@settings(max_examples=60, deadline=None)
@given(TAUS, st.integers(1, 8))
def test_powers_are_the_monomials(tau, degree):
    v = powers(tau, degree)
    assert v.shape == (degree + 1, len(tau))
    np.testing.assert_allclose(v, tau[None, :] ** np.arange(degree + 1)[:, None], rtol=1e-14, atol=0.0)


@settings(max_examples=60, deadline=None)
@given(TAUS, st.floats(0.01, 0.3))
def test_coefficient_jets_equal_the_closed_forms(tau, height_m):
    v = powers(tau, 6)
    # S'' peaks at 10/sqrt(3) ~ 5.8 and each coefficient is <= 180: rounding stays far below 1e-12
    np.testing.assert_allclose(SMOOTHSTEP5_JET_COEFFS @ v, np.array(smoothstep5(tau)), rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(
        height_m * CLEARANCE_JET_COEFFS @ v, np.array(clearance_profile(tau, height_m)), rtol=0.0, atol=1e-12
    )


def test_coefficient_rows_are_derivatives_of_each_other():
    # row k + 1 is d/dtau of row k: compare with the exact derivative of the coefficients
    k = np.arange(7)
    for jet in (SMOOTHSTEP5_JET_COEFFS, CLEARANCE_JET_COEFFS):
        for row in range(2):
            d = np.zeros(7)
            d[:-1] = jet[row, 1:] * k[1:]
            np.testing.assert_array_equal(jet[row + 1], d)
    s0, s1 = (SMOOTHSTEP5_JET_COEFFS[0] @ powers(np.array([x]), 6) for x in (0.0, 1.0))
    assert s0[0] == 0.0 and s1[0] == 1.0


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-2.0, 2.0, allow_nan=False), min_size=6, max_size=6).map(np.array),
    st.lists(st.floats(0.0, 1.5, allow_nan=False), min_size=1, max_size=30).map(np.array),
)
def test_quintic_jet_coefficients_equal_horner(coeffs, t_s):
    np.testing.assert_allclose(
        quintic_jet_coeffs(coeffs) @ powers(t_s, 5), np.array(quintic_eval(coeffs, t_s)), rtol=0.0, atol=1e-12
    )
