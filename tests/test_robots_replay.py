"""The G1's HTML replay renders the robot in headless Chromium (its STL meshes), judged as Talos' is in
``test_viz_browser``: the robot changes a block of pixels where it stands, and little elsewhere.

iCub is not in this test: its Collada (``.dae``) meshes come out scattered in meshcat's browser loader (only
the head in place, 3.5 % of the box changed), a known defect of its replay."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_viz_browser import CHROMIUM, DIFF_LEVEL, ROBOT_BOX, _screenshot, _walk, served  # noqa: F401

from robots import load_robot
from robots.viz import write_replay

pytestmark = [pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed"), pytest.mark.slow]


@pytest.mark.parametrize("name", ["g1"])
def test_replay_draws_the_robot(name: str, served: tuple[str, Path], tmp_path: Path) -> None:  # noqa: F811
    base_url, root = served
    robot = load_robot(name)
    frames = _walk(robot)
    write_replay(root / f"{name}.html", robot, frames, (), fps=25)
    write_replay(root / f"{name}_hidden.html", robot, frames, (), fps=25, show_robot=False)
    shown = _screenshot(f"{base_url}/{name}.html", tmp_path / "with.png", tmp_path / "profile1")
    hidden = _screenshot(f"{base_url}/{name}_hidden.html", tmp_path / "without.png", tmp_path / "profile2")
    changed = np.abs(shown.astype(int) - hidden.astype(int)).max(axis=2) > DIFF_LEVEL
    outside_mask = np.ones_like(changed)
    outside_mask[ROBOT_BOX] = False
    inside, outside = changed[ROBOT_BOX].mean(), changed[outside_mask].mean()
    print(f"{name}: robot pixels {inside:.1%} inside its box, {outside:.1%} outside")
    # the G1 (1.3 m) covers 12.6 % of Talos' box; a blank page gives 0
    assert inside > 0.05, f"robot covers only {inside:.1%} of its image box"
    assert outside < 0.02, f"{outside:.1%} of the pixels outside the robot's box changed"
