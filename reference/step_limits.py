"""Kinematic limits of one step, as numbers (a robot's are derived in ``robots.step_limits``).

A footstep is placed relative to the stance foot that supports the swing: in the stance sole's frame (x along
the stance foot's yaw, y toward the swing side, so a left swing has y to the left and a right swing to the
right) the swing sole centre d = R(yaw_stance)^T (p_swing - p_stance) must satisfy

    -max_backward_m <= d_x <= max_forward_m,     min_width_m <= d_y <= max_width_m.

d_y >= min_width_m > 0 is the no-crossing condition. The sole-overlap test of the planner (separating
axes) is made linear with the yaw fixed: the soles are apart along the stance y axis if
d_y >= w_st/2 + l/2 |sin(dyaw)| + w/2 |cos(dyaw)| + sole_clearance_m (the support radii of both
rectangles on that axis), so the effective lower bound is the larger of the two (``min_lateral_m``);
where the planned step is apart only along the stance x axis (the short inner steps of side-stepping:
0.108 m across, 0.25 m ahead at 0.1 m/s), the MPC keeps them apart that way instead,
|d_x| >= l_st/2 + l/2 |cos(dyaw)| + w/2 |sin(dyaw)| + sole_clearance_m, with d_y >= min_width_m
(``controller.mpc.step_kernels.footstep_table``). The separating axis is chosen from the planned step, so
the planned step is always feasible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from reference.errors import InvalidParameterError
from reference.validation import check_positive

__all__ = ["StepLimits"]


@dataclass(frozen=True)
class StepLimits:
    """Reach of one step in the stance sole frame [m] (see the module docstring).

    Attributes:
        max_forward_m, max_backward_m: sole-centre displacement along the stance foot's x [m].
        min_width_m, max_width_m: lateral displacement toward the swing side [m]; min > 0 (no crossing).
        sole_clearance_m: extra lateral gap kept between the two sole rectangles [m].
        source: how the numbers were obtained (free text, for reports).
    """

    max_forward_m: float
    max_backward_m: float
    min_width_m: float
    max_width_m: float
    sole_clearance_m: float = 0.01
    source: str = ""

    def __post_init__(self) -> None:
        for name in ("max_forward_m", "max_backward_m", "min_width_m", "max_width_m"):
            check_positive(name, getattr(self, name))
        check_positive("sole_clearance_m", self.sole_clearance_m, allow_zero=True)
        if self.max_width_m <= self.min_width_m:
            raise InvalidParameterError("max_width_m", self.max_width_m,
                                        f"a width > min_width_m = {self.min_width_m} m")

    def min_lateral_m(self, sole_length_m: float, sole_width_m: float, yaw_difference_rad: float) -> float:
        """Lower bound on d_y [m]: no crossing, no sole overlap at this yaw difference (module docstring)."""
        c, s = abs(math.cos(yaw_difference_rad)), abs(math.sin(yaw_difference_rad))
        overlap_free = 0.5 * sole_width_m + 0.5 * sole_length_m * s + 0.5 * sole_width_m * c
        return max(self.min_width_m, overlap_free + self.sole_clearance_m)
