"""``python -m reference`` and ``bench/reference.py --json`` run and print what they promise."""

import json
import pathlib
import subprocess
import sys

from reference import GaitRequest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_module_prints_plan_summary():
    out = subprocess.run([sys.executable, "-m", "reference"], capture_output=True, text=True, check=True,
                         cwd=ROOT, timeout=60).stdout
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
