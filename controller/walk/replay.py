"""``replay.html``: a standalone meshcat animation of a walk (footsteps, CoM path, XCoM, BoS, forces)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from reference import Plan, halfplanes_to_polygon
from robots import Footprint, ReplayFrames, RobotModel
from robots.meshcat_frames import subsample_indices

if TYPE_CHECKING:
    from controller.walk.result import WalkResult

__all__ = ["footprints", "replay_frames_from_log", "write_walk_replay"]

#: Vertices per BoS polygon in the replay (polygons with fewer vertices repeat their last one).
BOS_POLYGON_VERTICES = 16


def replay_frames_from_log(result: WalkResult, fps: float) -> ReplayFrames:
    """Subsample the walk log to ``fps`` and attach the BoS polygon of each frame's CoP pair (eq. 9)."""
    log = result.log
    idx = subsample_indices(log["t_s"], fps)
    t = log["t_s"][idx]
    A, b = result.plan.bos_halfplanes(t, result.bos)
    polys = np.zeros((len(idx), BOS_POLYGON_VERTICES, 2))
    for k in range(len(idx)):
        poly = halfplanes_to_polygon(A[k], b[k])[:BOS_POLYGON_VERTICES]
        if len(poly) == 0:
            poly = np.repeat(log["xcom_w"][idx[k]][None, :], 1, axis=0)
        polys[k, : len(poly)] = poly
        polys[k, len(poly):] = poly[-1]
    points = np.stack([log["left_foot_w"][idx], log["right_foot_w"][idx]], axis=1)
    forces = np.stack([log["wrench_left_w"][idx, :3], log["wrench_right_w"][idx, :3]], axis=1)
    return ReplayFrames(t_s=t, q=log["q"][idx], com_w=log["com_w"][idx], xcom_w=log["xcom_w"][idx],
                        bos_polygons_w=polys, contact_points_w=points, contact_forces_w=np.nan_to_num(forces))


def write_walk_replay(result: WalkResult, path: Path, fps: float = 30.0) -> Path:
    """Write the offline HTML replay of ``result`` to ``path``."""
    from robots import write_replay

    return write_replay(path, result.robot, replay_frames_from_log(result, fps),
                        footprints(result.plan, result.robot), fps=fps)


def footprints(the_plan: Plan, robot: RobotModel) -> list[Footprint]:
    """The plan's footsteps as sole rectangles for the viewers (left blue, right red)."""
    return [
        Footprint(center_w=np.asarray(fs.position_w, float), yaw_rad=float(fs.yaw_rad), side=fs.side,
                  half_length_m=robot.sole_half_length_m, half_width_m=robot.sole_half_width_m)
        for fs in the_plan.footsteps
    ]
