"""The standard figures of a results folder, as PNG: survivable push by direction (polar, one panel per
constraint set), fall rate over two axes (heatmap), minimum MoS against the MoS margin."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from controller.study.results import load_cases, load_cells
from reference.errors import InvalidParameterError

__all__ = ["plot_fall_heatmap", "plot_mos_vs_margin", "plot_push_polar", "plot_results"]

CONSTRAINTS = "mpc.problem.constraint_set"
MARGIN = "mpc.problem.mos_margin_m"


def _figure(**kw):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt, *plt.subplots(**kw)


def push_angles_rad(cases: pd.DataFrame, cells: pd.DataFrame) -> pd.Series:
    """Direction of each cell's push [rad]: its ``cell.direction_deg`` label (relative to the stance foot),
    else the world direction of its probes' force."""
    if "cell.direction_deg" in cells:
        return np.radians(cells["cell.direction_deg"].astype(float))
    force = cases.groupby("cell_id")["push.force_w"].first()
    return cells["cell_id"].map(lambda c: math.atan2(force[c][1], force[c][0]))


def plot_push_polar(cases: pd.DataFrame, cells: pd.DataFrame, path: Path, *, value: str = "bisect_survived",
                    unit: str = "") -> Path:
    """Largest survived push by direction (the worst cell of each direction), one polar panel per variant
    (``cell.variant`` of the push protocol) or else per constraint set."""
    cells = cells[cells["status"] == "done"].copy()
    cells["angle_rad"] = push_angles_rad(cases, cells)
    if "cell.variant" in cells:
        cells["panel"] = cells["cell.variant"]
    else:
        cells["panel"] = cells["cell_id"].map(cases.groupby("cell_id")[CONSTRAINTS].first())
    panels = sorted(cells["panel"].unique())
    plt, fig, axes = _figure(ncols=len(panels), subplot_kw={"projection": "polar"},
                             figsize=(4.5 * len(panels), 4.8), squeeze=False)
    rmax = float(cells[value].max()) if len(cells) else 1.0
    for ax, panel in zip(axes[0], panels, strict=True):
        sel = cells[cells["panel"] == panel].groupby("angle_rad")[value].min().sort_index()
        theta = np.append(sel.index.to_numpy(), sel.index[0])
        ax.plot(theta, np.append(sel.to_numpy(), sel.iloc[0]), "o-")
        ax.set_title(f"{panel}\nlargest survived push {unit}", fontsize=10)
        ax.set_rlim(0, 1.1 * rmax if rmax > 0 else 1.0)
        ax.set_theta_zero_location("N")  # forward up
        if "cell.direction_deg" in cells:  # relative to the stance foot: outward to the right
            ax.set_theta_direction(-1)
            ax.set_thetagrids([0, 90, 180, 270], ["forward", "outward", "backward", "inward"])
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _tick(value: object) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def plot_fall_heatmap(cases: pd.DataFrame, x: str, y: str, path: Path) -> Path:
    """Share of walks that fell (or errored) for each (x, y) pair of two config columns."""
    for name in (x, y):
        if name not in cases:
            raise InvalidParameterError("axis", name, "a column of the results (a dotted config field)")
    frame = cases.assign(failed=(cases["fell"].fillna(True).astype(bool)) | (cases["status"] != "done"))
    table = frame.pivot_table(index=y, columns=x, values="failed", aggfunc="mean")
    plt, fig, ax = _figure(figsize=(6, 4.5))
    cmap = matplotlib_colormap("Reds")
    cmap.set_bad("lightgrey")  # no case with these values
    im = ax.imshow(np.ma.masked_invalid(table.to_numpy(float)), origin="lower", vmin=0, vmax=1, cmap=cmap,
                   aspect="auto")
    ax.set_xticks(range(len(table.columns)), [_tick(v) for v in table.columns])
    ax.set_yticks(range(len(table.index)), [_tick(v) for v in table.index])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    fig.colorbar(im, ax=ax, label="fall rate")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_mos_vs_margin(cases: pd.DataFrame, path: Path) -> Path:
    """Minimum measured MoS [cm] against the MPC's MoS margin [cm], by constraint set (walks that ran)."""
    done = cases[cases["status"] == "done"]
    plt, fig, ax = _figure(figsize=(6, 4.5))
    for group, sel in done.groupby(CONSTRAINTS):
        stats = sel.groupby(MARGIN)["min_mos_m"].agg(["mean", "min", "max"]).sort_index()
        x = 100 * stats.index.to_numpy(float)
        spread = [100 * (stats["mean"] - stats["min"]), 100 * (stats["max"] - stats["mean"])]
        ax.errorbar(x, 100 * stats["mean"], yerr=spread, fmt="o-", label=group, capsize=3)
    ax.set_xlabel("MoS margin of the MPC [cm]")
    ax.set_ylabel("min measured MoS [cm]")
    ax.axhline(0, color="k", lw=0.5)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _varying(frame: pd.DataFrame, columns: list[str]) -> list[str]:
    return [c for c in columns if c in frame and frame[c].map(repr).nunique() > 1]


def matplotlib_colormap(name: str):
    import matplotlib

    return matplotlib.colormaps[name].copy()


def plot_results(results_dir: Path, out_dir: Path | None = None, *, x: str | None = None,
                 y: str | None = None) -> list[Path]:
    """Every standard figure the results support; returns the PNG paths (in ``out_dir``, default RESULTS).

    The heatmap uses ``x`` and ``y`` (default: the first two swept fields of the spec).
    """
    results_dir = Path(results_dir)
    out_dir = Path(out_dir) if out_dir is not None else results_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    cases = load_cases(results_dir).to_pandas()
    if cases.empty:
        raise InvalidParameterError("results", str(results_dir), "a results folder with at least one case")
    cells = load_cells(results_dir).to_pandas()
    paths = []
    if "bisect_survived" in cells and cells["bisect_survived"].notna().any():
        unit = "[m/s]" if "cell.direction_deg" in cells else ""
        paths.append(plot_push_polar(cases, cells, out_dir / "push_polar.png", unit=unit))
    swept = _varying(cells, [c for c in cells.columns if c.startswith("cell.")])  # the spec's axes
    swept = [c[len("cell."):] for c in swept if c[len("cell."):] in cases]
    if x is None and y is None and len(swept) >= 2:
        x, y = swept[0], swept[1]
    if x is not None and y is not None:
        paths.append(plot_fall_heatmap(cases, x, y, out_dir / "fall_rate.png"))
    if _varying(cases, [MARGIN]) and "min_mos_m" in cases:
        paths.append(plot_mos_vs_margin(cases, out_dir / "mos_vs_margin.png"))
    return paths
