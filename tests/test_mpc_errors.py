"""Bad configuration and bad input raise InvalidParameterError naming the value; exports are complete."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from lip_gait import LipGait

import controller.mpc as mpc_module
from controller.mpc import Mpc, MpcConfig, MpcProblemConfig, MpcReference, MpcSolverConfig, knot_times
from reference.constants import GRAVITY_MPS2
from reference.errors import InvalidParameterError

GAIT = LipGait(step_width_m=0.16, sole_width_m=0.13, bos_a_m=0.1, bos_e_m=0.15)
PROBLEM_FIELDS = {f.name for f in dataclasses.fields(MpcProblemConfig)}


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("dt_s", math.nan),
        ("dt_s", 0.0),
        ("dt_s", -0.1),
        ("horizon_knots", 0),
        ("horizon_knots", 2.5),
        ("constraint_set", "zmp+banana"),
        ("knot_alignment", "sideways"),
        ("backend", "cplex"),
        ("mos_margin_m", -0.01),
        ("mos_margin_m", math.inf),
        ("w_com_pos", math.nan),
        ("slack_weight_mos", -1.0),
        ("min_first_interval_s", 0.2),
        ("polish", 1),
        ("active_set_max_changes", -1),
        ("active_set_max_changes", True),
        ("cold_start_max_changes", -2),
        ("sparse_above_knots", 0),
        ("formulation", "dense"),
    ],
)
def test_bad_config_names_the_value(field: str, value: object) -> None:
    with pytest.raises(InvalidParameterError) as err:
        part = MpcProblemConfig if field in PROBLEM_FIELDS else MpcSolverConfig
        part(**{field: value})
    assert err.value.name == field
    assert err.value.value is value or (isinstance(value, float) and math.isnan(value))


def test_bad_solve_input_is_rejected_before_the_solver() -> None:
    cfg = MpcConfig(problem=MpcProblemConfig(horizon_knots=8))
    mpc = Mpc(cfg)
    ref = GAIT.mpc_reference(0.3, cfg.problem)
    with pytest.raises(InvalidParameterError, match="com_pos_w"):
        mpc.solve(np.array([np.nan, 0.0]), np.zeros(2), ref)
    with pytest.raises(InvalidParameterError, match="com_vel_w"):
        mpc.solve(np.zeros(2), np.zeros(3), ref)
    with pytest.raises(InvalidParameterError, match="mos_margin_m"):
        mpc.solve(np.zeros(2), np.zeros(2), ref, mos_margin_m=-0.1)
    with pytest.raises(InvalidParameterError, match="t_s"):
        mpc.solve(np.zeros(2), np.zeros(2), GAIT.mpc_reference(0.3, MpcProblemConfig()))
    with pytest.raises(InvalidParameterError, match="bos_a"):
        six_rows = dataclasses.replace(cfg.problem, n_bos_rows=6)
        mpc.solve(np.zeros(2), np.zeros(2), GAIT.mpc_reference(0.3, six_rows))


def test_bad_reference_is_rejected() -> None:
    ref = GAIT.mpc_reference(0.0, MpcProblemConfig(horizon_knots=4))
    fields = {f.name: getattr(ref, f.name) for f in dataclasses.fields(ref)}
    bad = {
        "t_s": fields["t_s"][::-1],
        "com_z_m": -fields["com_z_m"],
        "com_pos_w": fields["com_pos_w"][:, :1],
        "zmp_w": np.where(np.eye(5, 2) > 0, np.nan, fields["zmp_w"]),
        "support_a": 0.0 * fields["support_a"],
    }
    for name, value in bad.items():
        with pytest.raises(InvalidParameterError) as err:
            MpcReference(**{**fields, name: value})
        assert err.value.name == name
    with pytest.raises(InvalidParameterError, match="com_z_ddot_mps2"):
        MpcReference(**{**fields, "com_z_ddot_mps2": np.full(5, -20.0)}).omega_rps(GRAVITY_MPS2)


def test_knot_times() -> None:
    grid = knot_times(0.234, MpcProblemConfig())
    assert grid[0] == 0.234 and grid[1] == pytest.approx(0.3) and np.allclose(np.diff(grid[1:]), 0.1)
    near = knot_times(0.298, MpcProblemConfig())  # closer than min_first_interval_s to 0.3
    assert near[1] == pytest.approx(0.4)
    rel = knot_times(0.234, MpcProblemConfig(knot_alignment="relative"))
    np.testing.assert_allclose(rel, 0.234 + 0.1 * np.arange(17))
    with pytest.raises(InvalidParameterError, match="t0_s"):
        knot_times(math.nan, MpcProblemConfig())
    # contact events as knots, the grid point within dt/2 of each taken out; none closer than min_first to t0
    events = np.array([0.2371, 0.425, 0.56, 1.04])
    got = knot_times(0.234, MpcProblemConfig(horizon_knots=8), events)
    np.testing.assert_allclose(got, [0.234, 0.3, 0.425, 0.5, 0.56, 0.7, 0.8, 0.9, 1.04], atol=1e-12)
    assert got[2] == 0.425 and got[8] == 1.04  # exactly the event times
    np.testing.assert_array_equal(knot_times(0.234, MpcProblemConfig(), np.zeros(0)), grid)
    with pytest.raises(InvalidParameterError, match="contact_times_s"):
        knot_times(0.234, MpcProblemConfig(), np.array([0.5, 0.4]))



def _contact_knots_numpy(t0: float, config: MpcProblemConfig, events: np.ndarray) -> np.ndarray:
    """knot_times' "contacts" grid spelt in numpy: the global grid from the first point min_first after
    t0, the points within dt/2 of an event dropped, the events up to the last point kept merged in."""
    dt, k = config.dt_s, config.horizon_knots
    j = math.ceil((t0 + config.min_first_interval_s) / dt - 1e-9)
    grid = dt * (j + np.arange(2 * k + 2))
    window = events[np.searchsorted(events, grid[0] - dt):np.searchsorted(events, grid[-1] + dt)]
    if window.size:
        grid = grid[np.abs(grid[:, None] - window[None, :]).min(axis=1) >= 0.5 * dt - 1e-9 * dt]
    lo = t0 + config.min_first_interval_s - 1e-9 * dt
    return np.concatenate(([t0], np.union1d(grid, window[(window >= lo) & (window <= grid[-1])])[:k]))


def test_contact_knots_are_the_grid_merged_with_the_events_bit_for_bit() -> None:
    """The compiled "contacts" knots equal the numpy spelling of their definition exactly (they are the
    MPC's knot times: a last-bit change would change every walk), on events off the grid, on it (0.1 s
    multiples, which replace their grid point) and repeated; unsorted or non-finite events are refused."""
    rng = np.random.default_rng(7)
    config = MpcProblemConfig()
    for trial in range(200):
        events = np.sort(rng.uniform(0.0, 4.0, rng.integers(1, 40)))
        if trial % 2:
            events = np.sort(np.r_[np.round(events[::2], 1), events[::3]])
        t0 = float(rng.uniform(-0.2, 4.0))
        got = knot_times(t0, config, events)
        assert got.shape == (config.horizon_knots + 1,)
        np.testing.assert_array_equal(got, _contact_knots_numpy(t0, config, events))
    for bad in (np.array([0.5, np.nan]), np.array([[0.5]])):
        with pytest.raises(InvalidParameterError, match="contact_times_s"):
            knot_times(0.234, config, bad)

def test_public_api_is_exported() -> None:
    for name in mpc_module.__all__:
        assert hasattr(mpc_module, name), name
    assert {"Mpc", "MpcConfig", "MpcReference", "MpcSolution", "mpc_reference_from_plan"} <= set(
        mpc_module.__all__
    )
