"""A walk's files: log.npz, summary.json, walk.png, replay.html, written so that a folder holds one run.

:func:`prepare_output_dir` runs before the simulation: it creates the folder, checks that it can be
written and that no output name is taken by a folder, and removes the files of an older run.
:func:`save_outputs` writes each file under a temporary name and renames it into place (a reader never
sees half a file): the log first, then ``summary.json`` (so even an interrupted save leaves the run's
status), then the plot and the replay when they can be drawn, then ``summary.json`` again with the list
of files written and why any was not.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import numpy as np

from controller.walk.log import LOG_FIELDS
from controller.walk.replay import write_walk_replay
from controller.walk.result import WalkResult
from controller.walk.summary import WalkSummary, strict_json_value, summarize
from reference.errors import SaddlewalkError

__all__ = ["OUTPUT_FILES", "OutputError", "prepare_output_dir", "save_outputs"]

#: Every file a walk writes, by key.
OUTPUT_FILES = {"log": "log.npz", "summary": "summary.json", "plot": "walk.png", "replay": "replay.html"}

_TMP_MARK = ".tmp-"


class OutputError(SaddlewalkError, OSError):
    """The output folder cannot hold the walk's files (names the path and what is wrong)."""


def _tmp_path(path: Path) -> Path:
    """A hidden temporary name beside ``path`` with the same extension (matplotlib reads the format there)."""
    return path.with_name(f".{path.stem}{_TMP_MARK}{os.getpid()}{path.suffix}")


def prepare_output_dir(out_dir: Path) -> Path:
    """Create ``out_dir``, check that it takes files, and remove an older run's outputs; return it.

    Raises:
        OutputError: the path is a file, cannot be created or written, or an output name is a folder.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"output folder {str(out_dir)!r} is an existing file, not a folder")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / f".probe{_TMP_MARK}{os.getpid()}"
        probe.write_bytes(b"saddlewalk")
        probe.unlink()
    except OSError as err:
        raise OutputError(f"output folder {str(out_dir)!r} cannot be written: {err.strerror or err}") from err
    for name in OUTPUT_FILES.values():
        path = out_dir / name
        if path.is_dir():
            raise OutputError(f"{str(path)!r} is a folder: the walk writes a file of that name there")
    try:
        for name in OUTPUT_FILES.values():
            (out_dir / name).unlink(missing_ok=True)
        for stale in out_dir.glob(f".*{_TMP_MARK}*"):
            stale.unlink(missing_ok=True)
    except OSError as err:
        raise OutputError(f"cannot remove an older run's files in {str(out_dir)!r}: {err}") from err
    return out_dir


def _write_atomically(path: Path, write: Callable[[Path], object]) -> Path:
    """``write(tmp)`` then rename ``tmp`` to ``path``; the temporary file never stays behind."""
    tmp = _tmp_path(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as err:
        raise OutputError(f"cannot write {str(path)!r}: {err.strerror or err}") from err
    finally:
        tmp.unlink(missing_ok=True)
    return path


def save_outputs(result: WalkResult, out_dir: Path, *, summary: WalkSummary | None = None,
                 replay: bool = True) -> dict[str, Path]:
    """Write log.npz, summary.json, walk.png and (unless ``replay=False``) replay.html; return their paths.

    A partial walk (any status) writes the same files; a plot or replay that cannot be drawn from it is
    skipped and ``summary.json``'s ``not_written`` says why. Call :func:`prepare_output_dir` first (before
    the walk) to fail fast and to clear an older run.

    Raises:
        OutputError: a file cannot be written (what was written before stays, complete).
    """
    from controller.walk.plots import plot_walk  # matplotlib only when plotting

    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        prepare_output_dir(out_dir)
    summary = summary if summary is not None else summarize(result)
    paths: dict[str, Path] = {}
    not_written: dict[str, str] = {}
    footsteps = np.array([[*fs.position_w, fs.yaw_rad, fs.t_liftoff_s, fs.t_touchdown_s,
                           1.0 if fs.side == "left" else -1.0] for fs in result.plan.footsteps])
    paths["log"] = _write_atomically(out_dir / OUTPUT_FILES["log"], lambda p: _save_log(result, p, footsteps))
    paths["summary"] = _write_summary(out_dir, summary, paths, not_written)
    drawers: dict[str, Callable[[Path], object]] = {"plot": lambda p: plot_walk(result, p)}
    if replay:
        drawers["replay"] = lambda p: write_walk_replay(result, p)
    for key, draw in drawers.items():
        try:
            paths[key] = _write_atomically(out_dir / OUTPUT_FILES[key], draw)
        except OutputError:
            raise
        except Exception as err:  # a partial log may not draw; the log and summary are what matter
            not_written[OUTPUT_FILES[key]] = f"{type(err).__name__}: {err}"
    if not replay:
        not_written[OUTPUT_FILES["replay"]] = "not requested (--no-replay)"
    _write_summary(out_dir, summary, paths, not_written)
    return paths


def _write_summary(out_dir: Path, summary: WalkSummary, paths: dict[str, Path],
                   not_written: dict[str, str]) -> Path:
    record = {**strict_json_value(asdict(summary)),
              "files": sorted({*(p.name for p in paths.values()), OUTPUT_FILES["summary"]}),
              "not_written": not_written}
    text = json.dumps(record, indent=2, allow_nan=False)
    return _write_atomically(out_dir / OUTPUT_FILES["summary"], lambda p: p.write_text(text))


def _save_log(result: WalkResult, path: Path, footsteps: np.ndarray) -> None:
    arrays = {k: np.asarray(v) for k, v in result.log.items()}
    descriptions = np.array([f"{k}: {d}" for k, (_, d) in LOG_FIELDS.items()])
    with open(path, "wb") as f:  # a file object: numpy would append .npz to the temporary name
        np.savez_compressed(f, **arrays, field_descriptions=descriptions,
                            footsteps=footsteps,
                            footsteps_columns=np.array(["x_w", "y_w", "z_w", "yaw_rad", "t_liftoff_s",
                                                        "t_touchdown_s", "side(+1 left, -1 right)"]))
