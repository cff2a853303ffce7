"""Plan evaluation is batch-consistent: a vector of times (any order, out of range, on phase switches) gives
row for row what each time gives alone, and the partial samplers agree with the full sample."""

import numpy as np
import pytest

from reference import BosParams, GaitRequest, InvalidParameterError, WalkerGeometry, plan

GEO = WalkerGeometry()
PLANS = {
    "default": plan(GaitRequest(), GEO),
    "turning_heel_strike_offset": plan(
        GaitRequest(n_steps=6, turn_rate_rps=0.4, lateral_speed_mps=0.05, heel_strike_pitch_rad=0.3),
        GEO,
        left_foot_w=(0.3, 1.1, 0.5),
        right_foot_w=(0.38, 0.93, 0.4),
        com_w=(0.35, 1.0, 0.84),
        t0_s=3.0,
        require_feasible_com=False,  # a 0.3 rad heel strike asks the CoM to fall at 1.07 g
    ),
    "sidestep_unequal_legs": plan(
        GaitRequest(n_steps=5, speed_mps=0.3, lateral_speed_mps=-0.08, heel_strike_pitch_rad=0.2),
        WalkerGeometry(leg_length_left_m=0.9, leg_length_right_m=0.86),
        require_feasible_com=False,  # unequal legs and a heel strike: the CoM would fall at 1.3 g
    ),
    "right_first_long_double_support": plan(
        GaitRequest(n_steps=2, first_swing_side="right", double_support_share=0.4), GEO
    ),
}
TOL = 1e-12  # same arithmetic either way: agreement to rounding


def _times(p):
    rng = np.random.default_rng(7)
    switches = [ph.t_start_s for ph in p.phases] + [p.t_end_s]
    return {
        "grid": np.linspace(p.t0_s - 0.5, p.t_end_s + 0.5, 1501),
        "unsorted": rng.uniform(p.t0_s - 0.2, p.t_end_s + 0.2, 61),
        "switches": np.array(switches),
        "scalar": p.t0_s + 0.37 * p.duration_s,
        "list": [p.t0_s + 0.1, p.t0_s + 2.0],
    }


def _close(new, old):
    new, old = np.asarray(new, dtype=float), np.asarray(old, dtype=float)
    assert new.shape == old.shape
    np.testing.assert_allclose(new, old, rtol=0.0, atol=TOL)


@pytest.mark.parametrize("name", list(PLANS))
def test_batched_sample_equals_one_time_at_a_time(name):
    p = PLANS[name]
    times = _times(p)
    t_all = np.concatenate([np.atleast_1d(np.asarray(t, dtype=float)) for t in times.values()])
    t_pick = t_all[:: max(1, len(t_all) // 40)]
    batch = p.sample(t_pick)
    for i, t in enumerate(t_pick):
        one = p.sample(float(t))
        for field in one.__dataclass_fields__:
            _close(np.asarray(getattr(batch, field))[i], np.asarray(getattr(one, field))[0])
    assert batch.left_in_contact.dtype == bool and batch.phase_index.dtype.kind == "i"


@pytest.mark.parametrize("name", list(PLANS))
def test_partial_samplers_agree_with_the_full_sample(name):
    p = PLANS[name]
    for t in _times(p).values():
        full = p.sample(t)
        pos, vel, acc = p.sample_com(t)
        _close(pos, full.com_w)
        _close(vel, full.com_vel_w)
        _close(acc, full.com_acc_w)
        for side in ("left", "right"):
            f_pos, f_vel, f_acc, yaw, yaw_rate, _ = p.sample_foot(side, t)
            _close(f_pos, getattr(full, f"{side}_foot_pos_w"))
            _close(f_vel, getattr(full, f"{side}_foot_vel_w"))
            _close(f_acc, getattr(full, f"{side}_foot_acc_w"))
            _close(yaw, getattr(full, f"{side}_foot_yaw_rad"))
            _close(yaw_rate, getattr(full, f"{side}_foot_yaw_rate_rps"))


def test_unsorted_times_give_the_sorted_rows_permuted():
    p = PLANS["turning_heel_strike_offset"]
    t = np.random.default_rng(3).uniform(p.t0_s - 0.2, p.t_end_s + 0.2, 101)
    order = np.argsort(t)
    a, b = p.sample(t), p.sample(t[order])
    for field in a.__dataclass_fields__:
        _close(np.asarray(getattr(a, field))[order], getattr(b, field))


@pytest.mark.parametrize("bad", [np.nan, np.inf, [0.1, np.nan], np.zeros((2, 2))])
def test_bad_times_still_name_the_value(bad):
    p = PLANS["default"]
    for call in (p.sample, p.sample_com, lambda t: p.sample_foot("left", t), p.support_halfplanes):
        with pytest.raises(InvalidParameterError, match="t_s"):
            call(bad)


@pytest.mark.parametrize("name", list(PLANS))
def test_sorted_windows_of_one_or_two_phases_equal_the_gathered_rows(name):
    # sorted times within one or two phases take the per-phase path; reversed, the per-time gather
    p = PLANS[name]
    windows = [np.arange(f.t_liftoff_s, f.t_liftoff_s + p.step_period_s, 1e-3) for f in p.footsteps]
    windows += [np.linspace(ph.t_start_s, ph.t_end_s, 23) for ph in p.phases]
    for t in windows:
        a, b = p.sample(t), p.sample(t[::-1])
        for field in a.__dataclass_fields__:
            _close(np.asarray(getattr(a, field))[::-1], getattr(b, field))
        for x, y in zip(p.sample_com(t), p.sample_com(t[::-1]), strict=True):
            _close(x[::-1], y)
        for side in ("left", "right"):
            for x, y in zip(p.sample_foot(side, t), p.sample_foot(side, t[::-1]), strict=True):
                _close(x[::-1], y)


@pytest.mark.parametrize("name", list(PLANS))
def test_sample_with_halfplanes_equals_the_three_calls(name):
    p = PLANS[name]
    params = BosParams(a_m=0.04, e_m=0.05)
    for t in _times(p).values():
        s, sup_a, sup_b, bos_a, bos_b = p.sample_with_halfplanes(
            t, n_support_rows=10, bos_params=params, n_bos_rows=6
        )
        ref = p.sample(t)
        for field in s.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(s, field), getattr(ref, field))
        for got, want in zip((sup_a, sup_b), p.support_halfplanes(t, n_rows=10), strict=True):
            np.testing.assert_array_equal(got, want)
        for got, want in zip((bos_a, bos_b), p.bos_halfplanes(t, params, n_rows=6), strict=True):
            np.testing.assert_array_equal(got, want)
    with pytest.raises(InvalidParameterError, match="n_rows"):
        p.sample_with_halfplanes(p.t0_s, n_support_rows=3)
