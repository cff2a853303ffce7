"""Sweeps on a real Dask cluster (a LocalCluster of two worker processes on 127.0.0.1): the same rows as on
local processes; a worker killed mid-sweep loses only its case, and a rerun completes the rest."""

from __future__ import annotations

import math
import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import dask
import pytest
import study_fakes as fakes
from distributed import Client, LocalCluster

from controller.cli import main
from controller.study.engines import open_engine
from controller.study.fields import apply_overrides
from controller.study.results import load_cases
from controller.study.runner import Cell, RunOptions, run_cells
from controller.walk import WalkConfig

#: Summary keys that measure the machine, not the walk.
TIMING_KEYS = {"mpc_median_us", "mpc_p99_us", "wbc_median_us", "wbc_p99_us", "real_time_factor",
               "wall_time_s", "cpu", "case_wall_s", "host", "outputs", "attempts"}
KILL_WAIT_S = 120.0  # [s] a bound on waits (markers, a worker restart), not a speed requirement


#: Dask settings of the test cluster. Non-daemonic workers may fork each case into its own process (hard
#: timeouts: controller.study.isolate). The rest silences what only watches a cluster (the workers' stack
#: sampler, the 20 ms event-loop tick, the 0.5 s resource monitor): idle, the cluster (scheduler, nannies,
#: two workers) cost 0.17 s of CPU per second of wall time with them, 0.05 s without; nothing here is timed.
CLUSTER_CONFIG = {"distributed.worker.daemon": False, "distributed.worker.profile.enabled": False,
                  "distributed.admin.tick.interval": "1s", "distributed.admin.system-monitor.interval": "5s"}


def _rows(folder: Path) -> dict[str, dict]:
    return {r["case_id"]: r for r in load_cases(folder).to_pylist()}


#: 2 walks on each engine (one per worker), each a different physics (the speed)
SWEEP_ARGS = ["sweep", "run", "--set", "gait.n_steps=2", "--set", "tail_s=0.2", "--quiet",
              "--set", "mpc.problem.mos_margin_m=0.02",
              "--axis", "gait.speed_mps=0.3,0.4"]


@pytest.fixture(scope="module")
def local_rows(kernels_loaded: None, tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    """The sweep on a local pool of 2 processes, run before the cluster starts: a Dask client leaves
    threads in this process (its IO loop, its offload pool), and a process with threads spawns its pool
    instead of forking it (``controller.study.engines._local_pool``), a fresh interpreter per worker."""
    out = tmp_path_factory.mktemp("local")
    assert main([*SWEEP_ARGS, "--workers", "2", "--out", str(out)]) == 0
    return _rows(out)


@pytest.fixture(scope="module")
def cluster() -> Iterator[LocalCluster]:
    with dask.config.set(CLUSTER_CONFIG), LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as c:
        yield c


@pytest.mark.slow
def test_a_sweep_through_the_scheduler_gives_the_rows_of_a_local_run(local_rows: dict[str, dict],
                                                                     cluster: LocalCluster,
                                                                     tmp_path: Path) -> None:
    assert main([*SWEEP_ARGS, "--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "dask")]) == 0
    on_dask, local = _rows(tmp_path / "dask"), local_rows
    assert len(on_dask) == 2 and set(on_dask) == set(local)
    for case_id, row in on_dask.items():
        assert row["status"] == "done" and row["steps_planned"] == 2
        other = local[case_id]
        assert row["fell"] == other["fell"]
        for key, value in row.items():
            if key in TIMING_KEYS or key.startswith("time_split_s."):
                continue
            same = value == other[key] or (isinstance(value, float) and math.isnan(value)
                                           and math.isnan(other[key]))
            assert same, f"{case_id} {key}: {value} on Dask, {other[key]} locally"


def _kill_a_worker_once_two_cases_run(client: Client, markers: Path, killed: list[int]) -> None:
    pids = client.run(os.getpid)  # {worker address: pid}
    deadline = time.monotonic() + KILL_WAIT_S
    while time.monotonic() < deadline and len(list(markers.glob("started-*"))) < 2:
        time.sleep(0.05)
    pid = next(iter(pids.values()))
    os.kill(pid, signal.SIGKILL)
    killed.append(pid)


def test_a_worker_killed_mid_sweep_loses_only_its_case(cluster: LocalCluster, tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    results = tmp_path / "results"
    markers = results / "markers"  # where the fake leaves its marks when it has an outputs folder
    markers.mkdir(parents=True)
    monkeypatch.setenv(fakes.ENV_DIR, str(markers))
    cells = [Cell({}, apply_overrides(WalkConfig(), {"gait.swing_height_m": 0.1, "sim.noise_seed": i}))
             for i in range(6)]
    options = RunOptions(timeout_s=60.0, case_fn=fakes.fake_case, retries=0, keep_logs=True)
    killed: list[int] = []
    with Client(cluster.scheduler_address) as client:
        killer = threading.Thread(target=_kill_a_worker_once_two_cases_run, args=(client, markers, killed))
        killer.start()
        with open_engine(scheduler=cluster.scheduler_address) as engine:
            report = run_cells(cells, results, engine, options, progress=False)
        killer.join(KILL_WAIT_S)
        client.wait_for_workers(2, timeout=KILL_WAIT_S)  # the nanny restarted the killed worker
        rows = _rows(results)
        assert killed and len(rows) == 6
        lost = [r for r in rows.values() if r["status"] != "done"]
        assert len(lost) <= 1  # one case ran on the killed worker: rescheduled by Dask, or an error row
        assert all("lost worker" in r["error"] or "crash" in r["error"] for r in lost)
        repeated = [i for i in rows if len(fakes.runs(i)) > 1]  # started on the killed worker, run again
        assert len(lost) + len(repeated) == 1  # both workers were busy: the killed one's case, only it
        finished = {i for i, r in rows.items() if r["status"] == "done"}
        runs_before = {i: len(fakes.runs(i)) for i in finished}
        with open_engine(scheduler=cluster.scheduler_address) as engine:
            again = run_cells(cells, results, engine, options, progress=False)
    assert again.n_skipped == len(finished) and again.n_run == 6 - len(finished)
    assert all(r["status"] == "done" for r in _rows(results).values())
    assert {i: len(fakes.runs(i)) for i in finished} == runs_before  # finished cases were not repeated
    assert report.n_run == 6
