"""Ctrl-C during an OSQP solve, given back to Python.

The ``osqp`` wheels are built with OSQP's interrupt listener: for the length of ``solve()`` OSQP replaces
the process's SIGINT handler with its own, which stops the iterations and returns the status
``interrupted`` (``OSQP_SIGINT``), and then puts Python's handler back. A SIGINT that lands inside a
solve therefore never reaches Python: without this check the caller would see one unsolved QP (a held
whole-body command, an MPC fallback) and the walk would go on as if Ctrl-C had not been pressed. Every
direct OSQP call site (the whole-body QP's :class:`controller.wbc.osqp.PatternOsqp`, the MPC's ``osqp``
backend) passes the status through :func:`raise_if_interrupted`. (CasADi's ``osqp`` plugin does not
catch the signal: Python raises it after the call returns.)
"""

from __future__ import annotations

import osqp

__all__ = ["OSQP_INTERRUPTED", "raise_if_interrupted"]

#: OSQP's status value for a solve stopped by SIGINT.
OSQP_INTERRUPTED = int(osqp.SolverStatus.OSQP_SIGINT)


def raise_if_interrupted(status_val: int) -> None:
    """Raise ``KeyboardInterrupt("SIGINT")`` when an OSQP solve was stopped by SIGINT."""
    if status_val == OSQP_INTERRUPTED:
        raise KeyboardInterrupt("SIGINT")
