"""A biped's step reach (:class:`reference.StepLimits`) from its Pinocchio model: leg IK, joint limits.

How the numbers are obtained (``step_limits``): the base stays at the nominal posture (``q_nominal``: the
nominal CoM height, upright); one leg's sole is asked to move horizontally from its nominal place, kept flat
and at the same height, and the leg's joints are solved for it by damped least squares (Pinocchio forward
kinematics and frame Jacobians) with every iterate clamped to the joint limits. A displacement counts as
reachable when the pose error ends below 1 mm and 1 mrad. Bisection (to 1 mm) finds the reach forward,
backward, outward and inward. At touchdown the pelvis is about midway between the feet, so a step of
length d needs a reach of d/2 from each hip, and a lateral step of width W changes each leg's lateral
reach by (W - W_0)/2 (W_0 the nominal foot separation):

    max_forward = max_backward = 2 f min(reach_fwd, reach_back)   (f (reach_fwd + reach_back) with
                                                                    ``step_from_both_reaches``),
    max_width = W_0 + 2 f reach_out,   min_width = max(W_0 - 2 f reach_in, clearance),

with f = ``reach_fraction`` (default 0.9: the last 10 % of the reach straightens the knee, where the
whole-body QP loses authority). With ``base_follows_pendulum`` the base is not held at its nominal height
but lowered as the planner's CoM is at that stance, by eq. 3's pendulum height: a sole moved by u from
its place at ``q_nominal``, with r0 the horizontal vector from that place to the CoM and L the nominal CoM
height (the planner's pendulum length), drops the base by sqrt(L^2 - |r0|^2) - sqrt(L^2 - |r0 - u|^2)
(negative: raised). A robot whose nominal knee is almost straight (iCub: 0.2 rad) reaches little at the
nominal height, while its walk's CoM dips as eq. 3 says. With ``base_never_raised`` too a negative drop is 0:
a sole moved toward the CoM (inward) is reached with the base at the nominal height, not raised (eq. 3
raises it 3 mm for iCub's sole 2 cm inward, and its knee, kept bent, then ends the inward reach at 2.1 cm,
a 0.111 m minimum width against the 0.077 m inner steps of its 0.074 m/s side-step on its 0.12 m track,
which its fixed-footstep walks place; not raised: 5.9 cm). With ``step_from_both_reaches`` a step is the
leading leg's forward reach plus the trailing leg's backward one, the pelvis between the feet where the
legs put it rather than midway (iCub's hips are 1.8 cm ahead of its ankles at ``q_nominal``, so its
backward reach is the smaller one; in its walks the pelvis leans ahead of the rear foot by up to 12 cm).
Both legs are solved and the smaller reach is kept. The reach is what this
clamped iteration finds, a lower bound of the true one (an iterate stuck at a joint limit can stall it);
collisions between the legs are not modelled. min_width is only the no-crossing bound: the sole-overlap
bound of ``StepLimits`` (along y, or along x for a planned step apart only that way) covers the feet, so
the short inner steps of side-stepping, 0.108 m across, stay feasible (with the sole width + clearance
here, 0.14 m, they were not).
Checked for Talos (leg-length bound: 0.28-0.31 m in every direction). For iCub at the nominal height it
finds 3.8-7.4 cm (its knee is 0.2 rad from straight, where the leg's length ends); with its three options (its
``RobotConfig.step_limits_options``) 0.275 m steps and 0.045-0.363 m widths (its knees kept bent by
``controller_joint_limits_rad``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from reference.step_limits import StepLimits
from robots.model import RobotModel

__all__ = ["leg_reach_m", "step_limits"]

_IK_ITERATIONS = 200
_IK_DAMPING = 1e-4
_POS_TOL_M = 1e-3
_ROT_TOL_RAD = 1e-3
_BISECTION_TOL_M = 1e-3
_MAX_REACH_M = 1.0


def _leg_dofs(robot: RobotModel, side: str) -> np.ndarray:
    """Velocity indices of the joints between the free flyer and the ``side`` sole."""
    model = robot.model
    joint = model.frames[robot.sole_frame_id(side)].parentJoint
    dofs = []
    while joint > 1:  # 0 is the universe, 1 the free flyer
        j = model.joints[joint]
        dofs.extend(range(j.idx_v, j.idx_v + j.nv))
        joint = model.parents[joint]
    return np.array(sorted(dofs), dtype=np.int64)


def _pendulum_drop_m(robot: RobotModel, data: pin.Data, side: str, offset_xy_m: np.ndarray) -> float:
    """How far eq. 3's pendulum height falls [m] when the ``side`` sole moves by ``offset_xy_m`` from its
    place at ``q_nominal`` (module docstring; negative: it rises)."""
    q = robot.q_nominal
    pin.framesForwardKinematics(robot.model, data, q)
    r0 = pin.centerOfMass(robot.model, data, q)[:2] - data.oMf[robot.sole_frame_id(side)].translation[:2]
    length = robot.com_height_m
    r1 = r0 - np.asarray(offset_xy_m, dtype=float)
    h2 = length**2 - float(r1 @ r1)
    if h2 <= 0.0:
        return np.inf  # out of the pendulum's reach: not reachable
    return float(np.sqrt(length**2 - r0 @ r0) - np.sqrt(h2))


def _reachable(robot: RobotModel, data: pin.Data, side: str, dofs: np.ndarray,
               offset_xy_m: np.ndarray, base_follows_pendulum: bool = False,
               base_never_raised: bool = False) -> bool:
    """Whether the leg reaches its nominal sole pose moved by ``offset_xy_m`` (world x, y) [m], sole flat,
    base at the nominal posture (lowered by :func:`_pendulum_drop_m` with ``base_follows_pendulum``), within
    the joint limits (damped least squares, clamped iterates); with ``base_never_raised`` a negative drop is
    taken as 0."""
    model, frame = robot.model, robot.sole_frame_id(side)
    q = robot.q_nominal.copy()
    pin.framesForwardKinematics(model, data, q)
    target = pin.SE3(data.oMf[frame].rotation.copy(),
                     data.oMf[frame].translation + np.array([offset_xy_m[0], offset_xy_m[1], 0.0]))
    if base_follows_pendulum:
        drop = _pendulum_drop_m(robot, data, side, offset_xy_m)
        if not np.isfinite(drop):
            return False
        if base_never_raised:
            drop = max(drop, 0.0)
        q[2] -= drop  # the free flyer's world z
    q_idx = np.array([model.joints[j].idx_q for j in range(2, model.njoints)
                      if model.joints[j].idx_v in set(dofs.tolist())], dtype=np.int64)
    for _ in range(_IK_ITERATIONS):
        pin.framesForwardKinematics(model, data, q)
        err = pin.log6(data.oMf[frame].actInv(target)).vector  # in the sole frame
        if np.linalg.norm(err[:3]) < _POS_TOL_M and np.linalg.norm(err[3:]) < _ROT_TOL_RAD:
            return True
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL)[:, dofs]
        dq = jac.T @ np.linalg.solve(jac @ jac.T + _IK_DAMPING * np.eye(6), err)
        v = np.zeros(model.nv)
        v[dofs] = dq
        q = pin.integrate(model, q, v)
        q[q_idx] = np.clip(q[q_idx], robot.q_min[q_idx], robot.q_max[q_idx])
    return False


def leg_reach_m(robot: RobotModel, side: str, direction_xy: np.ndarray, *,
                base_follows_pendulum: bool = False, base_never_raised: bool = False) -> float:
    """Largest horizontal displacement [m] of the ``side`` sole along the unit ``direction_xy`` (world) that
    the leg reaches with the base at the nominal posture, or at eq. 3's height with
    ``base_follows_pendulum`` (module docstring), by bisection to 1 mm."""
    data = robot.new_data()
    dofs = _leg_dofs(robot, side)
    u = np.asarray(direction_xy, dtype=float) / np.linalg.norm(direction_xy)
    lo, hi = 0.0, _MAX_REACH_M
    while hi - lo > _BISECTION_TOL_M:
        mid = 0.5 * (lo + hi)
        reached = _reachable(robot, data, side, dofs, mid * u, base_follows_pendulum, base_never_raised)
        lo, hi = (mid, hi) if reached else (lo, mid)
    return lo


def step_limits(robot: RobotModel, *, reach_fraction: float = 0.9, sole_clearance_m: float = 0.01,
                base_follows_pendulum: bool = False, step_from_both_reaches: bool = False,
                base_never_raised: bool = False) -> StepLimits:
    """:class:`reference.StepLimits` of ``robot`` (module docstring: how the numbers are obtained)."""
    reach = {}
    for name, (dx, dy_left) in {"fwd": (1.0, 0.0), "back": (-1.0, 0.0), "out": (0.0, 1.0),
                                "in": (0.0, -1.0)}.items():
        reach[name] = min(leg_reach_m(robot, side, np.array([dx, dy_left if side == "left" else -dy_left]),
                                      base_follows_pendulum=base_follows_pendulum,
                                      base_never_raised=base_never_raised)
                          for side in ("left", "right"))
    f, w0 = reach_fraction, robot.foot_separation_m
    length = (f * (reach["fwd"] + reach["back"]) if step_from_both_reaches
              else 2.0 * f * min(reach["fwd"], reach["back"]))
    return StepLimits(
        max_forward_m=length, max_backward_m=length,
        min_width_m=max(w0 - 2.0 * f * reach["in"], sole_clearance_m),
        max_width_m=w0 + 2.0 * f * reach["out"], sole_clearance_m=sole_clearance_m,
        source=(f"{robot.name}: leg IK at the nominal posture"
                f"{' with the base at eq. 3 height' if base_follows_pendulum else ''}"
                f"{' (never raised)' if base_follows_pendulum and base_never_raised else ''} within the "
                f"joint limits{', step = forward + backward reach' if step_from_both_reaches else ''}; "
                f"reach forward "
                f"{reach['fwd']:.3f} m, backward {reach['back']:.3f} m, outward {reach['out']:.3f} m, inward "
                f"{reach['in']:.3f} m; x{f} (robots.step_limits)"),
    )
