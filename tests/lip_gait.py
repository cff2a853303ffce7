"""A planner-independent test/benchmark reference: a straight LIP walk with a fixed ZMP per step.

Footsteps p_0..p_N alternate left (+y) / right (-y); during step i (t in [iT, (i+1)T]) the ZMP is at
p_i, then at the midpoint of the last two feet for good. The CoM is the exact LIP solution for that ZMP,
with the DCM from the backward recursion xi(t) = p_i + (xi(t_{i+1}) - p_i) e^{omega (t - t_{i+1})},
xi(t_N) = final ZMP, and c_dot = omega (xi - c) integrated in closed form:

    c(tau) = p + (c_i - p) e^{-omega tau} + (xi(t_{i+1}) - p) e^{-omega T} sinh(omega tau).

The initial CoM is the periodic orbit's (between the feet, half a step behind p_0). Support polygons are
the stance sole (the hull of both soles at the end); the BoS is the eq. 9 reconstruction with p = 1 (a
diamond in saddle-space coordinates, ``shared/paper/NOTES.md``) for the pair (stance CoP, next CoP), with
equal legs so the saddle point is the midpoint: |x_S|/a + |y_S|/b <= 1, b = |l - r|/2 + e.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from scipy.spatial import ConvexHull

from controller.mpc.config import MpcProblemConfig
from controller.mpc.footsteps import FootstepReference
from controller.mpc.knots import knot_times
from controller.mpc.reference import MpcReference
from reference.bos import BosParams, bos_halfplanes_from_cops
from reference.constants import GRAVITY_MPS2
from reference.errors import InvalidParameterError
from reference.validation import check_positive

__all__ = ["LipGait", "diamond_bos_halfplanes", "polygon_halfplanes"]


def polygon_halfplanes(points_w: np.ndarray, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Convex hull of ``points_w`` (M, 2) as unit-normal half-planes A p <= b, padded to ``n_rows`` rows."""
    hull = ConvexHull(np.asarray(points_w, dtype=float))
    eq = hull.equations  # n.x + c <= 0 with unit n
    if eq.shape[0] > n_rows:
        raise InvalidParameterError("n_rows", n_rows, f">= {eq.shape[0]} (hull edges)")
    idx = np.arange(n_rows) % eq.shape[0]
    return eq[idx, :2].copy(), -eq[idx, 2].copy()


def diamond_bos_halfplanes(
    cop_right_w: np.ndarray, cop_left_w: np.ndarray, a_m: float, e_m: float, n_rows: int
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 9 BoS, reconstructed with p = 1 and equal legs, as 4 half-planes padded to ``n_rows``.

    SS axes: y_S from the right to the left CoP, x_S perpendicular (forward), origin at the midpoint.
    Diamond |x_S|/a + |y_S|/b <= 1, b = |l - r|/2 + e; a, e [m] (5 cm each from d_h = 10 cm).
    """
    r, l_ = np.asarray(cop_right_w, float), np.asarray(cop_left_w, float)
    d = l_ - r
    dist = float(np.hypot(*d))
    if dist <= 1e-9:
        raise InvalidParameterError("cop_left_w", cop_left_w, "a CoP distinct from cop_right_w")
    u_y = d / dist
    u_x = np.array([u_y[1], -u_y[0]])
    mid = 0.5 * (r + l_)
    b_half = 0.5 * dist + e_m
    rows = []
    for sx in (1.0, -1.0):
        for sy in (1.0, -1.0):
            rows.append(sx * u_x / a_m + sy * u_y / b_half)
    a = np.array(rows)
    b = a @ mid + 1.0
    norm = np.linalg.norm(a, axis=1)
    a, b = a / norm[:, None], b / norm
    if n_rows < 4:
        raise InvalidParameterError("n_rows", n_rows, ">= 4 (diamond)")
    idx = np.arange(n_rows) % 4
    return a[idx], b[idx]


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class LipGait:
    """Straight LIP walk (see module docstring). Lengths [m], durations [s].

    Attributes:
        n_steps: single-support steps N; step_length_m, step_width_m (CoP to CoP), step_duration_s;
        com_height_m: constant CoM height (omega = sqrt(g / z)); gravity_mps2;
        sole_length_m, sole_width_m: sole rectangle centred on the CoP;
        bos_a_m, bos_e_m: eq. 9 BoS half-width across and extension beyond the CoPs;
        bos_p: its exponent (1: the diamond, exact in 4 rows; > 1: the polygon of the reference's
            ``n_bos_rows`` edges that ``reference.bos.bos_halfplanes_from_cops`` inscribes);
        closing_step_m: length of the last step (p_N ahead of p_{N-1}; 0: the closing foot alongside, as a
            walk stops); None: ``step_length_m``.
        bos_sole_inset_m: where set, the BoS also holds the soles less this inset on every side (the hull
            of ``reference.bos``, 6 rows, as Talos'); None: eq. 9 alone.
    """

    n_steps: int = 10
    step_length_m: float = 0.2
    step_width_m: float = 0.2
    step_duration_s: float = 0.5
    com_height_m: float = 0.87
    gravity_mps2: float = GRAVITY_MPS2
    sole_length_m: float = 0.2
    sole_width_m: float = 0.1
    bos_a_m: float = 0.05
    bos_e_m: float = 0.05
    closing_step_m: float | None = None
    bos_p: float = 1.0
    bos_sole_inset_m: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.n_steps, bool) or not isinstance(self.n_steps, int) or self.n_steps < 1:
            raise InvalidParameterError("n_steps", self.n_steps, "an integer >= 1")
        if self.closing_step_m is not None:
            check_positive("closing_step_m", self.closing_step_m, allow_zero=True)
        for name in ("step_length_m", "bos_e_m"):
            check_positive(name, getattr(self, name), allow_zero=True)
        for name in ("step_width_m", "step_duration_s", "com_height_m", "gravity_mps2", "sole_length_m",
                     "sole_width_m", "bos_a_m"):
            check_positive(name, getattr(self, name))

    @property
    def omega_rps(self) -> float:
        """LIP natural frequency sqrt(g / z) [rad/s]."""
        return float(np.sqrt(self.gravity_mps2 / self.com_height_m))

    @property
    def duration_s(self) -> float:
        """Time of the last touchdown N T [s] (after it the walker stands on both feet)."""
        return self.n_steps * self.step_duration_s

    @cached_property
    def footsteps_w(self) -> np.ndarray:
        """CoPs p_0..p_N (N+1, 2) [m]; even indices are left feet (read-only: computed once)."""
        i = np.arange(self.n_steps + 1)
        y = np.where(i % 2 == 0, 0.5, -0.5) * self.step_width_m
        x = i * self.step_length_m
        if self.closing_step_m is not None:
            x[-1] = x[-2] + self.closing_step_m
        return _read_only(np.stack([x, y], axis=1))

    @property
    def contact_times_s(self) -> np.ndarray:
        """The contact switches iT, i = 1..N [s] (each a lift-off and a touchdown at once)."""
        return self.step_duration_s * np.arange(1, self.n_steps + 1)

    def _zmp_segments(self) -> tuple[np.ndarray, np.ndarray]:
        feet = self.footsteps_w
        final = 0.5 * (feet[-1] + feet[-2])
        return np.vstack([feet[:-1], final]), final

    @cached_property
    def _segment_states(self) -> tuple[np.ndarray, np.ndarray]:
        """DCM at each step boundary (N+1, 2) and CoM at each step start (N+1, 2) (computed once)."""
        w, t_step = self.omega_rps, self.step_duration_s
        zmp, final = self._zmp_segments()
        n = self.n_steps
        xi = np.zeros((n + 1, 2))
        xi[n] = final
        decay = np.exp(-w * t_step)
        for i in range(n - 1, -1, -1):
            xi[i] = zmp[i] + (xi[i + 1] - zmp[i]) * decay
        c = np.zeros((n + 1, 2))
        p0 = self.footsteps_w[0]
        c[0] = (p0[0] - 0.5 * self.step_length_m, 0.0)
        for i in range(n):
            c[i + 1] = zmp[i] + (c[i] - zmp[i]) * decay + (xi[i + 1] - zmp[i]) * decay * np.sinh(w * t_step)
        return _read_only(xi), _read_only(c)

    def sample(self, t_s: np.ndarray) -> dict[str, np.ndarray]:
        """CoM pos/vel (N, 2), ZMP (N, 2), stance index (N,) at times ``t_s`` (t < 0 clamps to 0)."""
        t = np.clip(np.atleast_1d(np.asarray(t_s, dtype=float)), 0.0, None)
        w, t_step, n = self.omega_rps, self.step_duration_s, self.n_steps
        zmp_seg, _ = self._zmp_segments()
        xi_b, c_b = self._segment_states
        seg = np.minimum(np.floor(t / t_step + 1e-9).astype(int), n)  # a knot on a switch: the new step
        tau = np.maximum(t - seg * t_step, 0.0)
        p = zmp_seg[seg]
        c_i = c_b[seg]
        # after the last step: xi = final ZMP, so the "next boundary" term uses xi itself with T -> tau
        xi_next = np.where((seg < n)[:, None], xi_b[np.minimum(seg + 1, n)], p)
        decay_t = np.where(seg < n, np.exp(-w * t_step), 0.0)[:, None]
        e_m = np.exp(-w * tau)[:, None]
        sh, ch = np.sinh(w * tau)[:, None], np.cosh(w * tau)[:, None]
        pos = p + (c_i - p) * e_m + (xi_next - p) * decay_t * sh
        vel = -w * (c_i - p) * e_m + w * (xi_next - p) * decay_t * ch
        return {"com_pos_w": pos, "com_vel_w": vel, "zmp_w": p, "segment": seg}

    @lru_cache(maxsize=4096)  # noqa: B019 (the gaits are few, hashable module constants)
    def _step_rows(self, stance: tuple[float, float], nxt: tuple[float, float], single: bool, ns: int,
                   nb: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Support (the ``stance`` sole, or in the final double support the hull of both soles) and BoS
        (the pair) half-planes of one step: read-only, computed once per step and footstep positions."""
        feet = np.array([stance, nxt])
        corners = self._sole_corners(feet[0]) if single else np.vstack([self._sole_corners(f) for f in feet])
        right, left = sorted(feet, key=lambda f: f[1])
        if self.bos_p == 1.0 and self.bos_sole_inset_m is None:
            bos = diamond_bos_halfplanes(right, left, self.bos_a_m, self.bos_e_m, nb)
        else:
            a, b = bos_halfplanes_from_cops(left, right, self.bos_params, nb, 0.0, 0.0)
            bos = (a[0], b[0])
        rows = (*polygon_halfplanes(corners, ns), *bos)
        return tuple(_read_only(r) for r in rows)

    @property
    def bos_params(self) -> BosParams:
        """The gait's BoS (``bos_p``, ``bos_a_m``, ``bos_e_m``, the soles less ``bos_sole_inset_m``)."""
        inset = self.bos_sole_inset_m
        soles = ((0.0, 0.0) if inset is None
                 else (self.sole_length_m - 2.0 * inset, self.sole_width_m - 2.0 * inset))
        return BosParams(p=self.bos_p, a_m=self.bos_a_m, e_m=self.bos_e_m, sole_length_m=soles[0],
                         sole_width_m=soles[1])

    def _sole_corners(self, cop: np.ndarray) -> np.ndarray:
        hl, hw = 0.5 * self.sole_length_m, 0.5 * self.sole_width_m
        return cop + np.array([[hl, hw], [hl, -hw], [-hl, -hw], [-hl, hw]])

    def _feet(self, moved: dict[int, np.ndarray] | None) -> np.ndarray:
        """p_0..p_N (N+1, 2) with the footsteps in ``moved`` (index -> (x, y)) where a walker put them."""
        feet = self.footsteps_w.copy()
        for i, xy in (moved or {}).items():
            feet[i] = xy
        return feet

    def mpc_reference(self, t0_s: float, config: MpcProblemConfig,
                      moved: dict[int, np.ndarray] | None = None) -> MpcReference:
        """The MPC horizon reference starting at ``t0_s`` with ``config``'s knots and row counts; the
        footsteps in ``moved`` (index -> (x, y) [m]) are where an adapting walker put them (polygons, ZMP
        reference and footstep reference follow; the CoM reference stays the nominal one)."""
        t = knot_times(t0_s, config, self.contact_times_s)
        s = self.sample(t)
        feet = self._feet(moved)
        n = self.n_steps
        seg = s["segment"]
        s["zmp_w"] = np.where((seg < n)[:, None], feet[np.minimum(seg, n)], 0.5 * (feet[n - 1] + feet[n]))
        ns, nb = config.n_support_rows, config.n_bos_rows
        sup_a, sup_b = np.zeros((t.size, ns, 2)), np.zeros((t.size, ns))
        bos_a, bos_b = np.zeros((t.size, nb, 2)), np.zeros((t.size, nb))
        for seg in np.unique(s["segment"]):  # the knots of one step share its polygons: built once
            pair = (feet[seg], feet[seg + 1]) if seg < n else (feet[n - 1], feet[n])
            knots = s["segment"] == seg
            sup_a[knots], sup_b[knots], bos_a[knots], bos_b[knots] = self._step_rows(
                tuple(map(float, pair[0])), tuple(map(float, pair[1])), bool(seg < n), ns, nb)
        return MpcReference(
            t_s=t, com_pos_w=s["com_pos_w"], com_vel_w=s["com_vel_w"], zmp_w=s["zmp_w"],
            com_z_m=np.full(t.size, self.com_height_m), com_z_ddot_mps2=np.zeros(t.size),
            support_a=sup_a, support_b=sup_b, bos_a=bos_a, bos_b=bos_b,
            footsteps=self.footstep_reference(t0_s, moved) if config.step_adaptation is not None else None,
        )

    def footstep_reference(self, t0_s: float,
                           moved: dict[int, np.ndarray] | None = None) -> FootstepReference:
        """The footsteps after the stance at ``t0_s`` [s]: footstep i (1..N) swings from p_{i-2} (p_{-1} =
        (-L, -w/2)) on [(i-1)T, iT) and lands at p_i (no double support)."""
        t_step, n = self.step_duration_s, self.n_steps
        feet = np.vstack([[-self.step_length_m, -0.5 * self.step_width_m], self._feet(moved)])  # p_{-1}..p_N
        m = min(int(np.floor(max(t0_s, 0.0) / t_step + 1e-12)), n)  # footsteps 0..m have landed
        placed = np.zeros((2, 2))
        for i in (m - 1, m):  # the latest left (even index) and right (odd) placements
            placed[0 if i % 2 == 0 else 1] = feet[i + 1]
        nxt = np.arange(m + 1, n + 1)
        bos = self.bos_params
        return FootstepReference(
            feet_xy_w=placed, feet_yaw_rad=np.zeros(2), xy_w=feet[nxt + 1], yaw_rad=np.zeros(nxt.size),
            sides=tuple("left" if i % 2 == 0 else "right" for i in nxt), t_liftoff_s=(nxt - 1) * t_step,
            t_touchdown_s=nxt * t_step, indices=tuple(int(i) for i in nxt), sole_length_m=self.sole_length_m,
            sole_width_m=self.sole_width_m, bos_a_m=self.bos_a_m, bos_e_m=self.bos_e_m, bos_p=self.bos_p,
            bos_sole_length_m=bos.sole_length_m, bos_sole_width_m=bos.sole_width_m,
        )
