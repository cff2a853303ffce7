"""The whole-body QP's tasks as objects, one class per task on a common base (the way pink and mink do it).

Each task declares its rows, weight, gains and the frames it reads, and returns its :class:`PdRows` for a
tick; ``controller.wbc.Wbc(robot, config, tasks=[...])`` stacks them (:class:`TaskStack`), so adding a task
is one new class and one list entry. Modules: ``base`` (:class:`WbcTask`, :class:`PdRows`,
:class:`FootContacts`), ``com``, ``orientation`` (torso and pelvis), ``angular_momentum``, ``swing_foot``,
``posture``, ``contact`` (a sole's stance equality), ``stack`` (offsets and the per-tick evaluation) and
``defaults`` (:func:`default_tasks`: today's list from a ``WbcConfig``).
"""

from controller.wbc.tasks.angular_momentum import AngularMomentumTask
from controller.wbc.tasks.base import FootContacts, PdRows, WbcTask, yaw_rotation, zero_rows
from controller.wbc.tasks.com import ComTask
from controller.wbc.tasks.contact import ContactTask
from controller.wbc.tasks.defaults import base_frame, default_tasks
from controller.wbc.tasks.orientation import OrientationTask
from controller.wbc.tasks.posture import PostureTask
from controller.wbc.tasks.stack import RowStack, TaskStack
from controller.wbc.tasks.swing_foot import SwingFootTask

__all__ = [
    "AngularMomentumTask",
    "ComTask",
    "ContactTask",
    "FootContacts",
    "OrientationTask",
    "PdRows",
    "PostureTask",
    "RowStack",
    "SwingFootTask",
    "TaskStack",
    "WbcTask",
    "base_frame",
    "default_tasks",
    "yaw_rotation",
    "zero_rows",
]
