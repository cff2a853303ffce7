"""Physical constants shared by every package (one definition each)."""

from __future__ import annotations

__all__ = ["GRAVITY_MPS2"]

#: Standard gravity |g| [m/s^2]: the planner's potential (eq. 3) and LIP frequency, the MPC's
#: omega^2 = (g + z_ddot) / z, and the tests' weight checks (MuJoCo's and Pinocchio's default |g| too).
GRAVITY_MPS2: float = 9.81
