"""Input checks shared by every package: raise :class:`InvalidParameterError`, never ``assert``."""

from __future__ import annotations

import math

import numpy as np

from reference.errors import InvalidParameterError

__all__ = ["as_points", "check_finite", "check_in_range", "check_positive", "check_real"]


def check_finite(name: str, value: float | np.ndarray) -> None:
    """Raise if ``value`` is not numeric or holds NaN or inf."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidParameterError(name, value, "a real number or an array of them") from err
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(name, value, "a finite number (no NaN or inf)")


def check_real(name: str, value: float) -> None:
    """Raise unless ``value`` is one finite real number (not a bool, string or array)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InvalidParameterError(name, value, "a real number")
    if not math.isfinite(float(value)):
        raise InvalidParameterError(name, value, "a finite number (no NaN or inf)")


def check_positive(name: str, value: float, *, allow_zero: bool = False) -> None:
    """Raise unless ``value`` is a finite number > 0 (>= 0 with ``allow_zero``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InvalidParameterError(name, value, "a real number")
    if not math.isfinite(float(value)):
        raise InvalidParameterError(name, value, "a finite number (no NaN or inf)")
    if allow_zero and value < 0:
        raise InvalidParameterError(name, value, "a number >= 0")
    if not allow_zero and value <= 0:
        raise InvalidParameterError(name, value, "a number > 0")


def check_in_range(name: str, value: float, lo: float, hi: float, *, closed: bool = True) -> None:
    """Raise unless ``value`` is a real number with ``lo <= value <= hi`` (strict with ``closed=False``)."""
    check_real(name, value)
    ok = lo <= value <= hi if closed else lo < value < hi
    if not ok:
        brackets = "[]" if closed else "()"
        raise InvalidParameterError(name, value, f"a number in {brackets[0]}{lo}, {hi}{brackets[1]}")


def as_points(name: str, value: object, *, dim: int = 2) -> np.ndarray:
    """Return ``value`` as a finite float array of shape (N, dim); a single point (dim,) gives N = 1."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(name, value, f"an array of shape (N, {dim}) or ({dim},)") from exc
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise InvalidParameterError(name, value, f"an array of shape (N, {dim}) or ({dim},)")
    check_finite(name, arr)
    return arr
