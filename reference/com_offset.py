"""A horizontal CoM offset o(t) added to the eq. (5) reference after a re-plan (reference.replan).

When footsteps move, the CoM reference moves with them: o(t) passes through knots (t_i, o_i) with zero
velocity and acceleration at every knot but the first, one quintic per axis and piece, and holds its last
value after the last knot. The first piece starts from the state (value, velocity, acceleration) of the
offset it replaces, so a re-planned CoM reference is C2 at the re-plan time. Before the first knot o = 0
(the first re-plan of a walk starts from o = 0 at rest).

Times are relative to the plan's t0 [s]; offsets in TS [m].
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from reference import _kernels as K
from reference.errors import InvalidParameterError
from reference.polynomials import quintic_coefficients

__all__ = ["ComOffset", "warm_up"]


@dataclass(frozen=True, eq=False)
class ComOffset:
    """Piecewise-quintic horizontal CoM offset (see the module docstring).

    Attributes:
        knots_s: piece boundaries (M + 1,), increasing, relative to the plan's t0 [s].
        coeffs: (M, 2, 6) quintic coefficients of x and y per piece, in the time since its start [m].
    """

    knots_s: np.ndarray
    coeffs: np.ndarray

    def __post_init__(self) -> None:
        knots = np.array(self.knots_s, dtype=float).reshape(-1)
        coeffs = np.array(self.coeffs, dtype=float).reshape(-1, 2, 6)
        if knots.size != coeffs.shape[0] + 1 or knots.size < 2 or np.any(np.diff(knots) <= 0.0):
            raise InvalidParameterError("knots_s", self.knots_s, "M + 1 increasing times for M >= 1 pieces")
        knots.setflags(write=False)
        coeffs.setflags(write=False)
        object.__setattr__(self, "knots_s", knots)
        object.__setattr__(self, "coeffs", coeffs)

    @cached_property
    def _flat_coeffs(self) -> np.ndarray:
        """The (M, 2, 6) coefficients flat (C order), as :func:`reference._kernels.offset_jet` reads them."""
        return self.coeffs.reshape(-1)

    def state_at(self, t_rel_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Offset (2,) [m], its velocity [m/s] and acceleration [m/s^2] at one relative time [s]."""
        jet = self.jet(np.array([float(t_rel_s)]))
        return jet[0, :, 0], jet[1, :, 0], jet[2, :, 0]

    def jet(self, t_rel_s: np.ndarray) -> np.ndarray:
        """(3, 2, N) [offset, velocity, acceleration] x [x, y] x time at relative times (N,) [s], in the
        layout of :meth:`reference.com_trajectory.ComTrajectory.jet` (zero before the first knot, the end
        value at rest after the last), by the compiled kernel :func:`reference._kernels.offset_jet` (the
        numbers of :func:`reference.polynomials.quintic_eval` per piece, bit for bit)."""
        t = np.ascontiguousarray(t_rel_s, dtype=float)
        if t.ndim != 1:
            raise InvalidParameterError("t_rel_s", t_rel_s, "a 1-D array of times [s]")
        out = np.empty((3, 2, t.size))
        K.offset_jet(t, self.knots_s, self._flat_coeffs, out)
        return out

    @classmethod
    def through(cls, previous: ComOffset | None, t_start_s: float, knots_s: np.ndarray,
                values_w: np.ndarray) -> ComOffset:
        """``previous`` (None: zero) up to ``t_start_s`` [s], then quintics from its state there through
        ``values_w`` (K, 2) [m] at ``knots_s`` (K,) [s] (> t_start_s, increasing), at rest at each knot."""
        knots = np.asarray(knots_s, dtype=float).reshape(-1)
        values = np.asarray(values_w, dtype=float).reshape(-1, 2)
        if knots.size == 0 or knots.size != values.shape[0] or np.any(np.diff(np.r_[t_start_s, knots]) <= 0):
            raise InvalidParameterError("knots_s", knots_s, f"increasing times after {t_start_s} s, one per "
                                                            "value")
        if previous is None:
            start = (np.zeros(2), np.zeros(2), np.zeros(2))
            head_knots, head_coeffs = np.zeros(0), np.zeros((0, 2, 6))
        else:
            start = previous.state_at(t_start_s)
            keep = int(np.searchsorted(previous.knots_s, t_start_s, side="left"))
            # the pieces up to t_start_s (the one containing it cut there); none if it starts later
            n_head = min(keep, previous.coeffs.shape[0])
            head_knots = previous.knots_s[:n_head]
            head_coeffs = previous.coeffs[:n_head]
            if n_head and t_start_s > previous.knots_s[-1]:
                # previous ended before t_start_s: hold its end value over a zero-motion piece
                hold = np.zeros((1, 2, 6))
                hold[0, :, 0] = start[0]
                head_knots = previous.knots_s
                head_coeffs = np.concatenate([previous.coeffs, hold])
        pieces = []
        p0, v0, a0 = start
        t0 = float(t_start_s)
        for t1, p1 in zip(knots, values, strict=True):
            pieces.append([quintic_coefficients(p0[axis], v0[axis], a0[axis], p1[axis], 0.0, 0.0, t1 - t0)
                           for axis in (0, 1)])
            p0, v0, a0, t0 = p1, np.zeros(2), np.zeros(2), float(t1)
        return cls(knots_s=np.r_[head_knots, float(t_start_s), knots],
                   coeffs=np.concatenate([head_coeffs, np.array(pieces)]))


def warm_up() -> None:
    """Load :func:`reference._kernels.offset_jet` from numba's on-disk cache (or compile it) now: a walk's
    first re-plan makes the first offset, inside its timed loop (``controller.walk.adaptation.StepAdapter``
    calls this when it is built)."""
    ComOffset(knots_s=np.array([0.0, 1.0]), coeffs=np.zeros((1, 2, 6))).jet(np.zeros(1))
