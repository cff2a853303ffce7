"""The MPC's input: per-knot references and constraint polygons, independent of any planner."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from controller.mpc.footsteps import FootstepReference
from reference.constants import GRAVITY_MPS2
from reference.errors import InvalidParameterError
from reference.validation import check_finite

__all__ = ["MpcReference"]


def _as_array(name: str, value: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.shape != shape:
        raise InvalidParameterError(name, f"array of shape {arr.shape}", f"shape {shape}")
    check_finite(name, arr)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class MpcReference:
    """References at the K+1 knots of one MPC horizon, all in the world frame ``_w``.

    The ZMP reference, the support polygon and the BoS of knot k apply to the interval
    [t_k, t_{k+1}] (the ZMP is piecewise constant); the row k = K of the per-interval arrays is used only
    by the terminal constraint. Half-planes are ``A @ p <= b`` with rows normalised here to unit normals,
    so ``b - A @ p`` is a signed distance [m].

    Attributes:
        t_s: knot times (K+1,) [s], strictly increasing; t_s[0] is the time of the measured state.
        com_pos_w, com_vel_w: CoM position (K+1, 2) [m] and velocity (K+1, 2) [m/s] references (x, y).
        zmp_w: ZMP reference (K+1, 2) [m].
        com_z_m: CoM height above the ground (K+1,) [m]; com_z_ddot_mps2 its acceleration [m/s^2]; the LIP
            frequency is omega_k^2 = (g + z_ddot_k) / z_k.
        support_a, support_b: ZMP support polygon of each knot's contact phase, (K+1, n_s, 2), (K+1, n_s).
        bos_a, bos_b: eq. 9 BoS (reconstructed, see ``shared/paper/NOTES.md``) of each knot's CoP pair,
            unshrunk, (K+1, n_b, 2), (K+1, n_b).
        footsteps: the plan's next footsteps (:class:`FootstepReference`); needed when the MPC adapts
            them (``MpcProblemConfig.step_adaptation``), ignored otherwise; None: not given.
        build_time_us: wall time spent building this reference [us] (set by
            ``mpc_reference_from_plan``; 0 otherwise); reported in ``MpcSolution.reference_time_us``.
    """

    t_s: np.ndarray
    com_pos_w: np.ndarray
    com_vel_w: np.ndarray
    zmp_w: np.ndarray
    com_z_m: np.ndarray
    com_z_ddot_mps2: np.ndarray
    support_a: np.ndarray
    support_b: np.ndarray
    bos_a: np.ndarray
    bos_b: np.ndarray
    footsteps: FootstepReference | None = None
    build_time_us: float = field(default=0.0, compare=False)

    def __post_init__(self) -> None:
        if self.footsteps is not None and not isinstance(self.footsteps, FootstepReference):
            raise InvalidParameterError("footsteps", type(self.footsteps).__name__, "a FootstepReference")
        t = np.atleast_1d(np.array(self.t_s, dtype=float))
        if t.ndim != 1 or t.size < 2:
            raise InvalidParameterError("t_s", self.t_s, "a 1-D array of at least 2 knot times [s]")
        n = t.size
        _set = object.__setattr__
        _set(self, "t_s", _as_array("t_s", t, (n,)))
        if not np.all(np.diff(t) > 0.0):
            raise InvalidParameterError("t_s", t, "strictly increasing knot times")
        for name in ("com_pos_w", "com_vel_w", "zmp_w"):
            _set(self, name, _as_array(name, getattr(self, name), (n, 2)))
        _set(self, "com_z_m", _as_array("com_z_m", self.com_z_m, (n,)))
        if np.any(self.com_z_m <= 0.0):
            raise InvalidParameterError("com_z_m", self.com_z_m, "CoM heights > 0 m")
        _set(self, "com_z_ddot_mps2", _as_array("com_z_ddot_mps2", self.com_z_ddot_mps2, (n,)))
        for a_name, b_name in (("support_a", "support_b"), ("bos_a", "bos_b")):
            a = np.array(getattr(self, a_name), dtype=float)
            if a.ndim != 3 or a.shape[0] != n or a.shape[2] != 2:
                raise InvalidParameterError(a_name, f"array of shape {a.shape}", f"shape ({n}, rows, 2)")
            b = _as_array(b_name, getattr(self, b_name), a.shape[:2])
            check_finite(a_name, a)
            norm = np.linalg.norm(a, axis=2)
            if np.any(norm <= 1e-12):
                raise InvalidParameterError(a_name, a, "half-plane normals of non-zero length")
            _set(self, a_name, _as_array(a_name, a / norm[..., None], a.shape))
            _set(self, b_name, _as_array(b_name, b / norm, b.shape))

    @classmethod
    def _trusted(cls, **fields: np.ndarray | float) -> MpcReference:
        """An instance from fields that are already what ``__post_init__`` makes of them (float arrays of
        the right shapes, finite, read-only, unit half-plane normals, positive heights, increasing
        times), without checking again: for builders that validated their inputs
        (``controller.mpc.from_plan``)."""
        if fields.keys() != _FIELD_NAMES:
            raise InvalidParameterError("fields", sorted(fields), f"exactly {sorted(_FIELD_NAMES)}")
        obj = object.__new__(cls)
        for name, value in fields.items():
            object.__setattr__(obj, name, value)
        return obj

    def with_footsteps(self, footsteps: FootstepReference | None) -> MpcReference:
        """This reference with ``footsteps`` in place of its own (``dataclasses.replace`` without checking
        and normalising the other fields again: they are this instance's, already checked)."""
        if footsteps is not None and not isinstance(footsteps, FootstepReference):
            raise InvalidParameterError("footsteps", type(footsteps).__name__, "a FootstepReference")
        obj = object.__new__(type(self))
        obj.__dict__.update(self.__dict__)
        object.__setattr__(obj, "footsteps", footsteps)
        return obj

    def with_zmp_shift(self, shift_w: np.ndarray) -> MpcReference:
        """This reference with its ZMP reference and support polygons moved by ``shift_w`` (K+1, 2) [m] per
        knot (``zmp_w + d``, ``support_b + A d``: the unit normals stay), the other fields this instance's,
        not checked and normalised again (``controller.walk.swing_zmp``, every MPC period)."""
        shift = _as_array("shift_w", shift_w, self.zmp_w.shape)
        obj = object.__new__(type(self))
        obj.__dict__.update(self.__dict__)
        zmp = self.zmp_w + shift
        support_b = self.support_b + np.einsum("kij,kj->ki", self.support_a, shift)
        for name, value in (("zmp_w", zmp), ("support_b", support_b)):
            value.setflags(write=False)
            object.__setattr__(obj, name, value)
        return obj

    @property
    def n_knots(self) -> int:
        """Number K of intervals (K+1 knots)."""
        return self.t_s.size - 1

    def omega_rps(self, gravity_mps2: float = GRAVITY_MPS2) -> np.ndarray:
        """LIP natural frequency at each knot, omega = sqrt((g + z_ddot) / z) (K+1,) [rad/s].

        Raises :class:`InvalidParameterError` if g + z_ddot <= 0 (the pendulum would be in free fall).
        """
        num = gravity_mps2 + self.com_z_ddot_mps2
        if np.any(num <= 0.0):
            raise InvalidParameterError("com_z_ddot_mps2", self.com_z_ddot_mps2,
                                        f"values > -g = {-gravity_mps2} m/s^2")
        return np.sqrt(num / self.com_z_m)


_FIELD_NAMES = frozenset(f.name for f in fields(MpcReference))
