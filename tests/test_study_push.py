"""The push protocol: directions relative to the stance foot, phases, impulse, bisection, MuJoCo survival."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import study_fakes as fakes

from controller.study.cases import run_walk_case
from controller.study.engines import open_engine
from controller.study.fields import apply_overrides
from controller.study.push import (
    DIRECTIONS,
    PushProtocol,
    push_cells,
    push_config,
    run_push_study,
    worst_by_direction,
)
from controller.study.runner import RunOptions, survived
from controller.walk import WalkConfig, geometry_from_robot
from reference import GaitRequest, plan
from reference.errors import InvalidParameterError
from robots import load_robot

MASS_KG = load_robot("talos").mass_kg


def _pushed(protocol: PushProtocol, direction: str, phase: str, dv: float) -> WalkConfig:
    base = apply_overrides(WalkConfig(), {"gait.n_steps": protocol.n_steps})
    return push_config(base, protocol, direction, phase, dv, mass_kg=MASS_KG)


def test_outward_is_away_from_the_stance_foot_and_flips_with_it() -> None:
    # step 3 (index 2) swings the left foot: stance on the right, so outward is to the left (+y)
    third = _pushed(PushProtocol(step_index=2), "outward", "ss45", 0.3).push.force_w
    fourth = _pushed(PushProtocol(step_index=3), "outward", "ss45", 0.3).push.force_w
    assert third[1] > 0 and fourth[1] < 0
    assert third[0] == pytest.approx(0.0, abs=1e-9) and fourth[0] == pytest.approx(0.0, abs=1e-9)
    inward = _pushed(PushProtocol(step_index=2), "inward", "ss45", 0.3).push.force_w
    assert inward[1] == pytest.approx(-third[1])
    diagonal = np.array(_pushed(PushProtocol(), "backward-outward", "ss45", 0.3).push.force_w)
    assert math.degrees(math.atan2(diagonal[1], diagonal[0])) == pytest.approx(135.0)


def test_phase_timing_and_impulse() -> None:
    protocol = PushProtocol(duration_s=0.1)
    gait = GaitRequest(n_steps=protocol.n_steps)
    steps = plan(gait, geometry_from_robot(load_robot("talos")), t0_s=WalkConfig().settle_s).footsteps
    third = steps[2]
    for phase, fraction in (("ss20", 0.2), ("ss45", 0.45), ("ss70", 0.7)):
        push = _pushed(protocol, "forward", phase, 0.25).push
        single_support_s = third.t_touchdown_s - third.t_liftoff_s
        assert push.start_s == pytest.approx(third.t_liftoff_s + fraction * single_support_s)
        assert push.duration_s == 0.1
        impulse_ns = np.linalg.norm(push.force_w) * push.duration_s
        assert impulse_ns == pytest.approx(0.25 * MASS_KG)  # dv = impulse / mass
    ds = _pushed(protocol, "forward", "ds", 0.25).push
    mid_ds = 0.5 * (steps[1].t_touchdown_s + third.t_liftoff_s)
    assert ds.start_s + 0.5 * ds.duration_s == pytest.approx(mid_ds)  # centred on mid double support


@pytest.mark.parametrize(("kw", "named"), [
    ({"directions": ("sideways",)}, "direction='sideways'"),
    ({"phases": ("ss120",)}, "phase='ss120'"),
    ({"phases": ("mid",)}, "phase='mid'"),
    ({"duration_s": 0.0}, "duration_s=0.0"),
    ({"tol_dv_mps": -0.02}, "tol_dv_mps=-0.02"),
    ({"steps_after": 0}, "steps_after=0"),
])
def test_bad_protocols_name_the_field(kw: dict, named: str) -> None:
    with pytest.raises(InvalidParameterError) as err:
        PushProtocol(**kw)
    assert named in str(err.value)


def test_variants_are_validated_before_anything_runs() -> None:
    with pytest.raises(InvalidParameterError, match="step_adaptaton"):
        push_cells(WalkConfig(), PushProtocol(), {"adapted": {"step_adaptaton": True}})
    cells = push_cells(WalkConfig(), PushProtocol(), {"zmp": {"mpc.problem.constraint_set": "zmp"}})
    assert len(cells) == len(DIRECTIONS) * 4


def test_the_study_bisects_each_cell_in_parallel(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(fakes.ENV_DIR, str(tmp_path))
    protocol = PushProtocol(directions=("outward", "forward"), phases=("ss45", "ds"), max_dv_mps=0.5,
                            tol_dv_mps=0.02)
    base = apply_overrides(WalkConfig(), {"gait.swing_height_m": 0.0})
    options = RunOptions(timeout_s=60.0, case_fn=fakes.fake_case)
    with open_engine(workers=2) as engine:
        variants = {"zmp": {"mpc.problem.constraint_set": "zmp"}}
        results, report = run_push_study(base, protocol, tmp_path / "r", engine, options, variants=variants,
                                         progress=False)
    threshold_mps = fakes.FATAL_PUSH_N * protocol.duration_s / MASS_KG  # the fake falls above 123.4 N
    assert len(results) == 4 and report.n_errors == 0
    for r in results:
        assert threshold_mps - 0.02 <= r.dv_mps <= threshold_mps
        assert r.impulse_ns == pytest.approx(r.dv_mps * MASS_KG)
    worst = worst_by_direction(results, "zmp")
    assert set(worst) == {"outward", "forward"} and all(v <= threshold_mps for v in worst.values())


@pytest.mark.slow
def test_a_small_push_is_survived_and_a_large_one_topples_talos() -> None:
    assert PushProtocol().n_steps == 7  # the default: two steps, the pushed one, four after it
    protocol = PushProtocol(steps_after=2)  # survival is judged the same way on a walk two steps shorter
    small = run_walk_case(_pushed(protocol, "outward", "ss45", 0.05), math.inf, None)
    large = run_walk_case(_pushed(protocol, "outward", "ss45", 1.5), math.inf, None)
    assert small["steps_planned"] == protocol.n_steps == 5
    assert survived({**small, "status": "done"}) and small["steps_completed"] == 5
    # toppled: either the fall detector fired, or the whole-body QP found no command for 100 ticks in a row
    # while the robot went over (the walk stops as ``controller_error``); neither counts as survived
    assert large["fell"] or large["status"] == "controller_error"
    assert not survived({**large, "status": "done"})
    assert large["steps_completed"] <= protocol.step_index + 1  # it fell during or right after the push
