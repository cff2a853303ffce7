"""The MPC's QP backends behind one interface: ``solve(QpNumbers, WarmStart | None) -> BackendResult``.

``base`` (the :class:`QpBackend` protocol and its typed inputs and result), ``casadi_conic`` (daqp,
qpOASES, OSQP and HiGHS through ``casadi.conic``, one class each), ``osqp_direct`` (OSQP on the sparse
matrices), ``active_set_first`` (the KKT-certified active-set path in front of a backend) and
``registry`` (:func:`make_backend`: the configured one).
"""

from controller.mpc.backends.active_set_first import ActiveSetFirst
from controller.mpc.backends.base import BackendResult, QpBackend, QpNumbers, WarmStart
from controller.mpc.backends.casadi_conic import (
    CasadiConicBackend,
    CasadiOsqpBackend,
    DaqpBackend,
    HighsBackend,
    QpoasesBackend,
)
from controller.mpc.backends.osqp_direct import OsqpBackend
from controller.mpc.backends.registry import BACKEND_CLASSES, make_backend

__all__ = [
    "BACKEND_CLASSES",
    "ActiveSetFirst",
    "BackendResult",
    "CasadiConicBackend",
    "CasadiOsqpBackend",
    "DaqpBackend",
    "HighsBackend",
    "OsqpBackend",
    "QpBackend",
    "QpNumbers",
    "QpoasesBackend",
    "WarmStart",
    "make_backend",
]
