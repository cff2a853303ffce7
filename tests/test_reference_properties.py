"""Property-based checks of plan() over random requests: our errors or a consistent plan, never a crash."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reference import (
    AMPLITUDE_LAWS,
    GaitRequest,
    GeometryError,
    InvalidParameterError,
    WalkerGeometry,
    pendulum_height,
    plan,
)

requests = st.builds(
    GaitRequest,
    speed_mps=st.floats(0.1, 1.0),
    step_length_m=st.floats(0.08, 0.4),
    step_width_m=st.floats(0.12, 0.3),
    n_steps=st.integers(2, 6),
    double_support_share=st.floats(0.05, 0.5),
    turn_rate_rps=st.floats(-0.5, 0.5),
    lateral_speed_mps=st.floats(-0.08, 0.08),
    swing_height_m=st.floats(0.0, 0.1),
    amplitude_law=st.sampled_from(AMPLITUDE_LAWS),
    first_swing_side=st.sampled_from(["left", "right"]),
    heel_strike_pitch_rad=st.floats(0.0, 0.4),
)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_requests_give_consistent_plans_or_our_errors(data):
    try:
        request = data.draw(requests)
    except InvalidParameterError:
        return  # e.g. turn rate or lateral speed too large for the step period: rejected by name
    legs = data.draw(st.tuples(st.floats(0.8, 0.95), st.floats(0.8, 0.95)))
    geometry = WalkerGeometry(leg_length_left_m=legs[0], leg_length_right_m=legs[1])
    try:
        p = plan(request, geometry)
    except (GeometryError, InvalidParameterError):
        return
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    t = np.sort(rng.uniform(p.t0_s + 1e-4, p.t_end_s - 1e-4, 40))
    h = 1e-6
    s, sp, sm = p.sample(t), p.sample(t + h), p.sample(t - h)
    for pos, vel, acc in [("com_w", "com_vel_w", "com_acc_w"),
                          ("left_foot_pos_w", "left_foot_vel_w", "left_foot_acc_w"),
                          ("right_foot_pos_w", "right_foot_vel_w", "right_foot_acc_w")]:
        vscale = 1.0 + np.abs(getattr(s, vel)).max()
        ascale = 1.0 + np.abs(getattr(s, acc)).max()
        np.testing.assert_allclose(getattr(s, vel), (getattr(sp, pos) - getattr(sm, pos)) / (2 * h),
                                   atol=1e-6 * vscale)
        np.testing.assert_allclose(getattr(s, acc), (getattr(sp, vel) - getattr(sm, vel)) / (2 * h),
                                   atol=2e-5 * ascale)
    # phases tile the plan; the ends are at rest
    bounds = [ph.t_start_s for ph in p.phases] + [p.phases[-1].t_end_s]
    assert np.all(np.diff(bounds) > 0) and bounds[0] == p.t0_s
    for edge in (p.t0_s, p.t_end_s):
        np.testing.assert_allclose(p.sample(edge).com_vel_w, 0.0, atol=1e-12)
    # in single support z is eq. (3) of the stance pendulum
    single = [ph for ph in p.phases if ph.support != "double"]
    ph = single[len(single) // 2]
    mid = p.sample(0.5 * (ph.t_start_s + ph.t_end_s))
    leg = geometry.leg_length_m(ph.support)
    cop = getattr(mid, f"{ph.support}_foot_pos_w")[0, :2]
    assert mid.com_w[0, 2] == pytest.approx(pendulum_height(mid.com_w[:, :2], cop, leg)[0], abs=1e-12)
