"""Pinocchio terms of one whole-body QP tick: dynamics, Jacobians and their drifts ``Jdot v``.

Two passes per tick: ``computeAllTerms(q, v)`` (M, h = C v + g, joint Jacobians, Jcom, centroidal matrix
Ag) and ``computeCentroidalMomentumTimeVariation(q, v, 0)`` (the drift of the centroidal momentum
``dAg v`` and, as a side effect, every body's acceleration at ``v_dot = 0`` which gives each frame's
``Jdot v``). Pinocchio's conventions: ``q`` has the base quaternion in xyzw order, ``v`` has the base twist
in the base frame.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

__all__ = ["FrameTerms", "WbcTerms", "compute_terms"]


class FrameTerms(NamedTuple):
    """Kinematics of one frame at one tick (immutable; NamedTuples here because four frames and the terms
    are built every control tick, where a frozen dataclass costs ~1 us more each).

    Attributes:
        placement_w: pose of the frame in the world (``oMf``).
        jacobian_local: (6, nv) twist Jacobian in the frame itself, [linear; angular] (``None`` for the
            tasks' frames, ``WbcTerms.frames``, like the other ``*_local`` fields; the ``*_lwa`` fields
            are ``None`` for a stance sole, whose swing task is off).
        jacobian_lwa: (6, nv) Jacobian in the frame's origin with world-aligned axes (LOCAL_WORLD_ALIGNED).
        drift_local: spatial acceleration at ``v_dot = 0`` in the frame (``Jdot_local v``) [m/s^2, rad/s^2].
        drift_classical_lwa: classical acceleration at ``v_dot = 0``, world axes [m/s^2, rad/s^2].
        velocity_local: twist in the frame [m/s, rad/s].
        velocity_lwa: twist with world-aligned axes [m/s, rad/s].
    """

    placement_w: pin.SE3
    jacobian_local: np.ndarray | None
    jacobian_lwa: np.ndarray | None
    drift_local: np.ndarray | None
    drift_classical_lwa: np.ndarray | None
    velocity_local: np.ndarray | None
    velocity_lwa: np.ndarray | None


class WbcTerms(NamedTuple):
    """Everything the QP reads from Pinocchio at one tick (world frame ``_w``, SI units).

    Attributes:
        mass_matrix: joint-space inertia M(q), (nv, nv) [kg, kg m, kg m^2].
        nonlinear: h(q, v) = C(q, v) v + g(q), (nv,) [N, N m].
        com_w: centre of mass [m]. com_vel_w: its velocity [m/s].
        com_jacobian_w: (3, nv). com_drift_w: ``Jcom_dot v`` [m/s^2].
        angular_momentum_w: centroidal angular momentum about the CoM [N m s].
        angular_momentum_jacobian: (3, nv) angular rows of Ag. angular_momentum_drift: ``dAg v`` angular
            part [N m].
        left_sole, right_sole: :class:`FrameTerms` of the soles (LOCAL fields always, world-aligned ones
            for a swinging sole).
        frames: :class:`FrameTerms` (world-aligned fields) of every frame the tasks declared, by name.
        q: the configuration (base quaternion xyzw) [m, rad]. v: the velocity (base twist in the base
            frame) [m/s, rad/s].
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
    frames: dict[str, FrameTerms]
    q: np.ndarray
    v: np.ndarray


_ZEROS: dict[int, np.ndarray] = {}


def _zeros(n: int) -> np.ndarray:
    """A shared read-only zero vector of length n (the ``v_dot = 0`` of the drift pass)."""
    z = _ZEROS.get(n)
    if z is None:
        z = _ZEROS[n] = np.zeros(n)
        z.flags.writeable = False
    return z


_LOCAL = pin.ReferenceFrame.LOCAL
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _frame_terms(model: pin.Model, data: pin.Data, frame_id: int, *, local: bool, lwa: bool) -> FrameTerms:
    """One frame's terms, straight from Pinocchio (numpy on 3-vectors costs more than these calls).

    ``local=False`` leaves the LOCAL-frame fields ``None``, ``lwa=False`` the world-aligned ones.
    """
    return FrameTerms(
        placement_w=data.oMf[frame_id],  # a reference into data, like every array here
        jacobian_local=pin.getFrameJacobian(model, data, frame_id, _LOCAL) if local else None,
        jacobian_lwa=pin.getFrameJacobian(model, data, frame_id, _LWA) if lwa else None,
        drift_local=pin.getFrameAcceleration(model, data, frame_id, _LOCAL).vector if local else None,
        drift_classical_lwa=pin.getFrameClassicalAcceleration(model, data, frame_id, _LWA).vector
        if lwa
        else None,
        velocity_local=pin.getFrameVelocity(model, data, frame_id, _LOCAL).vector if local else None,
        velocity_lwa=pin.getFrameVelocity(model, data, frame_id, _LWA).vector if lwa else None,
    )


def compute_terms(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    *,
    left_sole_id: int,
    right_sole_id: int,
    frame_ids: tuple[tuple[str, int], ...],
    total_mass_kg: float,
    sole_lwa: tuple[bool, bool] = (True, True),
) -> WbcTerms:
    """Run Pinocchio's two passes at ``(q, v)`` and collect the terms (frame ids are Pinocchio frame ids;
    ``frame_ids`` pairs each task frame's name with its id, giving ``WbcTerms.frames``).

    The arrays are views into ``data`` (no copies): they hold until the next call with the same ``data``.
    ``sole_lwa`` says for which sole (left, right) the world-aligned fields are needed (a swing foot's task);
    a stance foot only needs the LOCAL ones (its contact rows).
    """
    pin.computeAllTerms(model, data, q, v)
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, _zeros(model.nv))
    pin.updateFramePlacements(model, data)
    dhg = data.dhg.vector
    return WbcTerms(
        mass_matrix=data.M,
        nonlinear=data.nle,
        com_w=data.com[0],
        com_vel_w=data.vcom[0],
        com_jacobian_w=data.Jcom,
        com_drift_w=dhg[:3] / total_mass_kg,
        angular_momentum_w=data.hg.angular,
        angular_momentum_jacobian=data.Ag[3:],
        angular_momentum_drift=dhg[3:],
        left_sole=_frame_terms(model, data, left_sole_id, local=True, lwa=sole_lwa[0]),
        right_sole=_frame_terms(model, data, right_sole_id, local=True, lwa=sole_lwa[1]),
        frames={name: _frame_terms(model, data, fid, local=False, lwa=True) for name, fid in frame_ids},
        q=q,
        v=v,
    )
