"""The interface every MPC QP backend implements: ``solve(numbers, warm) -> BackendResult``.

The QP is the one :func:`controller.mpc.problem.build_problem` builds, in OSQP form
``min 1/2 z'Pz + q'z  s.t.  l <= A z <= u`` (plus ``z >= lbx`` for backends with variable bounds), with a
fixed sparsity pattern: a backend gets the per-solve numbers in fixed buffers (:class:`QpNumbers`, updated
in place by :class:`controller.mpc.Mpc` before every call) and returns one :class:`BackendResult`. A
backend never raises for a solver failure: it reports ``ok=False`` with the solver's status.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

__all__ = ["BackendResult", "QpBackend", "QpNumbers", "WarmStart"]


@dataclass(frozen=True, eq=False)
class QpNumbers:
    """The per-solve numbers of the MPC's QP, in buffers allocated once (the same arrays every solve).

    Attributes:
        t_s: the knot times of this solve (K+1,) [s] (the active-set path moves its set with the knots).
        q: linear cost (n,); a_nz: nonzeros of A in its fixed CSC order; lower, upper: row bounds (m,).
        p_upper_nz: nonzeros of P's upper triangle (CSC order); p_full_nz: of the full symmetric P.
    """

    t_s: np.ndarray
    q: np.ndarray
    a_nz: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    p_upper_nz: np.ndarray
    p_full_nz: np.ndarray


class WarmStart(NamedTuple):
    """A primal-dual guess for warm-started backends: z (n,), row multipliers lam_a (m,)."""

    z: np.ndarray
    lam_a: np.ndarray


@dataclass(frozen=True)
class BackendResult:
    """What one backend call returns.

    Attributes:
        status: the solver's own status text (e.g. "daqp 1: optimal", "solved", "active set reused
            (KKT-certified)").
        ok: the result is usable (solver status optimal or solved-inaccurate, finite z).
        z: the decision vector (n,) (None when the solver gave none).
        lam_a: row multipliers (m,) (CasADi sign convention: > 0 at an active upper bound; OSQP's y).
        lam_x: variable-bound multipliers (n,) (< 0 at an active lower bound; None without bounds).
        iterations: solver iterations (active-set changes for the KKT-certified path).
    """

    status: str
    ok: bool
    z: np.ndarray | None
    lam_a: np.ndarray | None
    lam_x: np.ndarray | None
    iterations: int


class QpBackend(Protocol):
    """A QP solver behind the MPC (one class per backend, ``controller.mpc.backends``)."""

    #: ``MpcSolverConfig.backend`` name (the KKT-certified path reports the backend it falls back to).
    name: str
    #: :meth:`solve` reads ``warm`` (the Mpc builds the shifted previous solution only then).
    uses_warm_start: bool

    def solve(self, numbers: QpNumbers, warm: WarmStart | None) -> BackendResult:
        """Solve the QP with ``numbers``; ``warm`` is the previous solution moved to the new knots."""
        ...

    def reset(self) -> None:
        """Forget what carries over from solve to solve (an active set); a built solver stays."""
        ...

    def recover(self) -> None:
        """After a failed solve: also drop solver state that cannot restart from an unsolved QP."""
        ...
