"""Contact phases and force-bound ramps of one foot, in seconds, from planned and measured contact."""

from __future__ import annotations

import numpy as np
import pytest

from controller.wbc.contact import ContactRampPhase, FootContactScheduler
from reference.errors import InvalidParameterError

DT = 1e-3
RAMP = 0.03


def _run(sched, t0, duration, **flags):
    out = []
    for k in range(round(duration / DT)):
        out.append(sched.update(t0 + k * DT, **flags))
    return out


def test_liftoff_ramp_is_linear_in_time_and_ends_in_swing():
    s = FootContactScheduler(RAMP)
    first = s.update(0.0, planned_contact=True, measured_contact=True)
    assert first.touched_down and first.load == 1.0
    out = _run(s, DT, 0.05, planned_contact=False, measured_contact=True)
    loads = np.array([o.load for o in out])
    # load falls by DT / RAMP per tick until 0, then the foot is in swing with zero bounds.
    n_ramp = round(RAMP / DT)
    np.testing.assert_allclose(loads[: n_ramp - 1], 1.0 - DT / RAMP * np.arange(1, n_ramp), atol=1e-9)
    assert all(o.is_contact for o in out[: n_ramp - 1])
    assert out[-1].phase is ContactRampPhase.SWING and out[-1].load == 0.0 and not out[-1].is_contact
    assert np.all(np.diff(loads) <= 1e-12)


def test_liftoff_announced_in_advance_reaches_zero_at_liftoff():
    s = FootContactScheduler(RAMP)
    t_liftoff = 0.1
    loads = []
    for k in range(round(t_liftoff / DT) + 1):
        t = k * DT
        st = s.update(
            t, planned_contact=t < t_liftoff, measured_contact=True, liftoff_in_s=max(0.0, t_liftoff - t)
        )
        loads.append(st.load)
    assert loads[round((t_liftoff - 2 * RAMP) / DT)] == pytest.approx(1.0)
    assert loads[round((t_liftoff - RAMP / 2) / DT)] == pytest.approx(0.5, abs=DT / RAMP + 1e-9)
    assert loads[-1] == 0.0
    assert s.phase is ContactRampPhase.SWING


def test_touchdown_ramps_up_and_sets_anchor_once():
    s = FootContactScheduler(RAMP, initially_in_contact=False)
    swing = _run(s, 0.0, 0.05, planned_contact=False, measured_contact=False)
    assert all(not o.is_contact and o.load == 0.0 for o in swing)
    td = _run(s, 0.05, 0.05, planned_contact=True, measured_contact=True)
    assert td[0].touched_down and td[0].load == 0.0
    assert not any(o.touched_down for o in td[1:])
    loads = np.array([o.load for o in td])
    np.testing.assert_allclose(loads[: round(RAMP / DT)], DT / RAMP * np.arange(round(RAMP / DT)), atol=1e-9)
    assert loads[-1] == 1.0


def test_late_touchdown_descends_and_early_touchdown_becomes_contact():
    late = FootContactScheduler(RAMP, initially_in_contact=False)
    out = _run(late, 0.0, 0.02, planned_contact=True, measured_contact=False)
    assert all(o.descending and not o.is_contact for o in out)
    assert late.update(0.02, planned_contact=True, measured_contact=True).touched_down

    early = FootContactScheduler(RAMP, initially_in_contact=False)
    _run(early, 0.0, 0.02, planned_contact=False, measured_contact=False)  # airborne
    st = early.update(0.02, planned_contact=False, measured_contact=True)  # hits the ground early
    assert st.touched_down and st.is_contact


def test_foot_still_touching_after_liftoff_is_not_recaptured():
    s = FootContactScheduler(RAMP)
    out = _run(s, 0.0, 0.1, planned_contact=False, measured_contact=True)
    assert out[-1].phase is ContactRampPhase.SWING  # measured contact alone does not re-capture the foot


def test_scheduler_rejects_bad_input():
    with pytest.raises(InvalidParameterError):
        FootContactScheduler(0.0)
    with pytest.raises(InvalidParameterError):
        FootContactScheduler(RAMP).update(float("nan"), planned_contact=True, measured_contact=True)
