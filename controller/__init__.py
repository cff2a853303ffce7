"""CasADi MPC with eq. 9 margin-of-stability constraints and a Pinocchio + OSQP whole-body QP."""

__all__: list[str] = []
