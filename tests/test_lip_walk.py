"""``bench/lip_walk.py``: the walk's MPC on the exact LIP along a robot's own plan (no robot, no whole-body
QP). iCub's brisk walk (issue 15, Froude number 0.06: 0.53 m/s in 0.215 m steps at 2.5 steps/s, a 0.081 s
double support) is tracked with iCub's MPC settings, and not with those before (knots on the 0.1 s grid,
eq. 9 rows), so the check can fail."""

from __future__ import annotations

from types import ModuleType

import pytest
from bench_scripts import load_bench


@pytest.fixture(scope="module")
def lip_walk() -> ModuleType:
    return load_bench("lip_walk")


def test_icubs_mpc_tracks_its_brisk_plan_on_the_exact_lip(lip_walk: ModuleType) -> None:
    """8 steps at 0.53 m/s (iCub's 3-step start): the CoM stays within 3 / 1.5 cm (x / y) of the plan after
    the first lift-off (1.9 / 0.8 cm measured) and ends within 1 cm of its end (1.1 mm); no ZMP row is
    violated. With the grid knots and the eq. 9 rows the same MPC leaves the plan by 0.5 m (diverged) 3.2 s
    into the plan, in the second step at full speed."""
    row = lip_walk.lip_walk("icub", 0.53, 8, {}, {})
    assert (row["knot_alignment"], row["constraint_set"]) == ("contacts", "zmp")  # iCub's config
    assert row["step_length_m"] == pytest.approx(0.215)
    assert not row["diverged"]
    assert row["max_com_error_x_m"] < 0.03 and row["max_com_error_y_m"] < 0.015
    assert row["final_error_m"] < 0.01
    assert row["violated_zmp"] == 0
    before = lip_walk.lip_walk("icub", 0.53, 8, {"knot_alignment": "grid", "constraint_set": "zmp+mos"}, {})
    assert before["diverged"]
