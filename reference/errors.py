"""The package's one exception root and its subclasses.

Every error raised on purpose by ``reference``, ``robots`` or ``controller`` derives from
:class:`SaddlewalkError`. Subclasses carry the offending value and say what would be valid, so a
user never has to read a traceback from deep inside a solver to learn what was wrong.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "GeometryError",
    "InfeasibleGaitError",
    "InvalidParameterError",
    "RobotModelError",
    "SaddlewalkError",
    "SolverError",
    "raise_if_interrupted",
]


class SaddlewalkError(Exception):
    """Root of every error raised on purpose by saddlewalk."""


class InvalidParameterError(SaddlewalkError, ValueError):
    """A user-supplied value is out of its valid range.

    Attributes:
        name: name of the parameter, as the user spelled it.
        value: the value that was given.
        expected: what would have been valid, in words.
    """

    def __init__(self, name: str, value: Any, expected: str) -> None:
        self.name = name
        self.value = value
        self.expected = expected
        super().__init__(f"invalid {name}={value!r}: expected {expected}")


class GeometryError(SaddlewalkError, ValueError):
    """A geometrically impossible configuration (legs too short for the stance, singular slope, ...)."""


class InfeasibleGaitError(InvalidParameterError, GeometryError):
    """A valid-looking request whose plan is physically impossible (eq. (7) singular, a CoM that would have
    to fall faster than g): names the request field to change, with a hint."""


class RobotModelError(SaddlewalkError, LookupError):
    """A robot, frame or model file that does not exist or does not load."""


class SolverError(SaddlewalkError, RuntimeError):
    """A numerical solver failed in a way that has no reported fallback."""


def raise_if_interrupted(interrupted: bool) -> None:
    """Give a Ctrl-C that a solver caught back to Python: ``KeyboardInterrupt("SIGINT")`` if ``interrupted``.

    The ``osqp`` wheels are built with OSQP's interrupt listener: for the length of a ``solve()`` OSQP
    replaces the process's SIGINT handler with its own, which stops the iterations and returns the status
    ``interrupted`` (``OSQP_SIGINT``), then puts Python's handler back. A SIGINT that lands inside a solve
    therefore never reaches Python: the caller would see one unsolved QP (a held whole-body command, an MPC
    fallback) and a walk would go on as if Ctrl-C had not been pressed. Every direct OSQP call (the
    whole-body QP's ``controller.wbc.osqp.PatternOsqp``, the MPC's ``osqp`` backend) passes its status
    through here. (CasADi's ``osqp`` plugin does not catch the signal: Python raises it after the call.)
    """
    if interrupted:
        raise KeyboardInterrupt("SIGINT")
