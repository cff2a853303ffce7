"""Execute the notebooks with nbclient (kernel python3, cwd notebooks/) and check their outputs.

All five run in one kernel, one after the other, each from a cleared namespace (``%reset -f``, matplotlib's
figures closed and its settings restored between them): each still runs top to bottom in a real Jupyter
kernel, and a name it does not define itself is undefined there, but the kernel's start, the imports and
the numba kernels' loading are paid once instead of five times (about 3 s of CPU per notebook).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from unittest import mock

import nbclient
import nbformat
import pytest

pytestmark = pytest.mark.slow  # started first under xdist (tests/conftest.py)

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
TIMEOUT_S = 900  # per cell: a guard against a hung kernel, not a speed bound (the longest cell takes ~30 s)
#: The notebooks' test mode, read by the kernel: notebook 02 runs only the kick magnitudes its checks read,
#: the weakest of each claim (0.1, 0.2, 0.3 m/s: 24 of its 40 kick runs; 0.3 m/s already topples, 0.4 too),
#: notebook 03 walks 4 steps instead of 6.
QUICK_ENV = {"SADDLEWALK_NOTEBOOK_QUICK": "1"}
NAMES = ("01_saddle_space.ipynb", "02_mpc_constraint_study.ipynb", "03_walking_talos.ipynb",
         "04_constraint_study.ipynb", "05_other_robots.ipynb")
#: Run before each notebook: nothing of the one before it is left but the imported modules.
CLEAN_SLATE = """\
import matplotlib
import matplotlib.pyplot
matplotlib.pyplot.close("all")
matplotlib.rc_file_defaults()
%reset -f"""


def _execute_all(names: tuple[str, ...]) -> dict[str, nbformat.NotebookNode]:
    """Each notebook of ``names`` executed in one kernel after a :data:`CLEAN_SLATE` cell, its outputs in
    its own cells. A failing cell does not stop the others (each notebook's test reads its own errors)."""
    notebooks = {name: nbformat.read(NOTEBOOKS / name, as_version=4) for name in names}
    joined = nbformat.v4.new_notebook()
    for nb in notebooks.values():
        joined.cells.append(nbformat.v4.new_code_cell(CLEAN_SLATE))
        joined.cells.extend(nb.cells)
    client = nbclient.NotebookClient(joined, kernel_name="python3", timeout=TIMEOUT_S, allow_errors=True,
                                     resources={"metadata": {"path": str(NOTEBOOKS)}})
    with mock.patch.dict(os.environ, QUICK_ENV):  # the kernel inherits this process's environment
        client.execute()
    clean = [c for c in joined.cells if c.source == CLEAN_SLATE]
    assert all(not c.outputs for c in clean), [c.outputs for c in clean]
    return notebooks  # the joined notebook holds the same cell objects: executed in place


@pytest.fixture(scope="module")
def executed() -> dict[str, nbformat.NotebookNode]:
    return _execute_all(NAMES)


def _tagged(nb: nbformat.NotebookNode) -> dict[str, nbformat.NotebookNode]:
    return {tag: cell for cell in nb.cells for tag in cell.get("metadata", {}).get("tags", [])}


def _text(cell: nbformat.NotebookNode) -> str:
    return "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")


def _html(cell: nbformat.NotebookNode) -> str:
    return "".join(o["data"].get("text/html", "") for o in cell.outputs if "data" in o)


def _assert_ran_cleanly(nb: nbformat.NotebookNode) -> None:
    """Every code cell ran, none left an error output."""
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors, [f"{e.ename}: {e.evalue}\n" + "\n".join(e.traceback[-3:]) for e in errors]
    assert all(c.execution_count is not None for c in nb.cells if c.cell_type == "code")


def _assert_one_figure(nb: nbformat.NotebookNode, tag: str) -> None:
    """The cell tagged ``tag`` shows exactly one real plot (a PNG, not an empty canvas)."""
    cell = _tagged(nb)[tag]
    images = [o for o in cell.outputs if "image/png" in o.get("data", {})]
    assert len(images) == 1, f"{tag}: expected one figure, got {len(images)}"
    assert len(images[0]["data"]["image/png"]) > 10_000


def _number(pattern: str, text: str) -> tuple[float, ...]:
    match = re.search(pattern, text)
    assert match is not None, f"{pattern!r} not in the output"
    return tuple(float(g) for g in match.groups())


@pytest.fixture(scope="module")
def saddle_space(executed: dict[str, nbformat.NotebookNode]) -> nbformat.NotebookNode:
    return executed["01_saddle_space.ipynb"]


def test_saddle_space_runs_without_errors(saddle_space: nbformat.NotebookNode) -> None:
    _assert_ran_cleanly(saddle_space)


@pytest.mark.parametrize(
    "tag", ["figure-potential", "figure-phase-portrait", "figure-bos", "figure-amplitude", "figure-eq9"]
)
def test_saddle_space_draws_each_figure(saddle_space: nbformat.NotebookNode, tag: str) -> None:
    _assert_one_figure(saddle_space, tag)


def test_saddle_space_numbers(saddle_space: nbformat.NotebookNode) -> None:
    cells = _tagged(saddle_space)
    check = _text(cells["check-saddle"])
    x, y = map(float, re.search(r"saddle point: \(([-\d.e]+), ([-\d.e]+)\) m", check).groups())
    assert abs(x) < 1e-9 and abs(y) < 1e-9  # feet at y = +-0.1 m, equal legs: the midpoint
    gap = float(re.search(r"finite difference\| = ([-\d.e+]+) J/m", check).group(1))
    assert gap < 1e-5
    ml = dict(re.findall(r"([\d.]+): ([\d.]+)", _text(cells["figure-bos"])))
    extents = [float(ml[v]) for v in ("0.7", "1.0", "1.2", "1.6")]
    assert extents == sorted(extents, reverse=True) and len(set(extents)) == 4
    # the BoS contains both CoPs (0.10 m apart laterally) and extends at most e + a = 10 cm beyond them
    assert all(0.10 <= e < 0.20 for e in extents)


@pytest.fixture(scope="module")
def mpc_study(executed: dict[str, nbformat.NotebookNode]) -> nbformat.NotebookNode:
    return executed["02_mpc_constraint_study.ipynb"]


MPC_STUDY_FIGURES = ["figure-nominal", "figure-margin", "figure-kick", "figure-kick-trace"]


def test_mpc_constraint_study_runs_and_draws_each_figure(mpc_study: nbformat.NotebookNode) -> None:
    _assert_ran_cleanly(mpc_study)
    for tag in MPC_STUDY_FIGURES:
        _assert_one_figure(mpc_study, tag)
    n_images = sum("image/png" in o.get("data", {}) for c in mpc_study.cells for o in c.get("outputs", []))
    assert n_images >= len(MPC_STUDY_FIGURES)


def test_mpc_constraint_study_numbers(mpc_study: nbformat.NotebookNode) -> None:
    cells = _tagged(mpc_study)
    nominal = _text(cells["check-nominal"])
    for cs in ("zmp", "zmp+mos", "zmp+mos+terminal"):  # the constrained ZMP stays in its support polygon
        (margin_cm,) = _number(rf"\s{re.escape(cs)}: min ZMP margin = ([-+\d.]+) cm", nominal)
        assert margin_cm >= -1e-4
    (outside_cm,) = _number(r"unconstrained ZMP leaves the support polygon by ([\d.]+) cm", nominal)
    assert outside_cm > 0.5
    sweep = _text(cells["figure-margin"])
    p5_cm = [_number(rf"margin {m} cm: min MoS [-+\d.]+ cm, p5 ([-+\d.]+) cm", sweep)[0] for m in (0, 1, 2)]
    assert p5_cm == sorted(p5_cm) and len(set(p5_cm)) == 3  # the margin lifts the MoS distribution
    with_mos, zmp_only = _number(r"inward 0.2 m/s: zmp\+mos min MoS ([-+\d.]+) cm vs zmp ([-+\d.]+) cm",
                                 _text(cells["check-kick"]))
    assert with_mos > zmp_only + 1.0  # [cm]: the MoS constraint keeps a larger margin after the kick
    assert _html(cells["table"]).count("<tr>") == 5  # header + one row per constraint set


@pytest.fixture(scope="module")
def talos_walk(executed: dict[str, nbformat.NotebookNode]) -> nbformat.NotebookNode:
    return executed["03_walking_talos.ipynb"]


def test_walking_talos_runs_and_draws_each_figure(talos_walk: nbformat.NotebookNode) -> None:
    _assert_ran_cleanly(talos_walk)
    for tag in ("figure-feet", "figure-walk"):
        _assert_one_figure(talos_walk, tag)
    src = re.search(r'<iframe[^>]*src="([^"]+)"', _html(_tagged(talos_walk)["replay"]))
    assert src is not None, "no embedded replay"
    page = NOTEBOOKS / src.group(1)
    assert page.stat().st_size > 1e6 and "meshcat" in page.read_text(encoding="utf-8")[:200_000].lower()


def test_walking_talos_numbers(talos_walk: nbformat.NotebookNode) -> None:
    check = _text(_tagged(talos_walk)["check-walk"])
    assert "fell: False" in check
    done, planned = _number(r"steps: (\d+) / (\d+)", check)
    assert done == planned == 4  # the notebook's test mode (QUICK_ENV): 4 steps instead of 6
    (final_cm,) = _number(r"final position error: ([\d.]+) cm", check)
    assert final_cm < 10.0
    (slip_mm,) = _number(r"max foot slip: ([\d.]+) mm", check)
    assert slip_mm < 10.0
    (load,) = _number(r"total F_z / \(m g\) = ([\d.]+)", _text(_tagged(talos_walk)["figure-feet"]))
    assert abs(load - 1.0) < 0.02  # standing at the end: the soles carry the robot's weight


@pytest.fixture(scope="module")
def constraint_study(executed: dict[str, nbformat.NotebookNode]) -> nbformat.NotebookNode:
    return executed["04_constraint_study.ipynb"]


def test_constraint_study_loads_the_sweep_and_draws_each_figure(
        constraint_study: nbformat.NotebookNode) -> None:
    _assert_ran_cleanly(constraint_study)
    for tag in ("figure-mos-margin", "figure-push-polar"):
        _assert_one_figure(constraint_study, tag)


def test_constraint_study_numbers(constraint_study: nbformat.NotebookNode) -> None:
    cells = _tagged(constraint_study)
    data = _text(cells["check-data"])
    walks, fell, errors = _number(r"margin sweep: (\d+) walks, (\d+) fell, (\d+) errors", data)
    assert walks == 6 and errors == 0 and fell == 0  # 2 sets x 3 margins; undisturbed 4-step walks stand
    n_cells, push_walks, push_errors = _number(r"push study: (\d+) cells, (\d+) walks, (\d+) errors", data)
    assert n_cells == 8 and push_errors == 0
    assert push_walks == 8 * 3  # 3 probes per bisection: 0.8 m/s / 2**3 = 0.1 m/s
    check = _text(cells["check-push"])
    assert "bisection brackets consistent: True" in check
    dv = [float(v) for v in re.findall(r"(?:zmp|zmp\+mos) ([\d.]+) m/s", check)]
    assert len(dv) == 8 and all(0.0 <= v <= 0.8 for v in dv)
    table = _html(cells["table"])
    headers = ("outward", "inward", "forward", "backward", "zmp", "zmp+mos")  # one row per direction
    assert all(f"<th>{h}</th>" in table for h in headers)


def test_other_robots_notebook(executed: dict[str, nbformat.NotebookNode]) -> None:
    nb = executed["05_other_robots.ipynb"]
    _assert_ran_cleanly(nb)
    cells = _tagged(nb)
    (froude,) = _number(r"g1 .*Froude ([0-9.]+)", _text(cells["robots"]))
    assert froude == pytest.approx(0.02, abs=0.002)
    # the G1's 4-step walk in MuJoCo, its own config (issue 15; test_robots_humanoids.py walks iCub's)
    walk = _text(cells["walk"])
    assert "fell: False" in walk
    done, planned = _number(r"steps: (\d+) / (\d+)", walk)
    assert done == planned == 4
    error_cm, slip_mm = _number(r"final position error: ([0-9.]+) cm, max foot slip: ([0-9.]+) mm", walk)
    assert error_cm <= 3.0 and slip_mm <= 5.0
    images = [o for o in cells["figure"].outputs if "image/png" in o.get("data", {})]
    assert len(images) == 1 and len(images[0]["data"]["image/png"]) > 10_000
