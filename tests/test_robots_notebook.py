"""Notebook 05 (other robots) executed top to bottom; its numbers checked."""

from __future__ import annotations

import pytest
from test_notebooks import _assert_ran_cleanly, _execute, _number, _tagged, _text


@pytest.mark.slow
def test_other_robots_notebook() -> None:
    nb = _execute("05_other_robots.ipynb")
    _assert_ran_cleanly(nb)
    cells = _tagged(nb)
    (froude,) = _number(r"g1 .*Froude ([0-9.]+)", _text(cells["robots"]))
    assert froude == pytest.approx(0.02, abs=0.002)
    error_cm, slip_mm = _number(r"final position error: ([0-9.]+) cm, max foot slip: ([0-9.]+) mm",
                                _text(cells["walk"]))
    assert error_cm <= 3.0 and slip_mm <= 5.0
    images = [o for o in cells["figure"].outputs if "image/png" in o.get("data", {})]
    assert len(images) == 1 and len(images[0]["data"]["image/png"]) > 10_000
