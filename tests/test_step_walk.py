"""Step adaptation in the closed-loop walk (MuJoCo): a touchdown moved mid-swing is tracked, the rest of the
walk re-planned to the original goal; with ``step_adaptation`` off the same request changes nothing."""

from __future__ import annotations

import numpy as np
import pytest

from controller.walk import WalkConfig, run_walk, summarize
from controller.walk.adaptation import mpc_step_targets
from reference import GaitRequest

#: The moved footstep (0-based; index 2 is the third step, a left foot) and its move [m], plan frame:
#: 3 cm forward and 6 cm outward, requested at 40 % of its swing.
MOVED_STEP = 2
MOVE_XY_M = np.array([0.03, 0.06])
AT_SWING_FRACTION = 0.4


class ForcedMove:
    """A step-target source: from AT_SWING_FRACTION of the moved footstep's swing on, it asks for that
    footstep at its original position + MOVE_XY_M; the other footsteps where the MPC puts them (the walk's
    default source, ``mpc_step_targets``: the BoS holds the soles, so the MPC keeps its balance by where the
    next feet go, README "the soles' hull"). Keeps the first plan it is shown (the original)."""

    def __init__(self) -> None:
        self.original = None

    def __call__(self, t_s: float, the_plan, sol) -> dict[int, np.ndarray]:
        if self.original is None:
            self.original = the_plan
        fs = self.original.footsteps[MOVED_STEP]
        targets = {i: xy for i, xy in mpc_step_targets(t_s, the_plan, sol).items() if i != MOVED_STEP}
        if t_s >= fs.t_liftoff_s + AT_SWING_FRACTION * (fs.t_touchdown_s - fs.t_liftoff_s):
            targets[MOVED_STEP] = fs.position_w[:2] + MOVE_XY_M
        return targets


@pytest.fixture(scope="module")
def walks():
    results = {}
    for adaptation in (True, False):
        # with adaptation off only the moved step's landing is checked: the walk ends two steps after it
        n_steps = 6 if adaptation else MOVED_STEP + 2
        cfg = WalkConfig(gait=GaitRequest(speed_mps=0.4, n_steps=n_steps, step_width_m=0.17),
                         step_adaptation=adaptation, tail_s=0.8)
        source = ForcedMove()
        result = run_walk(cfg, step_targets=source)
        results[adaptation] = (source.original or result.plan, result)  # off: never asked
    return results


def _landed_xy(result, index: int) -> np.ndarray:
    """Measured sole position (x, y) [m] of footstep ``index`` 50 ms after its planned touchdown."""
    fs = result.plan.footsteps[index]
    k = int(np.searchsorted(result.log["t_s"], fs.t_touchdown_s + 0.05))
    return result.log[f"{fs.side}_foot_w"][k, :2]


@pytest.mark.slow
def test_moved_touchdown_is_tracked_without_a_fall(walks):
    original, result = walks[True]
    summary = summarize(result)
    assert not result.fell, result.fall_reason
    forced = [a for a in result.adaptations if MOVED_STEP in a.moved]
    assert [a.moved for a in forced] == [(MOVED_STEP,)]  # once, alone; the MPC's own moves are of others
    assert result.goal_plan is original and result.plan is result.adaptations[-1].plan
    target = original.footsteps[MOVED_STEP].position_w[:2] + MOVE_XY_M
    np.testing.assert_allclose(result.plan.footsteps[MOVED_STEP].position_w[:2], target, atol=1e-12)
    # the sole lands where it was sent (the plan frame's x, y are the world's), within 1 cm
    assert np.linalg.norm(_landed_xy(result, MOVED_STEP) - target) < 0.01
    # the rest of the walk was re-planned toward the original goal: the walk ends there, standing
    goal = original.sample(original.t_end_s).com_w[0, :2]
    assert np.linalg.norm(result.log["com_w"][-1, :2] - goal) < 0.02
    assert summary.max_foot_slip_m < 0.005
    # the swing-foot reference the WBC tracked is C2 at the switch: its second difference (the reference
    # acceleration, ~20 m/s^2 there) changes by less than 1 m/s^2 per tick around it; a jump of 1 mm in
    # position, 0.1 m/s in velocity or 1 m/s^2 in acceleration would show as >= 1 m/s^2
    t = result.log["t_s"]
    dt = t[1] - t[0]
    side = original.footsteps[MOVED_STEP].side
    k = int(np.searchsorted(t, forced[0].t_s))
    p = result.log[f"{side}_foot_plan_w"][k - 20:k + 21]
    acc = (p[2:] - 2.0 * p[1:-1] + p[:-2]) / dt**2
    assert np.abs(np.diff(acc, axis=0)).max() < 1.0


@pytest.mark.slow
def test_without_adaptation_the_request_changes_nothing(walks):
    original, result = walks[False]
    assert not result.fell
    assert result.adaptations == ()
    planned = original.footsteps[MOVED_STEP].position_w[:2]
    assert np.linalg.norm(_landed_xy(result, MOVED_STEP) - planned) < 0.01
