"""Knot times of one MPC horizon from the time of the measured state (and the plan's contact events)."""

from __future__ import annotations

import math

import numpy as np

from controller.mpc.config import MpcProblemConfig, check_problem_config
from reference.errors import InvalidParameterError
from reference.validation import check_finite

__all__ = ["knot_times"]


def knot_times(t0_s: float, config: MpcProblemConfig,
               contact_times_s: np.ndarray | None = None) -> np.ndarray:
    """K+1 knot times [s] starting at the measurement time ``t0_s``.

    ``"relative"``: t0 + k dt. ``"grid"``: t0, then the global grid points j*dt from the first one at least
    ``min_first_interval_s`` after t0 (the first interval is in [min_first_interval_s, dt + min_first)), so
    that knots stay on contact switches that lie on the grid. ``"contacts"`` (default): the same global
    grid with every contact event (lift-off, touchdown; ``contact_times_s``, sorted) put in as a knot and
    the grid point closer than dt/2 to it taken out, so every interval lies in one contact phase. That is
    what makes the eq. 9 constraint hold in continuous time: a knot's support polygon and BoS apply to its
    whole interval, and with ``mos_intersample`` the XCoM at a lift-off knot lies in both the double-support
    BoS before it and the single-support one after it (on the plain grid a lift-off inside an interval
    met the single-support BoS only at the next knot, up to 0.1 s late, and the measured MoS jumped to -2
    cm there; README, "Measured results"). Without contact times it is ``"grid"``. The knots are a fixed
    global set, so consecutive solves share them as on the grid.
    """
    check_problem_config(config)
    check_finite("t0_s", t0_s)
    t0 = float(t0_s)
    dt, k = config.dt_s, config.horizon_knots
    if config.knot_alignment == "relative":
        return t0 + dt * np.arange(k + 1)
    j = math.ceil((t0 + config.min_first_interval_s) / dt - 1e-9)
    if config.knot_alignment == "grid" or contact_times_s is None or len(contact_times_s) == 0:
        return np.concatenate(([t0], dt * (j + np.arange(k))))
    events = np.asarray(contact_times_s, dtype=float)
    if events.ndim != 1 or not np.all(np.isfinite(events)) or np.any(np.diff(events) < 0.0):
        raise InvalidParameterError("contact_times_s", contact_times_s,
                                    "a sorted 1-D array of finite times [s]")
    grid = dt * (j + np.arange(2 * k + 2))  # more than enough: each event takes out at most one grid point
    lo = t0 + config.min_first_interval_s - 1e-9 * dt
    window = events[np.searchsorted(events, grid[0] - dt):np.searchsorted(events, grid[-1] + dt)]
    if window.size:
        near = np.abs(grid[:, None] - window[None, :]).min(axis=1) < 0.5 * dt - 1e-9 * dt
        grid = grid[~near]
    merged = np.union1d(grid, window[(window >= lo) & (window <= grid[-1])])
    return np.concatenate(([t0], merged[:k]))
