"""Knot times of one MPC horizon from the time of the measured state (and the plan's contact events)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from controller.mpc.config import MpcProblemConfig, check_problem_config
from reference.errors import InvalidParameterError
from reference.validation import check_finite

__all__ = ["knot_times", "warm_up"]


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
    if not (isinstance(t0_s, float) and math.isfinite(t0_s)):  # a float (np.float64 too) is checked here
        check_finite("t0_s", t0_s)
    t0 = float(t0_s)
    dt, k = config.dt_s, config.horizon_knots
    if config.knot_alignment == "relative":
        return t0 + dt * np.arange(k + 1)
    j = math.ceil((t0 + config.min_first_interval_s) / dt - 1e-9)
    if config.knot_alignment == "grid" or contact_times_s is None or len(contact_times_s) == 0:
        return np.concatenate(([t0], dt * (j + np.arange(k))))
    events = np.ascontiguousarray(contact_times_s, dtype=float)
    out = np.empty(k + 1)
    lo = t0 + config.min_first_interval_s - 1e-9 * dt
    n = _contact_knots(t0, dt, j, lo, events, out) if events.ndim == 1 else -1
    if n < 0:
        raise InvalidParameterError("contact_times_s", contact_times_s,
                                    "a sorted 1-D array of finite times [s]")
    return out[:n]


@njit(cache=True)
def _contact_knots(t0: float, dt: float, j: int, lo: float, events: np.ndarray, out: np.ndarray) -> int:
    """The ``"contacts"`` knots of :func:`knot_times` into out (K+1,): t0, then the first K of the global
    grid dt (j + i), i < 2 K + 2 (the points closer than dt/2 to an event taken out) merged with the events
    in [lo, the last grid point kept], without repeats, in order. Returns how many knots were written (K+1
    unless the grid runs out), -1 if ``events`` is not sorted and finite. One compiled loop for the dozen
    numpy calls it replaces (searchsorted, the distance table, union1d), the same numbers bit for bit."""
    n_ev = events.shape[0]
    for i in range(n_ev):
        if not math.isfinite(events[i]) or (i and events[i] < events[i - 1]):
            return -1
    k = out.shape[0] - 1
    n_grid = 2 * k + 2
    grid = np.empty(n_grid)
    for i in range(n_grid):
        grid[i] = dt * float(j + i)
    # the events within dt of the grid: [first >= grid[0] - dt, first >= grid[-1] + dt)
    a_lo, a_hi = grid[0] - dt, grid[n_grid - 1] + dt
    w0 = 0
    while w0 < n_ev and events[w0] < a_lo:
        w0 += 1
    w1 = w0
    while w1 < n_ev and events[w1] < a_hi:
        w1 += 1
    near = 0.5 * dt - 1e-9 * dt
    kept = 0
    for i in range(n_grid):
        close = False
        for w in range(w0, w1):
            if abs(grid[i] - events[w]) < near:
                close = True
                break
        if not close:
            grid[kept] = grid[i]
            kept += 1
    last = grid[kept - 1] if kept else -math.inf
    out[0] = t0
    n, g, w = 1, 0, w0
    prev = math.nan
    while n <= k and (g < kept or w < w1):
        if w < w1 and not (lo <= events[w] <= last):
            w += 1
            continue
        if g < kept and (w >= w1 or grid[g] <= events[w]):
            value = grid[g]
            g += 1
        else:
            value = events[w]
            w += 1
        if value != prev:  # union1d: each value once
            out[n] = value
            n += 1
            prev = value
    return n


def warm_up() -> None:
    """Load the ``"contacts"`` knots' kernel from numba's on-disk cache (or compile it) now, not in the
    first control period (:class:`controller.mpc.Mpc` calls this when it is built)."""
    _contact_knots(0.0, 0.1, 1, 0.0, np.array([0.5]), np.empty(3))
