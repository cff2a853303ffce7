"""Pinocchio terms of one whole-body QP tick: dynamics, Jacobians and their drifts ``Jdot v``.

Two passes per tick: ``computeAllTerms(q, v)`` (M, h = C v + g, joint Jacobians, Jcom, centroidal matrix
Ag) and ``computeCentroidalMomentumTimeVariation(q, v, 0)`` (the drift of the centroidal momentum
``dAg v`` and, as a side effect, every body's acceleration at ``v_dot = 0`` which gives each frame's
``Jdot v``); then each frame's pose and, in one compiled call per frame
(:func:`controller.wbc.kernels.frame_terms`), its Jacobians, velocity and drift from those passes' joint
results. Pinocchio's conventions: ``q`` has the base quaternion in xyzw order, ``v`` has the base twist in the
base frame.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from controller.wbc.kernels import frame_terms
from reference.errors import RobotModelError

__all__ = ["FrameTerms", "TermsReader", "WbcTerms", "compute_terms"]


class FrameTerms(NamedTuple):
    """Kinematics of one frame at one tick (immutable; NamedTuples here because four frames and the terms
    are built every control tick, where a frozen dataclass costs ~1 us more each).

    Attributes:
        placement_w: pose of the frame in the world (``oMf``).
        jacobian_local: (6, nv) twist Jacobian in the frame itself, [linear; angular] (``None`` for the
            tasks' frames, ``WbcTerms.frames``, like the other ``*_local`` fields; the ``*_lwa`` fields
            are ``None`` for a stance sole, whose swing task is off, and in the whole-body QP the LOCAL
            drift and velocity are ``None`` for a swinging sole, whose contact rows are off).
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


class _FrameSlot(NamedTuple):
    """One frame read by :class:`TermsReader`: the inputs of :func:`controller.wbc.kernels.frame_terms`
    (views into ``data``, written in place by Pinocchio's passes, and constants), its output buffers and
    the :class:`FrameTerms` over them, one per combination of the optional fields."""

    frame_id: int
    inputs: tuple
    jacobian_local: np.ndarray
    jacobian_lwa: np.ndarray
    rates: np.ndarray
    terms: dict[tuple[bool, bool], FrameTerms]  # by (local_rates, lwa)


class TermsReader:
    """:func:`compute_terms` bound to one model and ``data``, for a control loop.

    The arrays ``data`` keeps in place (M, h, the CoM, its Jacobian, Ag, the centroidal momentum and its
    drift, the joint Jacobians, each joint's pose, velocity and acceleration, each frame's pose) are viewed
    once here, and each frame's Jacobians and rates are computed by one compiled call
    (:func:`controller.wbc.kernels.frame_terms`, Pinocchio's expressions) into buffers kept here, instead of
    half a dozen Pinocchio getters per frame per tick each returning new arrays. The terms are those of the
    getters (bit for bit on the robots here; ``tests/test_wbc_terms.py`` checks them to rounding). Every
    array of the returned terms is overwritten by the next call.

    Args: as :func:`compute_terms` (``frame_ids`` pairs each task frame's name with its Pinocchio id).

    Raises:
        RobotModelError: a model with mimic joints (its Jacobians have extra columns; not supported).
    """

    def __init__(
        self,
        model: pin.Model,
        data: pin.Data,
        *,
        left_sole_id: int,
        right_sole_id: int,
        frame_ids: tuple[tuple[str, int], ...],
        total_mass_kg: float,
    ) -> None:
        if getattr(model, "nvExtended", model.nv) != model.nv:  # (Pinocchio >= 3.4 has mimic joints)
            raise RobotModelError("the whole-body QP's terms do not support mimic joints")
        self.model, self.data = model, data
        self._mass_kg = float(total_mass_kg)
        self._zero_v = _zeros(model.nv)
        dhg = data.dhg.vector  # views into data, written in place by every pass
        self._dhg_linear, self._dhg_angular = dhg[:3], dhg[3:]
        self._fixed = (data.M, data.nle, data.com[0], data.vcom[0], data.Jcom, data.hg.angular, data.Ag[3:])
        dof_joint = np.zeros(model.nv, dtype=np.int64)
        for j in range(1, model.njoints):
            dof_joint[model.idx_vs[j] : model.idx_vs[j] + model.nvs[j]] = j
        self._dof_joint = dof_joint
        self._soles = (self._slot(int(left_sole_id), local=True), self._slot(int(right_sole_id), local=True))
        self._frame_slots = tuple((str(name), self._slot(int(fid), local=False)) for name, fid in frame_ids)

    def _slot(self, frame_id: int, *, local: bool) -> _FrameSlot:
        """The inputs, buffers and terms of one frame (``local``: its LOCAL Jacobian too, a sole's)."""
        model, data = self.model, self.data
        frame = model.frames[frame_id]
        joint = int(frame.parentJoint)
        supports = set(model.supports[joint])
        columns = np.array([c for c in range(model.nv) if self._dof_joint[c] in supports], dtype=np.int64)
        placement = np.ascontiguousarray(np.vstack((frame.placement.rotation, frame.placement.translation)))
        pose = data.oMf[frame_id]  # a reference into data (its arrays are views)
        inputs = (
            data.J, columns, pose.rotation, pose.translation, data.oMi[joint].rotation,
            data.v[joint].vector, data.a[joint].vector, placement,
        )  # fmt: skip
        nv = model.nv
        jacobian_local, jacobian_lwa, rates = np.zeros((6, nv)), np.zeros((6, nv)), np.zeros((4, 6))
        terms = {
            (local_rates, lwa): FrameTerms(
                pose,
                jacobian_local if local else None,
                jacobian_lwa if lwa else None,
                rates[1] if local_rates else None,
                rates[3] if lwa else None,
                rates[0] if local_rates else None,
                rates[2] if lwa else None,
            )
            for local_rates in (False, True)
            for lwa in (False, True)
        }
        return _FrameSlot(frame_id, inputs, jacobian_local, jacobian_lwa, rates, terms)

    def __call__(
        self,
        q: np.ndarray,
        v: np.ndarray,
        *,
        sole_lwa: tuple[bool, bool] = (True, True),
        sole_local_rates: tuple[bool, bool] = (True, True),
    ) -> WbcTerms:
        """Pinocchio's two passes at ``(q, v)`` and the terms (see :func:`compute_terms`)."""
        model, data = self.model, self.data
        pin.computeAllTerms(model, data, q, v)
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, self._zero_v)
        # each frame's pose (the expression of updateFramePlacements, for the frames read here only)
        update_placement = pin.updateFramePlacement
        soles = []
        for slot, lwa, local_rates in zip(self._soles, sole_lwa, sole_local_rates, strict=True):
            lwa, local_rates = bool(lwa), bool(local_rates)
            update_placement(model, data, slot.frame_id)
            frame_terms(*slot.inputs, True, local_rates, lwa, slot.jacobian_local, slot.jacobian_lwa,
                        slot.rates)  # fmt: skip
            soles.append(slot.terms[local_rates, lwa])
        frames = {}
        for name, slot in self._frame_slots:
            update_placement(model, data, slot.frame_id)
            frame_terms(*slot.inputs, False, False, True, slot.jacobian_local, slot.jacobian_lwa, slot.rates)
            frames[name] = slot.terms[False, True]
        mass_matrix, nonlinear, com, com_vel, com_jacobian, momentum, momentum_jacobian = self._fixed
        return WbcTerms(
            mass_matrix,
            nonlinear,
            com,
            com_vel,
            com_jacobian,
            self._dhg_linear / self._mass_kg,
            momentum,
            momentum_jacobian,
            self._dhg_angular,
            soles[0],
            soles[1],
            frames,
            q,
            v,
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
    sole_local_rates: tuple[bool, bool] = (True, True),
) -> WbcTerms:
    """Run Pinocchio's two passes at ``(q, v)`` and collect the terms (frame ids are Pinocchio frame ids;
    ``frame_ids`` pairs each task frame's name with its id, giving ``WbcTerms.frames``). A control loop
    keeps one :class:`TermsReader` instead (the same terms, without looking ``data``'s arrays up again).

    The arrays are views into ``data`` (no copies): they hold until the next call with the same ``data``.
    ``sole_lwa`` says for which sole (left, right) the world-aligned fields are needed (a swing foot's task);
    a stance foot only needs the LOCAL ones (its contact rows). ``sole_local_rates`` says for which sole the
    LOCAL velocity and drift are needed (a stance foot's contact rows; a swinging sole's rows are inactive
    and only its LOCAL Jacobian, a torque-row coefficient, is used); the others are ``None``.
    """
    reader = TermsReader(
        model, data, left_sole_id=left_sole_id, right_sole_id=right_sole_id, frame_ids=frame_ids,
        total_mass_kg=total_mass_kg,
    )  # fmt: skip
    return reader(q, v, sole_lwa=sole_lwa, sole_local_rates=sole_local_rates)
