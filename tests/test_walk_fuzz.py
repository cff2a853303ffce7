"""Fuzzing the CLI and WalkConfig (hypothesis, derandomized in CI): every case either passes its checks or
is refused naming the flag (CLI, exit 2) or the field (API); none gives a traceback. The CLI cases run
with ``--check``: everything a walk checks before its simulation (arguments, configuration, the plan's
feasibility, the memory budget, --out), so each costs milliseconds."""

from __future__ import annotations

import contextlib
import io
import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from controller.cli import EXIT_BAD_ARGS, EXIT_OK, main
from controller.mpc import MpcConfig, MpcProblemConfig
from controller.walk import PushConfig, WalkConfig
from reference import GaitRequest, InvalidParameterError
from robots import SimConfig

NASTY_FLOATS = st.one_of(
    st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e300, math.inf, -math.inf, math.nan, 2.0**63]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-2.0, 2.0),
)
NUMBER_TEXT = NASTY_FLOATS.map(repr) | st.text(alphabet="0123456789.,-+eEnaif ", max_size=8)

FLOAT_FLAGS = ("--speed", "--step-length", "--step-width", "--double-support", "--turn-rate",
               "--lateral-speed", "--mos-margin", "--push-time", "--push-duration", "--noise",
               "--mass-scale", "--friction", "--wbc-period")
INT_FLAGS = ("--steps", "--seed", "--max-held-wbc-ticks")

FLAG_VALUE = st.one_of(
    st.tuples(st.sampled_from(FLOAT_FLAGS), NUMBER_TEXT),
    st.tuples(st.sampled_from(INT_FLAGS),
              st.one_of(st.integers(-5, 10**30).map(str), st.sampled_from(["four", "1.5", "", "-0"]))),
    st.tuples(st.just("--robot"), st.sampled_from(["talos", "talos_legs", "nao_v9", "", "TALOS"])),
    st.tuples(st.just("--constraints"), st.sampled_from(["none", "zmp", "zmp+mos", "bogus", ""])),
    st.tuples(st.just("--push-force"), st.one_of(NUMBER_TEXT, st.tuples(NUMBER_TEXT, NUMBER_TEXT, NUMBER_TEXT)
                                                 .map(",".join))),
    st.tuples(st.just("--push-direction"), st.tuples(NUMBER_TEXT, NUMBER_TEXT, NUMBER_TEXT).map(",".join)),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(flags=st.lists(FLAG_VALUE, min_size=1, max_size=4, unique_by=lambda fv: fv[0]))
def test_cli_runs_or_exits_2_naming_a_flag(flags, tmp_path):
    argv = ["walk", "--check", "--out", str(tmp_path / "out")]
    for flag, value in flags:
        argv += [flag, value]
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exit_:  # argparse's own syntax errors
            code = exit_.code
    text = err.getvalue()
    assert "Traceback" not in text, (argv, text)
    assert code in (EXIT_OK, EXIT_BAD_ARGS), (argv, code, text)
    if code == EXIT_BAD_ARGS:
        named = [flag for flag, _ in flags if flag in text]
        assert named, (argv, text)


FIELD_VALUES = st.one_of(NASTY_FLOATS, st.integers(-3, 10**12), st.none(), st.booleans(), st.text(max_size=4))


@settings(max_examples=300, deadline=None)
@given(field=st.sampled_from(["robot", "gait", "mpc", "wbc", "sim", "push", "bos", "mpc_period_s",
                              "wbc_period_s", "settle_s", "tail_s", "min_base_height_m",
                              "max_held_wbc_ticks", "max_log_mib"]),
       value=FIELD_VALUES)
def test_walk_config_accepts_or_names_the_field(field, value):
    try:
        WalkConfig(**{field: value})
    except InvalidParameterError as err:
        # the field itself, or (for a long settle / tail) the steps whose log would not fit the budget
        assert err.name in (field, "n_steps", "settle_s"), (field, value, err)


@settings(max_examples=100, deadline=None)
@given(gait=st.builds(GaitRequest, n_steps=st.integers(2, 40), speed_mps=st.floats(0.05, 1.0)),
       margin=NASTY_FLOATS, push_start=NASTY_FLOATS)
def test_walk_config_of_valid_parts_checks_how_they_combine(gait, margin, push_start):
    try:
        mpc = MpcConfig(problem=MpcProblemConfig(mos_margin_m=margin))
        push = PushConfig(force_w=(0.0, 10.0, 0.0), start_s=push_start)
    except InvalidParameterError:
        return  # refused by the part itself (tested with the part)
    try:
        cfg = WalkConfig(gait=gait, mpc=mpc, push=push, sim=SimConfig())
    except InvalidParameterError as err:
        assert err.name in ("start_s", "n_steps"), err
        if err.name == "start_s":
            assert push_start >= WalkConfig(gait=gait).walk_duration_s
        return
    assert push_start < cfg.walk_duration_s
