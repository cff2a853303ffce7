"""The whole-body inverse-dynamics QP (Pinocchio terms, task objects, compiled assembly, KKT-certified
working set, OSQP).

Modules: ``types`` (:class:`WbcConfig`, :class:`WbcReference`, :class:`WbcCommand`), ``terms`` (Pinocchio's
per-tick quantities of the soles and of every frame the tasks name), ``tasks`` (one class per task on the
:class:`WbcTask` base, the :class:`~controller.wbc.tasks.TaskStack` that lays a list out, and
:func:`default_tasks`), ``contact`` (the contact ramps), ``cone`` (the sole wrench cone), ``problem`` (the
QP's fixed layout and its builder), ``kernels`` (compiled loops), ``scaling``, ``active_set``, ``osqp``
and ``wbc`` (:class:`Wbc`: one solve per control tick).
"""

from controller.wbc.tasks import WbcTask, default_tasks
from controller.wbc.types import WbcCommand, WbcConfig, WbcReference
from controller.wbc.wbc import Wbc

__all__ = ["Wbc", "WbcCommand", "WbcConfig", "WbcReference", "WbcTask", "default_tasks"]
