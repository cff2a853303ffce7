"""The optimised Plan evaluation equals the frozen pre-optimisation one (bench/_reference_v0.py) to 1e-12."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from reference import GaitRequest, InvalidParameterError, WalkerGeometry, plan

_V0_PATH = Path(__file__).resolve().parents[1] / "bench" / "_reference_v0.py"
_spec = importlib.util.spec_from_file_location("_reference_v0", _V0_PATH)
v0 = importlib.util.module_from_spec(_spec)
sys.modules["_reference_v0"] = v0  # dataclasses resolve the module by name
_spec.loader.exec_module(v0)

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
    ),
    "sidestep_unequal_legs": plan(
        GaitRequest(n_steps=5, speed_mps=0.3, lateral_speed_mps=-0.08, heel_strike_pitch_rad=0.2),
        WalkerGeometry(leg_length_left_m=0.9, leg_length_right_m=0.86),
    ),
    "right_first_long_double_support": plan(
        GaitRequest(n_steps=2, first_swing_side="right", double_support_share=0.4), GEO
    ),
}
TOL = 1e-12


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
def test_sample_equals_frozen_reference(name):
    p = PLANS[name]
    ref = v0.from_plan(p)
    for t in _times(p).values():
        new, old = p.sample(t), ref.sample(t)
        for field in old.__dataclass_fields__:
            _close(getattr(new, field), getattr(old, field))
        assert np.array_equal(new.phase_index, old.phase_index)
        assert new.left_in_contact.dtype == bool and new.phase_index.dtype.kind == "i"


@pytest.mark.parametrize("name", list(PLANS))
def test_partial_samplers_and_polygons_equal_frozen_reference(name):
    p = PLANS[name]
    ref = v0.from_plan(p)
    for t in _times(p).values():
        for a, b in zip(p.sample_com(t), ref.sample_com(t), strict=True):
            _close(a, b)
        for side in ("left", "right"):
            for a, b in zip(p.sample_foot(side, t), ref.sample_foot(side, t), strict=True):
                _close(a, b)
        for a, b in zip(p.support_halfplanes(t, 8), ref.support_halfplanes(t, 8), strict=True):
            _close(a, b)
        for a, b in zip(p.bos_halfplanes(t, None, 4), ref.bos_halfplanes(t, None, 4), strict=True):
            _close(a, b)


def test_com_trajectory_evaluate_equals_frozen_reference():
    for p in PLANS.values():
        ct = p.com_trajectory
        ref = v0.from_plan(p).com_trajectory
        t = np.linspace(-0.3, ct.end_s + 0.3, 777)
        for a, b in zip(ct.evaluate(t), ref.evaluate(t), strict=True):
            _close(a, b)
            assert a.flags.c_contiguous


@pytest.mark.parametrize("bad", [np.nan, np.inf, [0.1, np.nan], np.zeros((2, 2))])
def test_bad_times_still_name_the_value(bad):
    p = PLANS["default"]
    for call in (p.sample, p.sample_com, lambda t: p.sample_foot("left", t), p.support_halfplanes):
        with pytest.raises(InvalidParameterError, match="t_s"):
            call(bad)
