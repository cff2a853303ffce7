"""The one place where Pinocchio and MuJoCo states are converted.

Pinocchio (free flyer): ``q = [p_w, quat_xyzw, joints]``, ``v = [v_b, ω_b, joint rates]`` with the
base linear and angular velocity both in the base (local) frame.
MuJoCo (free joint): ``qpos = [p_w, quat_wxyz, ...]``, ``qvel = [v_w, ω_b, ...]`` with the linear
velocity in the world frame and the angular velocity in the base frame; joints are matched by name
(``qpos_adr`` / ``dof_adr`` give each Pinocchio actuated joint's MuJoCo address).

So ``qvel[:3] = R_wb v_b``, ``qvel[3:6] = ω_b``: ``qvel = T(q) v`` with ``T = blkdiag(R_wb, I, P)``,
and the mass matrices are related by ``M_pin = Tᵀ M_mj T``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reference.errors import InvalidParameterError

__all__ = ["StateMapping", "quat_wxyz_to_xyzw", "quat_xyzw_to_wxyz", "rotation_from_quat_xyzw"]


def quat_xyzw_to_wxyz(quat_xyzw: np.ndarray) -> np.ndarray:
    """Reorder a quaternion from x-first (Pinocchio) to w-first (MuJoCo)."""
    q = np.asarray(quat_xyzw, dtype=float)
    return np.array([q[3], q[0], q[1], q[2]])


def quat_wxyz_to_xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    """Reorder a quaternion from w-first (MuJoCo) to x-first (Pinocchio)."""
    q = np.asarray(quat_wxyz, dtype=float)
    return np.array([q[1], q[2], q[3], q[0]])


def rotation_from_quat_xyzw(quat_xyzw: np.ndarray) -> np.ndarray:
    """Rotation matrix R_wb (3, 3) of a unit quaternion (x, y, z, w); normalises its input."""
    x, y, z, w = np.asarray(quat_xyzw, dtype=float) / np.linalg.norm(quat_xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@dataclass(frozen=True, eq=False)
class StateMapping:
    """Pinocchio <-> MuJoCo state conversion for a free-floating robot with 1-dof joints.

    Attributes:
        qpos_adr: (nu,) MuJoCo qpos address of each Pinocchio actuated joint (Pinocchio order).
        dof_adr: (nu,) MuJoCo dof address of each Pinocchio actuated joint.
        nq: configuration size (same in both).
        nv: velocity size (same in both).
    """

    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    nq: int
    nv: int

    def __post_init__(self) -> None:
        # gather indices: q = qpos[_q_from_qpos], v = qvel[_v_from_qvel] (base linear part rotated after)
        q_index = np.r_[0, 1, 2, 4, 5, 6, 3, np.asarray(self.qpos_adr, dtype=np.intp)]
        v_index = np.r_[0:6, np.asarray(self.dof_adr, dtype=np.intp)]
        object.__setattr__(self, "_q_from_qpos", q_index)
        object.__setattr__(self, "_v_from_qvel", v_index)

    def _check(self, name: str, x: np.ndarray, n: int) -> np.ndarray:
        arr = np.asarray(x, dtype=float)
        if arr.shape != (n,):
            raise InvalidParameterError(name, arr.shape, f"shape ({n},)")
        if not np.all(np.isfinite(arr)):
            raise InvalidParameterError(name, x, "finite values (no NaN or inf)")
        return arr

    def qpos_from_q(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo qpos (base quaternion w-first) from Pinocchio q (x-first)."""
        q = self._check("q", q, self.nq)
        norm = np.linalg.norm(q[3:7])
        if norm < 1e-9:
            raise InvalidParameterError("q[3:7]", q[3:7], "a non-zero quaternion (x, y, z, w)")
        qpos = np.zeros(self.nq)
        qpos[:3] = q[:3]
        qpos[3:7] = quat_xyzw_to_wxyz(q[3:7] / norm)
        qpos[self.qpos_adr] = q[7:]
        return qpos

    def q_from_qpos(self, qpos: np.ndarray) -> np.ndarray:
        """Pinocchio q (quaternion x-first) from MuJoCo qpos (w-first)."""
        return np.asarray(qpos, dtype=float)[self._q_from_qpos]

    def velocity_map(self, q: np.ndarray) -> np.ndarray:
        """T (nv, nv) with ``qvel = T v``: base linear velocity rotated to world, joints permuted."""
        q = np.asarray(q, dtype=float)
        t = np.zeros((self.nv, self.nv))
        t[:3, :3] = rotation_from_quat_xyzw(q[3:7])
        t[3:6, 3:6] = np.eye(3)
        t[self.dof_adr, np.arange(6, self.nv)] = 1.0
        return t

    def qvel_from_v(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """MuJoCo qvel (base linear velocity in world) from Pinocchio v (base twist in base frame)."""
        v = self._check("v", v, self.nv)
        qvel = np.zeros(self.nv)
        qvel[:3] = rotation_from_quat_xyzw(np.asarray(q, dtype=float)[3:7]) @ v[:3]
        qvel[3:6] = v[3:6]
        qvel[self.dof_adr] = v[6:]
        return qvel

    def v_from_qvel(self, q: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Pinocchio v (base twist in base frame) from MuJoCo qvel; ``q`` is the Pinocchio q."""
        v = np.asarray(qvel, dtype=float)[self._v_from_qvel]
        x, y, z, w = np.asarray(q, dtype=float)[3:7].tolist()
        n2 = x * x + y * y + z * z + w * w
        if n2 != 1.0:  # normalise, as rotation_from_quat_xyzw does
            n = math.sqrt(n2) or math.nan  # a zero quaternion gives NaN, as before
            x, y, z, w = x / n, y / n, z / n, w / n
        a, b, c = v[0:3].tolist()
        v[0:3] = (  # R_wbᵀ qvel[:3], R_wb of rotation_from_quat_xyzw
            (1 - 2 * (y * y + z * z)) * a + 2 * (x * y + z * w) * b + 2 * (x * z - y * w) * c,
            2 * (x * y - z * w) * a + (1 - 2 * (x * x + z * z)) * b + 2 * (y * z + x * w) * c,
            2 * (x * z + y * w) * a + 2 * (y * z - x * w) * b + (1 - 2 * (x * x + y * y)) * c,
        )
        return v
