"""The HTML replay renders the robot in a real browser (headless Chromium, served from localhost).

Two replays of the same walk, one with the robot hidden, are screenshot; the robot must account for
a substantial block of pixels in the middle of the image, and only there does it differ much. A blank
or broken page gives two identical images and fails.
"""

from __future__ import annotations

import functools
import http.server
import shutil
import subprocess
import threading
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from robots import load_robot
from robots.meshcat_frames import Footprint, ReplayFrames
from robots.viz import write_replay

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
WIDTH, HEIGHT = 800, 600
# the camera looks at the CoM from ViewerStyle.camera_offset_w; Talos fills this central box
ROBOT_BOX = (slice(150, 420), slice(330, 480))  # rows, columns (Talos spans ~165-400, 355-455)
DIFF_LEVEL = 40  # per-channel difference [0-255] that counts a pixel as changed

pytestmark = [
    pytest.mark.skipif(CHROMIUM is None,
                       reason="chromium not installed (bash .ci/ensure_chromium.sh installs it)"),
    pytest.mark.slow,
]


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, Path]]:
    """An http.server on 127.0.0.1 (free port) serving a temporary directory."""
    root = tmp_path_factory.mktemp("replays")
    handler = functools.partial(_QuietHandler, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}", root
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:
        pass


def _screenshot(url: str, out: Path, profile: Path) -> np.ndarray:
    """Headless Chromium screenshot of ``url`` as an (H, W, 3) uint8 array."""
    cmd = [
        str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        f"--user-data-dir={profile}", f"--window-size={WIDTH},{HEIGHT}",
        # without run-all-compositor-stages Chromium 156 sometimes never finishes a virtual-time run
        "--virtual-time-budget=2000", "--run-all-compositor-stages-before-draw", f"--screenshot={out}", url,
    ]  # fmt: skip
    try:
        proc = subprocess.run(cmd, capture_output=True, timeout=90, check=False)
    except subprocess.TimeoutExpired:
        pytest.fail(f"chromium took > 90 s on {url}")
    if not out.is_file():
        pytest.fail(f"chromium wrote no screenshot (rc={proc.returncode}): {proc.stderr.decode()[-2000:]}")
    return np.asarray(Image.open(out).convert("RGB"))


#: Frames of the replay walked: two, the fewest a replay takes. Chromium draws every frame of a playing
#: animation in software (SwiftShader), 0.3-1 s of CPU each with the robot's meshes, in renderer and GPU
#: processes that getrusage does not see: the 26-frame replay cost 9-48 s of CPU per page, two frames 6-18 s
#: (a cpuacct cgroup, one page after another); the last frame is what the screenshot checks either way.
REPLAY_FRAMES = 2


def _walk(robot, n: int = REPLAY_FRAMES, dt_s: float = 0.04) -> ReplayFrames:  # type: ignore[no-untyped-def]
    t = np.arange(n) * dt_s
    q = np.tile(robot.q_nominal, (n, 1))
    q[:, 0] = 0.2 * t
    com = np.c_[q[:, 0], np.zeros(n), np.full(n, robot.com_height_m)]
    return ReplayFrames(t, q, com, com[:, :2] + [0.05, 0.0])


def test_replay_draws_the_robot(served: tuple[str, Path], tmp_path: Path) -> None:
    base_url, root = served
    robot = load_robot("talos")
    frames = _walk(robot)
    steps = [Footprint(np.array([0.0, s * 0.085, 0.0]), 0.0, side, 0.1, 0.05)
             for s, side in ((1, "left"), (-1, "right"))]  # fmt: skip
    write_replay(root / "with_robot.html", robot, frames, steps, fps=25)
    write_replay(root / "without_robot.html", robot, frames, steps, fps=25, show_robot=False)
    shown = _screenshot(f"{base_url}/with_robot.html", tmp_path / "with.png", tmp_path / "profile1")
    hidden = _screenshot(f"{base_url}/without_robot.html", tmp_path / "without.png", tmp_path / "profile2")
    assert shown.shape == hidden.shape == (HEIGHT, WIDTH, 3)

    # the page rendered a scene at all: the background gradient and grid are not one flat colour
    assert hidden.reshape(-1, 3).std(axis=0).max() > 10.0

    changed = np.abs(shown.astype(int) - hidden.astype(int)).max(axis=2) > DIFF_LEVEL
    inside = changed[ROBOT_BOX].mean()
    outside_mask = np.ones_like(changed)
    outside_mask[ROBOT_BOX] = False
    outside = changed[outside_mask].mean()
    # Talos at ~3 m covers ~1/3 of the central box; a blank page gives 0
    assert inside > 0.15, f"robot covers only {inside:.1%} of its image box"
    assert outside < 0.02, f"{outside:.1%} of the pixels outside the robot's box changed"
    # the robot is grey/white/black on a saturated blue sky: its pixels are unsaturated
    rgb = shown[ROBOT_BOX][changed[ROBOT_BOX]].astype(float)
    saturation = (rgb.max(axis=1) - rgb.min(axis=1)) / np.maximum(rgb.max(axis=1), 1.0)
    assert np.median(saturation) < 0.3
