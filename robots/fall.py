"""Fall detection from a measured :class:`RobotState`."""

from __future__ import annotations

from dataclasses import dataclass

from reference.errors import InvalidParameterError
from reference.validation import check_positive
from robots.model import RobotModel
from robots.state import RobotState

__all__ = ["DEFAULT_MIN_BASE_HEIGHT_M", "FallStatus", "detect_fall"]

#: A base below this height [m] counts as a fall (Talos stands with its base at about 1.02 m).
DEFAULT_MIN_BASE_HEIGHT_M = 0.6


@dataclass(frozen=True)
class FallStatus:
    """Whether the robot fell, and why (empty reason when it did not)."""

    fell: bool
    reason: str


def detect_fall(state: RobotState, robot: RobotModel,
                min_base_height_m: float = DEFAULT_MIN_BASE_HEIGHT_M) -> FallStatus:
    """The robot fell if its base is below ``min_base_height_m`` [m] or any non-sole geom touches the floor.

    The default threshold suits Talos (nominal base height 1.02 m). ``robot`` is part of the signature
    so that callers need not change when thresholds become robot-specific; it is checked for type.
    """
    check_positive("min_base_height_m", min_base_height_m)
    if not isinstance(robot, RobotModel):
        raise InvalidParameterError("robot", type(robot).__name__, "a RobotModel")
    base_z = float(state.q[2])
    if base_z < min_base_height_m:
        return FallStatus(True, f"base height {base_z:.3f} m < {min_base_height_m:.3f} m")
    if state.other_contacts > 0:
        return FallStatus(True, f"{state.other_contacts} non-sole robot geom(s) touch the floor")
    return FallStatus(False, "")
