"""Footsteps as MPC variables (``MpcProblemConfig.step_adaptation``): the moving support and eq. 9 BoS, reach
limits, the linearisation of the BoS, and push recovery on the exact LIP (replanned every 10 ms).

The plant is the exact LIP driven by the first planned ZMP; the "walker" puts each footstep where the MPC
last adapted it (``LipGait.mpc_reference(..., moved)``), as the walk integration does.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from lip_gait import LipGait

from controller.mpc import (
    FootstepReference,
    Mpc,
    MpcConfig,
    MpcProblemConfig,
    MpcSolution,
    MpcSolverConfig,
    StepAdaptation,
)
from controller.mpc.footsteps import PlacementTable, fill_knot_layout, knot_layout
from controller.mpc.model import lip_flow
from controller.mpc.step_bos import edge_distances, edge_linearisation, edge_rows
from controller.mpc.step_kernels import midpoint_regions_into
from reference import StepLimits, bos_halfplanes_from_cops, convex_hull, halfplanes_to_polygon
from reference import sole_corners as rotated_sole
from reference.bos import BosParams
from reference.errors import InvalidParameterError

pytestmark = pytest.mark.slow  # started first under xdist (tests/conftest.py)

GAIT = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
LIMITS = StepLimits(max_forward_m=0.4, max_backward_m=0.2, min_width_m=0.1, max_width_m=0.45)
ADAPT = StepAdaptation(limits=LIMITS, w_footstep=100.0)
PERIOD_S = 0.01
PUSH_T_S = 2.2  # mid left stance ([2.0, 2.5) s); the right foot swings


def config(solver: MpcSolverConfig | None = None, **problem: object) -> MpcConfig:
    """An MpcConfig with these problem fields (and solver)."""
    return MpcConfig(problem=MpcProblemConfig(**problem), solver=solver or MpcSolverConfig())


@dataclasses.dataclass
class Run:
    t_s: np.ndarray
    com_err_m: np.ndarray
    solutions: list[MpcSolution]
    moved: dict[int, np.ndarray]
    final_vel_mps: np.ndarray


def closed_loop(cfg: MpcConfig, push_vel_mps: tuple[float, float], t_start_s: float = 1.7,
                t_end_s: float = 4.5, stop_err_m: float = np.inf, gait: LipGait = GAIT) -> Run:
    """The exact LIP under the MPC from ``t_start_s`` to ``t_end_s``, or until the CoM is ``stop_err_m``
    off the plan (a diverged LIP only diverges further: no need to simulate it to the end)."""
    mpc = Mpc(cfg)
    s0 = gait.sample(t_start_s)
    pos, vel = s0["com_pos_w"][0], s0["com_vel_w"][0]
    moved: dict[int, np.ndarray] = {}
    ts, err, sols = [], [], []
    for j in range(round((t_end_s - t_start_s) / PERIOD_S)):
        t = t_start_s + j * PERIOD_S
        if abs(t - PUSH_T_S) < 1e-9:
            vel = vel + np.asarray(push_vel_mps)
        ref = gait.mpc_reference(t, cfg.problem, moved)
        sol = mpc.solve(pos, vel, ref)
        moved.update(zip(sol.footstep_indices, sol.footsteps_xy_w, strict=True))
        ts.append(t)
        err.append(np.linalg.norm(pos - ref.com_pos_w[0]))
        sols.append(sol)
        pos, vel, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], PERIOD_S)
        if err[-1] > stop_err_m:
            break
    return Run(np.array(ts), np.array(err), sols, moved, vel)


# ---------------------------------------------------------------- the geometry, without a solver
def test_diamond_rows_are_the_reference_bos_halfplanes() -> None:
    """The symbolic eq. 9 rows equal reference.bos's half-planes: max_i g_i = max_i (A_i xi - b_i)."""
    rng = np.random.default_rng(3)
    rows = edge_distances()
    params = BosParams(a_m=0.0525, e_m=0.07)
    for _ in range(200):
        c1, c2 = rng.uniform(-0.4, 0.4, 2), rng.uniform(-0.4, 0.4, 2)
        if np.linalg.norm(c2 - c1) < 0.05:
            continue
        xi = rng.uniform(-0.6, 0.6, 2)
        g = np.asarray(rows(xi, c1, c2, params.a_m, params.e_m)).ravel()
        a, b = bos_halfplanes_from_cops(c1, c2, params, 4)
        assert g.max() == pytest.approx(np.max(a[0] @ xi - b[0]), abs=1e-12)


def test_bos_linearisation_meets_its_taylor_bound_and_is_second_order() -> None:
    """|g - g_lin| <= 1/2 max_t |d' H(t) d| along the segment (Taylor, H the Hessian of each row in
    (xi, c1, c2)), and halving the step quarters the error (to 10 %)."""
    xi, c1, c2, a, e = (ca.SX.sym(n, s) for n, s in (("xi", 2), ("c1", 2), ("c2", 2), ("a", 1), ("e", 1)))
    x = ca.vertcat(xi, c1, c2)
    g = edge_rows(xi, c1, c2, a, e)
    hess = ca.Function("h", [x, a, e], [ca.vertcat(*[ca.hessian(g[i], x)[0].reshape((1, 36))
                                                     for i in range(4)])])
    exact, lin = edge_distances(), edge_linearisation()
    rng = np.random.default_rng(7)
    a_m, e_m = 0.1, 0.15
    for _ in range(100):
        x0 = np.concatenate([rng.uniform(-0.3, 0.3, 2), [0.0, 0.1], rng.uniform(0.1, 0.5, 2) * [1, -1]])
        d = rng.uniform(-0.05, 0.05, 6)
        g0, gx, g1, g2 = (np.asarray(v) for v in lin(x0[:2], x0[2:4], x0[4:], a_m, e_m))
        jac = np.hstack([gx, g1, g2])

        def err(h: float, x0: np.ndarray = x0, d: np.ndarray = d, g0: np.ndarray = g0,
                jac: np.ndarray = jac) -> np.ndarray:
            x1 = x0 + h * d
            return np.abs(np.asarray(exact(x1[:2], x1[2:4], x1[4:], a_m, e_m)).ravel()
                          - (g0.ravel() + jac @ (h * d)))

        curv = np.max([np.abs(np.einsum("rij,i,j->r", np.asarray(hess(x0 + t * d, a_m, e_m)).reshape(4, 6, 6),
                                        d, d)) for t in np.linspace(0.0, 1.0, 21)], axis=0)
        assert np.all(err(1.0) <= 0.5 * curv * 1.05 + 1e-12)
        big, small = err(0.1).max(), err(0.05).max()
        if big > 1e-9:
            assert small == pytest.approx(big / 4.0, rel=0.1)


def test_sliding_sole_is_the_minkowski_mix_inside_the_hull() -> None:
    """In double support the support is (1 - beta) R_a (+) beta R_b at (1 - beta) p_a + beta p_b: its
    support function is the mix of the two soles' (exact), so it lies in their convex hull."""
    rng = np.random.default_rng(5)
    fs = FootstepReference(
        feet_xy_w=[[0.0, 0.1], [0.3, -0.1]], feet_yaw_rad=[0.0, 0.0], xy_w=[[0.5, 0.1]], yaw_rad=[0.2],
        sides=("left",), t_liftoff_s=[0.5], t_touchdown_s=[1.0], indices=(0,), sole_length_m=0.2,
        sole_width_m=0.1, bos_a_m=0.05, bos_e_m=0.05)
    cfg = MpcProblemConfig(step_adaptation=ADAPT, horizon_knots=4)
    t = np.array([0.6, 1.0, 1.1, 1.2, 1.3])  # knots 1..4: double support on (0.3, -0.1) and footstep 0
    feet = np.array([[0.3, -0.1], [0.5, 0.1]])
    for beta_want in rng.uniform(0.0, 1.0, 5):
        zmp = np.tile((1 - beta_want) * feet[0] + beta_want * feet[1], (5, 1))
        lay = knot_layout(fs, t, zmp, cfg.step_adaptation)
        assert lay.support_variable[1:].all()
        poly = halfplanes_to_polygon(lay.support_a[2], lay.support_b[2])
        corners = [sole_corners(c, y) for c, y in ((feet[0], 0.0), (feet[1], 0.2))]
        for ang in np.linspace(0, 2 * np.pi, 24, endpoint=False):
            u = np.array([np.cos(ang), np.sin(ang)])
            want = (1 - beta_want) * np.max(corners[0] @ u) + beta_want * np.max(corners[1] @ u)
            assert np.max(poly @ u) == pytest.approx(want, abs=1e-9)
        hull = convex_hull(np.vstack(corners))
        h_edges = np.roll(hull, -1, axis=0) - hull
        normals = np.stack([h_edges[:, 1], -h_edges[:, 0]], axis=1)
        assert np.all(np.einsum("ej,vj->ve", normals, poly) <= np.sum(normals * hull, axis=1) + 1e-9)
        assert lay.support_w[2, 0] == pytest.approx(beta_want)  # slot 0 is the leading foot (0.5, 0.1)


def test_a_layout_refilled_in_place_equals_a_fresh_one() -> None:
    """``fill_knot_layout`` (the MPC's packing keeps the layout's arrays and the placement table between
    solves) overwrites every entry: refilled for the references of the LIP walk one after another, starting
    from arrays of NaN (the footstep count and the number of variables changing on the way: every third
    reference with all but its last footstep frozen), each layout
    equals a fresh ``knot_layout`` exactly; a table of another footstep count is refused, naming it."""
    cfg = MpcProblemConfig(step_adaptation=ADAPT)
    ref = GAIT.mpc_reference(0.0, cfg)
    out = knot_layout(ref.footsteps, ref.t_s, ref.zmp_w, ADAPT)
    for f in dataclasses.fields(out):  # free: the table's (below); the fade rows' arrays: None (off)
        arr = getattr(out, f.name)
        if arr is None:
            continue
        arr[...] = {np.dtype(np.bool_): True, np.dtype(np.int64): -7}.get(arr.dtype, np.nan)
    table, counts, variables = None, set(), set()
    for j, t in enumerate(np.arange(0.0, GAIT.duration_s - 1.0, 0.23)):
        fs = GAIT.mpc_reference(float(t), cfg).footsteps
        if j % 3 == 2:  # all but the last footstep frozen: at most one variable
            fs = fs.with_targets(fs.target_xy_w, np.arange(fs.n_footsteps) < fs.n_footsteps - 1)
        ref = GAIT.mpc_reference(float(t), cfg).with_footsteps(fs)
        if table is None or table.n_footsteps != fs.n_footsteps:
            table = PlacementTable.empty(fs.n_footsteps, ADAPT.n_footsteps)
            table.xy[...] = np.nan
        m = fill_knot_layout(fs, ref.t_s, ref.zmp_w, ADAPT, out, table)
        fresh = knot_layout(fs, ref.t_s, ref.zmp_w, ADAPT)
        for f in dataclasses.fields(out):
            got = table.free[:m] if f.name == "free" else getattr(out, f.name)
            assert np.array_equal(got, getattr(fresh, f.name)), (t, f.name)
        counts.add(fs.n_footsteps)
        variables.add(m)
    assert len(counts) > 1 and len(variables) > 1  # both changed on the way
    with pytest.raises(InvalidParameterError, match="table"):
        fill_knot_layout(fs, ref.t_s, ref.zmp_w, ADAPT, out, PlacementTable.empty(fs.n_footsteps + 1, 2))


def _inside_hull(points: np.ndarray, corners: np.ndarray, tol_m: float) -> bool:
    """Every point (M, 2) is inside the convex hull of ``corners`` (N, 2) to ``tol_m``."""
    hull = convex_hull(corners)
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1) / np.linalg.norm(edges, axis=1)[:, None]
    return bool(np.all(points @ normals.T <= np.sum(normals * hull, axis=1) + tol_m))


SOLE_M = (0.156, 0.06)  # a small humanoid's sole (length, width): the midpoint rectangle matters most there


@settings(max_examples=150, deadline=None)
@given(ahead=st.floats(-0.12, 0.12), across=st.floats(0.07, 0.3), turn=st.floats(-0.4, 0.4),
       lin=st.lists(st.floats(-0.05, 0.05), min_size=4, max_size=4),
       frac=st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4))
@example(ahead=0.0, across=0.15, turn=0.0, lin=[0.0] * 4, frac=[1.0, 1.0, -1.0, -1.0])
@example(ahead=0.0, across=0.15, turn=0.0, lin=[0.01, -0.01, 0.0, 0.0], frac=[-1.0, -1.0, 1.0, 1.0])
def test_midpoint_region_stays_inside_the_soles_hull(ahead: float, across: float, turn: float,
                                                     lin: list[float], frac: list[float]) -> None:
    """``double_support_region = "midpoint"``: the rectangle about the feet's midpoint (half-sizes from the
    trust region about the expansion point, ``step_kernels.midpoint_regions_into``) is inside the convex
    hull of the two soles for every footstep the trust region allows (random feet, yaws, expansion points
    and footsteps in the box). A left step from the fixed right foot (one variable foot), then a right step
    (both variable); side by side (|ahead| + |lin| <= 1 cm, 0.15 m apart, aligned), the one-variable
    double support takes the rectangle, hw + d_min / 2 >= 7.5 cm across instead of the sole's 3 cm."""
    length, width = SOLE_M
    c, s = np.cos(turn), np.sin(turn)
    right = np.array([0.0, -0.5 * across])
    first = right + np.array([ahead, across])
    second = first + np.array([[c, -s], [s, c]]) @ np.array([0.5 * ahead, -across])
    yaws = (0.0, turn, 0.5 * turn)  # right, first, second
    fs = FootstepReference(
        feet_xy_w=[[-0.2, 0.5 * across], right], feet_yaw_rad=[0.0, 0.0], xy_w=[first, second],
        yaw_rad=yaws[1:], sides=("left", "right"), t_liftoff_s=[0.1, 0.6], t_touchdown_s=[0.4, 0.9],
        indices=(0, 1), sole_length_m=length, sole_width_m=width, bos_a_m=0.05, bos_e_m=0.05)
    adapt = StepAdaptation(limits=LIMITS)
    t = np.array([0.0, 0.2, 0.45, 0.5, 1.0, 1.1])  # double support on (right, first), then (first, second)
    pairs = {2: (right, first, 0, 1), 3: (right, first, 0, 1), 4: (first, second, 1, 2),
             5: (first, second, 1, 2)}
    zmp = np.tile(right, (t.size, 1))
    for k, (p, q, _, _) in pairs.items():
        zmp[k] = 0.5 * (p + q)
    lay = knot_layout(fs, t, zmp, adapt)
    assert np.array_equal(lay.double_support, [True, False, True, True, True, True])
    delta = adapt.max_change_per_solve_m
    f_lin = lay.f_nominal + np.reshape(lin, (2, 2))
    f = f_lin + delta * np.reshape(frac, (2, 2))  # a footstep the trust region allows
    taken = midpoint_regions_into(lay.double_support, lay.support_variable, lay.cop_fixed, lay.cop_w, f_lin,
                                  lay.f_nominal, zmp, delta, 0.5 * length, 0.5 * width, lay.support_a,
                                  lay.support_b, lay.support_w)
    feet = lay.cop_fixed + lay.cop_w @ f  # (K+1, 2 feet, 2) where the QP's footsteps put them
    for k, (_, _, i, j) in pairs.items():
        b = lay.support_b[k] + lay.support_a[k] @ (lay.support_w[k] @ (f - lay.f_nominal))
        region = halfplanes_to_polygon(lay.support_a[k], b)
        assert region.shape[0] >= 4
        soles = np.vstack([rotated_sole(feet[k, 0], yaws[i] if i else 0.0, length, width),
                           rotated_sole(feet[k, 1], yaws[j], length, width)])
        assert _inside_hull(region, soles, 1e-9)
    side_by_side = abs(turn) <= 0.05 and abs(ahead) + max(map(abs, lin[:2])) <= 0.01 \
        and across - max(map(abs, lin[:2])) >= 0.15
    if side_by_side:
        assert taken >= 2
        width_across = np.ptp(halfplanes_to_polygon(lay.support_a[2], lay.support_b[2])[:, 1])
        assert width_across >= 0.15 - 1e-9  # 2 (hw + d_min / 2), d_min >= 0.15 - 1 cm - 5 cm


def sole_corners(center: np.ndarray, yaw: float) -> np.ndarray:
    from reference import sole_corners as corners

    return corners(center, yaw, 0.2, 0.1)


# ---------------------------------------------------------------- the QP
def test_pinned_footsteps_reproduce_the_fixed_footstep_mpc() -> None:
    """With a huge footstep weight the footsteps stay put and the MPC is the fixed-footstep one: the layout
    rebuilds the reference's support polygons and BoS from the footstep times (single support here), and
    without the relaxation to the reference's own MoS (which the fixed MPC does not have) the rows too."""
    pinned = StepAdaptation(limits=LIMITS, w_footstep=1e7, mos_from_reference=False)
    for cs in ("zmp", "zmp+mos", "zmp+mos+terminal"):
        adapt = config(constraint_set=cs, step_adaptation=pinned)
        mpc_fixed, mpc_adapt = Mpc(config(constraint_set=cs)), Mpc(adapt)  # built once: reset per solve
        for t in (0.37, 1.23, 2.21):
            ref = GAIT.mpc_reference(t, adapt.problem)
            args = (ref.com_pos_w[0] + [0.0, 0.01], ref.com_vel_w[0])
            mpc_fixed.reset()
            mpc_adapt.reset()
            a, b = mpc_fixed.solve(*args, ref), mpc_adapt.solve(*args, ref)
            assert not a.fallback and not b.fallback
            np.testing.assert_allclose(b.zmp, a.zmp, atol=2e-5)
            np.testing.assert_allclose(b.mos_m, a.mos_m, atol=2e-5)
            np.testing.assert_allclose(b.footsteps_xy_w, ref.footsteps.xy_w[:2], atol=1e-5)
            assert b.footstep_indices == ref.footsteps.indices[:2]


@pytest.mark.parametrize("push_vel_mps", [(0.0, -0.5), (0.6, 0.0), (-0.5, 0.0), (0.4, -0.4)],
                         ids=["lateral-toward-swing", "forward", "backward", "diagonal"])
def test_kick_that_topples_fixed_footsteps_is_recovered_by_stepping(
        push_vel_mps: tuple[float, float]) -> None:
    """A 0.1 s-scale kick mid stance: with fixed footsteps the XCoM leaves every support the walk will
    have and the CoM diverges (metres off); with the next two footsteps free the MPC steps and the CoM
    returns to the plan: bounded, back within 2 cm and slow, with every ZMP inside its moved polygon."""
    fixed = closed_loop(config(), push_vel_mps, stop_err_m=2.0)
    assert fixed.com_err_m.max() > 2.0  # toppled: the LIP diverges (the run stops there)
    adapt = closed_loop(config(step_adaptation=ADAPT), push_vel_mps)
    assert adapt.com_err_m.max() < 0.3
    assert adapt.com_err_m[-1] < 0.02
    assert np.linalg.norm(adapt.final_vel_mps - GAIT.sample(adapt.t_s[-1])["com_vel_w"][0]) < 0.1
    for sol in adapt.solutions:
        assert not sol.fallback
        assert sol.zmp_margin_m.min() >= -1e-9  # the applied ZMP plan is inside the adapted polygons
    moved = np.array([adapt.moved[i] - GAIT.footsteps_w[i] for i in adapt.moved])
    assert np.abs(moved).max() > 0.1  # it did step somewhere else
    assert all(s.ok for s in adapt.solutions[-50:])


@pytest.mark.parametrize("constraint_set", ["none", "zmp", "zmp+mos+terminal"])
def test_every_constraint_set_steps_out_of_a_lateral_kick(constraint_set: str) -> None:
    """With a ZMP constraint the right foot steps out to catch a 0.4 m/s kick to the right; without one
    (``none``: the ZMP may go anywhere) nothing forces a step, and it still recovers."""
    cfg = config(constraint_set=constraint_set, step_adaptation=ADAPT)
    run = closed_loop(cfg, (0.0, -0.4), t_end_s=3.5)
    assert run.com_err_m.max() < 0.3
    assert run.com_err_m[-1] < 0.03
    assert not any(s.fallback for s in run.solutions)
    if constraint_set != "none":
        assert run.moved[5][1] - GAIT.footsteps_w[5][1] < -0.05


def _check_limits(sol: MpcSolution, ref_feet: dict[int, np.ndarray]) -> None:
    """Each adapted footstep against the foot it is placed from (the previous footstep; LIP walk: yaw 0)."""
    for i, xy in zip(sol.footstep_indices, sol.footsteps_xy_w, strict=True):
        base = ref_feet[i - 1]
        side = 1.0 if i % 2 == 0 else -1.0  # even footsteps are left feet
        dx, dy = xy[0] - base[0], side * (xy[1] - base[1])
        tol = 1e-7
        assert -LIMITS.max_backward_m - tol <= dx <= LIMITS.max_forward_m + tol, (i, dx)
        lateral_min = LIMITS.min_lateral_m(GAIT.sole_length_m, GAIT.sole_width_m, 0.0)
        assert lateral_min - tol <= dy <= LIMITS.max_width_m + tol, (i, dy)


def test_exactly_tracked_gait_keeps_the_planned_footsteps() -> None:
    """Unbiased: on the exact LIP gait, undisturbed, with no constraint active (``zmp``: the ZMP reference
    is at the sole centres), the proposals are the plan's footsteps to solver accuracy, from the first
    solve on (measured: 2e-13 m; 11-15 mm when the ZMP-tracking reference moved with the footsteps, which
    let them trade the ZMP-rate cost for footstep cost). With ``zmp+mos`` this gait's XCoM path leaves its
    eq. 9 BoS between knots (the fixed-footstep MPC's ``mos_interval_m`` is at the margin): against the
    BoS as it is the footsteps move (more than 1 cm), against the BoS relaxed to the reference's own MoS
    (``mos_from_reference``, the default) they stay the plan's."""
    def largest_shift(adaptation: StepAdaptation, constraint_set: str) -> float:
        run = closed_loop(config(step_adaptation=adaptation, constraint_set=constraint_set), (0.0, 0.0),
                          t_start_s=0.0, t_end_s=1.6)
        assert not any(sol.fallback for sol in run.solutions)
        return max(np.abs(sol.footsteps_xy_w - GAIT.footsteps_w[list(sol.footstep_indices)]).max()
                   for sol in run.solutions)

    assert largest_shift(ADAPT, "zmp") < 1e-3
    assert largest_shift(ADAPT, "zmp+mos") < 1e-3
    assert largest_shift(dataclasses.replace(ADAPT, mos_from_reference=False), "zmp+mos") > 1e-2
    fixed = closed_loop(config(constraint_set="zmp+mos"), (0.0, 0.0), t_start_s=0.0, t_end_s=1.6)
    assert min(sol.mos_interval_m.min() for sol in fixed.solutions) < fixed.solutions[0].mos_margin_m + 1e-6


#: A small humanoid's walk that stops with the closing foot alongside (0.15 m track, 0.156 x 0.06 m soles,
#: 0.3 s steps, CoM at 0.477 m) and its reach.
CLOSING_GAIT = LipGait(n_steps=6, step_length_m=0.18, step_width_m=0.15, step_duration_s=0.3,
                       com_height_m=0.477, sole_length_m=SOLE_M[0], sole_width_m=SOLE_M[1],
                       closing_step_m=0.0)
CLOSING_LIMITS = StepLimits(max_forward_m=0.279, max_backward_m=0.279, min_width_m=0.11, max_width_m=0.363)


@pytest.mark.parametrize("region", ["sliding_sole", "midpoint"])
def test_closing_stance_keeps_the_closing_foot_with_the_midpoint_region(region: str) -> None:
    """A 0.14 m/s kick toward the swing side at the start of the last swing (XCoM 0.14 / omega = 3.1 cm off)
    must be stopped in the closing stance, the feet side by side 0.15 m apart. With the sliding sole the
    closing double support's ZMP may go only hw = 3 cm from the midpoint, so the MPC moves the closing
    foot outward (measured 5.2 cm by its freeze 0.1 s before touchdown); the midpoint rectangle spans
    hw + d_min / 2 = 8 cm (d_min = 0.15 - 0.05 m trust region), no constraint binds and the footstep
    stays at its target (to 1 mm: the QP's tolerance, the footstep cost pulls it back otherwise)."""
    gait, n = CLOSING_GAIT, CLOSING_GAIT.n_steps
    cfg = config(step_adaptation=StepAdaptation(limits=CLOSING_LIMITS, double_support_region=region))
    mpc = Mpc(cfg)
    t0 = gait.duration_s - gait.step_duration_s + 0.01
    s0 = gait.sample(t0)
    pos, vel = s0["com_pos_w"][0], s0["com_vel_w"][0] + np.array([0.0, 0.14])  # the swing (left) side
    moved: dict[int, np.ndarray] = {}
    taken = 0
    for j in range(19):  # until the closing footstep is frozen (0.1 s before its touchdown)
        ref = gait.mpc_reference(t0 + j * PERIOD_S, cfg.problem, moved)
        sol = mpc.solve(pos, vel, ref)
        assert n in sol.footstep_indices
        moved.update(zip(sol.footstep_indices, sol.footsteps_xy_w, strict=True))
        taken += mpc._steps.midpoint_knots
        pos, vel, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], PERIOD_S)
    outward = moved[n][1] - gait.footsteps_w[n][1]
    if region == "midpoint":
        assert taken > 0
        assert np.abs(moved[n] - gait.footsteps_w[n]).max() < 1e-3
    else:
        assert taken == 0
        assert outward > 0.03

def test_footstep_limits_hold_at_every_solve_under_random_kicks() -> None:
    """Property over seeded random kicks (up to 0.8 m/s, any direction, also too strong to recover):
    every adapted footstep is inside the reach limits at every solve, and never crosses."""
    rng = np.random.default_rng(11)
    cfg = config(step_adaptation=ADAPT)
    for _ in range(4):
        speed, ang = rng.uniform(0.2, 0.8), rng.uniform(-np.pi, np.pi)
        run = closed_loop(cfg, (speed * np.cos(ang), speed * np.sin(ang)), t_end_s=3.0)
        feet = {i: GAIT.footsteps_w[i] for i in range(GAIT.n_steps + 1)}
        for sol in run.solutions:  # footsteps placed from an adapted one: against this solve's value
            feet.update(zip(sol.footstep_indices, sol.footsteps_xy_w, strict=True))
            _check_limits(sol, feet)


def test_bos_linearisation_error_in_closed_loop() -> None:
    """Stated bound: re-linearised every 10 ms, the BoS linearisation error at the solution (points at most
    5 cm outside their BoS) is below 1 mm in undisturbed walking, and below 12 cm at any solve of a
    0.5 m/s kick, 1 mm from the eighth solve (70 ms) after it on except in a solve where a new footstep
    becomes a variable (its expansion point is its plan position, and the trust region lets it move 5 cm
    at once): below 2 cm there (measured: 47 mm in the solves of the kick, whose plan moves far from the
    expansion point; 0.8 mm 60 ms after; 14.7 mm when the next footstep enters, 0.21 s after, 2.9 mm
    without the relaxation to the reference's own MoS, ``mos_from_reference``)."""
    nominal = closed_loop(config(step_adaptation=ADAPT), (0.0, 0.0), t_end_s=3.0)
    assert max(s.bos_linearisation_error_m for s in nominal.solutions) < 1e-3
    for kick in ((0.0, -0.5), (-0.5, 0.0)):
        run = closed_loop(config(step_adaptation=ADAPT), kick, t_end_s=3.0)
        err = np.array([s.bos_linearisation_error_m for s in run.solutions])
        assert err.max() < 0.12
        entered = np.array([False] + [not set(s.footstep_indices) <= set(p.footstep_indices)
                                      for p, s in zip(run.solutions[:-1], run.solutions[1:], strict=True)])
        late = run.t_s >= PUSH_T_S + 0.065
        assert err[late & ~entered].max() < 0.001
        assert err[late & entered].max(initial=0.0) < 0.02


def test_ellipse_rows_step_out_of_a_kick_with_a_second_order_linearisation_error() -> None:
    """Eq. 9 with p = 2 (the README's choice for Talos): the footstep MPC's rows are the 8 edges of the
    ellipse's inscribed octagon (``reference.bos.bos_edges``), their CoPs moving with the footsteps. A
    0.5 m/s kick toward the swing side is recovered as with the diamond (back within 2 cm, every applied
    ZMP in its moved polygon, the swing foot stepping out); the linearisation error at the solution stays
    below 1 mm undisturbed and from 70 ms after the kick on, as the diamond's
    (``test_bos_linearisation_error_in_closed_loop``), and the undisturbed walk keeps its footsteps."""
    gait = dataclasses.replace(GAIT, bos_p=2.0)
    cfg = config(step_adaptation=ADAPT, n_bos_rows=8)
    nominal = closed_loop(cfg, (0.0, 0.0), t_end_s=3.0, gait=gait)
    assert max(s.bos_linearisation_error_m for s in nominal.solutions) < 1e-3
    assert max(np.abs(xy - gait.footsteps_w[i]).max() for i, xy in nominal.moved.items()) < 1e-3
    run = closed_loop(cfg, (0.0, -0.5), gait=gait)
    assert run.com_err_m.max() < 0.3
    assert run.com_err_m[-1] < 0.02
    for sol in run.solutions:
        assert not sol.fallback
        assert sol.zmp_margin_m.min() >= -1e-9
    assert run.moved[5][1] - gait.footsteps_w[5][1] < -0.05  # the right foot stepped out
    err = np.array([s.bos_linearisation_error_m for s in run.solutions])
    entered = np.array([False] + [not set(s.footstep_indices) <= set(p.footstep_indices)
                                  for p, s in zip(run.solutions[:-1], run.solutions[1:], strict=True)])
    assert err[(run.t_s >= PUSH_T_S + 0.065) & ~entered].max() < 0.001


def test_adaptation_needs_footsteps_and_the_diamonds_four_rows() -> None:
    cfg = config(step_adaptation=ADAPT)
    ref = GAIT.mpc_reference(1.0, MpcProblemConfig())
    with pytest.raises(InvalidParameterError, match="footsteps"):
        Mpc(cfg).solve(ref.com_pos_w[0], ref.com_vel_w[0], ref)
    eight = config(step_adaptation=ADAPT, n_bos_rows=8)  # fine for p > 1; the diamond (p = 1) has 4 edges
    ref = GAIT.mpc_reference(1.0, eight.problem)
    with pytest.raises(InvalidParameterError, match=r"n_bos_rows=8.*4 with step adaptation.*p = 1"):
        Mpc(eight).solve(ref.com_pos_w[0], ref.com_vel_w[0], ref)
    with pytest.raises(InvalidParameterError, match=r"n_bos_rows=9.*even number with step_adaptation"):
        MpcProblemConfig(step_adaptation=ADAPT, n_bos_rows=9)  # no polygon of ours has an odd count
    with pytest.raises(InvalidParameterError, match="n_footsteps"):
        StepAdaptation(limits=LIMITS, n_footsteps=0)
    for depth in (0.0, -0.01, float("nan")):
        with pytest.raises(InvalidParameterError, match="steer_depth_m"):
            StepAdaptation(limits=LIMITS, steer_depth_m=depth)
    with pytest.raises(InvalidParameterError, match=r"double_support_region.*'hull'"):
        StepAdaptation(limits=LIMITS, double_support_region="hull")
    with pytest.raises(InvalidParameterError, match="max_width_m"):
        StepLimits(max_forward_m=0.3, max_backward_m=0.1, min_width_m=0.3, max_width_m=0.2)
    with pytest.raises(InvalidParameterError, match="t_touchdown_s"):
        FootstepReference(feet_xy_w=np.zeros((2, 2)), feet_yaw_rad=[0, 0], xy_w=[[0.2, 0.1]], yaw_rad=[0.0],
                          sides=("left",), t_liftoff_s=[1.0], t_touchdown_s=[0.5], indices=(0,),
                          sole_length_m=0.2, sole_width_m=0.1, bos_a_m=0.05, bos_e_m=0.05)


@pytest.mark.parametrize("overrides", [{"formulation": "sparse"}, {"backend": "casadi:qpoases"},
                                       {"reuse_active_set": False}])
def test_qp_forms_and_solvers_agree_with_adaptation(overrides: dict) -> None:
    """The sparse form (states kept, no banded path with footstep columns), qpOASES and daqp without the
    active-set reuse find the same optimum as the default (condensed, reuse + daqp) after a kick."""
    base = config(step_adaptation=ADAPT)
    ref = GAIT.mpc_reference(2.23, base.problem)
    args = (ref.com_pos_w[0], ref.com_vel_w[0] + [0.0, -0.3], ref)
    want = Mpc(base).solve(*args)
    got = Mpc(config(MpcSolverConfig(**overrides), step_adaptation=ADAPT)).solve(*args)
    assert not want.fallback and not got.fallback
    np.testing.assert_allclose(got.zmp, want.zmp, atol=1e-5)
    np.testing.assert_allclose(got.footsteps_xy_w, want.footsteps_xy_w, atol=1e-6)
    assert np.abs(want.footsteps_xy_w - ref.footsteps.xy_w[:2]).max() > 0.02  # it did move them


def _soles_overlap(p: np.ndarray, q: np.ndarray, length_m: float, width_m: float) -> bool:
    """Two yaw-0 sole rectangles centred at p and q overlap (axis-aligned: apart along x or y)."""
    return abs(p[0] - q[0]) < length_m and abs(p[1] - q[1]) < width_m


def test_the_sole_overlap_row_keeps_a_side_step_feasible() -> None:
    """Issue 12: side-stepping's inner step is 0.108 m across (less than the soles' 0.14 m lateral bound) and
    0.25 m ahead: its soles are apart along x only. The overlap row is the planner's separating-axis test
    along the axis the planned step is apart on, so the planned step is inside the reach rows (before:
    the lateral bound pushed it 3 cm out), and every point of the rows keeps the soles apart."""
    limits = StepLimits(max_forward_m=0.5, max_backward_m=0.5, min_width_m=0.01, max_width_m=0.7)
    length, width = 0.21, 0.13
    left, inner = np.array([0.0, 0.148]), np.array([0.25, 0.04])  # a right step from the left foot
    fs = FootstepReference(
        feet_xy_w=[left, [-0.25, -0.085]], feet_yaw_rad=[0.0, 0.0], xy_w=[inner, [0.5, 0.272]],
        yaw_rad=[0.0, 0.0], sides=("right", "left"), t_liftoff_s=[0.5, 1.0], t_touchdown_s=[0.9, 1.4],
        indices=(0, 1), sole_length_m=length, sole_width_m=width, bos_a_m=0.05, bos_e_m=0.05)
    adaptation = StepAdaptation(limits=limits)
    lay = knot_layout(fs, np.linspace(0.6, 2.1, 16), np.tile(left, (16, 1)), adaptation)
    a, b = lay.limit_a[0], lay.limit_b[0]
    assert np.all(a @ (inner - left) <= b + 1e-12)  # the planned step is feasible
    assert b[1] == pytest.approx(-(length + limits.sole_clearance_m))  # d_x >= 0.22 m ("sole", default)
    planned = knot_layout(fs, np.linspace(0.6, 2.1, 16), np.tile(left, (16, 1)),
                          dataclasses.replace(adaptation, x_row_floor="planned"))
    assert planned.limit_b[0, 1] == pytest.approx(-0.25)  # d_x >= the planned 0.25 m (> the soles' 0.22 m)
    assert np.all(planned.limit_b[0, [0, 2, 3]] == b[[0, 2, 3]])
    assert b[3] == pytest.approx(-limits.min_width_m)
    rng = np.random.default_rng(3)
    points = left + rng.uniform([-0.6, -0.8], [0.6, 0.1], (4000, 2))
    inside = [p for p in points if np.all(a @ (p - left) <= b)]
    assert len(inside) > 100
    assert not any(_soles_overlap(p, left, length, width) for p in inside)
    # an ordinary step (0.17 m across) keeps the lateral row: shorter steps than the soles stay possible
    lay = knot_layout(dataclasses.replace(fs, xy_w=np.array([[0.25, -0.022], [0.5, 0.148]])),
                      np.linspace(0.6, 2.1, 16), np.tile(left, (16, 1)), adaptation)
    assert lay.limit_b[0, 1] == pytest.approx(limits.max_backward_m)
    assert lay.limit_b[0, 3] == pytest.approx(-limits.min_lateral_m(length, width, 0.0))


def _layout_of_one_step(base_xy: np.ndarray, step_xy: np.ndarray, turn: float = 0.0,
                        limits: StepLimits = LIMITS, floor: str = "planned") -> tuple[np.ndarray, np.ndarray]:
    """The reach rows (4, 2), (4,) of a left step ``step_xy`` from the right foot at ``base_xy`` (yaw 0),
    with ``StepAdaptation.x_row_floor = floor``."""
    fs = FootstepReference(
        feet_xy_w=[base_xy + np.array([-0.25, 0.17]), base_xy], feet_yaw_rad=[0.0, 0.0],
        xy_w=[step_xy, step_xy + np.array([0.25, -0.17])], yaw_rad=[turn, turn], sides=("left", "right"),
        t_liftoff_s=[0.5, 1.0], t_touchdown_s=[0.9, 1.4], indices=(0, 1), sole_length_m=0.21,
        sole_width_m=0.13, bos_a_m=0.05, bos_e_m=0.05)
    lay = knot_layout(fs, np.linspace(0.6, 2.1, 16), np.tile(base_xy, (16, 1)),
                      StepAdaptation(limits=limits, x_row_floor=floor))
    return lay.limit_a[0], lay.limit_b[0]


@settings(max_examples=60, deadline=None)
@given(ahead=st.floats(-0.45, 0.45), across=st.floats(0.02, 0.4), turn=st.floats(-0.3, 0.3),
       floor=st.sampled_from(("sole", "planned")))
def test_the_reach_rows_keep_the_planned_step_and_its_separation(ahead: float, across: float,
                                                                 turn: float, floor: str) -> None:
    """For any planned step: it satisfies its rows, every point of the rows keeps the soles apart at its
    yaw (``StepLimits.min_lateral_m`` along y, the sole lengths along x), and where the rows keep the
    soles apart along x they keep it on the planned side, and with ``x_row_floor = "planned"`` at least as
    far along x as planned (the planner's swings pass the sole closer than at touchdown: the placement must
    not come closer than the one it accepted)."""
    limits = StepLimits(max_forward_m=0.5, max_backward_m=0.5, min_width_m=0.01, max_width_m=0.7)
    lateral = limits.min_lateral_m(0.21, 0.13, turn)
    apart_x = 0.105 * (1.0 + abs(np.cos(turn))) + 0.065 * abs(np.sin(turn)) + limits.sole_clearance_m
    assume(across >= lateral or abs(ahead) >= apart_x)  # a plan's step: its soles apart
    base = np.array([0.3, -0.1])
    step = base + np.array([ahead, across])
    a, b = _layout_of_one_step(base, step, turn, limits, floor)
    d = step - base
    assert np.all(a @ d <= b + 1e-12)
    rng = np.random.default_rng(0)
    for p in rng.uniform([-0.6, 0.0], [0.6, 0.8], (400, 2)):
        if not np.all(a @ p <= b):
            continue
        assert p[1] >= lateral - 1e-12 or abs(p[0]) >= apart_x - 1e-12
        if p[1] < lateral - 1e-12:  # apart along x only: on the planned side, and not closer than planned
            floor_x = max(apart_x, abs(d[0])) if floor == "planned" else apart_x
            assert abs(p[0]) >= floor_x - 1e-12 and np.sign(p[0]) == np.sign(d[0])


def test_the_x_row_removes_placements_the_replanner_refuses() -> None:
    """Talos-like 7-step plan whose footstep 2 was moved 8 cm inward and 4 cm ahead (apart from the right
    stance foot along x only: 0.29 m ahead, 0.09 m across; the re-planner accepted it): the MPC row is d_x
    >= 0.29 m, and the placements the former row d_x >= 0.22 m (the soles' length + 1 cm) added, 0.22 m
    ahead and 2-12 cm across, are all refused by the re-planner (the next swing passes the sole below
    1 cm), while the planned one is accepted (``x_row_floor = "planned"``; an unknown floor is refused)."""
    from reference import GaitRequest, WalkerGeometry, plan
    from reference.errors import SaddlewalkError
    from reference.replan import replan_steps

    geo = WalkerGeometry(leg_length_left_m=0.88, leg_length_right_m=0.88, sole_length_m=0.21,
                         sole_width_m=0.13, d_h_m=0.105, mass_kg=90.0, com_height_m=0.88)
    walk = plan(GaitRequest(speed_mps=0.4, n_steps=7, step_width_m=0.17), geo, t0_s=1.0)
    fs = walk.footsteps
    base = fs[1].position_w[:2]
    t = fs[2].t_liftoff_s + 0.3 * (fs[2].t_touchdown_s - fs[2].t_liftoff_s)
    moved = replan_steps(walk, {2: base + np.array([0.29, 0.09])}, t_s=t, require_feasible_com=False)
    limits = StepLimits(max_forward_m=0.5, max_backward_m=0.5, min_width_m=0.01, max_width_m=0.7)
    a, b = _layout_of_one_step(base, moved.footsteps[2].position_w[:2], limits=limits)
    assert b[1] == pytest.approx(-0.29) and b[3] == pytest.approx(-0.01)

    def accepted(d: np.ndarray) -> bool:
        try:
            replan_steps(moved, {2: base + d}, t_s=t + 0.05, require_feasible_com=False)
        except SaddlewalkError:
            return False
        return True

    with pytest.raises(InvalidParameterError, match="x_row_floor"):
        StepAdaptation(limits=limits, x_row_floor="swing")
    assert accepted(np.array([0.29, 0.09]))
    for dy in (0.02, 0.06, 0.12):
        d = np.array([0.22, dy])
        assert not np.all(a @ d <= b) and not accepted(d)


def test_footstep_targets_replaced_as_dataclasses_replace_does() -> None:
    """``FootstepReference.with_targets`` and ``MpcReference.with_footsteps`` (the walk's step-adaptation
    hook, every MPC period) give what ``dataclasses.replace`` gives, field for field, checking only the new
    values; a bad one raises naming it."""
    from dataclasses import fields, replace

    from controller.mpc import MpcProblemConfig, mpc_reference_from_plan
    from reference import GaitRequest, WalkerGeometry, plan

    cfg = MpcProblemConfig(step_adaptation=StepAdaptation(limits=LIMITS))
    ref = mpc_reference_from_plan(plan(GaitRequest(), WalkerGeometry()), 1.3, cfg)
    fs = ref.footsteps
    n = fs.n_footsteps
    assert n >= 2
    target = fs.xy_w + 0.01
    frozen = np.arange(n) == 0
    want = replace(ref, footsteps=replace(fs, target_xy_w=target, frozen=frozen))
    got = ref.with_footsteps(fs.with_targets(target, frozen))
    for f in fields(want):
        a, b = getattr(got, f.name), getattr(want, f.name)
        if f.name != "footsteps":
            np.testing.assert_array_equal(a, b, err_msg=f.name)
    for f in fields(want.footsteps):
        np.testing.assert_array_equal(getattr(got.footsteps, f.name), getattr(want.footsteps, f.name),
                                      err_msg=f.name)
    assert not got.footsteps.target_xy_w.flags.writeable and not got.footsteps.frozen.flags.writeable
    assert fs.frozen.sum() == 0 and got.footsteps is not fs  # the original is unchanged
    with pytest.raises(InvalidParameterError, match="frozen"):
        fs.with_targets(target, np.zeros(n + 1, dtype=bool))
    with pytest.raises(InvalidParameterError, match="target_xy_w"):
        fs.with_targets(np.full((n, 2), np.nan), frozen)
    with pytest.raises(InvalidParameterError, match="footsteps"):
        ref.with_footsteps("not a footstep reference")
