"""The whole-body inverse-dynamics QP (Pinocchio terms, compiled assembly, KKT-certified working set, OSQP).

Modules: ``types`` (:class:`WbcConfig`, :class:`WbcReference`, :class:`WbcCommand`), ``terms`` (Pinocchio's
per-tick quantities), ``tasks`` (task rows), ``contact`` (the contact ramps), ``cone`` (the sole wrench cone),
``problem`` (the QP's fixed layout and its builder), ``kernels`` (compiled loops), ``scaling``,
``active_set``, ``osqp`` and ``wbc`` (:class:`Wbc`: one solve per control tick).
"""

from controller.wbc.types import WbcCommand, WbcConfig, WbcReference
from controller.wbc.wbc import Wbc

__all__ = ["Wbc", "WbcCommand", "WbcConfig", "WbcReference"]
