"""End to end: ``saddlewalk walk --steps 4`` in MuJoCo, and the CLI's error paths (exit code 2)."""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from controller.cli import EXIT_BAD_ARGS, EXIT_OK, main, push_force_from_args
from controller.walk.log import LOG_FIELDS
from reference import InvalidParameterError

SUMMARY_KEYS = ("fell", "steps_completed", "distance_m", "planned_distance_m", "final_position_error_m",
                "com_rms_error_m", "min_mos_m", "max_foot_slip_m", "mpc_median_us", "mpc_p99_us",
                "wbc_median_us", "wbc_p99_us", "real_time_factor")


@pytest.fixture(scope="module")
def walk4(tmp_path_factory):
    """``saddlewalk walk --steps 4`` through the CLI's ``main`` in this process (the exit code it returns
    and what it prints). The installed console script in a process of its own is run by
    tests/test_walk_failures.py (its exit code and files on SIGINT and SIGTERM) and by
    test_the_console_script_exits_2_naming_the_flag; a
    process here would only add a fresh interpreter's imports and kernel loads (about 3 s of CPU)."""
    out = tmp_path_factory.mktemp("walk4")
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["walk", "--steps", "4", "--out", str(out)])
    assert "summary" in stdout.getvalue(), stderr.getvalue()[-2000:]
    return code, out, stdout.getvalue()


def _refuse(name: str) -> None:
    raise ValueError(f"non-strict JSON constant {name}")


@pytest.mark.slow
def test_walk_four_steps_does_not_fall(walk4):
    code, out, stdout = walk4
    assert code == EXIT_OK
    assert stdout.count("step ") >= 4  # a progress line per step
    summary = json.loads((out / "summary.json").read_text(), parse_constant=_refuse)  # strict JSON
    for key in SUMMARY_KEYS:
        assert key in summary
    assert summary["fell"] is False and summary["status"] == "completed" and summary["stop_reason"] == ""
    assert summary["files"] == ["log.npz", "replay.html", "summary.json", "walk.png"]
    assert summary["steps_completed"] == 4
    # The plan's final CoM is reached within 5 cm (the walking issue's full-run bound is 10 cm).
    assert summary["final_position_error_m"] < 0.05
    assert abs(summary["distance_m"] - summary["planned_distance_m"]) < 0.05
    # Feet do not slide: < 1 cm per stance (Coulomb friction 1.0 in MuJoCo vs 0.5 assumed by the WBC).
    assert summary["max_foot_slip_m"] < 0.01
    assert summary["mpc_fallbacks"] == 0  # every MPC solve succeeded (violations are soft and reported)
    # Between the second touchdown and the last lift-off the CoM moves at the requested 0.4 m/s (+-15 %:
    # the window holds a start-up transient of the MPC's CoM, which leads or lags the plan's by ~1 cm).
    assert abs(summary["steady_speed_mps"] - 0.4) < 0.06


def test_walk_log_is_well_formed(walk4):
    _, out, _ = walk4
    log = np.load(out / "log.npz")
    n = log["t_s"].shape[0]
    assert n > 1000
    for name in LOG_FIELDS:
        assert log[name].shape[0] == n
    # Measured arrays are finite every tick; time advances by the physics step.
    for name in ("q", "v", "com_w", "tau", "wrench_left_w", "wrench_right_w", "mos_m"):
        assert np.all(np.isfinite(log[name])), name
    np.testing.assert_allclose(np.diff(log["t_s"]), 1e-3, atol=1e-12)
    # Unit base quaternion (Pinocchio xyzw) in every logged configuration.
    np.testing.assert_allclose(np.linalg.norm(log["q"][:, 3:7], axis=1), 1.0, atol=1e-6)
    # The soles carry the weight: the mean total normal force over the walk is m g within 5 %.
    fz = log["wrench_left_w"][:, 2] + log["wrench_right_w"][:, 2]
    from robots import load_robot

    mg = load_robot("talos").mass_kg * 9.81
    assert abs(fz.mean() - mg) < 0.05 * mg
    assert log["footsteps"].shape == (4, 7)


def test_walk_plot_and_replay_exist(walk4):
    _, out, _ = walk4
    png = (out / "walk.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    html = (out / "replay.html").read_text()
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:2000].lower()
    assert "animation" in html.lower()


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["walk", "--speed", "-0.4"], "invalid --speed -0.4 (speed_mps)"),
        (["walk", "--speed", "nan"], "--speed"),
        (["walk", "--step-width", "0"], "--step-width"),
        (["walk", "--robot", "nao_v9"], "invalid --robot 'nao_v9'"),
        (["walk", "--constraints", "bogus"], "--constraints 'bogus'"),
        (["walk", "--push-force", "1,2"], "--push-force"),
        (["walk", "--mass-scale", "-1"], "--mass-scale"),
        (["walk", "--noise", "nan"], "--noise"),
        (["walk", "--seed", "-1", "--noise", "0.001"], "--seed"),
        (["walk", "--step-width", "0.01"], "--step-width"),  # soles would overlap
        (["walk", "--step-width", "1.0"], "invalid --step-width 1.0"),  # the sway, not the speed (issue 14)
        (["walk", "--step-length", "2"], "invalid --step-length 2.0"),  # legs cannot reach: no GeometryError
        (["walk", "--speed", "5", "--steps", "2"], "--speed"),  # CoM would have to fall faster than g
        (["walk", "--push-force", "50", "--push-duration", "-1"], "--push-duration"),
        (["walk", "--push-force", "50", "--push-time", "100"], "--push-time"),  # after the walk ends
        (["walk", "--wbc-period", "0.0015"], "--wbc-period"),
        (["walk", "--wbc-period", "1"], "--wbc-period"),  # slower than the MPC
        (["walk", "--mos-margin", "1"], "--mos-margin"),  # leaves no BoS
        (["walk", "--steps", "20000"], "--steps"),  # over the log's memory budget
        (["walk", "--ramp-steps", "0"], "invalid --ramp-steps 0"),
        (["walk", "--swing-law", "spline"], "invalid --swing-law 'spline'"),
        (["walk", "--set", "mpc.problem.bogus=1"], "mpc.problem.constraint_set, mpc.problem.dt_s"),
        (["walk", "--set", "gait.speed_mps=-0.4"], "invalid --set gait.speed_mps -0.4: expected a number"),
        (["walk", "--set", "robot=g1"], "expected --robot to choose it"),
        (["walk", "--bos-p", "0.5"], "invalid --bos-p 0.5: expected an exponent >= 1"),
        (["walk", "--bos-p", "nan"], "invalid --bos-p nan"),
        (["walk", "--bos-p", "1", "--step-adaptation", "--set", "mpc.problem.n_bos_rows=12"], "n_bos_rows"),
        (["walk", "--step-adaptation", "--set", "mpc.problem.step_adaptation.mos_moves_footsteps=sometimes"],
         "invalid --set mpc.problem.step_adaptation.mos_moves_footsteps 'sometimes'"),
    ],
)
def test_bad_arguments_exit_2_naming_the_flag(argv, needle, capsys, tmp_path):
    code = main([*argv, "--out", str(tmp_path)])
    assert code == EXIT_BAD_ARGS
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_the_console_script_exits_2_naming_the_flag():
    """The installed ``saddlewalk`` (or ``python -m controller``) in a process of its own: the process's exit
    status is the CLI's code for bad input, and stderr names the flag, without a traceback."""
    script = Path(sys.executable).with_name("saddlewalk")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "controller"]
    proc = subprocess.run([*cmd, "walk", "--speed", "-0.4", "--steps", "4"], capture_output=True, text=True,
                          timeout=300, check=False)
    assert proc.returncode == EXIT_BAD_ARGS, proc.stderr[-2000:]
    assert "invalid --speed -0.4 (speed_mps)" in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stdout == ""


def test_argparse_errors_exit_2():
    with pytest.raises(SystemExit) as err:
        main(["walk", "--steps", "four"])
    assert err.value.code == 2


def test_push_force_parsing():
    assert push_force_from_args(None, "0,1,0") == (0.0, 0.0, 0.0)
    assert push_force_from_args("10,0,-5", "0,1,0") == (10.0, 0.0, -5.0)
    np.testing.assert_allclose(push_force_from_args("50", "0,3,4"), (0.0, 30.0, 40.0))
    with pytest.raises(InvalidParameterError, match="push-direction"):
        push_force_from_args("50", "0,0,0")


def test_set_overrides_any_field_after_the_flags():
    """``saddlewalk walk --set PATH=VALUE``: the dotted field is set on the config the flags built (a field
    the flags also set takes the --set value; fields derived from it, the step length from the speed,
    follow)."""
    from controller.cli import _config_from_args, build_parser

    args = build_parser().parse_args(["walk", "--speed", "0.4", "--step-adaptation",
                                      "--set", "gait.speed_mps=0.6",
                                      "--set", "mpc.problem.step_adaptation.mos_moves_footsteps=once_pushed"])
    cfg, _ = _config_from_args(args)
    assert cfg.gait.speed_mps == 0.6
    assert cfg.gait.step_length_m == pytest.approx(0.6 / cfg.gait.cadence_sps, rel=1e-12)
    assert cfg.mpc.problem.step_adaptation.mos_moves_footsteps == "once_pushed"
    assert cfg.step_adaptation


def test_bos_p_gives_the_robots_bos_with_that_exponent():
    """``--bos-p``: the robot's BoS (a = e = d_h / 2 of its sole, 5.25 cm for Talos; with step adaptation its
    soles less 1 cm too, the hull) with that exponent; without it the walk takes the robot's
    (``RobotConfig.bos_p``); a diamond keeps 4 MPC rows, the hull has 6 whatever p."""
    from controller.cli import _config_from_args, build_parser
    from controller.walk.build import plan_walk

    parser = build_parser()
    cfg, robot = _config_from_args(parser.parse_args(["walk", "--bos-p", "1"]))
    assert cfg.bos.p == 1.0 and not cfg.bos.has_soles
    assert (cfg.bos.a_m, cfg.bos.e_m) == (pytest.approx(0.0525, abs=1e-9), pytest.approx(0.0525, abs=1e-9))
    assert plan_walk(cfg, robot).config.mpc.problem.n_bos_rows == 4
    for argv in (["walk", "--bos-p", "1", "--step-adaptation"], ["walk", "--bos-p", "1", "--set",
                                                                  "step_adaptation=true"]):
        cfg, _ = _config_from_args(parser.parse_args(argv))
        assert (cfg.bos.sole_length_m, cfg.bos.sole_width_m) == (pytest.approx(0.19, abs=1e-9),
                                                                 pytest.approx(0.11, abs=1e-9))
        assert plan_walk(cfg, robot).config.mpc.problem.n_bos_rows == 6
    cfg, _ = _config_from_args(parser.parse_args(["walk", "--bos-p", "2", "--set", "bos.e_m=0.03"]))
    assert (cfg.bos.p, cfg.bos.e_m) == (2.0, 0.03)  # --set comes after the other flags
    cfg, _ = _config_from_args(parser.parse_args(["walk"]))
    assert cfg.bos is None
    planned = plan_walk(cfg, robot)
    assert planned.bos.p == 2.0 and planned.config.mpc.problem.n_bos_rows == 8
