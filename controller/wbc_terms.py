"""Pinocchio terms of one whole-body QP tick: dynamics, Jacobians and their drifts ``Jdot v``.

Two passes per tick: ``computeAllTerms(q, v)`` (M, h = C v + g, joint Jacobians, Jcom, centroidal matrix
Ag) and ``computeCentroidalMomentumTimeVariation(q, v, 0)`` (the drift of the centroidal momentum
``dAg v`` and, as a side effect, every body's acceleration at ``v_dot = 0`` which gives each frame's
``Jdot v``). Pinocchio's conventions: ``q`` has the base quaternion in xyzw order, ``v`` has the base twist
in the base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["FrameTerms", "WbcTerms", "compute_terms"]


@dataclass(frozen=True)
class FrameTerms:
    """Kinematics of one frame at one tick.

    Attributes:
        placement_w: pose of the frame in the world (``oMf``).
        jacobian_local: (6, nv) twist Jacobian in the frame itself, [linear; angular].
        jacobian_lwa: (6, nv) Jacobian in the frame's origin with world-aligned axes (LOCAL_WORLD_ALIGNED).
        drift_local: spatial acceleration at ``v_dot = 0`` in the frame (``Jdot_local v``) [m/s^2, rad/s^2].
        drift_classical_lwa: classical acceleration at ``v_dot = 0``, world axes [m/s^2, rad/s^2].
        velocity_local: twist in the frame [m/s, rad/s].
        velocity_lwa: twist with world-aligned axes [m/s, rad/s].
    """

    placement_w: pin.SE3
    jacobian_local: np.ndarray
    jacobian_lwa: np.ndarray
    drift_local: np.ndarray
    drift_classical_lwa: np.ndarray
    velocity_local: np.ndarray
    velocity_lwa: np.ndarray


@dataclass(frozen=True)
class WbcTerms:
    """Everything the QP reads from Pinocchio at one tick (world frame ``_w``, SI units).

    Attributes:
        mass_matrix: joint-space inertia M(q), (nv, nv) [kg, kg m, kg m^2].
        nonlinear: h(q, v) = C(q, v) v + g(q), (nv,) [N, N m].
        com_w: centre of mass [m]. com_vel_w: its velocity [m/s].
        com_jacobian_w: (3, nv). com_drift_w: ``Jcom_dot v`` [m/s^2].
        angular_momentum_w: centroidal angular momentum about the CoM [N m s].
        angular_momentum_jacobian: (3, nv) angular rows of Ag. angular_momentum_drift: ``dAg v`` angular
            part [N m].
        left_sole, right_sole, torso, base: :class:`FrameTerms`.
    """

    mass_matrix: np.ndarray
    nonlinear: np.ndarray
    com_w: np.ndarray
    com_vel_w: np.ndarray
    com_jacobian_w: np.ndarray
    com_drift_w: np.ndarray
    angular_momentum_w: np.ndarray
    angular_momentum_jacobian: np.ndarray
    angular_momentum_drift: np.ndarray
    left_sole: FrameTerms
    right_sole: FrameTerms
    torso: FrameTerms
    base: FrameTerms


_LOCAL = pin.ReferenceFrame.LOCAL
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _frame_terms(model: pin.Model, data: pin.Data, frame_id: int) -> FrameTerms:
    """One frame's terms; every quantity comes straight from Pinocchio (numpy on 3-vectors costs more)."""
    return FrameTerms(
        placement_w=data.oMf[frame_id].copy(),
        jacobian_local=pin.getFrameJacobian(model, data, frame_id, _LOCAL),
        jacobian_lwa=pin.getFrameJacobian(model, data, frame_id, _LWA),
        drift_local=pin.getFrameAcceleration(model, data, frame_id, _LOCAL).vector,
        drift_classical_lwa=pin.getFrameClassicalAcceleration(model, data, frame_id, _LWA).vector,
        velocity_local=pin.getFrameVelocity(model, data, frame_id, _LOCAL).vector,
        velocity_lwa=pin.getFrameVelocity(model, data, frame_id, _LWA).vector,
    )


def compute_terms(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    *,
    left_sole_id: int,
    right_sole_id: int,
    torso_id: int,
    base_id: int,
    total_mass_kg: float,
) -> WbcTerms:
    """Run Pinocchio's two passes at ``(q, v)`` and collect the terms (frame ids are Pinocchio frame ids)."""
    pin.computeAllTerms(model, data, q, v)
    mass_matrix = data.M.copy()
    nonlinear = data.nle.copy()
    com_w = data.com[0].copy()
    com_vel_w = data.vcom[0].copy()
    com_jacobian = data.Jcom.copy()
    ang_jacobian = data.Ag[3:].copy()
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    dhg = data.dhg.vector
    return WbcTerms(
        mass_matrix=mass_matrix,
        nonlinear=nonlinear,
        com_w=com_w,
        com_vel_w=com_vel_w,
        com_jacobian_w=com_jacobian,
        com_drift_w=dhg[:3] / total_mass_kg,
        angular_momentum_w=data.hg.angular.copy(),
        angular_momentum_jacobian=ang_jacobian,
        angular_momentum_drift=dhg[3:].copy(),
        left_sole=_frame_terms(model, data, left_sole_id),
        right_sole=_frame_terms(model, data, right_sole_id),
        torso=_frame_terms(model, data, torso_id),
        base=_frame_terms(model, data, base_id),
    )
