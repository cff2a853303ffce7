"""``python -m controller.walk.warm`` (run by ``make test`` before pytest): every numba kernel a walk runs is
compiled (or loaded from the on-disk cache) by one of its two groups."""

from __future__ import annotations

from controller.walk.warm import warm_mpc_and_planner, warm_wbc


def test_each_group_compiles_its_kernels() -> None:
    from controller.mpc import step_kernels as sk
    from controller.wbc import kernels as wk
    from reference import _kernels as rk
    from robots import contacts

    warm_wbc()
    for kernel in (wk.working_set_kkt_solve, wk.torques_from_solution, wk.assemble_qp, wk.scale_qp,
                   wk.check_state, wk.frame_terms, wk.stack_targets, contacts._sole_wrenches):
        assert kernel.signatures, kernel.__name__
    warm_mpc_and_planner()
    # the footstep MPC's, called per solve (the eq. 9 feasibility search: StepAdaptation.mos_feasibility;
    # the expansion rollout from a previous solution: held ZMPs, XCoM)
    for kernel in (sk.layout_into, sk.expansion_into, sk.adapted_supports_into,
                   sk.bos_rows_into, sk.bos_linearisation_error, sk.held_zmps_into, sk.xcom_into,
                   sk.xcom_innovation):
        assert kernel.signatures, kernel.__name__
    planner = [getattr(rk, name) for name in dir(rk) if hasattr(getattr(rk, name), "signatures")]
    assert any(kernel.signatures for kernel in planner)


def test_whole_body_ticks_compile_nothing_after_the_warm_up() -> None:
    """The warm-up's argument layouts are the tick's (Pinocchio's column-major matrices included): a few
    whole-body QP ticks of each robot, standing and with the left foot swinging, add no kernel signature (a
    new one would be compiled, or loaded, inside a control tick)."""
    from wbc_scenarios import standing_pose, standing_reference

    from controller.wbc import Wbc
    from controller.wbc import kernels as wk
    from robots import Sim, load_robot

    kernels = [getattr(wk, name) for name in wk.__all__ if hasattr(getattr(wk, name), "signatures")]
    for name in ("talos", "g1", "icub"):
        robot = load_robot(name)
        wbc = Wbc(robot)  # warms the kernels up
        counts = [len(kernel.signatures) for kernel in kernels]
        sim = Sim(robot)
        state = sim.reset(robot.q_nominal)
        pose = standing_pose(robot)
        for k in range(6):
            cmd = wbc.step(state, standing_reference(pose, left_contact=k < 2, left_foot_lift_m=0.01 * k))
            sim.step(cmd.tau)
            state = sim.state()
        assert [len(kernel.signatures) for kernel in kernels] == counts, name
        assert wbc.contact_statuses["left"].phase.value != "stance"  # the swing rows were evaluated too
