"""The sweep's driver on a local process pool, with a cheap fake case (tests/study_fakes.py): retries, error
rows, the hard timeout, a killed pool process, resume without repeating finished cases, bisection, rows."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest
import study_fakes as fakes

from controller.study.engines import open_engine
from controller.study.fields import apply_overrides, config_hash, field_names
from controller.study.results import load_cases, load_cells
from controller.study.runner import Bisection, Cell, RunOptions, run_cells
from controller.walk import WalkConfig


@pytest.fixture
def fake_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / "markers"
    folder.mkdir()
    monkeypatch.setenv(fakes.ENV_DIR, str(folder))
    return folder


def _cell(**overrides: object) -> Cell:
    return Cell({}, apply_overrides(WalkConfig(), {"gait.swing_height_m": 0.0, **overrides}))


def _options(**kw: object) -> RunOptions:
    return RunOptions(**{"timeout_s": 60.0, "case_fn": fakes.fake_case, **kw})


def test_failures_are_retried_once_then_recorded_and_a_rerun_skips_finished_cases(fake_dir: Path,
                                                                                  tmp_path: Path) -> None:
    cells = [_cell(**{"gait.speed_mps": 0.3}), _cell(**{"gait.speed_mps": 0.6}),
             _cell(**{"sim.noise_seed": fakes.CRASH_ONCE_SEED}),
             _cell(**{"sim.noise_seed": fakes.CRASH_ALWAYS_SEED})]
    ids = [c.cell_id for c in cells]
    results = tmp_path / "results"
    with open_engine(workers=2) as engine:
        report = run_cells(cells, results, engine, _options(), progress=False)
        assert (report.n_run, report.n_skipped, report.n_fell, report.n_errors) == (4, 0, 1, 1)
        rows = {r["case_id"]: r for r in load_cases(results).to_pylist()}
        assert set(rows) == set(ids)
        ok, fell, crash_once, crash_always = (rows[i] for i in ids)
        assert (ok["status"], ok["fell"], ok["attempts"], ok["survived"]) == ("done", False, 1, True)
        assert (fell["status"], fell["fell"], fell["survived"]) == ("done", True, False)
        assert (crash_once["status"], crash_once["attempts"]) == ("done", 2)
        assert crash_always["status"] == "error" and crash_always["attempts"] == 2
        assert "crash" in crash_always["error"] and "-9" in crash_always["error"]
        assert [len(fakes.runs(i)) for i in ids] == [1, 1, 2, 2]  # only the crashed cases ran again
        again = run_cells(cells, results, engine, _options(), progress=False)
    assert (again.n_run, again.n_skipped) == (1, 3)  # only the error row is run again
    assert [len(fakes.runs(i)) for i in ids] == [1, 1, 2, 4]


def test_a_rerun_under_other_code_runs_its_cases_again(fake_dir: Path, tmp_path: Path) -> None:
    """Rows carry the fingerprint of the code that ran them (``RunOptions.code_version``; default: this
    process', ``controller.study.version.code_version``); a rerun reuses only its own code's rows, runs the
    others again (replacing them: one row per case) and reports how many it did not reuse."""
    cells = [_cell(**{"gait.speed_mps": 0.3}), _cell(**{"gait.speed_mps": 0.5})]
    ids = [c.cell_id for c in cells]
    results = tmp_path / "results"
    with open_engine(workers=1) as engine:
        first = run_cells(cells, results, engine, _options(code_version="a"), progress=False)
        same = run_cells(cells, results, engine, _options(code_version="a"), progress=False)
        other = run_cells(cells, results, engine, _options(code_version="b"), progress=False)
    assert (first.n_run, first.n_skipped, first.n_stale) == (2, 0, 0)
    assert (same.n_run, same.n_skipped, same.n_stale) == (0, 2, 0)
    assert (other.n_run, other.n_skipped, other.n_stale) == (2, 0, 2)
    assert [len(fakes.runs(i)) for i in ids] == [2, 2]
    rows = load_cases(results).to_pylist()
    assert sorted(r["case_id"] for r in rows) == sorted(ids) and {r["code_version"] for r in rows} == {"b"}


def test_the_code_fingerprint_follows_the_source(tmp_path: Path) -> None:
    """``code_version`` hashes the packages' ``.py`` bytes: a copy of the packages gives the same 16 hex
    digits, and one changed byte in one file (a default in the MPC's footstep config) another."""
    import shutil
    import subprocess
    import sys

    import controller

    src = Path(controller.__file__).parent.parent
    for package in ("controller", "reference", "robots"):
        shutil.copytree(src / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__"))
    probe = "from controller.study.version import code_version; print(code_version())"

    def fingerprint(root: Path) -> str:
        env = {**os.environ, "PYTHONPATH": str(root)}
        return subprocess.run([sys.executable, "-c", probe], env=env, cwd=root, check=True, text=True,
                              capture_output=True).stdout.strip()

    from controller.study.version import code_version

    here = code_version()
    assert len(here) == 16 and int(here, 16) >= 0
    assert fingerprint(tmp_path) == here
    footsteps = tmp_path / "controller" / "mpc" / "footsteps.py"
    text = footsteps.read_text()
    assert "w_footstep: float = 10.0" in text
    footsteps.write_text(text.replace("w_footstep: float = 10.0", "w_footstep: float = 10.5"))
    assert fingerprint(tmp_path) != here


def test_a_hung_case_is_killed_at_its_time_limit(fake_dir: Path, tmp_path: Path) -> None:
    cells = [_cell(**{"sim.noise_seed": fakes.HANG_SEED}), _cell()]
    with open_engine(workers=2) as engine:
        # a limit of 2 + 1 s: far below the hung fake's hour, far above what the quick fake needs (fork, an
        # import, a file) even on a machine several times slower than ours
        options = _options(timeout_s=2.0, kill_grace_s=1.0, retries=0)
        report = run_cells(cells, tmp_path / "r", engine, options, progress=False)
    rows = {r["case_id"]: r for r in load_cases(tmp_path / "r").to_pylist()}
    hung = rows[cells[0].cell_id]
    assert hung["status"] == "error" and hung["error"].startswith("timeout")
    assert hung["case_wall_s"] < 60  # killed after 2 + 1 s, not after the fake's hour
    assert rows[cells[1].cell_id]["status"] == "done" and report.n_errors == 1


@pytest.mark.slow
def test_a_killed_pool_process_loses_only_the_cases_in_flight(fake_dir: Path, tmp_path: Path) -> None:
    cells = [_cell(**{"gait.swing_height_m": 0.05, "sim.noise_seed": i}) for i in range(6)]
    killed: list[int] = []

    with open_engine(workers=2) as engine:
        def kill_a_pool_process(_row: dict) -> None:
            if not killed:  # after the first finished case, while others run
                pid = next(iter(engine.executor._processes))  # the pool's own processes (a test may look)
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)

        report = run_cells(cells, tmp_path / "r", engine, _options(), progress=False,
                           on_row=kill_a_pool_process)
    rows = load_cases(tmp_path / "r").to_pylist()
    assert killed and len(rows) == 6 and report.n_errors == 0
    assert all(r["status"] == "done" for r in rows)
    repeated = [r for r in rows if r["attempts"] > 1]
    assert len(repeated) <= 2  # at most the cases in flight on the broken pool (2 workers)
    # the others ran once; a repeated one may have finished twice (its orphaned process ran on)
    assert all(len(fakes.runs(r["case_id"])) == 1 for r in rows if r["attempts"] == 1)


def test_bisection_finds_the_survival_threshold(fake_dir: Path, tmp_path: Path) -> None:
    base = apply_overrides(WalkConfig(), {"gait.swing_height_m": 0.0})

    def config_at(force_n: float) -> WalkConfig:
        return apply_overrides(base, {"push.force_w": [0.0, force_n, 0.0]})

    cell = Cell({"what": "lateral"}, bisection=Bisection("push.force_w", 0.0, 400.0, 2.0, config_at))
    with open_engine(workers=1) as engine:
        report = run_cells([cell], tmp_path / "r", engine, _options(), progress=False)
    (summary,) = report.cells
    assert summary["bisect_survived"] <= fakes.FATAL_PUSH_N < summary["bisect_fell"]
    assert summary["bisect_fell"] - summary["bisect_survived"] <= 2.0
    assert summary["n_walks"] == cell.bisection.iterations == 8  # 400 / 2**8 < 2 N
    assert load_cells(tmp_path / "r").to_pylist()[0]["bisect_survived"] == summary["bisect_survived"]
    probes = load_cases(tmp_path / "r").to_pylist()
    assert sorted(r["bisect_iteration"] for r in probes) == list(range(8))
    assert all(r["survived"] == (r["bisect_value"] <= fakes.FATAL_PUSH_N) for r in probes)


def test_rows_hold_every_config_field_summary_key_and_run_facts(fake_dir: Path, tmp_path: Path) -> None:
    cell = _cell(**{"mpc.problem.mos_margin_m": 0.02})
    with open_engine(workers=1) as engine:
        run_cells([cell], tmp_path / "r", engine, _options(keep_logs=True), progress=False)
    (row,) = load_cases(tmp_path / "r").to_pylist()
    assert set(field_names(WalkConfig)) <= set(row)
    assert row["mpc.problem.mos_margin_m"] == 0.02 and row["push.force_w"] == [0.0, 0.0, 0.0]
    assert row["min_mos_m"] == pytest.approx(-0.01) and row["time_split_s.fake"] == 0.1
    assert row["case_id"] == config_hash(cell.config) and row["host"]
    assert row["case_wall_s"] > 0 and row["error"] == ""
    assert Path(row["outputs"], "summary.json").exists()


def test_a_walk_that_stops_on_a_controller_failure_did_not_survive() -> None:
    """Every planned step taken is not enough: a walk whose final stop ends in a controller failure (held
    whole-body commands) did not finish standing; a completed one, or a fake without a walk status, did."""
    from controller.study.runner import survived

    row = {"status": "done", "fell": False, "steps_completed": 4, "steps_planned": 4}
    assert survived({**row, "walk_status": "completed"}) and survived(row)
    assert not survived({**row, "walk_status": "controller_error"})
    assert not survived({**row, "walk_status": "completed", "steps_completed": 3})
    assert not survived({**row, "walk_status": "completed", "status": "error"})


def test_a_sweep_with_its_progress_bar_leaves_no_monitor_thread(fake_dir: Path, tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """tqdm's monitor thread would outlive the bar, and a process with a second thread spawns its next local
    pool instead of forking it (``engines._local_pool``): the runner's bar starts none, even with tqdm's
    default monitor interval set explicitly."""
    import threading

    import tqdm
    from tqdm._monitor import TMonitor

    monkeypatch.setattr(tqdm.tqdm, "monitor_interval", 10)
    with open_engine(workers=1) as engine:
        report = run_cells([_cell()], tmp_path / "r", engine, _options(), progress=True)
    assert report.n_run == 1
    assert not any(isinstance(t, TMonitor) and t.is_alive() for t in threading.enumerate())
