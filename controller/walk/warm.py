"""Compile the numba kernels once, before many processes need them: ``python -m controller.walk.warm``.

The first process after an install (or after a kernel file changes) that runs the whole-body QP, the
footstep MPC, the planner or the simulator's contact reader compiles their kernels (about 60 s of CPU here:
the WBC's 37 s, the footstep MPC's 13 s, the planner's 5 s, the contact reader's 3 s) and writes numba's
on-disk cache (``__pycache__``); a process that starts before the cache is written compiles them too.
``make test`` runs this first (again only when a kernel file changes), so that its pytest workers and the
notebook kernels and CLI processes they start load the kernels instead of each compiling them: the two
groups compile in two processes at once, the longer one taking what the WBC's alone takes. With the cache
in place each group loads in about a second.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

__all__ = ["main", "warm_mpc_and_planner", "warm_wbc"]


def warm_wbc() -> None:
    """The whole-body QP tick's kernels (``controller.wbc.kernels.warm_up``) and the simulator's contact
    reader (``robots.contacts``: Talos standing, its soles on the floor)."""
    import numpy as np

    from controller.wbc.kernels import warm_up
    from robots import Sim, load_robot

    warm_up()
    robot = load_robot("talos")
    sim = Sim(robot)
    sim.reset(robot.q_nominal)
    for _ in range(5):
        sim.step(np.zeros(robot.nv - 6))
    if not (sim.state().left_wrench.in_contact or sim.state().right_wrench.in_contact):
        raise RuntimeError("warm-up: no sole on the floor, the contact reader did not run")


def warm_mpc_and_planner() -> None:
    """The planner's kernels (one default plan, whose start lean uses the progress kernel too, and a
    re-plan's CoM offset) and the footstep MPC's (built with step adaptation: ``Mpc`` warms them up at
    construction, ``controller.mpc.step_numbers.warm_up``, with the knot grid's and the working set's)."""
    from controller.mpc import Mpc, MpcConfig, MpcProblemConfig, StepAdaptation
    from reference import GaitRequest, WalkerGeometry, plan
    from reference.com_offset import warm_up as warm_up_com_offset
    from robots import load_robot, step_limits

    plan(GaitRequest(), WalkerGeometry())
    warm_up_com_offset()
    limits = step_limits(load_robot("talos"))  # the reach a Talos walk's MPC is given
    Mpc(MpcConfig(problem=MpcProblemConfig(step_adaptation=StepAdaptation(limits=limits))))


def main() -> None:
    """Both groups, each in a fresh process of its own (spawned: nothing inherited half-compiled)."""
    groups = (warm_wbc, warm_mpc_and_planner)
    with ProcessPoolExecutor(len(groups), mp_context=multiprocessing.get_context("spawn")) as pool:
        for done in [pool.submit(group) for group in groups]:
            done.result()  # a kernel that fails to compile fails here, naming itself


if __name__ == "__main__":
    main()
