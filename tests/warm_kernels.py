"""Compile every numba kernel of the package once, or load it from numba's on-disk cache (``cache=True``).

After a fresh clone (no cache yet) compiling them costs about 75 s of CPU (2-core AMD EPYC): the
whole-body QP's kernels ~35 s, the footstep MPC's ~30 s, the planner's and the contact reader's ~10 s. A
process that needs a kernel before any other has cached it compiles it itself, so the two pytest workers
and the processes they start (notebook kernels, pools, CLI runs) each compiled them at the start of a
suite. ``tests/conftest.py`` runs the two halves of :data:`PARTS` at once, each in its own process, before
the workers start: the kernels are compiled once, on both cores, and every later process loads them (~0.5 s).

``python tests/warm_kernels.py PART`` (PART one of :data:`PARTS`).
"""

from __future__ import annotations

import sys
from collections.abc import Callable


def _whole_body_qp() -> None:
    from controller.wbc.kernels import warm_up

    warm_up()


def _planner_footsteps_contacts() -> None:
    import numpy as np

    from controller.mpc import Mpc, MpcConfig, MpcProblemConfig, StepAdaptation
    from reference import GaitRequest, WalkerGeometry, plan
    from robots import Sim, load_robot, step_limits

    the_plan = plan(GaitRequest(), WalkerGeometry())
    the_plan.sample(0.5)
    the_plan.sample(np.linspace(0.0, the_plan.t_end_s, 50))
    talos = load_robot("talos")
    adapt = StepAdaptation(limits=step_limits(talos))
    Mpc(MpcConfig(problem=MpcProblemConfig(constraint_set="zmp+mos", step_adaptation=adapt)))  # its warm-up
    Sim(talos).state()


#: The kernels in two groups of about equal compile time: the whole-body QP's, and the others.
PARTS: dict[str, Callable[[], None]] = {"wbc": _whole_body_qp, "other": _planner_footsteps_contacts}


if __name__ == "__main__":
    PARTS[sys.argv[1]]()
