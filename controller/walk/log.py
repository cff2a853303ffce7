"""Per-tick log of a closed-loop walk: arrays that grow with the walk, written to ``log.npz``.

Every array has the tick axis first. Measured quantities come from :class:`robots.RobotState` (what
MuJoCo reports); references come from the plan, the MPC or the whole-body QP, and their names say which.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LOG_FIELDS", "PLAN_TRACK_FLOATS_PER_TICK", "WalkLog", "log_bytes_per_tick"]

# name -> (trailing shape key, description). Shape keys: scalar, 2, 3, 6, nq, nv, nu.
LOG_FIELDS: dict[str, tuple[str, str]] = {
    "t_s": ("scalar", "simulation time [s]"),
    "q": ("nq", "measured configuration, Pinocchio order (base quaternion xyzw)"),
    "v": ("nv", "measured velocity, Pinocchio order (base twist in the base frame)"),
    "com_w": ("3", "measured CoM in world [m]"),
    "com_vel_w": ("3", "measured CoM velocity in world [m/s]"),
    "com_plan_w": ("3", "planner CoM reference (eq. 5) [m]"),
    "com_ref_w": ("3", "CoM reference sent to the whole-body QP: MPC's LIP flow at the tick, plan's z [m]"),
    "zmp_w": ("2", "measured ZMP from the contact wrenches, on the sole plane [m]"),
    "zmp_mpc_w": ("2", "ZMP of the MPC's first knot [m]"),
    "zmp_plan_w": ("2", "planner ZMP reference [m]"),
    "xcom_w": ("2", "measured extrapolated CoM c + c_dot/omega0 [m]"),
    "mos_m": ("scalar", "measured XCoM's signed distance to the eq. 9 BoS border (positive inside) [m]"),
    "mpc_mos_m": ("scalar", "MPC's predicted minimum MoS over its horizon at the last solve [m]"),
    "wrench_left_w": ("6", "measured left sole wrench: force [N], torque about the sole origin [N m], world"),
    "wrench_right_w": ("6", "measured right sole wrench, world [N, N m]"),
    "contact_measured": ("2", "measured contact (left, right) as 0/1"),
    "contact_planned": ("2", "planned contact (left, right) as 0/1"),
    "left_foot_w": ("3", "measured left sole position [m]"),
    "right_foot_w": ("3", "measured right sole position [m]"),
    "left_foot_plan_w": ("3", "planned left sole frame origin, world [m]"),
    "right_foot_plan_w": ("3", "planned right sole frame origin, world [m]"),
    "cop_left_plan_w": ("2", "left CoP of the planned pair whose eq. 9 BoS applies, world [m]"),
    "cop_right_plan_w": ("2", "right CoP of the planned pair whose eq. 9 BoS applies, world [m]"),
    "cop_yaw_plan_rad": ("2", "yaws of the planned pair's feet (left, right), world [rad] (the soles' BoS)"),
    "omega0_plan_rps": ("scalar", "planned LIP frequency sqrt(g / z_CoM) [rad/s] (of the measured XCoM)"),
    "tau": ("nu", "commanded actuated torques [N m]"),
    "wbc_solve_us": ("scalar", "whole-body QP time for this tick, Pinocchio + assembly + solve [us]"),
    "wbc_ok": ("scalar", "1 if the whole-body QP solved, 0 if the last good command was held"),
    "mpc_solve_us": ("scalar", "MPC solve time, NaN on ticks without a solve [us]"),
    "mpc_ok": ("scalar", "1 if the MPC solved with no constraint violated, 0 otherwise, NaN without a solve"),
    "mpc_fallback": ("scalar", "1 if the MPC solver failed (shifted previous plan used), NaN if no solve"),
}


#: Floats per tick held by the plan on the tick grid, for the memory estimate: an upper bound (``PlanTrack``
#: packs ~35 a tick of whole-body references and samples the plan in blocks; this held the whole PlanSample).
PLAN_TRACK_FLOATS_PER_TICK = 100

_FIXED_SIZES = {"scalar": 1, "2": 2, "3": 3, "6": 6}


def log_bytes_per_tick(nq: int, nv: int, nu: int) -> int:
    """Bytes per tick of the log and of the plan on the tick grid (float64)."""
    sizes = {**_FIXED_SIZES, "nq": nq, "nv": nv, "nu": nu}
    return 8 * (sum(sizes[key] for key, _ in LOG_FIELDS.values()) + PLAN_TRACK_FLOATS_PER_TICK)


class WalkLog:
    """Per-tick arrays: the loop writes row ``k`` of ``arrays`` and sets ``n`` to the ticks run.

    Args:
        capacity: rows allocated at first; :meth:`reserve` grows them (a re-planned walk may get longer).
        nq, nv, nu: configuration, velocity and torque sizes.
    """

    def __init__(self, capacity: int, nq: int, nv: int, nu: int) -> None:
        self.nq, self.nv, self.nu = nq, nv, nu
        self.n = 0
        self._sizes = {"scalar": (), "2": (2,), "3": (3,), "6": (6,), "nq": (nq,), "nv": (nv,), "nu": (nu,)}
        self.arrays: dict[str, np.ndarray] = {
            name: np.full((int(capacity), *self._sizes[key]), np.nan) for name, (key, _) in LOG_FIELDS.items()
        }

    @property
    def capacity(self) -> int:
        """Rows allocated."""
        return self.arrays["t_s"].shape[0]

    def reserve(self, n_rows: int) -> None:
        """Make room for ``n_rows`` rows (new rows NaN); the arrays are new objects after a growth."""
        old_rows = self.capacity
        if n_rows <= old_rows:
            return
        for name, old in self.arrays.items():
            new = np.full((int(n_rows), *old.shape[1:]), np.nan)
            new[:old_rows] = old
            self.arrays[name] = new

    def view(self) -> dict[str, np.ndarray]:
        """Arrays trimmed to the ticks recorded so far (views, no copy)."""
        return {k: a[: self.n] for k, a in self.arrays.items()}
