"""``python -m reference`` and ``bench/reference.py --json`` (a script in a process of its own, as benches are
run) run and print what they promise."""

import json
import pathlib
import runpy
import subprocess
import sys

from reference import GaitRequest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_module_prints_plan_summary(capsys, monkeypatch):
    """``python -m reference``'s ``__main__`` run in this process (runpy: the same module code; a fresh
    interpreter would add about 2 s of imports and kernel loads and test nothing more)."""
    monkeypatch.setattr(sys, "argv", ["python -m reference"])
    runpy.run_module("reference", run_name="__main__", alter_sys=True)
    out = capsys.readouterr().out
    r = GaitRequest()
    assert f"{60 * r.cadence_sps:.1f} steps/min" in out
    assert "A_y (lip_periodic)" in out
    rows = [line for line in out.splitlines() if line.split() and line.split()[0].isdigit()]
    assert len(rows) == r.n_steps


def test_bench_json_last_line_has_the_keys():
    cmd = [sys.executable, "bench/reference.py", "--json", "--repeats", "5"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=ROOT, timeout=120).stdout
    last = json.loads(out.strip().splitlines()[-1])
    for key in ("mos_single_median_us", "mos_single_p99_us", "mos_batched_per_point_us",
                "step_trajectory_median_us", "step_trajectory_p99_us", "cpu"):
        assert key in last
    assert all(last[k] > 0 for k in last if k.endswith("_us"))
