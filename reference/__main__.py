"""``python -m reference``: plan the default request on Talos-like geometry and print a summary."""

from __future__ import annotations

from reference.planner import plan
from reference.request import GaitRequest, WalkerGeometry


def main() -> None:
    """Print the footsteps table, cadence, A_y and duration of the default plan."""
    geometry = WalkerGeometry()
    print(
        f"walker: legs {geometry.leg_length_left_m} / {geometry.leg_length_right_m} m, sole "
        f"{geometry.sole_length_m} x {geometry.sole_width_m} m, d_h {geometry.d_h_m} m, {geometry.mass_kg} kg"
    )
    print(plan(GaitRequest(), geometry).summary())


if __name__ == "__main__":
    main()
