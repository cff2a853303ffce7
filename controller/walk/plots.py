"""``walk.png``: the walk from above (footsteps, CoM, ZMP, XCoM, BoS) and CoM and MoS against time."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from reference import halfplanes_to_polygon, sole_corners

if TYPE_CHECKING:
    from controller.walk.result import WalkResult

__all__ = ["plot_walk"]

SIDE_COLOURS = {"left": "tab:blue", "right": "tab:red"}


def plot_walk(result: WalkResult, path: Path) -> Path:
    """Write ``walk.png``: top view, CoM x / y (+ ZMP) / z and MoS against time (SI units; double supports
    shaded grey)."""
    log = result.log
    t = log["t_s"]
    robot = result.robot
    the_plan = result.plan
    # A Figure without pyplot: saving never changes the caller's matplotlib backend (notebooks).
    fig = Figure(figsize=(14, 11), constrained_layout=True)
    grid = fig.add_gridspec(3, 2, height_ratios=[1.3, 1.0, 1.0])
    ax_top = fig.add_subplot(grid[0, :])
    ax_x = fig.add_subplot(grid[1, 0])
    ax_y = fig.add_subplot(grid[1, 1], sharex=ax_x)
    ax_z = fig.add_subplot(grid[2, 0], sharex=ax_x)
    ax_m = fig.add_subplot(grid[2, 1], sharex=ax_x)

    hl, hw = robot.sole_half_length_m, robot.sole_half_width_m
    for i, fs in enumerate(the_plan.footsteps):
        corners = sole_corners(np.asarray(fs.position_w), fs.yaw_rad, 2 * hl, 2 * hw)
        ax_top.add_patch(Polygon(corners, closed=True, fill=False, ec=SIDE_COLOURS[fs.side], lw=1.2,
                                 label=f"{fs.side} footstep" if i < 2 else None))
    # BoS of the CoP pair at the middle of each single-support phase (eq. 9, reconstructed; the hull with
    # the pair's soles where the BoS holds them: the 8 rows the MPC constrains).
    bos_label = "BoS (eq. 9 + soles' hull)" if result.bos.has_soles else "BoS (eq. 9)"
    mids = [0.5 * (ph.t_start_s + ph.t_end_s) for ph in the_plan.phases if ph.support != "double"]
    if mids:
        A, b = the_plan.bos_halfplanes(np.asarray(mids), result.bos)
        for k in range(len(mids)):
            poly = halfplanes_to_polygon(A[k], b[k])
            if len(poly):
                ax_top.add_patch(Polygon(poly, closed=True, fill=True, fc="tab:green", alpha=0.08,
                                         ec="tab:green", lw=0.6, label=bos_label if k == 0 else None))
    ax_top.plot(log["com_plan_w"][:, 0], log["com_plan_w"][:, 1], "k--", lw=1,
                label="CoM plan (eq. 5)")
    ax_top.plot(log["com_w"][:, 0], log["com_w"][:, 1], "k-", lw=1.5, label="CoM measured")
    ax_top.plot(log["xcom_w"][:, 0], log["xcom_w"][:, 1], "-", color="tab:green", lw=0.8,
                label="XCoM measured")
    ax_top.plot(log["zmp_w"][:, 0], log["zmp_w"][:, 1], ".", color="tab:orange", ms=1, label="ZMP measured")
    pts = np.vstack([log["com_w"][:, :2], [np.asarray(fs.position_w)[:2] for fs in the_plan.footsteps]])
    lo, hi = pts.min(axis=0) - 0.25, pts.max(axis=0) + 0.25
    ax_top.set_xlim(lo[0], hi[0])
    ax_top.set_ylim(lo[1], hi[1])
    ax_top.set_aspect("equal", adjustable="box")
    ax_top.set_xlabel("x world [m]")
    ax_top.set_ylabel("y world [m]")
    title = "Walk from above" + (f" (FELL at {result.fall_time_s:.2f} s)" if result.fell else "")
    ax_top.set_title(title)
    ax_top.legend(loc="best", fontsize=8)
    ax_top.grid(True, alpha=0.3)

    ax_x.plot(t, log["com_plan_w"][:, 0], "k--", lw=1, label="plan")
    ax_x.plot(t, log["com_ref_w"][:, 0], color="tab:purple", lw=1, label="MPC ref")
    ax_x.plot(t, log["com_w"][:, 0], "k-", lw=1.2, label="measured")
    ax_x.set_ylabel("CoM x [m]")
    ax_x.legend(fontsize=8)
    ax_y.plot(t, log["com_plan_w"][:, 1], "k--", lw=1)
    ax_y.plot(t, log["com_ref_w"][:, 1], color="tab:purple", lw=1)
    ax_y.plot(t, log["com_w"][:, 1], "k-", lw=1.2)
    ax_y.plot(t, log["zmp_w"][:, 1], ".", color="tab:orange", ms=0.8, label="ZMP measured")
    ax_y.set_ylabel("CoM / ZMP y [m]")
    ax_y.legend(fontsize=8)
    ax_z.plot(t, log["com_plan_w"][:, 2], "k--", lw=1, label="plan (eq. 3 + 8)")
    ax_z.plot(t, log["com_w"][:, 2], "k-", lw=1.2, label="measured")
    ax_z.set_ylabel("CoM z [m]")
    ax_z.set_xlabel("time [s]")
    ax_z.legend(fontsize=8)
    ax_m.plot(t, 100 * log["mos_m"], color="tab:green", lw=1.2, label="measured XCoM MoS")
    ax_m.plot(t, 100 * log["mpc_mos_m"], color="tab:olive", lw=0.8, label="MPC min predicted MoS")
    ax_m.axhline(0.0, color="k", lw=0.6)
    ax_m.axhline(100 * result.config.mpc.problem.mos_margin_m, color="tab:green", lw=0.6, ls=":",
                 label="MoS margin")
    finite = np.concatenate([100 * log["mos_m"], 100 * log["mpc_mos_m"]])
    finite = finite[np.isfinite(finite)]
    if finite.size:  # a fall sends the MoS to -metres; keep the walking range readable
        ax_m.set_ylim(max(finite.min() - 1.0, -20.0), min(finite.max() + 1.0, 20.0))
    ax_m.set_ylabel("MoS [cm] (clipped to +-20)")
    ax_m.set_xlabel("time [s]")
    ax_m.legend(fontsize=8)
    for ax in (ax_x, ax_y, ax_z, ax_m):
        for ph in the_plan.phases:  # double supports shaded
            if ph.support == "double":
                ax.axvspan(ph.t_start_s, ph.t_end_s, color="0.85", alpha=0.5, lw=0)
        ax.grid(True, alpha=0.3)
    path = Path(path)
    fig.savefig(path, dpi=100)
    return path
