"""Execute the notebooks with nbclient (kernel python3, cwd notebooks/) and check their outputs."""

from __future__ import annotations

import re
from pathlib import Path

import nbclient
import nbformat
import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
TIMEOUT_S = 170  # per cell; each notebook must finish in < 3 min


def _execute(name: str) -> nbformat.NotebookNode:
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    client = nbclient.NotebookClient(
        nb, kernel_name="python3", timeout=TIMEOUT_S, resources={"metadata": {"path": str(NOTEBOOKS)}}
    )
    client.execute()  # raises CellExecutionError on the first failing cell
    return nb


def _tagged(nb: nbformat.NotebookNode) -> dict[str, nbformat.NotebookNode]:
    return {tag: cell for cell in nb.cells for tag in cell.get("metadata", {}).get("tags", [])}


def _text(cell: nbformat.NotebookNode) -> str:
    return "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")


@pytest.fixture(scope="module")
def saddle_space() -> nbformat.NotebookNode:
    return _execute("01_saddle_space.ipynb")


def test_saddle_space_runs_without_errors(saddle_space: nbformat.NotebookNode) -> None:
    errors = [
        o for c in saddle_space.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"
    ]
    assert not errors
    assert all(c.execution_count is not None for c in saddle_space.cells if c.cell_type == "code")


@pytest.mark.parametrize(
    "tag", ["figure-potential", "figure-phase-portrait", "figure-bos", "figure-amplitude", "figure-eq9"]
)
def test_saddle_space_draws_each_figure(saddle_space: nbformat.NotebookNode, tag: str) -> None:
    cell = _tagged(saddle_space)[tag]
    images = [o for o in cell.outputs if "image/png" in o.get("data", {})]
    assert len(images) == 1, f"{tag}: expected one figure, got {len(images)}"
    assert len(images[0]["data"]["image/png"]) > 10_000  # a real plot, not an empty canvas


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
