"""Sweep specs: TOML and command-line axes, ranges, cases, bisection; bad specs fail before anything runs."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from controller.study.spec import build_cells, load_spec, parse_assignment, spec_from_mapping
from reference.errors import InvalidParameterError

SPEC = """
name = "demo"
timeout_s = 120
[base]
"gait.n_steps" = 4
[axes]
"mpc.problem.constraint_set" = ["zmp", "zmp+mos"]
"mpc.problem.mos_margin_m" = { start = 0.0, stop = 0.02, num = 3 }
[axes.gait]
speed_mps = { start = 0.2, stop = 0.6, step = 0.2 }
[[cases]]
"gait.turn_rate_rps" = 0.0
[[cases]]
name = "turning"
"gait.turn_rate_rps" = 0.3
"""


def test_toml_spec_is_the_cartesian_product_times_the_cases(tmp_path: Path) -> None:
    (tmp_path / "s.toml").write_text(SPEC)
    spec = load_spec(tmp_path / "s.toml")
    assert spec.name == "demo" and spec.timeout_s == 120
    cells = build_cells(spec)
    assert len(cells) == spec.n_cells == 2 * 3 * 3 * 2
    margins = sorted({c.config.mpc.problem.mos_margin_m for c in cells})
    speeds = sorted({c.config.gait.speed_mps for c in cells})
    assert margins == [0.0, 0.01, 0.02] and speeds == [0.2, 0.4, 0.6]  # ranges include stop, no 0.6000001
    assert {c.config.gait.n_steps for c in cells} == {4}
    assert {c.config.gait.turn_rate_rps for c in cells} == {0.0, 0.3}
    assert {c.labels["case"] for c in cells} == {"case 0", "turning"}
    assert len({c.cell_id for c in cells}) == len(cells)


def test_bisection_cell_probes_a_vector_field_along_its_direction() -> None:
    spec = spec_from_mapping({"axes": {"mpc.problem.constraint_set": ["zmp", "zmp+mos"]},
                              "bisect": {"field": "push.force_w", "direction": [0, 2, 0], "lo": 0, "hi": 800,
                                         "tol": 25}})
    cells = build_cells(spec)
    assert len(cells) == 2 and all(c.bisection is not None for c in cells)
    b = cells[0].bisection
    assert b.iterations == math.ceil(math.log2(800 / 25))
    assert b.config_at(300.0).push.force_w == (0.0, 300.0, 0.0)  # the direction is normalised


def test_command_line_assignments() -> None:
    assert parse_assignment("mpc.problem.constraint_set=zmp,zmp+mos", option="--axis") == (
        "mpc.problem.constraint_set", ["zmp", "zmp+mos"])
    assert parse_assignment("gait.speed_mps=0.2:0.6:0.2", option="--axis") == (
        "gait.speed_mps", [0.2, 0.4, 0.6])
    assert parse_assignment("push.force_w=[0,100,0],[0,200,0]", option="--axis") == (
        "push.force_w", [[0, 100, 0], [0, 200, 0]])
    assert parse_assignment("push.start_s=null,1.5", option="--axis") == ("push.start_s", [None, 1.5])
    with pytest.raises(InvalidParameterError, match="--axis"):
        parse_assignment("gait.speed_mps", option="--axis")


@pytest.mark.parametrize(("data", "named"), [
    ({"axes": {"gait.sped_mps": [0.3]}}, "field='gait.sped_mps'"),
    ({"axes": {"gait.speed_mps": []}}, "axes.gait.speed_mps=[]"),
    ({"axes": {"gait.speed_mps": [0.3, -0.4]}}, "gait.speed_mps=-0.4"),
    ({"axes": {"gait.speed_mps": {"start": 0.2, "stop": 0.6}}}, "axes.gait.speed_mps"),
    ({"base": {"robot": "nao"}}, "robot='nao'"),
    ({"base": {"mpc.problem.constraint_set": "mos"}}, "mpc.problem.constraint_set='mos'"),
    ({"cases": [{"sim.friction": -1.0}]}, "sim.friction"),
    ({"axez": {}}, "spec key='axez'"),
    ({"bisect": {"field": "gait.speed_mps", "lo": 0.1, "hi": 1.0, "tol": 0.1, "direction": [1, 0]}},
     "bisect.direction"),
    ({"bisect": {"field": "push.force_w", "lo": 0, "hi": 800, "tol": 0, "direction": [0, 1, 0]}}, "tol"),
    ({"bisect": {"field": "gait.speed_mps", "lo": -0.1, "hi": 1.0, "tol": 0.1}}, "gait.speed_mps=-0.1"),
])
def test_bad_specs_name_the_field_and_value(data: dict, named: str) -> None:
    with pytest.raises(InvalidParameterError) as err:
        build_cells(spec_from_mapping(data))
    assert named in str(err.value)


def test_invalid_toml_is_reported_with_the_file(tmp_path: Path) -> None:
    (tmp_path / "bad.toml").write_text("[axes\n")
    with pytest.raises(InvalidParameterError, match=r"bad\.toml"):
        load_spec(tmp_path / "bad.toml")


def test_a_field_the_robot_overrides_cannot_be_studied_at_its_class_default() -> None:
    """The walk fills in a robot's ``mpc_overrides`` where a field holds its class default: a cell asking
    the G1 (whose config sets ``constraint_set = "zmp"``) for the default ``"zmp+mos"`` would run ``"zmp"``
    under the ``zmp+mos`` label. It is refused, naming the path and what would run; Talos (no override) and
    the G1's own value are built as asked."""
    from controller.study.cli import push_base_config
    from controller.study.push import PushProtocol, push_cells

    axis = {"mpc.problem.constraint_set": ["zmp", "zmp+mos"]}
    with pytest.raises(InvalidParameterError, match=r"mpc.problem.constraint_set.*'zmp\+mos'.*run 'zmp'"):
        build_cells(spec_from_mapping({"axes": axis, "base": {"robot": "g1"}}))
    assert len(build_cells(spec_from_mapping({"axes": axis, "base": {"robot": "talos"}}))) == 2
    g1 = push_base_config("g1", None, {})
    with pytest.raises(InvalidParameterError, match=r"mpc\.problem\.constraint_set"):
        push_cells(g1, PushProtocol(), {"zmp+mos": {"mpc.problem.constraint_set": "zmp+mos"}})
    cells = push_cells(g1, PushProtocol(), {"zmp": {"mpc.problem.constraint_set": "zmp"}})
    assert {c.labels["variant"] for c in cells} == {"zmp"}
