"""Per-sole contact wrenches from MuJoCo's contact list (``mj_contactForce``).

:func:`measure_contacts` is the general reader (any condim); :class:`ContactReader` gives the same
result with a geom-pair table precomputed per model and one compiled pass over the contact list per
step, for the 1 kHz loop (it falls back to :func:`measure_contacts` where its fast path does not apply).
"""

from __future__ import annotations

import mujoco
import numpy as np
from numba import njit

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


class ContactReader:
    """Fast :func:`measure_contacts` for one model: ``reader(data)`` returns the same triple.

    A table per geom pair ``(geom1, geom2)`` holds the sole membership times the sign ``s`` that
    turns the force of geom1 on geom2 into the force of the floor on the robot, and whether the pair
    is another robot geom on the floor. Per step, one compiled pass (:func:`_sole_wrenches`) rotates
    the contact forces ``f_c`` (efc rows, contact frame ``C``) to world, ``Cᵀ f_c``, and sums the
    signed per-contact outer products ``[1, r]ᵀ [Cᵀ f_c, s f_n]`` (``r`` = contact point minus the
    left sole origin), which gives, per sole, ``F = Σ f_w``, ``Σ f_n``, ``Σ r f_wᵀ`` (whose skew part is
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
        self._floor = int(floor)
        self._sole_bodies = np.array([mj.left_sole_body_id, mj.right_sole_body_id], dtype=np.int64)

    def __call__(self, data: mujoco.MjData) -> tuple[ContactWrench, ContactWrench, int]:
        """Floor wrenches on the left and right soles and the number of other robot geoms on the
        floor, equal to ``measure_contacts(mj, data)`` up to rounding."""
        ncon = data.ncon
        if ncon == 0:
            return ContactWrench.zero(), ContactWrench.zero(), 0
        if not self.fast:
            return measure_contacts(self.mj, data)
        contact = data.contact
        out = np.empty((2, 10))
        other = _sole_wrenches(contact.geom, contact.efc_address, data.efc_force, contact.pos, contact.frame,
                               contact.dist, data.xpos, self._table, self._sole_bodies, self._floor, out)
        return _wrench_from_packed(out[0]), _wrench_from_packed(out[1]), other


def _wrench_from_packed(row: np.ndarray) -> ContactWrench:
    """One sole's :class:`ContactWrench` from its packed row [F (3), torque (3), CoP (3), Σ f_n]."""
    normal = float(row[9])
    if normal <= 0.0:
        return ContactWrench(row[0:3], row[3:6], row[6:9], False, 0.0)  # CoP NaN (kernel)
    return ContactWrench(row[0:3], row[3:6], row[6:9], True, normal)


@njit(cache=True)
def _sole_wrenches(geom: np.ndarray, efc_address: np.ndarray, efc_force: np.ndarray, pos: np.ndarray,
                   frame: np.ndarray, dist: np.ndarray, xpos: np.ndarray, table: np.ndarray,
                   sole_bodies: np.ndarray, floor: int, out: np.ndarray) -> int:
    """:class:`ContactReader`'s sums for condim-3 contacts, one pass over the contact list.

    Per active contact k with floor-on-robot sign s (``table``): ``f_w = C_kᵀ f_c`` (``C_k`` the
    contact frame, rows normal and tangents; ``f_c = efc_force[adr : adr + 3]``) and, per sole with
    signed membership w, ``F += w f_w``, ``Σ f_n += w s f_n``, ``Σ r f_wᵀ += w r f_wᵀ`` and ``Σ f_n r
    += w s f_n r`` with r the contact point minus the left sole origin. Writes per sole (rows of
    ``out`` (2, 10)) the force [N], the torque about the sole origin [N m] (``Σ r × f - (o - o_l) ×
    F``), the CoP [m] (NaN without normal force) and ``Σ f_n`` [N]; returns the number of distinct
    other robot geoms on the floor (active contact or dist <= 0).
    """
    ncon = geom.shape[0]
    sums = np.zeros((2, 4, 4))  # per sole: rows [1, r], columns [f_w, s f_n]
    ol = xpos[sole_bodies[0]]
    seen = np.empty(ncon, dtype=np.int64)
    n_other = 0
    g = np.empty(4)  # [f_w, s f_n] of one contact
    h = np.empty(4)  # [1, r] of one contact
    h[0] = 1.0
    for k in range(ncon):
        g1, g2 = geom[k, 0], geom[k, 1]
        adr = efc_address[k]
        if table[g1, g2, _OTHER] > 0.0 and (adr >= 0 or dist[k] <= 0.0):
            robot_geom = g2 if g1 == floor else g1
            new = True
            for j in range(n_other):
                if seen[j] == robot_geom:
                    new = False
            if new:
                seen[n_other] = robot_geom
                n_other += 1
        if adr < 0:
            continue
        fn, ft1, ft2 = efc_force[adr], efc_force[adr + 1], efc_force[adr + 2]
        for j in range(3):
            g[j] = frame[k, j] * fn + frame[k, 3 + j] * ft1 + frame[k, 6 + j] * ft2
        g[3] = fn * table[g1, g2, _SIGN]
        for i in range(3):
            h[i + 1] = pos[k, i] - ol[i]
        for side in range(2):
            w = table[g1, g2, _LEFT if side == 0 else _RIGHT]
            if w != 0.0:
                for i in range(4):
                    for j in range(4):
                        sums[side, i, j] += w * (h[i] * g[j])
    for side in range(2):
        s = sums[side]
        o = xpos[sole_bodies[side]]
        fx, fy, fz, normal = s[0, 0], s[0, 1], s[0, 2], s[0, 3]
        dx, dy, dz = o[0] - ol[0], o[1] - ol[1], o[2] - ol[2]
        row = out[side]
        row[0], row[1], row[2] = fx, fy, fz
        row[3] = s[2, 2] - s[3, 1] - (dy * fz - dz * fy)
        row[4] = s[3, 0] - s[1, 2] - (dz * fx - dx * fz)
        row[5] = s[1, 1] - s[2, 0] - (dx * fy - dy * fx)
        row[9] = normal
        if normal <= 0.0:
            row[6], row[7], row[8] = np.nan, np.nan, np.nan
        else:
            row[6] = ol[0] + s[1, 3] / normal
            row[7] = ol[1] + s[2, 3] / normal
            row[8] = ol[2] + s[3, 3] / normal
    return n_other
