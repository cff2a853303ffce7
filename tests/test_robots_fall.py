"""Fall detection: the per-tick ``FallDetector`` and ``detect_fall`` agree; bad arguments raise ours."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from reference.errors import InvalidParameterError
from robots import ContactWrench, RobotState, detect_fall, load_robot
from robots.fall import DEFAULT_MIN_BASE_HEIGHT_M, FallDetector


@pytest.fixture(scope="module")
def talos():
    return load_robot("talos")


def _state(robot, base_z: float, other: int) -> RobotState:
    q = robot.q_nominal.copy()
    q[2] = base_z
    return RobotState(0.0, q, np.zeros(robot.nv), ContactWrench.zero(), ContactWrench.zero(), other)


@pytest.mark.parametrize(("base_z", "other", "fell"), [(1.02, 0, False), (0.59, 0, True), (0.6, 0, False),
                                                        (1.02, 2, True), (0.3, 1, True)])
def test_detector_equals_detect_fall(talos, base_z, other, fell) -> None:
    state = _state(talos, base_z, other)
    status = FallDetector(talos)(state)
    assert status == detect_fall(state, talos)
    assert status.fell is fell
    assert (status.reason == "") is (not fell)
    if base_z < DEFAULT_MIN_BASE_HEIGHT_M:
        assert f"{base_z:.3f}" in status.reason
    elif other:
        assert str(other) in status.reason


def test_detector_threshold_and_bad_arguments(talos) -> None:
    assert FallDetector(talos, 1.1)(_state(talos, 1.02, 0)).fell
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(InvalidParameterError, match="min_base_height_m"):
            FallDetector(talos, bad)
    with pytest.raises(InvalidParameterError, match="robot"):
        FallDetector("talos")
    with pytest.raises(dataclasses.FrozenInstanceError):
        FallDetector(talos).min_base_height_m = 0.1
