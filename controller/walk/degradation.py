"""Degradation made visible: held whole-body commands and MPC fallbacks, reported once and then rate-limited
(in simulated time, so a run reports the same on any machine), and the stop after too many held commands."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["NOTICE_PERIOD_S", "DegradationMonitor"]

#: At most one notice per kind per this much simulated time [s]; the events in between are counted.
NOTICE_PERIOD_S = 1.0


class _Counter:
    """Events of one kind: total, in a row, and not yet reported, with the time of the last notice."""

    def __init__(self, what: str) -> None:
        self.what = what
        self.total = 0
        self.in_a_row = 0
        self.unreported = 0
        self.last_notice_s = -float("inf")

    def event(self, t_s: float, notify: Callable[[str], None], period_s: float) -> None:
        self.total += 1
        self.in_a_row += 1
        self.unreported += 1
        if t_s - self.last_notice_s >= period_s:
            notify(f"t={t_s:6.3f} s  {self.what} ({self.in_a_row} in a row, {self.total} in all)")
            self.last_notice_s = t_s
            self.unreported = 0

    def flush(self, t_s: float, notify: Callable[[str], None]) -> None:
        if self.unreported:
            notify(f"t={t_s:6.3f} s  {self.what}: {self.unreported} more since the last notice "
                   f"({self.total} in all)")
            self.unreported = 0


class DegradationMonitor:
    """Counts held whole-body commands and MPC fallbacks and reports them through ``notify``.

    Args:
        notify: receives one line per notice.
        max_held_wbc_ticks: :meth:`wbc_tick` asks to stop after this many held commands in a row.
        period_s: at most one notice per kind per this much simulated time [s].
    """

    def __init__(self, notify: Callable[[str], None], max_held_wbc_ticks: int,
                 period_s: float = NOTICE_PERIOD_S) -> None:
        self.notify = notify
        self.max_held_wbc_ticks = int(max_held_wbc_ticks)
        self.period_s = float(period_s)
        self.held = _Counter("whole-body QP failed: holding its last good command")
        self.fallbacks = _Counter("MPC solve failed: following its shifted previous solution")

    def wbc_tick(self, ok: bool, t_s: float) -> bool:
        """One whole-body QP solve at ``t_s`` [s]; True when the walk must stop (too many held in a row)."""
        if ok:
            self.held.in_a_row = 0
            return False
        self.held.event(t_s, self.notify, self.period_s)
        return self.held.in_a_row >= self.max_held_wbc_ticks

    def mpc_solve(self, fallback: bool, t_s: float) -> None:
        """One MPC solve at ``t_s`` [s]."""
        if not fallback:
            self.fallbacks.in_a_row = 0
            return
        self.fallbacks.event(t_s, self.notify, self.period_s)

    def held_reason(self) -> str:
        """Why the walk stopped for held commands."""
        return (f"the whole-body QP held its last command for {self.held.in_a_row} solves in a row "
                f"(max_held_wbc_ticks = {self.max_held_wbc_ticks})")

    def flush(self, t_s: float) -> None:
        """Report what the rate limit held back (at the end of the walk, ``t_s`` [s])."""
        self.held.flush(t_s, self.notify)
        self.fallbacks.flush(t_s, self.notify)
