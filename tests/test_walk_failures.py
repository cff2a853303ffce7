"""A walk that breaks loses nothing: every way a run can stop leaves a loadable log, a strict-JSON
``summary.json`` with its status and reason, and the documented exit code; the output folder is checked
before anything runs. Faults are injected (monkeypatched components), so each run stops within a second
of simulated time."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import controller.walk
from controller.cli import (
    EXIT_CONTROLLER_FAILURE,
    EXIT_DIVERGED,
    EXIT_INTERRUPTED,
    EXIT_OUTPUT_ERROR,
    main,
)
from controller.mpc import Mpc
from controller.walk import OutputError, prepare_output_dir
from controller.wbc import Wbc
from robots import RobotState, Sim

#: A tiny walk: two steps, no replay, no progress lines.
TINY = ["walk", "--steps", "2", "--no-replay", "--quiet"]
FAULT_TIME_S = 0.05


def _strict_json(path: Path) -> dict:
    def refuse(name: str) -> None:
        raise ValueError(f"non-strict JSON constant {name}")

    return json.loads(path.read_text(), parse_constant=refuse)


def _check_partial_outputs(out: Path, status: str) -> dict:
    summary = _strict_json(out / "summary.json")
    assert summary["status"] == status
    assert summary["stop_reason"]
    log = np.load(out / "log.npz")
    n = log["t_s"].shape[0]
    assert summary["ticks_completed"] == n
    assert all(log[name].shape[0] == n for name in ("q", "v", "tau", "com_w", "mos_m"))
    assert np.all(np.isfinite(log["q"])) and np.all(np.isfinite(log["tau"]))  # completed ticks only
    assert summary["final_position_error_m"] is None  # a partial walk has no final error: null, not NaN
    assert not list(out.glob(".*tmp-*")), "temporary files left behind"
    assert set(summary["files"]) >= {"log.npz", "summary.json"}
    return summary


@pytest.mark.slow
def test_a_non_finite_measured_state_stops_as_diverged_with_its_log(tmp_path, monkeypatch, capsys):
    real_state = Sim.state

    def nan_after_fault(self) -> RobotState:
        s = real_state(self)
        if s.t_s < FAULT_TIME_S:
            return s
        return RobotState(s.t_s, np.full_like(s.q, np.nan), s.v, s.left_wrench, s.right_wrench,
                          s.other_contacts)

    monkeypatch.setattr(Sim, "state", nan_after_fault)
    code = main([*TINY, "--out", str(tmp_path)])
    assert code == EXIT_DIVERGED
    summary = _check_partial_outputs(tmp_path, "diverged")
    assert "non-finite" in summary["stop_reason"]
    assert summary["ticks_completed"] == round(FAULT_TIME_S / 1e-3)  # every tick before the fault
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.slow
def test_an_mpc_exception_stops_as_controller_error_with_its_log(tmp_path, monkeypatch, capsys):
    real_solve = Mpc.solve
    calls = []

    def failing_solve(self, *args, **kwargs):
        calls.append(1)
        if len(calls) > 5:
            raise RuntimeError("injected MPC fault")
        return real_solve(self, *args, **kwargs)

    monkeypatch.setattr(Mpc, "solve", failing_solve)
    code = main([*TINY, "--out", str(tmp_path)])
    assert code == EXIT_CONTROLLER_FAILURE
    summary = _check_partial_outputs(tmp_path, "controller_error")
    assert summary["stop_reason"] == "MPC: RuntimeError: injected MPC fault"
    assert summary["ticks_completed"] == 50  # five MPC periods of 10 ticks
    err = capsys.readouterr().err
    assert "injected MPC fault" in err and "Traceback" not in err
    calls[:] = [1] * 5  # the very first solve fails: nothing completed, the files still say so
    code = main([*TINY, "--out", str(tmp_path), "--debug"])
    assert code == EXIT_CONTROLLER_FAILURE
    assert "Traceback" in capsys.readouterr().err  # --debug shows it
    summary = _check_partial_outputs(tmp_path, "controller_error")
    assert summary["ticks_completed"] == 0 and summary["steps_completed"] == 0


@pytest.mark.slow
def test_a_physics_divergence_stops_as_diverged_with_its_log(tmp_path, capsys):
    code = main([*TINY, "--out", str(tmp_path), "--push-force", "1e9", "--push-time", str(FAULT_TIME_S)])
    assert code == EXIT_DIVERGED
    summary = _check_partial_outputs(tmp_path, "diverged")
    assert "MuJoCo simulation diverged" in summary["stop_reason"]
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.slow
def test_held_whole_body_commands_are_reported_once_and_stop_the_walk(tmp_path, monkeypatch, capsys):
    real_step = Wbc.step

    def held_after_fault(self, state, ref):
        cmd = real_step(self, state, ref)
        return replace(cmd, ok=False) if state.t_s >= FAULT_TIME_S else cmd

    monkeypatch.setattr(Wbc, "step", held_after_fault)
    code = main([*TINY, "--out", str(tmp_path), "--max-held-wbc-ticks", "20"])
    assert code == EXIT_CONTROLLER_FAILURE
    summary = _check_partial_outputs(tmp_path, "controller_error")
    assert "20 solves in a row" in summary["stop_reason"]
    assert summary["wbc_failures"] == 19  # the 20th held command stops the walk before its physics step
    notices = [line for line in capsys.readouterr().err.splitlines() if "holding its last good" in line]
    # once at the first held command, once more (the count) at the end: rate-limited, not 20 lines
    assert len(notices) == 2, notices
    assert "1 in a row" in notices[0] and "19 more" in notices[1]


def test_an_unusable_out_fails_with_exit_5_before_anything_is_built(tmp_path, monkeypatch, capsys):
    def never(*_a, **_k):
        raise AssertionError("the walk was built")

    monkeypatch.setattr(controller.walk, "build_walk", never)
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    for out in (a_file, a_file / "below_a_file"):
        assert main([*TINY, "--out", str(out)]) == EXIT_OUTPUT_ERROR
        err = capsys.readouterr().err
        assert str(a_file) in err and "--out" in err and "Traceback" not in err
    taken = tmp_path / "taken"
    (taken / "walk.png").mkdir(parents=True)
    assert main([*TINY, "--out", str(taken)]) == EXIT_OUTPUT_ERROR
    assert "walk.png" in capsys.readouterr().err


def test_prepare_output_dir_removes_an_older_run_and_our_temporary_files(tmp_path):
    for name in ("log.npz", "summary.json", "walk.png", "replay.html", ".log.tmp-123.npz", "notes.txt"):
        (tmp_path / name).write_text("old")
    assert prepare_output_dir(tmp_path) == tmp_path
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]  # the user's own file stays
    with pytest.raises(OutputError, match="existing file"):
        prepare_output_dir(tmp_path / "notes.txt")
    made = prepare_output_dir(tmp_path / "new" / "deeper")
    assert made.is_dir() and not list(made.iterdir())


#: Runs argv[1:] with SIGINT at its default action: a process started with SIGINT ignored (a background
#: job of a non-interactive shell, e.g. ``make test &``) passes that on to its children, and a Python started
#: so keeps ignoring it (it installs its KeyboardInterrupt handler only over the default action), as a
#: background job should; the test needs a walk that Ctrl-C reaches, wherever the suite was started from.
_SIGINT_DEFAULT = ("import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
                   "os.execv(sys.argv[1], sys.argv[1:])")


def _console_command() -> list[str]:
    script = Path(sys.executable).with_name("saddlewalk")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "controller"]
    return [sys.executable, "-c", _SIGINT_DEFAULT, *command]


@pytest.mark.slow
@pytest.mark.parametrize("sig, reason", [(signal.SIGINT, "SIGINT"), (signal.SIGTERM, "SIGTERM")])
def test_a_signal_to_a_running_walk_leaves_a_loadable_partial_log(sig, reason, tmp_path):
    """The walk is signalled after its first step line (the loop is running), in its own process (SIGINT
    at its default action: :data:`_SIGINT_DEFAULT`). The whole-body QP every 2 ms halves the walk's cost
    here; its OSQP solves still catch SIGINT for their length (``reference.errors.raise_if_interrupted``
    gives it back)."""
    proc = subprocess.Popen([*_console_command(), "walk", "--steps", "20", "--wbc-period", "0.002",
                             "--no-replay", "--out", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stdout:
            if line.startswith("step "):
                break
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == EXIT_INTERRUPTED, err[-2000:]
    assert "Traceback" not in err
    summary = _check_partial_outputs(tmp_path, "interrupted")
    assert reason in summary["stop_reason"]
    assert summary["steps_completed"] >= 1 and summary["steps_completed"] < 20
