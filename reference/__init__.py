"""Saddle-space reference planner (pure numpy): Tiseo, Veluvolu, Ang (2019)."""

from reference.errors import (
    GeometryError,
    InvalidParameterError,
    RobotModelError,
    SaddlewalkError,
    SolverError,
)

__all__ = [
    "GeometryError",
    "InvalidParameterError",
    "RobotModelError",
    "SaddlewalkError",
    "SolverError",
]
