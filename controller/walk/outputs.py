"""A walk's files: log.npz, summary.json, walk.png, replay.html."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from controller.walk.log import LOG_FIELDS
from controller.walk.replay import write_walk_replay
from controller.walk.result import WalkResult
from controller.walk.summary import WalkSummary, summarize

__all__ = ["save_outputs"]


def save_outputs(result: WalkResult, out_dir: Path, *, summary: WalkSummary | None = None,
                 replay: bool = True) -> dict[str, Path]:
    """Write log.npz, summary.json, walk.png and (unless ``replay=False``) replay.html; return their paths."""
    from controller.walk.plots import plot_walk  # matplotlib only when plotting

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = summary if summary is not None else summarize(result)
    paths: dict[str, Path] = {}
    footsteps = np.array([[*fs.position_w, fs.yaw_rad, fs.t_liftoff_s, fs.t_touchdown_s,
                           1.0 if fs.side == "left" else -1.0] for fs in result.plan.footsteps])
    paths["log"] = _save_log(result, out_dir / "log.npz", footsteps)
    paths["summary"] = out_dir / "summary.json"
    paths["summary"].write_text(summary.to_json())
    paths["plot"] = plot_walk(result, out_dir / "walk.png")
    if replay:
        paths["replay"] = write_walk_replay(result, out_dir / "replay.html")
    return paths


def _save_log(result: WalkResult, path: Path, footsteps: np.ndarray) -> Path:
    arrays = {k: np.asarray(v) for k, v in result.log.items()}
    descriptions = np.array([f"{k}: {d}" for k, (_, d) in LOG_FIELDS.items()])
    np.savez_compressed(path, **arrays, field_descriptions=descriptions,
                        footsteps=footsteps,
                        footsteps_columns=np.array(["x_w", "y_w", "z_w", "yaw_rad", "t_liftoff_s",
                                                    "t_touchdown_s", "side(+1 left, -1 right)"]))
    return path
