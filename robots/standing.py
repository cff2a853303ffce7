"""A joint-space PD + gravity-compensation standing controller for tests, benches and fallbacks.

``tau = g(q)[6:] + Kp (q_nom - q) - Kd v[6:]`` with per-joint gains capped so that the explicit
1 kHz loop stays stable on light joints: with the joint's effective inertia
``m_j = 1 / (M(q_nom)^-1)_jj`` (free-floating, the smallest it can be), ``Kp_j dt² / m_j <= a`` and
``Kd_j dt / m_j <= b``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from reference.validation import check_positive
from robots.model import RobotModel
from robots.state import RobotState

__all__ = ["StandingPd", "build_standing_pd"]


@dataclass(frozen=True)
class StandingPd:
    """Per-joint gains (nu,) and the posture to hold.

    Attributes:
        kp: stiffness [N m/rad]; kd: damping [N m s/rad]; q_ref: (nq,) posture held.
    """

    kp: np.ndarray
    kd: np.ndarray
    q_ref: np.ndarray

    def torque(self, robot: RobotModel, data: pin.Data, state: RobotState) -> np.ndarray:
        """Joint torques (nu,) [N m] in Pinocchio actuated order."""
        g = pin.computeGeneralizedGravity(robot.model, data, state.q)
        return g[6:] + self.kp * (self.q_ref[7:] - state.q[7:]) - self.kd * state.v[6:]


def build_standing_pd(
    robot: RobotModel,
    *,
    timestep_s: float = 1e-3,
    kp_max: float = 5000.0,
    kd_max: float = 100.0,
    stiffness_cap: float = 0.1,
    damping_cap: float = 0.6,
) -> StandingPd:
    """Gains that hold ``robot.q_nominal`` in MuJoCo at ``timestep_s`` [s]; see the module docstring."""
    for name, value in (
        ("timestep_s", timestep_s),
        ("kp_max", kp_max),
        ("kd_max", kd_max),
        ("stiffness_cap", stiffness_cap),
        ("damping_cap", damping_cap),
    ):
        check_positive(name, value)
    data = robot.new_data()
    mass = pin.crba(robot.model, data, robot.q_nominal)
    mass = np.triu(mass) + np.triu(mass, 1).T
    m_eff = 1.0 / np.diag(np.linalg.inv(mass))[6:]
    kp = np.minimum(kp_max, stiffness_cap * m_eff / timestep_s**2)
    kd = np.minimum(kd_max, damping_cap * m_eff / timestep_s)
    return StandingPd(kp=kp, kd=kd, q_ref=robot.q_nominal.copy())
