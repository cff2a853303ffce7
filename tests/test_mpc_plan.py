"""Bridge from the saddle-space planner: knots, heights, polygons; the MPC follows a real plan."""

from __future__ import annotations

import numpy as np
import pytest

from controller.mpc import Mpc, MpcConfig, MpcProblemConfig, mpc_reference_from_plan
from controller.mpc.model import lip_flow
from reference import GRAVITY_MPS2, GaitRequest, Plan, WalkerGeometry, plan


@pytest.fixture(scope="module")
def the_plan() -> Plan:
    return plan(GaitRequest(), WalkerGeometry())


def test_reference_from_plan_samples_the_plan_at_the_knots(the_plan: Plan) -> None:
    cfg = MpcConfig()
    ref = mpc_reference_from_plan(the_plan, 1.234, cfg.problem)
    s = the_plan.sample(ref.t_s)
    assert ref.t_s[0] == 1.234 and ref.n_knots == 16
    np.testing.assert_array_equal(ref.com_pos_w, s.com_w[:, :2])
    np.testing.assert_array_equal(ref.zmp_w, s.zmp_ref_w)
    omega = ref.omega_rps(GRAVITY_MPS2)
    np.testing.assert_allclose(omega, np.sqrt((GRAVITY_MPS2 + s.com_acc_w[:, 2]) / s.com_w[:, 2]), rtol=1e-12)
    # the plan's ZMP reference lies in its own support polygon at every knot
    margin = np.min(ref.support_b - np.einsum("krj,kj->kr", ref.support_a, ref.zmp_w), axis=1)
    assert margin.min() >= -1e-9
    assert ref.bos_a.shape == (17, cfg.problem.n_bos_rows, 2)


@pytest.mark.parametrize("t0_s", [0.0, 1.234, 1.249, 1.2499, 2.0, 3.31])
def test_contact_knots_put_every_interval_in_one_contact_phase(the_plan: Plan, t0_s: float) -> None:
    """Default ``"contacts"`` alignment: every contact event of the horizon is a knot, taking the phase
    after it (so the eq. 9 BoS of its interval is the new one); every interval lies in one phase; the other
    knots are grid points at least dt/2 from any event; the first interval is at least min_first long (an
    event closer than that to t0 is not a knot)."""
    cfg = MpcProblemConfig()
    ref = mpc_reference_from_plan(the_plan, t0_s, cfg)
    t = ref.t_s
    events = np.array([ph.t_start_s for ph in the_plan.phases[1:]])
    inside = events[(events > t[0] + cfg.min_first_interval_s) & (events <= t[-1])]
    assert inside.size >= 2  # 1.6 s holds a lift-off and a touchdown
    assert np.abs(t[:, None] - inside[None, :]).min(axis=0).max() <= 1e-12
    phase = the_plan.sample_com_zmp(t).phase_index
    before_next = the_plan.sample_com_zmp(np.nextafter(t[1:], -np.inf)).phase_index
    np.testing.assert_array_equal(phase[1:-1], before_next[1:])  # knot k's phase holds until t_{k+1}
    if not np.any((events > t[0]) & (events < t[1])):  # else an event closer than min_first to t0
        assert phase[0] == before_next[0]
    grid = t[1:][np.abs(t[1:, None] - events[None, :]).min(axis=1) > 1e-12]
    np.testing.assert_allclose(grid / cfg.dt_s, np.round(grid / cfg.dt_s), atol=1e-9)
    assert np.abs(grid[:, None] - events[None, :]).min() >= 0.5 * cfg.dt_s - 1e-9
    assert t[1] - t[0] >= cfg.min_first_interval_s - 1e-12


def test_mpc_follows_the_plan_on_the_lip(the_plan: Plan) -> None:
    """2 s of the default plan (0.4 m/s), replanned every 10 ms on the exact LIP plant."""
    cfg = MpcConfig()
    mpc = Mpc(cfg)
    s = the_plan.sample(0.0)
    pos, vel = s.com_w[0, :2], s.com_vel_w[0, :2]
    for j in range(200):
        ref = mpc_reference_from_plan(the_plan, 0.01 * j, cfg.problem)
        sol = mpc.solve(pos, vel, ref)
        assert not sol.fallback and sol.zmp_margin_m.min() >= -1e-6
        assert np.linalg.norm(pos - ref.com_pos_w[0]) < 0.05
        pos, vel, _ = lip_flow(pos, vel, sol.zmp[0], sol.omega_rps[0], 0.01)


def test_reused_knot_rows_match_a_fresh_sample(the_plan: Plan) -> None:
    """Consecutive calls reuse the grid knots' rows; each reference still equals the plan sampled at its
    knots (fields of sample_with_halfplanes, normalised) to rounding, and is read-only."""
    from controller.mpc.from_plan import _reference_from_sample

    cfg = MpcConfig()
    for t in np.arange(0.0, the_plan.t_end_s + 0.3, 0.01):
        ref = mpc_reference_from_plan(the_plan, t, cfg.problem, ground_z_m=0.02)
        fresh = _reference_from_sample(the_plan, ref.t_s, cfg.problem, None, 0.02)
        for name in ("t_s", "com_pos_w", "com_vel_w", "zmp_w", "com_z_m", "com_z_ddot_mps2", "support_a",
                     "support_b", "bos_a", "bos_b"):
            got, want = getattr(ref, name), getattr(fresh, name)
            assert got.shape == want.shape and not got.flags.writeable
            np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12, err_msg=name)
        assert ref.build_time_us > 0.0


def test_sample_com_zmp_is_the_sample_without_the_feet(the_plan: Plan) -> None:
    rng = np.random.default_rng(3)
    for t in (rng.uniform(-0.5, the_plan.t_end_s + 0.5, 40), np.sort(rng.uniform(1.0, 1.3, 7)), 1.234):
        s, lean = the_plan.sample(t), the_plan.sample_com_zmp(t)
        for name in ("t_s", "com_w", "com_vel_w", "com_acc_w", "zmp_ref_w", "phase_index"):
            np.testing.assert_array_equal(getattr(lean, name), getattr(s, name), err_msg=name)
    sup_a, sup_b, bos_a, bos_b = the_plan.phase_halfplanes(n_support_rows=8, n_bos_rows=4)
    ph = s.phase_index
    _, a, b, c, d = the_plan.sample_with_halfplanes(1.234, n_support_rows=8, n_bos_rows=4)
    for got, want in ((sup_a[ph], a), (sup_b[ph], b), (bos_a[ph], c), (bos_b[ph], d)):
        np.testing.assert_array_equal(got, want)


def test_invalid_plan_sample_raises_named_error(the_plan: Plan) -> None:
    """A ground above the CoM gives heights <= 0: the checked construction names com_z_m."""
    from reference.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="com_z_m"):
        mpc_reference_from_plan(the_plan, 0.5, MpcProblemConfig(), ground_z_m=5.0)
    with pytest.raises(InvalidParameterError, match="com_z_m"):
        mpc_reference_from_plan(the_plan, 0.5, MpcProblemConfig(), ground_z_m=float("nan"))
    with pytest.raises(InvalidParameterError, match="MpcProblemConfig") as err:
        mpc_reference_from_plan(the_plan, 0.5, MpcConfig())  # the whole config, not its problem part
    assert err.value.name == "config"


def _replan_of(base: Plan, shift_xy: tuple[float, float] = (0.03, 0.02)) -> tuple[Plan, float]:
    """``base`` with its fourth footstep moved by ``shift_xy`` [m] at mid-swing, and the re-plan time [s]."""
    from reference import replan_steps

    fs = base.footsteps[3]
    t_s = 0.5 * (fs.t_liftoff_s + fs.t_touchdown_s)
    return replan_steps(base, {3: fs.position_w[:2] + np.array(shift_xy)}, t_s=t_s), t_s


def test_phase_rows_of_a_replan_are_its_full_tables_bit_for_bit() -> None:
    """A re-plan's per-phase rows (``Plan.phase_halfplanes_of``, built lazily through the memo it shares
    with the plan it came from, whose tables were all built) are exactly the rows of the same re-plan of an
    untouched plan, built at once; and the BoS rows are those of ``bos_halfplanes_from_cops`` on its CoPs."""
    from reference.bos import bos_halfplanes_from_cops
    from reference.errors import InvalidParameterError

    used = plan(GaitRequest(), WalkerGeometry())
    used.phase_halfplanes(n_support_rows=8, n_bos_rows=4)  # fills the memo the re-plan shares
    lazy, _ = _replan_of(used)
    full, _ = _replan_of(plan(GaitRequest(), WalkerGeometry()))
    tables = full.phase_halfplanes(n_support_rows=8, n_bos_rows=4)
    n_phases = len(full.phases)
    for idx in (np.arange(n_phases), np.array([n_phases - 1, 2, 2, 7]), np.zeros(0, dtype=int)):
        rows = lazy.phase_halfplanes_of(idx, n_support_rows=8, n_bos_rows=4)
        for got, want in zip(rows, tables, strict=True):
            np.testing.assert_array_equal(got, want[idx])
    pt = full.phase_table
    direct = bos_halfplanes_from_cops(pt.cop_left, pt.cop_right, full.bos_params, 4)
    np.testing.assert_array_equal(tables[2], direct[0])
    np.testing.assert_array_equal(tables[3], direct[1])
    with pytest.raises(InvalidParameterError, match="phases"):
        lazy.phase_halfplanes_of([n_phases], n_support_rows=8, n_bos_rows=4)


def test_references_of_a_replan_match_its_checked_construction() -> None:
    """After a re-plan the MPC reference builds only the phases its horizons reach; each reference still
    equals the checked construction from ``sample_with_halfplanes`` at its knots to rounding, with step
    adaptation its footsteps too; a footstep reference is shared by the calls with the same footsteps."""
    from controller.mpc import StepAdaptation
    from controller.mpc.from_plan import _reference_from_sample
    from reference import StepLimits

    base = plan(GaitRequest(), WalkerGeometry())
    limits = StepLimits(max_forward_m=0.4, max_backward_m=0.2, min_width_m=0.1, max_width_m=0.45)
    cfg = MpcProblemConfig(step_adaptation=StepAdaptation(limits=limits))
    new, t_s = _replan_of(base)
    seen = {}
    for t in np.arange(t_s, new.t_end_s + 0.3, 0.01):
        ref = mpc_reference_from_plan(new, t, cfg)
        fresh = _reference_from_sample(new, ref.t_s, cfg, None, 0.0, ref.footsteps)
        for name in ("t_s", "com_pos_w", "com_vel_w", "zmp_w", "com_z_m", "com_z_ddot_mps2", "support_a",
                     "support_b", "bos_a", "bos_b"):
            np.testing.assert_allclose(getattr(ref, name), getattr(fresh, name), rtol=0.0, atol=1e-12,
                                       err_msg=name)
        fs = ref.footsteps
        i = fs.indices[0] if fs.indices else len(new.footsteps)
        assert seen.setdefault(fs.indices, fs) is fs  # built once per cut
        np.testing.assert_array_equal(fs.xy_w, np.reshape([new.footsteps[j].position_w[:2]
                                                           for j in fs.indices], (-1, 2)))
        assert all(new.footsteps[j].t_touchdown_s <= t for j in range(i))
    assert len(seen) > 5
