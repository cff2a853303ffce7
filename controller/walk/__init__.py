"""The closed-loop walk and what it leaves: configuration, the loop, references, log, summary, plots, replay.

Modules: ``config`` (:class:`WalkConfig`, :class:`PushConfig`), ``loop`` (:func:`run_walk`), ``references``
(the controllers' references on the tick grid), ``measure`` (measured ZMP, walker geometry), ``result``
(:class:`WalkResult`), ``log``, ``summary``, ``plots``, ``replay`` and ``outputs`` (:func:`save_outputs`).
"""

from controller.walk.config import PushConfig, WalkConfig
from controller.walk.loop import run_walk
from controller.walk.measure import geometry_from_robot, measured_zmp
from controller.walk.outputs import save_outputs
from controller.walk.result import WalkResult
from controller.walk.summary import WalkSummary, summarize

__all__ = [
    "PushConfig",
    "WalkConfig",
    "WalkResult",
    "WalkSummary",
    "geometry_from_robot",
    "measured_zmp",
    "run_walk",
    "save_outputs",
    "summarize",
]
