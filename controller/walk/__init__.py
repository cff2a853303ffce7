"""The closed-loop walk and what it leaves: configuration, the loop, references, log, summary, plots, replay.

Modules: ``config`` (:class:`WalkConfig`, :class:`PushConfig`), ``adaptation`` (step adaptation:
:class:`StepAdapter`, :class:`StepAdaptationHook`), ``build`` (:func:`build_walk`,
:func:`run_walk`), ``loop`` (:class:`Walk`, :class:`WalkParts`, the per-MPC-period :class:`MpcPeriodHook`),
``frames`` (:class:`PlanToWorld`, the one place where plan and world frames meet), ``references`` (the plan
on the tick grid and the controllers' references), ``measure`` (measured ZMP, walker geometry, the log's
derived fields), ``result`` (:class:`WalkResult`), ``log``, ``summary``, ``plots``, ``replay`` and
``outputs`` (:func:`save_outputs`).
"""

from controller.walk.adaptation import Adaptation, StepAdaptationConfig, StepAdaptationHook, StepAdapter
from controller.walk.build import build_walk, run_walk
from controller.walk.config import PushConfig, WalkConfig
from controller.walk.frames import PlanToWorld
from controller.walk.loop import MpcPeriodHook, MpcReferenceHook, Walk, WalkParts
from controller.walk.measure import geometry_from_robot, measured_zmp
from controller.walk.outputs import OutputError, prepare_output_dir, save_outputs
from controller.walk.result import WalkResult
from controller.walk.summary import WalkSummary, summarize
from controller.walk.timing import StepTiming, StepTimingConfig, TimingChoice, choose_touchdown

__all__ = [
    "Adaptation",
    "MpcPeriodHook",
    "MpcReferenceHook",
    "OutputError",
    "PlanToWorld",
    "PushConfig",
    "StepAdaptationConfig",
    "StepAdaptationHook",
    "StepAdapter",
    "StepTiming",
    "StepTimingConfig",
    "TimingChoice",
    "Walk",
    "WalkConfig",
    "WalkParts",
    "WalkResult",
    "WalkSummary",
    "build_walk",
    "choose_touchdown",
    "geometry_from_robot",
    "measured_zmp",
    "prepare_output_dir",
    "run_walk",
    "save_outputs",
    "summarize",
]
