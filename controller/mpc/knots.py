"""Knot times of one MPC horizon from the time of the measured state."""

from __future__ import annotations

import math

import numpy as np

from controller.mpc.config import MpcProblemConfig, check_problem_config
from reference.validation import check_finite

__all__ = ["knot_times"]


def knot_times(t0_s: float, config: MpcProblemConfig) -> np.ndarray:
    """K+1 knot times [s] starting at the measurement time ``t0_s``.

    ``"relative"``: t0 + k dt. ``"grid"``: t0, then the global grid points j*dt from the first one at least
    ``min_first_interval_s`` after t0 (the first interval is in [min_first_interval_s, dt + min_first)), so
    that knots stay on contact switches that lie on the grid.
    """
    check_problem_config(config)
    check_finite("t0_s", t0_s)
    t0 = float(t0_s)
    dt, k = config.dt_s, config.horizon_knots
    if config.knot_alignment == "relative":
        return t0 + dt * np.arange(k + 1)
    j = math.ceil((t0 + config.min_first_interval_s) / dt - 1e-9)
    return np.concatenate(([t0], dt * (j + np.arange(k))))
