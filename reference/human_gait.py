"""Compare the planner's amplitude laws with published human CoM excursions (../shared/data/human_gait.md).

Orendurff et al. 2004 (treadmill, 10 adults) give ML and vertical CoM peak-to-peak excursions at 0.7 and
1.6 m/s; their per-speed step length and width were not found. The comparison therefore ASSUMES typical
values, stated in :data:`ASSUMED_GAIT`: cadence about 89 and 126 steps/min (step lengths 0.47 and 0.76 m),
step width 0.10 m (Hof et al. 2007: stride width 9 +- 3 cm), pendulum length h_iF0 = 0.57 h_body = 1.0 m
for h_body = 1.75 m (eq. 8 text), d_h = 0.10 m, double-support share 0.2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reference.gait_laws import AMPLITUDE_LAWS
from reference.planner import plan
from reference.request import GaitRequest, WalkerGeometry

__all__ = [
    "ASSUMED_GAIT",
    "HUMAN_GEOMETRY",
    "ORENDURFF_2004",
    "HumanComparison",
    "compare_with_orendurff",
    "comparison_table",
]

ORENDURFF_2004 = {0.7: (0.070, 0.0274), 1.6: (0.039, 0.0483)}
"""speed [m/s] -> (ML CoM p-p [m], vertical CoM p-p [m]), Orendurff et al. 2004 (secondary sources)."""

ASSUMED_GAIT = {0.7: (0.47, 0.10), 1.6: (0.76, 0.10)}
"""speed [m/s] -> (step length [m], step width [m]): assumptions, the published table was not found."""

HUMAN_GEOMETRY = WalkerGeometry(
    leg_length_left_m=1.0, leg_length_right_m=1.0, sole_length_m=0.26, sole_width_m=0.09, d_h_m=0.10,
    mass_kg=70.0,
)
"""A 1.75 m adult: h_iF0 = 0.57 h_body, d_h = 10 cm."""


@dataclass(frozen=True)
class HumanComparison:
    """One row: law, speed [m/s], heel-strike pitch [rad], predicted and measured p-p excursions [m]."""

    law: str
    speed_mps: float
    heel_strike_pitch_rad: float
    ml_pp_m: float
    vertical_pp_m: float
    ml_pp_measured_m: float
    vertical_pp_measured_m: float


def compare_with_orendurff(heel_strike_pitch_rad: float = 0.0) -> list[HumanComparison]:
    """Plan 8 steps per law and speed; measure the steady-state excursions (steps 3 and 4)."""
    rows = []
    for law in AMPLITUDE_LAWS:
        for speed, (ml_ref, vz_ref) in ORENDURFF_2004.items():
            step_length, step_width = ASSUMED_GAIT[speed]
            request = GaitRequest(
                speed_mps=speed, step_length_m=step_length, step_width_m=step_width, n_steps=8,
                amplitude_law=law, heel_strike_pitch_rad=heel_strike_pitch_rad,
            )
            p = plan(request, HUMAN_GEOMETRY, require_feasible_com=False)  # the model's kinematics only
            single = [ph for ph in p.phases if ph.support != "double"]
            s = p.sample(np.linspace(single[2].t_start_s, single[4].t_start_s, 2001))
            rows.append(HumanComparison(
                law=law, speed_mps=speed, heel_strike_pitch_rad=heel_strike_pitch_rad,
                ml_pp_m=float(np.ptp(s.com_w[:, 1])), vertical_pp_m=float(np.ptp(s.com_w[:, 2])),
                ml_pp_measured_m=ml_ref, vertical_pp_measured_m=vz_ref,
            ))
    return rows


def comparison_table(heel_strike_pitch_rad: float = 0.0) -> str:
    """Markdown table of :func:`compare_with_orendurff` in cm."""
    lines = [
        "| law | v (m/s) | ML p-p model (cm) | ML p-p Orendurff (cm) | vert. p-p model (cm) "
        "| vert. p-p Orendurff (cm) |",
        "|---|---|---|---|---|---|",
    ]
    for r in compare_with_orendurff(heel_strike_pitch_rad):
        lines.append(
            f"| {r.law} | {r.speed_mps} | {100 * r.ml_pp_m:.1f} | {100 * r.ml_pp_measured_m:.1f} | "
            f"{100 * r.vertical_pp_m:.1f} | {100 * r.vertical_pp_measured_m:.2f} |"
        )
    return "\n".join(lines)
