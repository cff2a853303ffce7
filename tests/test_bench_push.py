"""``bench/push.py``'s ``--scan``: its dv grid and its tally (no walks: the cells' rows are made here)."""

from __future__ import annotations

from types import ModuleType

import pytest
from bench_scripts import load_bench

from reference.errors import InvalidParameterError


@pytest.fixture(scope="module")
def push() -> ModuleType:
    return load_bench("push")


def test_the_scan_grid_holds_both_ends_without_float_drift(push: ModuleType) -> None:
    """0.26:0.36:0.01 is the 11 values 0.26, 0.27, ..., 0.36 exactly as typed (10 steps of a binary-inexact
    0.01 would end at 0.36000000000000004 or drop it); one value when LO = HI."""
    grid = push.scan_grid("0.26:0.36:0.01")
    assert len(grid) == 11 and grid[0] == 0.26 and grid[-1] == 0.36 and grid[7] == 0.33
    assert push.scan_grid("0.3:0.3:0.05") == (0.3,)
    assert push.scan_grid("0.2:0.35:0.1") == (0.2, 0.3)  # HI need not be on the grid


@pytest.mark.parametrize("text", ["0.3:0.2:0.01", "0:0.2:0.1", "0.1:0.2:0", "0.1:0.2", "a:b:c", "nan:1:0.1",
                                  "0.1:100:0.0001"])
def test_a_bad_scan_names_the_flag(push: ModuleType, text: str) -> None:
    with pytest.raises(InvalidParameterError, match="--scan"):
        push.scan_grid(text)


def test_the_tally_counts_completed_walks_by_phase_in_dv_order(push: ModuleType) -> None:
    """Rows as the runner reports cells, out of order: per variant and direction, the grid ascending, each
    phase's outcomes in the grid's order, and the counts."""
    outcomes = {("zmp", "ss20"): [True, True, False], ("zmp", "ds"): [True, False, False],
                ("zmp+mos", "ss20"): [True, False, True], ("zmp+mos", "ds"): [False, False, False]}
    grid = (0.30, 0.31, 0.32)
    rows = [{"cell.variant": v, "cell.direction": "inward", "cell.phase": ph, "cell.dv_mps": dv,
             "survived": ok} for (v, ph), oks in outcomes.items() for dv, ok in zip(grid, oks, strict=True)]
    tally = push.scan_tally(rows[::-1])
    for variant in ("zmp", "zmp+mos"):
        entry = tally[variant]["inward"]
        assert entry["dv_mps"] == list(grid)
        for phase in ("ss20", "ds"):
            assert entry["completed"][phase] == outcomes[(variant, phase)]
        assert entry["n_walks"] == 6
    assert (tally["zmp"]["inward"]["n_completed"], tally["zmp+mos"]["inward"]["n_completed"]) == (3, 2)


def test_targets_name_a_direction_without_a_target(push: ModuleType) -> None:
    with pytest.raises(InvalidParameterError, match="--directions"):
        push._target_dvs(("inward", "forward-outward"))
    assert push._target_dvs(("inward",)) == {"inward": (0.30,)}


def test_step_adaptation_fields_set_the_adapted_variants_only(push: ModuleType) -> None:
    """``--set mpc.problem.step_adaptation.NAME=VALUE`` (the step-adjusting MPC's ``StepAdaptation``) goes to
    the adapted variants; the base walk and the fixed-footstep variants do not get it (a fixed-footstep walk
    refuses footstep variables); a bad value, or such a field with no adapted variant, names its flag
    before any walk runs."""
    key = "mpc.problem.step_adaptation.mos_liftoff_test"
    base, variants, adaptation, sets = push.study_variants({key: "never", "gait.n_steps": 7}, ("zmp+mos",),
                                                           no_fixed=False, no_adapted=False)
    assert adaptation and sets == ("zmp+mos",) and base.gait.n_steps == 7
    assert base.mpc.problem.step_adaptation is None
    assert variants["zmp+mos adapted"][key] == "never" and key not in variants["zmp+mos fixed"]
    with pytest.raises(InvalidParameterError, match=key):
        push.study_variants({key: "sometimes"}, ("zmp+mos",), no_fixed=False, no_adapted=False)
    with pytest.raises(InvalidParameterError, match="--set"):
        push.study_variants({key: "never"}, ("zmp+mos",), no_fixed=False, no_adapted=True)
