"""``python -m reference [--human]``: the default plan on Talos-like geometry, or the human-data table."""

from __future__ import annotations

import argparse

from reference.human_gait import comparison_table
from reference.planner import plan
from reference.request import GaitRequest, WalkerGeometry


def main() -> None:
    """Print the footsteps table, cadence, A_y and duration of the default plan (or ``--human``)."""
    parser = argparse.ArgumentParser(prog="python -m reference", description=__doc__)
    parser.add_argument("--human", action="store_true", help="compare the amplitude laws with human data")
    args = parser.parse_args()
    if args.human:
        print("Without heel strike (eq. 8 off):")
        print(comparison_table(0.0))
        print("\nWith a heel-strike pitch of 0.35 rad (eq. 8):")
        print(comparison_table(0.35))
        return
    geometry = WalkerGeometry()
    print(
        f"walker: legs {geometry.leg_length_left_m} / {geometry.leg_length_right_m} m, sole "
        f"{geometry.sole_length_m} x {geometry.sole_width_m} m, d_h {geometry.d_h_m} m, {geometry.mass_kg} kg"
    )
    print(plan(GaitRequest(), geometry).summary())


if __name__ == "__main__":
    main()
