"""Bridge from the saddle-space planner (``reference.Plan``) to the MPC's own :class:`MpcReference`.

The knots after t_0 lie on a global grid (``knot_times``; by default with the plan's contact events as
knots), so consecutive solves share all of them (9 solves in 10 at dt = 0.1 s, replanned every 10 ms) or
all but one. Their rows (CoM, ZMP reference,
height, polygons) are sampled, validated and normalised once per plan and sampling setup and kept
(``_KnotRows``); each call samples only knot 0 and the knots it has not seen, in one lean
``Plan.sample_com_zmp`` call; the polygons are
normalised once per contact phase, when a horizon first reaches it (``Plan.phase_halfplanes_of``: a
re-plan's first reference builds the phases of one horizon, not the whole walk's).
"""

from __future__ import annotations

import bisect
import time
import weakref
from typing import Any

import numpy as np

from controller.mpc.config import MpcProblemConfig, check_problem_config
from controller.mpc.footsteps import FootstepReference
from controller.mpc.knots import knot_times
from controller.mpc.reference import MpcReference

__all__ = ["mpc_reference_from_plan"]

#: per plan (weakly held): sampling setup -> the rows of its last grid knots
_CACHES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


#: The least share of its weight the feet are taken to carry in the MPC's LIP [-]: a plan's CoM height that
#: asks to fall faster than (1 - this) g (a re-plan's eq. 3 heights at a wide recovery step, which the walk
#: applies rather than keep a plan the push made impossible) is clipped there. The LIP's horizontal
#: acceleration omega^2 (c - p) = (g + z_ddot) / z (c - p) is the feet's horizontal force over the mass,
#: which falls with their normal force (friction and the ZMP both scale with it): a CoM carried by 10 % of
#: its weight is nearly ballistic, as the LIP then says, instead of an error (omega^2 <= 0).
MIN_SUPPORTED_WEIGHT_SHARE = 0.1


def supported_z_ddot_floor(gravity_mps2: float) -> float:
    """The least CoM z acceleration the MPC's LIP is given [m/s^2]: -(1 - MIN_SUPPORTED_WEIGHT_SHARE) g."""
    return -(1.0 - MIN_SUPPORTED_WEIGHT_SHARE) * float(gravity_mps2)


class _KnotRows:
    """Validated per-knot rows of one plan and sampling setup, packed one row per knot (W,): CoM (x, y)
    [m], velocity [m/s], ZMP reference [m], height above the ground [m], its acceleration [m/s^2], then
    the knot phase's support polygon, unit normals (n_s, 2) and offsets (n_s,) [m], and BoS, (n_b, 2),
    (n_b,), normalised as :class:`MpcReference` does, once per phase."""

    _STATE = 8  # columns before the polygons

    def __init__(self, plan: Any, config: MpcProblemConfig, bos_params: Any, ground_z_m: float) -> None:
        self.plan, self.ground_z_m = plan, float(ground_z_m)
        self.min_z_ddot = supported_z_ddot_floor(config.gravity_mps2)
        self.n_s, self.n_b = n_s, n_b = config.n_support_rows, config.n_bos_rows
        o = self._STATE
        self.cols = {"support_a": slice(o, o + 2 * n_s), "support_b": slice(o + 2 * n_s, o + 3 * n_s),
                     "bos_a": slice(o + 3 * n_s, o + 3 * n_s + 2 * n_b),
                     "bos_b": slice(o + 3 * n_s + 2 * n_b, o + 3 * (n_s + n_b))}
        self.width = o + 3 * (n_s + n_b)
        self.bos_params = bos_params
        n_phases = len(plan.phases)
        self.poly = np.empty((n_phases, self.width - o))  # rows of the phases in self.built
        self.poly_valid = np.ones(n_phases, dtype=bool)
        self.built = np.zeros(n_phases, dtype=bool)
        self.t = np.zeros(0)  # the grid knots of the last call (knots 1..K)
        self.rows = np.zeros((0, self.width))

    def _build(self, phases: np.ndarray) -> None:
        """Normalise the polygons of the ``phases`` not built yet (``Plan.phase_halfplanes_of``): only the
        phases the horizons reach are built, not a whole re-plan's."""
        built = self.built[phases]
        if built.all():  # the usual case: every phase of the horizon seen before
            return
        new = np.unique(phases[~built])
        o, n_s, n_b = self._STATE, self.n_s, self.n_b
        tables = self.plan.phase_halfplanes_of(new, n_support_rows=n_s, bos_params=self.bos_params,
                                               n_bos_rows=n_b)
        poly = np.empty((new.size, self.width - o))
        valid = np.ones(new.size, dtype=bool)
        for a, b, a_name, b_name in ((*tables[:2], "support_a", "support_b"),
                                     (*tables[2:], "bos_a", "bos_b")):
            norm = np.linalg.norm(a, axis=2)
            valid &= np.all(norm > 1e-12, axis=1) & np.isfinite(a).all(axis=(1, 2)) & np.isfinite(b).all(1)
            with np.errstate(divide="ignore", invalid="ignore"):  # invalid phases are never used
                poly[:, self.cols[a_name].start - o:self.cols[a_name].stop - o] = (
                    a / norm[..., None]).reshape(new.size, -1)
                poly[:, self.cols[b_name].start - o:self.cols[b_name].stop - o] = b / norm
        self.poly[new], self.poly_valid[new], self.built[new] = poly, valid, True

    def sample(self, t: np.ndarray | float) -> np.ndarray | None:
        """Rows (N, W) at the times t [s] in one plan call; None if they would not make a valid
        :class:`MpcReference` (non-finite values, heights <= 0, zero normals)."""
        s = self.plan.sample_com_zmp(t)
        p = s.phase_index
        self._build(p)
        out = np.empty((p.size, self.width))
        out[:, 0:2] = s.com_w[:, :2]
        out[:, 2:4] = s.com_vel_w[:, :2]
        out[:, 4:6] = s.zmp_ref_w
        out[:, 6] = s.com_w[:, 2] - self.ground_z_m
        np.maximum(s.com_acc_w[:, 2], self.min_z_ddot, out=out[:, 7])
        out[:, self._STATE:] = self.poly[p]
        state = out[:, :self._STATE]
        if not (np.isfinite(state).all() and (state[:, 6] > 0.0).all() and self.poly_valid[p].all()):
            return None
        return out

    def rows_at(self, t: np.ndarray) -> np.ndarray | None:
        """Rows (K+1, W) at the knots t [s]: knot 0 and the grid knots not seen in the last call sampled
        (in one call), the others reused; None as :meth:`sample`."""
        grid, old = t[1:], self.t
        i = int(np.searchsorted(old, grid[0])) if old.size else 0
        shared = old.size - i if i < old.size else 0
        if shared and not (old.size - i == shared and (old[i:] == grid[:shared]).all()):
            shared = 0
        if shared == 0:  # nothing to reuse: everything in one call
            rows = self.sample(t)
        else:
            new = self.sample(float(t[0]) if shared == grid.size else np.concatenate((t[:1], grid[shared:])))
            if new is None:
                return None
            rows = np.empty((t.size, self.width))
            rows[0] = new[0]
            rows[1:1 + shared] = self.rows[i:]
            rows[1 + shared:] = new[1:]
        if rows is not None:
            self.t, self.rows = grid, rows[1:]
        return rows

    def reference(self, t: np.ndarray, rows: np.ndarray, build_time_us: float,
                  footsteps: FootstepReference | None = None) -> MpcReference:
        """The :class:`MpcReference` of validated rows (read-only views of them and of t)."""
        rows.setflags(write=False)  # the cache keeps rows[1:] and never writes into it
        t.setflags(write=False)
        n, c = t.size, self.cols
        return MpcReference._trusted(
            t_s=t, com_pos_w=rows[:, 0:2], com_vel_w=rows[:, 2:4], zmp_w=rows[:, 4:6], com_z_m=rows[:, 6],
            com_z_ddot_mps2=rows[:, 7], support_a=rows[:, c["support_a"]].reshape(n, self.n_s, 2),
            support_b=rows[:, c["support_b"]], bos_a=rows[:, c["bos_a"]].reshape(n, self.n_b, 2),
            bos_b=rows[:, c["bos_b"]], footsteps=footsteps, build_time_us=build_time_us,
        )


class _PlanFootsteps:
    """The plan's footsteps as arrays (built once per plan and BoS), cut per call into a
    :class:`FootstepReference`."""

    def __init__(self, plan: Any, bos_params: Any) -> None:
        bos = bos_params if bos_params is not None else plan.bos_params
        steps = plan.footsteps
        self.xy = np.array([f.position_w[:2] for f in steps], dtype=float).reshape(-1, 2)
        self.yaw = np.array([f.yaw_rad for f in steps], dtype=float)
        self.sides = tuple(f.side for f in steps)
        self.t_lo = np.array([f.t_liftoff_s for f in steps], dtype=float)
        self.t_td = np.array([f.t_touchdown_s for f in steps], dtype=float)
        self._lo_list, self._td_list = self.t_lo.tolist(), self.t_td.tolist()  # for bisect: no numpy call
        self.initial = {f.side: f for f in plan.initial_stance}
        geo = plan.geometry
        self.fixed = {"sole_length_m": geo.sole_length_m, "sole_width_m": geo.sole_width_m,
                      "bos_a_m": bos.a_m, "bos_e_m": bos.e_m, "bos_p": bos.p,
                      "bos_sole_length_m": bos.sole_length_m, "bos_sole_width_m": bos.sole_width_m}
        self._cut: dict[tuple[int, int], FootstepReference] = {}  # (landed, last) -> its reference

    def at(self, t: np.ndarray) -> FootstepReference:
        """The feet at t[0] and the footsteps that land after it and lift off before t[-1] [s]: a function
        of the two footstep counts only, so built (and checked) once per pair and shared (it is immutable)."""
        landed = bisect.bisect_right(self._td_list, t[0])  # np.searchsorted(side="right") on the sorted times
        last = max(bisect.bisect_right(self._lo_list, t[-1]), landed)
        cut = self._cut.get((landed, last))
        if cut is None:
            cut = self._cut[landed, last] = self._reference(landed, last)
        return cut

    def _reference(self, landed: int, last: int) -> FootstepReference:
        """The :class:`FootstepReference` of the feet placed by the first ``landed`` footsteps and the
        footsteps ``landed .. last - 1``."""
        feet, yaw = np.empty((2, 2)), np.empty(2)
        for i, side in enumerate(("left", "right")):
            mine = [j for j in range(landed) if self.sides[j] == side]
            if mine:
                feet[i], yaw[i] = self.xy[mine[-1]], self.yaw[mine[-1]]
            else:
                feet[i], yaw[i] = self.initial[side].position_w[:2], self.initial[side].yaw_rad
        sel = slice(landed, last)
        return FootstepReference(
            feet_xy_w=feet, feet_yaw_rad=yaw, xy_w=self.xy[sel], yaw_rad=self.yaw[sel], sides=self.sides[sel],
            t_liftoff_s=self.t_lo[sel], t_touchdown_s=self.t_td[sel], indices=tuple(range(landed, last)),
            n_plan_footsteps=len(self.sides), **self.fixed,
        )


def _plan_footsteps(plan: Any, bos_params: Any) -> _PlanFootsteps:
    try:
        per_plan = _CACHES.get(plan)
        if per_plan is None:
            per_plan = _CACHES[plan] = {}
    except TypeError:
        return _PlanFootsteps(plan, bos_params)
    key = ("footsteps", bos_params)
    if key not in per_plan:
        per_plan[key] = _PlanFootsteps(plan, bos_params)
    return per_plan[key]


def _contact_times(plan: Any) -> np.ndarray:
    """The plan's contact events (every phase start after the first) [s], sorted; each nudged up to the
    first time the plan reports the new phase at (a phase is [start, end)), so that a knot put on it
    (``knot_times``, ``"contacts"``) takes the phase that follows the event."""
    try:
        per_plan = _CACHES.get(plan)
        if per_plan is None:
            per_plan = _CACHES[plan] = {}
    except TypeError:
        per_plan = {}
    if "contacts" not in per_plan:
        starts = np.array([ph.t_start_s for ph in plan.phases[1:]], dtype=float)
        if starts.size:
            want = np.arange(1, starts.size + 1)
            for _ in range(4):  # rounding of t - t0 in the plan's lookup: at most a few ulps
                late = plan.sample_com_zmp(starts).phase_index < want
                if not late.any():
                    break
                starts[late] = np.nextafter(starts[late], np.inf)
        per_plan["contacts"] = np.maximum.accumulate(starts)
    return per_plan["contacts"]


def _knot_rows(plan: Any, config: MpcProblemConfig, bos_params: Any, ground_z_m: float) -> _KnotRows:
    key = (config.n_support_rows, config.n_bos_rows, bos_params, float(ground_z_m))
    try:
        per_plan = _CACHES.get(plan)
        if per_plan is None:
            per_plan = _CACHES[plan] = {}
    except TypeError:  # a plan that cannot be weakly referenced: no reuse
        return _KnotRows(plan, config, bos_params, ground_z_m)
    rows = per_plan.get(key)
    if rows is None:
        rows = per_plan[key] = _KnotRows(plan, config, bos_params, ground_z_m)
    return rows


def _reference_from_sample(plan: Any, t: np.ndarray, config: MpcProblemConfig, bos_params: Any,
                           ground_z_m: float, footsteps: FootstepReference | None = None) -> MpcReference:
    """The checked construction (raises the :class:`MpcReference` error naming a bad value)."""
    s, sup_a, sup_b, bos_a, bos_b = plan.sample_with_halfplanes(
        t, n_support_rows=config.n_support_rows, bos_params=bos_params, n_bos_rows=config.n_bos_rows
    )
    return MpcReference(
        t_s=t,
        com_pos_w=np.asarray(s.com_w)[:, :2],
        com_vel_w=np.asarray(s.com_vel_w)[:, :2],
        zmp_w=np.asarray(s.zmp_ref_w),
        com_z_m=np.asarray(s.com_w)[:, 2] - ground_z_m,
        com_z_ddot_mps2=np.maximum(np.asarray(s.com_acc_w)[:, 2],
                                   supported_z_ddot_floor(config.gravity_mps2)),
        support_a=sup_a,
        support_b=sup_b,
        bos_a=bos_a,
        bos_b=bos_b,
        footsteps=footsteps,
    )


def mpc_reference_from_plan(plan: Any, t_s: float, config: MpcProblemConfig, *, bos_params: Any = None,
                            ground_z_m: float = 0.0) -> MpcReference:
    """Sample ``plan`` (a ``reference.Plan``) at the MPC knots starting at ``t_s`` [s].

    CoM position/velocity (x, y), the ZMP reference, the CoM height above ``ground_z_m`` and its
    acceleration (omega^2 = (g + z_ddot) / z), the support polygon of each knot's contact phase and the
    eq. 9 BoS (reconstruction, ``plan.bos_halfplanes``) of its CoP pair. Times after the plan's end are
    clamped by the plan (standing). With ``config.step_adaptation``, also the plan's footsteps around the
    horizon (:class:`FootstepReference`, with the BoS's a, e and p). With the ``"contacts"`` knot
    alignment (default) the plan's lift-offs and touchdowns are knots (``knot_times``), each on the first
    time the plan reports the phase after it. Grid knots already sampled
    by an earlier call with the same plan and setup are reused (see the module docstring); the first call
    samples all knots in one call, exactly as ``plan.sample_with_halfplanes`` at those knots.

    Args:
        plan: the planner's ``Plan``.
        t_s: time of the measured state [s].
        config: gives the knot times and the half-plane row counts.
        bos_params: ``reference.BosParams`` of the BoS (default: the plan's own).
        ground_z_m: ground height under the CoM [m].

    Returns:
        the :class:`MpcReference`, its ``build_time_us`` set.
    """
    t_start = time.perf_counter()
    check_problem_config(config)
    t = knot_times(t_s, config, _contact_times(plan) if config.knot_alignment == "contacts" else None)
    cache = _knot_rows(plan, config, bos_params, ground_z_m)
    steps = _plan_footsteps(plan, bos_params).at(t) if config.step_adaptation is not None else None
    rows = cache.rows_at(t)
    if rows is None:  # an invalid sample: the checked construction names the bad value
        return _reference_from_sample(plan, t, config, bos_params, ground_z_m, steps)
    return cache.reference(t, rows, (time.perf_counter() - t_start) * 1e6, steps)
