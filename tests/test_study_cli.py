"""``saddlewalk sweep run|plot`` and ``saddlewalk push``: bad input exits 2 before any case runs; figures."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.image as mpimg
import pytest
import study_fakes as fakes

from controller.cli import main
from controller.study.engines import open_engine
from controller.study.fields import apply_overrides
from controller.study.push import PushProtocol, run_push_study
from controller.study.runner import Cell, RunOptions, run_cells
from controller.walk import WalkConfig

BAD_SPEC = """
[axes]
"mpc.problem.constraint_set" = ["zmp", "zmp+mos"]
"gait.speed_mps" = [0.3, -0.4]
"""


def test_a_bad_spec_exits_2_naming_field_and_value_before_any_case(tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture) -> None:
    (tmp_path / "bad.toml").write_text(BAD_SPEC)
    assert main(["sweep", "run", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "r"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "gait.speed_mps" in err and "-0.4" in err
    assert not (tmp_path / "r").exists()  # nothing ran, nothing was written


@pytest.mark.parametrize("args", [
    ["sweep", "run", "--axis", "gait.sped=0.3"],
    ["sweep", "run", "--axis", "gait.speed_mps"],
    ["sweep", "run", "--set", "mpc.problem.constraint_set=zmp,zmp+mos"],
    ["sweep", "run", "--bisect", "push.force_w=0:800"],
    ["sweep", "run", "--workers", "0"],
    ["sweep", "run", "--scheduler", "localhost:8786"],
    ["push", "--directions", "sideways"],
    ["push", "--phases", "ss150"],
    ["push", "--set", "step_adaptaton=true"],
    ["push", "--robot", "atlas"],
    ["push", "--step-index", "0"],
])
def test_bad_arguments_exit_2(args: list[str], tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main([*args, "--out", str(tmp_path / "r"), "--quiet"]) == 2
    assert "invalid" in capsys.readouterr().err
    assert not (tmp_path / "r" / "cases").exists()


def _is_a_picture(path: Path) -> bool:
    image = mpimg.imread(path)
    return path.stat().st_size > 10_000 and image.std() > 0.02


def test_sweep_plot_draws_the_standard_figures(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(fakes.ENV_DIR, str(tmp_path))
    base = apply_overrides(WalkConfig(), {"gait.swing_height_m": 0.0})
    options = RunOptions(timeout_s=60.0, case_fn=fakes.fake_case)
    grid = [Cell({}, apply_overrides(base, {"mpc.problem.constraint_set": cs, "mpc.problem.mos_margin_m": m,
                                            "gait.speed_mps": v}))
            for cs in ("zmp", "zmp+mos") for m in (0.0, 0.01) for v in (0.4, 0.5)]
    protocol = PushProtocol(directions=("outward", "forward", "inward", "backward"), phases=("ss45",),
                            max_dv_mps=0.4, tol_dv_mps=0.1)
    with open_engine(workers=2) as engine:
        run_cells(grid, tmp_path / "grid", engine, options, progress=False)
        run_push_study(base, protocol, tmp_path / "push", engine, options, progress=False,
                       variants={"zmp": {"mpc.problem.constraint_set": "zmp"}, "zmp+mos": {}})
    axes = ["--x", "mpc.problem.mos_margin_m", "--y", "gait.speed_mps"]
    assert main(["sweep", "plot", str(tmp_path / "grid"), *axes]) == 0
    assert _is_a_picture(tmp_path / "grid" / "fall_rate.png")
    assert _is_a_picture(tmp_path / "grid" / "mos_vs_margin.png")
    assert main(["sweep", "plot", str(tmp_path / "push"), "--out", str(tmp_path / "figs")]) == 0
    assert _is_a_picture(tmp_path / "figs" / "push_polar.png")


@pytest.mark.slow
def test_push_command_prints_a_table_json_and_a_polar_plot(kernels_loaded: None, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture) -> None:
    """``saddlewalk push`` runs real walks on 2 workers and prints the table, the JSON line and the polar
    plot: one probe per cell (0.3 m/s), on 4-step walks (the pushed third step and one after it, the
    shortest the protocol allows: the command's output is the point here, survival is judged in
    tests/test_study_push.py)."""
    out = tmp_path / "push"
    code = main(["push", "--directions", "outward,forward", "--phases", "ss45", "--max-dv", "0.6", "--tol-dv",
                 "0.3", "--steps-after", "1", "--workers", "2", "--out", str(out), "--json", "--quiet"])
    assert code == 0
    lines = capsys.readouterr().out.splitlines()
    result = json.loads(lines[-1])
    worst = result["push_dv_mps_by_variant"]["zmp+mos"]
    assert set(worst) == {"outward", "forward"}
    assert all(v in (0.0, 0.3) for v in worst.values())  # one probe (0.3 m/s) per cell, to 0.3 m/s
    assert any(line.startswith("zmp+mos") and "outward" in line for line in lines)
    assert (out / "push_polar.png").exists()


def test_push_study_walks_the_chosen_robot_at_its_own_gait() -> None:
    """``saddlewalk push --robot g1``: the pushed walk is the G1's default gait (its track, step length,
    swing height and ramp), not Talos' 0.4 m/s at 0.17 m; ``--speed`` changes only the speed (the step
    length follows it); ``--set`` still wins."""
    from controller.study.cli import push_base_config
    from robots import load_robot
    from robots.gait import default_gait

    g1 = load_robot("g1")
    base = push_base_config("g1", None, {})
    assert base.robot == "g1" and base.gait == default_gait(g1)
    assert base.gait.step_width_m == pytest.approx(0.18)
    assert base.gait.ramp_up_steps == g1.config.gait.ramp_steps
    slow = push_base_config("g1", 0.25, {"gait.swing_height_m": 0.03})
    assert slow.gait.speed_mps == 0.25 and slow.gait.swing_height_m == 0.03
    assert slow.gait.step_length_m == default_gait(g1, speed_mps=0.25).step_length_m < base.gait.step_length_m
