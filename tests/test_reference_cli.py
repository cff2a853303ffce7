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


def test_bench_scripts_import_their_own_checkout(tmp_path):
    """A bench script imports the packages of the checkout it is in, not those the virtual environment's
    editable install points at (in a git worktree they differ: every bench number measured in one would
    otherwise be the other checkout's code). Run as a script is: its folder first on the path, the
    current directory elsewhere."""
    code = (f"import sys; sys.path.insert(0, {str(ROOT / 'bench')!r}); import _bench, controller, reference; "
            "print(controller.__file__); print(reference.__file__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=tmp_path, timeout=120).stdout.split()
    assert [pathlib.Path(p).resolve().parents[1] for p in out] == [ROOT, ROOT]
