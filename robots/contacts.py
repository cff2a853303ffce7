"""Per-sole contact wrenches from MuJoCo's contact list (``mj_contactForce``).

:func:`measure_contacts` is the general reader (any condim); :class:`ContactReader` gives the same
result with index tables precomputed per model and a handful of numpy calls per step, for the 1 kHz
loop (it falls back to :func:`measure_contacts` where its fast path does not apply).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from reference.errors import RobotModelError
from robots.mujoco_model import MjRobot
from robots.state import ContactWrench

__all__ = ["ContactReader", "measure_contacts"]


def measure_contacts(mj: MjRobot, data: mujoco.MjData) -> tuple[ContactWrench, ContactWrench, int]:
    """Floor wrenches on the left and right soles and the number of other robot geoms on the floor.

    Contact forces are those of ``mj_contactForce``: for elliptic cones the constraint force
    ``efc_force[efc_address : efc_address + dim]`` in the contact frame (rows of ``contact.frame``:
    normal, tangent 1, tangent 2), exerted by geom1 on geom2. They are rotated to world axes and
    signed as the force of the floor on the robot; torsional/rolling components (condim > 3) are
    added as pure torques. Torques are about each sole frame origin (world axes). Vectorised over the
    contact list (a Python loop over ``mj_contactForce`` costs ~10 us per contact).
    """
    if mj.model.opt.cone != mujoco.mjtCone.mjCONE_ELLIPTIC:
        raise RobotModelError("measure_contacts reads efc_force directly and needs elliptic cones")
    ncon = int(data.ncon)
    if ncon == 0:
        return ContactWrench.zero(), ContactWrench.zero(), 0
    contact = data.contact
    g1 = contact.geom1[:ncon]
    g2 = contact.geom2[:ncon]
    floor = mj.floor_geom_id
    floor_first = g1 == floor
    with_floor = floor_first | (g2 == floor)
    robot_geom = np.where(floor_first, g2, g1)
    adr_all = contact.efc_address[:ncon]
    active = adr_all >= 0
    left = robot_geom == mj.left_sole_geom_id
    right = robot_geom == mj.right_sole_geom_id
    other = _count_other(with_floor & ~(left | right), robot_geom, active, contact.dist[:ncon])

    sole = with_floor & active & (left | right)
    idx = np.flatnonzero(sole)
    if idx.size == 0:
        return ContactWrench.zero(), ContactWrench.zero(), other
    adr = adr_all[idx]
    dim = contact.dim[idx]
    f_c = data.efc_force[adr[:, None] + _XYZ]
    if np.any(dim == 1):
        f_c[dim == 1, 1:] = 0.0  # frictionless contacts have a single (normal) row
    frames = contact.frame[idx].reshape(-1, 3, 3)
    sign = np.where(floor_first[idx], 1.0, -1.0)
    forces_w = sign[:, None] * np.einsum("kij,ki->kj", frames, f_c)
    torsion_w = np.zeros_like(forces_w)
    for k in np.flatnonzero(dim >= 4):  # torsional (and rolling) friction: pure torques
        extra = data.efc_force[adr[k] + 3 : adr[k] + min(int(dim[k]), 6)]
        torsion_w[k] = sign[k] * frames[k][: extra.size].T @ extra
    points_w = contact.pos[idx]
    normal = f_c[:, 0]
    is_left = left[idx]
    return (
        _sum_wrench(
            forces_w[is_left],
            torsion_w[is_left],
            points_w[is_left],
            normal[is_left],
            data.xpos[mj.left_sole_body_id],
        ),
        _sum_wrench(
            forces_w[~is_left],
            torsion_w[~is_left],
            points_w[~is_left],
            normal[~is_left],
            data.xpos[mj.right_sole_body_id],
        ),
        other,
    )


_XYZ = np.arange(3)[None, :]


def _sum_wrench(
    forces_w: np.ndarray,
    torsion_w: np.ndarray,
    points_w: np.ndarray,
    normal: np.ndarray,
    origin_w: np.ndarray,
) -> ContactWrench:
    """Net wrench of point forces about ``origin_w``; CoP = normal-force weighted mean of the points."""
    if forces_w.shape[0] == 0:
        return ContactWrench.zero()
    force = forces_w.sum(axis=0)
    m = (points_w - origin_w).T @ forces_w  # Σ r fᵀ; the moment Σ r × f is its skew part
    torque = np.array([m[1, 2] - m[2, 1], m[2, 0] - m[0, 2], m[0, 1] - m[1, 0]]) + torsion_w.sum(axis=0)
    total_normal = float(normal.sum())
    if total_normal <= 0.0:
        return ContactWrench(force, torque, np.full(3, np.nan), False, 0.0)
    cop = normal @ points_w / total_normal
    return ContactWrench(force, torque, cop, True, total_normal)


def _count_other(
    other_with_floor: np.ndarray, robot_geom: np.ndarray, active: np.ndarray, dist_m: np.ndarray
) -> int:
    """Distinct non-sole robot geoms on the floor: an active contact or a penetration (dist <= 0 [m])."""
    touching = other_with_floor & (active | (dist_m <= 0.0))
    return len(set(robot_geom[touching].tolist())) if touching.any() else 0


# Columns of ContactReader's per geom pair table: signed sole membership, other robot geom, sign.
_LEFT, _RIGHT, _OTHER, _SIGN = range(4)
_MAX_PATTERNS = 4096  # contact patterns (geom pair lists) remembered by a ContactReader


@dataclass(frozen=True, eq=False)
class _Pattern:
    """Per contact list ``[(geom1, geom2), ...]``: signed membership, sign and work arrays."""

    weights: np.ndarray  # (ncon, 2) left/right membership times the sign
    sign: np.ndarray  # (ncon,) +1 when the floor is geom1, -1 when it is geom2, 0 otherwise
    has_other: bool  # another robot geom is on the floor
    h: np.ndarray  # (ncon, 4) work array [1, r]
    g: np.ndarray  # (ncon, 4) work array [f_w, s f_n]


class ContactReader:
    """Fast :func:`measure_contacts` for one model: ``reader(data)`` returns the same triple.

    A table per geom pair ``(geom1, geom2)`` holds the sole membership times the sign ``s`` that
    turns the force of geom1 on geom2 into the force of the floor on the robot, and whether the pair
    is another robot geom on the floor; the rows of a whole contact list are remembered (the same
    sole corners touch step after step). Per step, the contact forces ``f_c`` (efc rows, contact
    frame ``C``) are rotated to world, ``Cᵀ f_c``, and one product of the signed membership matrix
    with the per-contact outer products ``[1, r]ᵀ [Cᵀ f_c, s f_n]`` (``r`` = contact point minus the
    left sole origin) gives, per sole, ``F = Σ f_w``, ``Σ f_n``, ``Σ r f_wᵀ`` (whose skew part is
    the moment ``Σ r × f_w``) and ``Σ f_n r`` (the CoP numerator). Applies to models whose contacts
    all have condim 3 (no explicit contact pairs); other models use :func:`measure_contacts`.

    Args:
        mj: the compiled robot (elliptic cones required, as for :func:`measure_contacts`).
    """

    def __init__(self, mj: MjRobot) -> None:
        model = mj.model
        if model.opt.cone != mujoco.mjtCone.mjCONE_ELLIPTIC:
            raise RobotModelError("measure_contacts reads efc_force directly and needs elliptic cones")
        self.mj = mj
        self.fast = model.npair == 0 and bool(np.all(model.geom_condim == 3))
        n = model.ngeom
        floor = mj.floor_geom_id
        table = np.zeros((n, n, 4))
        for robot_geom in range(n):
            if robot_geom == floor:
                continue
            for g1, g2, sign in ((floor, robot_geom, 1.0), (robot_geom, floor, -1.0)):
                table[g1, g2, _SIGN] = sign
                if robot_geom == mj.left_sole_geom_id:
                    table[g1, g2, _LEFT] = sign
                elif robot_geom == mj.right_sole_geom_id:
                    table[g1, g2, _RIGHT] = sign
                else:
                    table[g1, g2, _OTHER] = 1.0
        self._table = table
        self._patterns: dict[bytes, _Pattern] = {}

    def _pattern(self, geom: np.ndarray) -> _Pattern:
        """The pattern of the contact list with geom pairs ``geom`` (ncon, 2)."""
        key = geom.tobytes()
        pattern = self._patterns.get(key)
        if pattern is None:
            rows = self._table[geom[:, 0], geom[:, 1]]
            h = np.empty((geom.shape[0], 4))
            h[:, 0] = 1.0
            pattern = _Pattern(
                weights=rows[:, :2].copy(),
                sign=rows[:, _SIGN].copy(),
                has_other=bool(rows[:, _OTHER].any()),
                h=h,
                g=np.empty((geom.shape[0], 4)),
            )
            if len(self._patterns) >= _MAX_PATTERNS:
                self._patterns.clear()
            self._patterns[key] = pattern
        return pattern

    def __call__(self, data: mujoco.MjData) -> tuple[ContactWrench, ContactWrench, int]:
        """Floor wrenches on the left and right soles and the number of other robot geoms on the
        floor, equal to ``measure_contacts(mj, data)`` up to rounding."""
        ncon = data.ncon
        if ncon == 0:
            return ContactWrench.zero(), ContactWrench.zero(), 0
        if not self.fast:
            return measure_contacts(self.mj, data)
        contact = data.contact
        pattern = self._pattern(contact.geom)
        adr = contact.efc_address
        other = 0
        if pattern.has_other:
            g1, g2 = contact.geom1, contact.geom2
            robot_geom = np.where(g1 == self.mj.floor_geom_id, g2, g1)
            on_floor = self._table[g1, g2, _OTHER] > 0.0
            other = _count_other(on_floor, robot_geom, adr >= 0, contact.dist)
        first, last = int(adr[0]), int(adr[-1])
        weights = pattern.weights
        if first >= 0 and last - first == 3 * (ncon - 1):
            # all contacts active: their 3 efc rows each follow one another (MuJoCo's layout)
            f_c = data.efc_force[first : last + 3].reshape(ncon, 3)
        else:
            active = adr >= 0
            if not active.any():
                return ContactWrench.zero(), ContactWrench.zero(), other
            f_c = data.efc_force[np.where(active, adr, 0)[:, None] + _XYZ]
            weights = weights * active[:, None]
        xpos = data.xpos
        o_l = xpos[self.mj.left_sole_body_id].tolist()
        o_r = xpos[self.mj.right_sole_body_id].tolist()
        h, g = pattern.h, pattern.g
        np.subtract(contact.pos, o_l, out=h[:, 1:])
        np.einsum("kij,ki->kj", contact.frame.reshape(ncon, 3, 3), f_c, out=g[:, :3])
        np.multiply(f_c[:, 0], pattern.sign, out=g[:, 3])
        sums = (weights.T @ (h[:, :, None] * g[:, None, :]).reshape(ncon, 16)).tolist()
        return _wrench_from_sums(sums[0], o_l, o_l), _wrench_from_sums(sums[1], o_r, o_l), other


def _wrench_from_sums(s: list[float], origin_w: list[float], ref_w: list[float]) -> ContactWrench:
    """One sole's wrench from its 16 sums ``Σ [1, r]ᵀ [f_w, f_n]`` (row-major, r = p - ref_w).

    Torque about ``origin_w``: ``Σ r × f - (origin_w - ref_w) × F``; CoP: ``ref_w + Σ f_n r / Σ f_n``.
    """
    fx, fy, fz, normal = s[0], s[1], s[2], s[3]
    dx, dy, dz = origin_w[0] - ref_w[0], origin_w[1] - ref_w[1], origin_w[2] - ref_w[2]
    tx = s[10] - s[13] - (dy * fz - dz * fy)
    ty = s[12] - s[6] - (dz * fx - dx * fz)
    tz = s[5] - s[8] - (dx * fy - dy * fx)
    if normal <= 0.0:
        packed = np.array([fx, fy, fz, tx, ty, tz, np.nan, np.nan, np.nan])
        return ContactWrench(packed[0:3], packed[3:6], packed[6:9], False, 0.0)
    cop = (ref_w[0] + s[7] / normal, ref_w[1] + s[11] / normal, ref_w[2] + s[15] / normal)
    packed = np.array([fx, fy, fz, tx, ty, tz, *cop])
    return ContactWrench(packed[0:3], packed[3:6], packed[6:9], True, normal)
