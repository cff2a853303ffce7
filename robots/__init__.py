"""Robot models (Pinocchio, example-robot-data) and the MuJoCo physics test bed."""

__all__: list[str] = []
