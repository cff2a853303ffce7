"""Fall detection from a measured :class:`RobotState`."""

from __future__ import annotations

from dataclasses import dataclass

from reference.errors import InvalidParameterError
from reference.validation import check_positive
from robots.model import RobotModel
from robots.state import RobotState

__all__ = ["DEFAULT_MIN_BASE_HEIGHT_M", "FallDetector", "FallStatus", "detect_fall"]

#: A base below this height [m] counts as a fall (Talos stands with its base at about 1.02 m).
DEFAULT_MIN_BASE_HEIGHT_M = 0.6


@dataclass(frozen=True)
class FallStatus:
    """Whether the robot fell, and why (empty reason when it did not)."""

    fell: bool
    reason: str


_STANDING = FallStatus(False, "")


@dataclass(frozen=True)
class FallDetector:
    """:func:`detect_fall` with its arguments checked once, for a per-tick loop.

    Attributes:
        robot: the robot (checked for type; thresholds may become robot-specific).
        min_base_height_m: a base below this height above the world origin is a fall [m].
    """

    robot: RobotModel
    min_base_height_m: float = DEFAULT_MIN_BASE_HEIGHT_M

    def __post_init__(self) -> None:
        check_positive("min_base_height_m", self.min_base_height_m)
        if not isinstance(self.robot, RobotModel):
            raise InvalidParameterError("robot", type(self.robot).__name__, "a RobotModel")

    def __call__(self, state: RobotState) -> FallStatus:
        """Fell if the base is below ``min_base_height_m`` or any non-sole geom touches the floor."""
        base_z = float(state.q[2])
        if base_z < self.min_base_height_m:
            return FallStatus(True, f"base height {base_z:.3f} m < {self.min_base_height_m:.3f} m")
        if state.other_contacts > 0:
            return FallStatus(True, f"{state.other_contacts} non-sole robot geom(s) touch the floor")
        return _STANDING


def detect_fall(state: RobotState, robot: RobotModel,
                min_base_height_m: float = DEFAULT_MIN_BASE_HEIGHT_M) -> FallStatus:
    """The robot fell if its base is below ``min_base_height_m`` [m] or any non-sole geom touches the floor.

    The default threshold suits Talos (nominal base height 1.02 m). ``robot`` is part of the signature
    so that callers need not change when thresholds become robot-specific; it is checked for type.
    """
    return FallDetector(robot, min_base_height_m)(state)
