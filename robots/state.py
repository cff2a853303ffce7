"""Measured robot state crossing from the test bed to the controller: :class:`RobotState`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ContactWrench", "RobotState"]


@dataclass(frozen=True)
class ContactWrench:
    """Net floor wrench on one sole, measured from MuJoCo's contacts.

    Attributes:
        force_w: (3,) force on the sole, world axes [N].
        torque_w: (3,) torque on the sole about the sole frame origin, world axes [N m].
        cop_w: (3,) centre of pressure in world coordinates [m] (normal-force weighted mean of the
            contact points, i.e. on the floor); NaN when not in contact.
        in_contact: at least one contact with positive normal force.
        normal_force_n: sum of the contact normal forces [N] (>= 0).
    """

    force_w: np.ndarray
    torque_w: np.ndarray
    cop_w: np.ndarray
    in_contact: bool
    normal_force_n: float

    @staticmethod
    def zero() -> ContactWrench:
        """No contact."""
        return ContactWrench(np.zeros(3), np.zeros(3), np.full(3, np.nan), False, 0.0)


@dataclass(frozen=True)
class RobotState:
    """Robot state in Pinocchio conventions.

    Attributes:
        t_s: simulation time [s].
        q: (nq,) configuration, ``[p_w [m], quat_xyzw, joints [rad]]``.
        v: (nv,) velocity, ``[v_b [m/s], ω_b [rad/s], joint rates [rad/s]]``; base twist in the base frame.
        left_wrench / right_wrench: floor wrench on each sole during the last physics step (contacts
            and sole poses of the start of that step, as MuJoCo integrates them; after ``reset``, of
            the reset state).
        other_contacts: number of robot geoms other than the soles touching the floor.
    """

    t_s: float
    q: np.ndarray
    v: np.ndarray
    left_wrench: ContactWrench
    right_wrench: ContactWrench
    other_contacts: int
