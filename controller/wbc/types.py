"""Typed, frozen data crossing the whole-body controller's border: configuration, reference, command.

Frames: ``_w`` is the world frame (z up); ``sole`` frames are the URDF's ``*_sole_link`` frames (z along the
sole's normal, x forward). Units are SI and stated per field. Quaternions never cross this border.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from reference.errors import InvalidParameterError
from reference.validation import check_finite, check_positive

__all__ = ["WbcCommand", "WbcConfig", "WbcReference"]


@dataclass(frozen=True, kw_only=True)
class WbcConfig:
    """Every weight, gain and limit of the whole-body QP, in SI units.

    The task weights and gains (``com_*``, ``foot_*``, ``torso_weight``, ``base_weight``, ``orientation_*``,
    ``angular_momentum_*``, ``posture_*``, ``contact_kp/kd``, ``late_touchdown_descent_mps``) are those of the
    default task list (``controller.wbc.tasks.default_tasks``); a ``Wbc`` given its own ``tasks`` reads its
    weights and gains from those objects and only the rest (regularisation, contact, limits, solver) from
    here.

    Task weights multiply squared residuals of accelerations (``w * |J v_dot + Jdot v - a_des|^2``), so a
    weight ratio of 100 means one residual is traded against ten times another. Gains follow the PD law
    ``a_des = a_ff + kp * e + kd * e_dot``.

    Attributes:
        com_weight: CoM acceleration task weight [(m/s^2)^-2].
        com_kp: CoM position gain [1/s^2].
        com_kd: CoM velocity gain [1/s].
        foot_weight: swing-foot SE3 acceleration task weight [(m/s^2)^-2].
        foot_kp: swing-foot position and orientation gain [1/s^2].
        foot_kd: swing-foot velocity gain [1/s].
        torso_weight: torso orientation task weight [(rad/s^2)^-2].
        base_weight: pelvis (free-flyer) orientation task weight [(rad/s^2)^-2].
        orientation_kp: torso and pelvis orientation gain [1/s^2].
        orientation_kd: torso and pelvis angular-velocity gain [1/s].
        angular_momentum_weight: centroidal angular-momentum rate task weight [(N m)^-2].
        angular_momentum_kd: angular-momentum damping, ``dL_des = -kd * L`` [1/s].
        posture_weight: joint posture task weight [(rad/s^2)^-2].
        posture_kp: posture gain toward ``q_nominal`` [1/s^2].
        posture_kd: posture damping [1/s].
        acceleration_regularization: weight on ``|v_dot|^2`` [(rad/s^2)^-2].
        force_regularization: weight on the normal contact force squared [N^-2] (conditions the force
            split between the feet, which the tasks barely determine).
        tangential_force_regularization: weight on each tangential contact force squared [N^-2].
        torque_regularization: weight on each contact torque component squared (centres the CoP) [(N m)^-2].
        contact_kp: stance-foot Baumgarte position gain [1/s^2].
        contact_kd: stance-foot Baumgarte velocity gain [1/s].
        friction_coefficient: friction coefficient of the linearised pyramid [-] (keep below the simulator's).
        cop_margin_m: distance kept between the CoP and the sole rectangle's edges [m].
        min_normal_force_n: lower bound of a fully loaded foot's normal force [N].
        max_normal_force_n: upper bound of a fully loaded foot's normal force [N].
        contact_ramp_s: duration over which a foot's force bounds ramp from 0 to full at touchdown and from
            full to 0 before lift-off [s].
        late_touchdown_descent_mps: vertical speed at which a foot that is planned in contact but not yet
            touching keeps descending [m/s].
        joint_position_horizon_s: look-ahead of the joint position limit (velocity damper) [s].
        joint_velocity_horizon_s: time to reach the joint velocity limit [s].
        max_joint_acceleration: absolute bound on any actuated joint acceleration [rad/s^2].
        relax_joint_limits_on_failure: when a tick's QP fails, solve it again with the joint rows widened
            to +-max_joint_acceleration (the position and velocity dampers dropped for that tick) before
            holding the last good command (``controller.wbc.wbc.RELAXED_STATUS``).
        osqp_eps_abs: OSQP absolute tolerance [-].
        osqp_eps_rel: OSQP relative tolerance [-].
        osqp_max_iter: OSQP iteration cap per warm-started tick [-].
        osqp_first_max_iter: iteration cap of the first (cold) solve [-].
        osqp_polish: run OSQP's polishing step.
        osqp_adaptive_rho: let OSQP adapt its step size rho.
        osqp_rho: OSQP's initial step size rho (of the equilibrated problem) [-].
        osqp_adaptive_rho_interval: iterations between rho adaptations [-]. 0 is OSQP's automatic choice,
            which depends on measured setup time and so makes runs non-reproducible; 24 (one adaptation
            just before each convergence check) is deterministic and measured as fast (bench/wbc.py).
        osqp_check_termination: iterations between OSQP's convergence checks [-].
    """

    com_weight: float = 10.0
    com_kp: float = 400.0
    com_kd: float = 40.0
    foot_weight: float = 10.0
    foot_kp: float = 400.0
    foot_kd: float = 40.0
    torso_weight: float = 1.0
    base_weight: float = 1.0
    orientation_kp: float = 100.0
    orientation_kd: float = 20.0
    angular_momentum_weight: float = 1e-2
    angular_momentum_kd: float = 10.0
    posture_weight: float = 1e-2
    posture_kp: float = 25.0
    posture_kd: float = 10.0
    acceleration_regularization: float = 1e-5
    force_regularization: float = 1e-5
    tangential_force_regularization: float = 1e-5
    torque_regularization: float = 1e-5
    contact_kp: float = 10.0
    contact_kd: float = 6.0
    friction_coefficient: float = 0.5
    cop_margin_m: float = 0.015
    min_normal_force_n: float = 10.0
    max_normal_force_n: float = 2000.0
    contact_ramp_s: float = 0.03
    late_touchdown_descent_mps: float = 0.1
    joint_position_horizon_s: float = 0.1
    joint_velocity_horizon_s: float = 0.05
    max_joint_acceleration: float = 1000.0
    relax_joint_limits_on_failure: bool = True
    osqp_eps_abs: float = 1e-4
    osqp_eps_rel: float = 1e-4
    osqp_max_iter: int = 400
    osqp_first_max_iter: int = 20000
    osqp_polish: bool = False
    osqp_adaptive_rho: bool = True
    osqp_rho: float = 0.1
    osqp_adaptive_rho_interval: int = 24
    osqp_check_termination: int = 25

    def __post_init__(self) -> None:
        zero_ok = {
            "angular_momentum_weight",
            "angular_momentum_kd",
            "posture_weight",
            "posture_kp",
            "posture_kd",
            "base_weight",
            "torso_weight",
            "acceleration_regularization",
            "force_regularization",
            "tangential_force_regularization",
            "torque_regularization",
            "contact_kp",
            "contact_kd",
            "min_normal_force_n",
            "cop_margin_m",
            "late_touchdown_descent_mps",
            "osqp_adaptive_rho_interval",
        }
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool):
                continue
            check_positive(f.name, value, allow_zero=f.name in zero_ok)
        for name in (
            "osqp_max_iter",
            "osqp_first_max_iter",
            "osqp_adaptive_rho_interval",
            "osqp_check_termination",
        ):
            if getattr(self, name) != int(getattr(self, name)):
                raise InvalidParameterError(name, getattr(self, name), "an integer >= 1")
        if self.min_normal_force_n >= self.max_normal_force_n:
            raise InvalidParameterError(
                "min_normal_force_n",
                self.min_normal_force_n,
                f"< max_normal_force_n={self.max_normal_force_n}",
            )


def _vec3(name: str, value: object) -> np.ndarray:
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.shape != (3,):
        raise InvalidParameterError(name, value, "a 3-vector")
    check_finite(name, arr)
    arr.setflags(write=False)
    return arr


_ZERO3 = (0.0, 0.0, 0.0)

_REFERENCE_VECTORS = (
    "com_pos_w",
    "com_vel_w",
    "com_acc_w",
    "left_foot_pos_w",
    "left_foot_vel_w",
    "left_foot_acc_w",
    "right_foot_pos_w",
    "right_foot_vel_w",
    "right_foot_acc_w",
)
_REFERENCE_SCALARS = (
    "left_foot_yaw_rad",
    "left_foot_yaw_rate_rps",
    "right_foot_yaw_rad",
    "right_foot_yaw_rate_rps",
)

_REFERENCE_FLAGS = ("left_contact", "right_contact")
_LIFTOFFS = ("left_liftoff_in_s", "right_liftoff_in_s")
_REFERENCE_SCALARS_AND_LIFTOFFS = (*_REFERENCE_SCALARS, *_LIFTOFFS)


@dataclass(frozen=True, kw_only=True)
class WbcReference:
    """What the whole-body QP should track at one control tick (world frame, SI).

    Attributes:
        com_pos_w: CoM position [m]. com_vel_w: CoM velocity [m/s]. com_acc_w: CoM feed-forward
            acceleration [m/s^2].
        left_foot_pos_w, right_foot_pos_w: sole-frame origin position [m]; with ``*_vel_w`` [m/s] and
            ``*_acc_w`` [m/s^2]. Used as the swing-foot reference; ignored while the foot is a contact.
        left_foot_yaw_rad, right_foot_yaw_rad: sole yaw about world z [rad] (roll and pitch are kept at 0);
            ``*_yaw_rate_rps`` [rad/s].
        left_contact, right_contact: planned contact state.
        left_liftoff_in_s, right_liftoff_in_s: optional time until the planned lift-off of a foot in contact
            [s]; when below ``WbcConfig.contact_ramp_s`` the foot starts unloading so that its force reaches
            zero at lift-off. With ``inf`` (default) the unloading ramp starts when the contact flag turns
            False, and the foot stays a contact for ``contact_ramp_s`` longer.
        torso_yaw_rad: torso and pelvis yaw [rad]; ``None`` means the mean of the two feet's yaws.
    """

    com_pos_w: np.ndarray
    com_vel_w: np.ndarray = field(default_factory=lambda: np.zeros(3))
    com_acc_w: np.ndarray = field(default_factory=lambda: np.zeros(3))
    left_foot_pos_w: np.ndarray
    left_foot_vel_w: np.ndarray = field(default_factory=lambda: np.zeros(3))
    left_foot_acc_w: np.ndarray = field(default_factory=lambda: np.zeros(3))
    left_foot_yaw_rad: float = 0.0
    left_foot_yaw_rate_rps: float = 0.0
    right_foot_pos_w: np.ndarray
    right_foot_vel_w: np.ndarray = field(default_factory=lambda: np.zeros(3))
    right_foot_acc_w: np.ndarray = field(default_factory=lambda: np.zeros(3))
    right_foot_yaw_rad: float = 0.0
    right_foot_yaw_rate_rps: float = 0.0
    left_contact: bool = True
    right_contact: bool = True
    left_liftoff_in_s: float = math.inf
    right_liftoff_in_s: float = math.inf
    torso_yaw_rad: float | None = None

    def __post_init__(self) -> None:
        # Hot path (every 1 ms tick): one stack and one finiteness check for the well-formed case; the
        # per-field checks below run only when that fails, so that the error names the bad field.
        try:
            stacked = np.array([getattr(self, name) for name in _REFERENCE_VECTORS], dtype=float)
        except (TypeError, ValueError):
            stacked = None
        scalars = [getattr(self, name) for name in _REFERENCE_SCALARS]
        if (
            stacked is not None
            and stacked.shape == (len(_REFERENCE_VECTORS), 3)
            and np.isfinite(stacked).all()
            and all(isinstance(x, (int, float)) and math.isfinite(x) for x in scalars)
        ):
            stacked.setflags(write=False)
            for i, name in enumerate(_REFERENCE_VECTORS):
                object.__setattr__(self, name, stacked[i])
        else:
            for name in _REFERENCE_VECTORS:
                object.__setattr__(self, name, _vec3(name, getattr(self, name)))
            for name in _REFERENCE_SCALARS:
                check_finite(name, getattr(self, name))
        for name in ("left_liftoff_in_s", "right_liftoff_in_s"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or math.isnan(value) or value < 0:
                raise InvalidParameterError(name, value, "a time >= 0 [s] or inf")
        if self.torso_yaw_rad is not None:
            check_finite("torso_yaw_rad", self.torso_yaw_rad)
        for name in ("left_contact", "right_contact"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise InvalidParameterError(name, getattr(self, name), "a bool")

    #: Row order of :meth:`from_packed`'s ``vectors_w`` (N, 9, 3) [m, m/s, m/s^2] ...
    PACKED_VECTORS = _REFERENCE_VECTORS
    #: ... of its ``scalars`` (N, 6) [rad, rad/s, s] ...
    PACKED_SCALARS = _REFERENCE_SCALARS_AND_LIFTOFFS
    #: ... and of its ``contacts`` (N, 2).
    PACKED_FLAGS = _REFERENCE_FLAGS

    @classmethod
    def from_packed(cls, vectors_w: np.ndarray, scalars: np.ndarray,
                    contacts: np.ndarray) -> tuple[WbcReference, ...]:
        """N references from packed per-tick arrays, validated at once (the walk's path: one call per MPC
        period instead of a constructor per tick).

        Args:
            vectors_w: (N, 9, 3) float, the vector fields in :attr:`PACKED_VECTORS` order [m, m/s, m/s^2].
            scalars: (N, 6) float, :attr:`PACKED_SCALARS`: the feet's yaws [rad] and yaw rates [rad/s],
                then the lift-off times [s] (>= 0 or inf).
            contacts: (N, 2) bool, :attr:`PACKED_FLAGS`.

        Checks what the constructor checks, one call per array; an error names the bad field and its
        first bad row. Row ``i`` equals ``WbcReference(**fields of row i)`` (``torso_yaw_rad`` None); its
        vectors are read-only views of one copy of ``vectors_w``.
        """
        vectors = np.array(vectors_w, dtype=float)  # a copy: the caller may reuse its buffer
        values = np.asarray(scalars, dtype=float)
        flags = np.asarray(contacts)
        n = vectors.shape[0] if vectors.ndim == 3 else -1
        for name, arr, shape in (("vectors_w", vectors, (n, 9, 3)), ("scalars", values, (n, 6)),
                                 ("contacts", flags, (n, 2))):
            if arr.shape != shape:
                raise InvalidParameterError(name, arr.shape, "shapes (N, 9, 3), (N, 6), (N, 2)")
        if flags.dtype != np.bool_:
            raise InvalidParameterError("contacts", contacts, "a bool array")
        liftoff = values[:, 4:]
        if not (np.isfinite(vectors).all() and np.isfinite(values[:, :4]).all() and (liftoff >= 0.0).all()):
            for names, arr, ok, expected in (
                (_REFERENCE_VECTORS, vectors, np.isfinite(vectors).all(axis=2), "finite values"),
                (_REFERENCE_SCALARS, values[:, :4], np.isfinite(values[:, :4]), "finite values"),
                (_LIFTOFFS, liftoff, liftoff >= 0.0, "a time >= 0 [s] or inf"),  # False for NaN
            ):
                bad = np.argwhere(~ok)
                if bad.size:
                    row, col = bad[0]
                    raise InvalidParameterError(f"{names[col]}[{row}]", arr[row, col], expected)
        vectors.setflags(write=False)
        rows = values.tolist()
        both = flags.tolist()
        out = []
        n_v = len(_REFERENCE_VECTORS)
        vector_rows = list(vectors.reshape(-1, 3))  # the n * 9 row views in one call
        new, names = object.__new__, _REFERENCE_VECTORS + _REFERENCE_SCALARS_AND_LIFTOFFS
        for i in range(n):
            obj = new(cls)
            d = obj.__dict__
            d.update(zip(names, vector_rows[n_v * i : n_v * (i + 1)] + rows[i], strict=True))
            d["left_contact"], d["right_contact"] = both[i]
            d["torso_yaw_rad"] = None
            out.append(obj)
        return tuple(out)

    @property
    def torso_yaw(self) -> float:
        """Torso yaw [rad]: ``torso_yaw_rad`` or the circular mean of the feet's yaws."""
        if self.torso_yaw_rad is not None:
            return float(self.torso_yaw_rad)
        return math.atan2(
            math.sin(self.left_foot_yaw_rad) + math.sin(self.right_foot_yaw_rad),
            math.cos(self.left_foot_yaw_rad) + math.cos(self.right_foot_yaw_rad),
        )


@dataclass(frozen=True)
class WbcCommand:
    """Result of one whole-body QP tick.

    Attributes:
        tau: actuated joint torques [N m], shape (nv-6,), in Pinocchio's joint order.
        v_dot: generalised acceleration [m/s^2, rad/s^2], shape (nv,), free-flyer part in the base frame
            (Pinocchio's convention).
        wrench_left, wrench_right: contact wrench [fx, fy, fz, tx, ty, tz] in the world frame, torque about
            the sole-frame origin [N, N m]. Zero for a foot that is not a contact.
        status: OSQP's status string (``"solved"``) or the reason for a fallback.
        ok: True when this tick's QP solved; False when the last good command is held.
        solve_time_us, pinocchio_time_us, assembly_time_us: time spent in OSQP, in Pinocchio and in numpy
            assembly this tick [us].
        dynamics_residual: ``max |M v_dot + h - S^T tau - J_c^T f|`` of the returned command [N, N m].
        n_failures: failed solves since construction (cumulative).
        left_load, right_load: force-bound ramp factor of each foot in [0, 1] (0: swing, 1: full contact).
        iterations: OSQP iterations this tick (0 when the previous working set was certified).
        working_set_reused: True when the QP was solved exactly on the previous tick's working set (KKT
            certified, controller.wbc.active_set) and OSQP was not run.
    """

    tau: np.ndarray
    v_dot: np.ndarray
    wrench_left: np.ndarray
    wrench_right: np.ndarray
    status: str
    ok: bool
    solve_time_us: float
    pinocchio_time_us: float
    assembly_time_us: float
    dynamics_residual: float
    n_failures: int
    left_load: float = 1.0
    right_load: float = 1.0
    iterations: int = 0
    working_set_reused: bool = False
