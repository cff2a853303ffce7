"""``make_backend(problem, config)``: the backend class named by ``MpcSolverConfig.backend``, behind the
KKT-certified active-set path when ``config.reuses_active_set``."""

from __future__ import annotations

from controller.mpc.backends.active_set_first import ActiveSetFirst
from controller.mpc.backends.base import QpBackend
from controller.mpc.backends.casadi_conic import (
    CasadiOsqpBackend,
    DaqpBackend,
    HighsBackend,
    QpoasesBackend,
)
from controller.mpc.backends.osqp_direct import OsqpBackend
from controller.mpc.config import MpcSolverConfig
from controller.mpc.problem import MpcProblem

__all__ = ["BACKEND_CLASSES", "make_backend"]

#: ``MpcSolverConfig.backend`` -> backend class (the keys are ``controller.mpc.config.BACKENDS``).
BACKEND_CLASSES: dict[str, type] = {
    "casadi:daqp": DaqpBackend,
    "casadi:qpoases": QpoasesBackend,
    "osqp": OsqpBackend,
    "casadi:osqp": CasadiOsqpBackend,
    "casadi:highs": HighsBackend,
}


def make_backend(problem: MpcProblem, config: MpcSolverConfig) -> QpBackend:
    """The backend for ``config.backend`` on ``problem``, wrapped in :class:`ActiveSetFirst` when the
    active-set reuse applies (``config.reuses_active_set``)."""
    backend: QpBackend = BACKEND_CLASSES[config.backend](problem, config)
    if config.reuses_active_set:
        return ActiveSetFirst(problem, config, backend)
    return backend
