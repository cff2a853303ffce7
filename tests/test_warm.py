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
                   contacts._sole_wrenches):
        assert kernel.signatures, kernel.__name__
    warm_mpc_and_planner()
    # the footstep MPC's, called per solve (the eq. 9 feasibility search: StepAdaptation.mos_feasibility;
    # the expansion rollout from a previous solution: held ZMPs, XCoM)
    for kernel in (sk.layout_into, sk.expansion_into, sk.adapted_supports_into,
                   sk.bos_rows_into, sk.bos_linearisation_error, sk.held_zmps_into, sk.xcom_into):
        assert kernel.signatures, kernel.__name__
    planner = [getattr(rk, name) for name in dir(rk) if hasattr(getattr(rk, name), "signatures")]
    assert any(kernel.signatures for kernel in planner)
