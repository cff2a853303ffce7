"""The push-recovery protocol: the largest survivable push by direction, phase and duration, by bisection.

A walk of ``step_index + 1 + steps_after`` steps (default 7) is pushed on the base during step
``step_index`` (default 2, the third step) for ``duration_s``; it survives when it takes every planned step
(so at least ``steps_after`` after the push) and finishes standing. The push is bisected in velocity change
dv = impulse / robot mass [m/s] (to ``tol_dv_mps``, default 0.02 m/s, about 1.8 N s on Talos).

Directions are relative to the **stance foot** of the pushed step, in its yaw frame: ``forward``,
``backward``, ``outward`` (away from the stance foot's side, i.e. towards the swing foot: to the right when
standing on the left foot, so it flips with the stance side), ``inward``, and the four diagonals
(``forward-outward``, ...). Phases: ``ssNN`` pushes at NN % of the step's single support, ``ds`` at the middle
of the double support just before it (whose stance foot is the one the step will stand on).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controller.study.engines import Engine
from controller.study.fields import apply_overrides, check_kept_by_robot, with_field
from controller.study.runner import Bisection, Cell, RunOptions, SweepReport, run_cells
from reference.errors import InvalidParameterError

__all__ = ["DIRECTIONS", "PHASES", "PushCase", "PushProtocol", "PushResult", "push_cells", "push_config",
           "run_push_study", "worst_by_direction"]

_D = math.sqrt(0.5)
#: (forward, outward) components of each direction in the stance foot's frame, and its angle [deg].
DIRECTIONS: dict[str, tuple[float, float]] = {
    "forward": (1.0, 0.0), "forward-outward": (_D, _D), "outward": (0.0, 1.0),
    "backward-outward": (-_D, _D), "backward": (-1.0, 0.0), "backward-inward": (-_D, -_D),
    "inward": (0.0, -1.0), "forward-inward": (_D, -_D),
}
#: The phases of the standard protocol (issue 12): 20 / 45 / 70 % of single support, mid double support.
PHASES: tuple[str, ...] = ("ss20", "ss45", "ss70", "ds")


def direction_deg(name: str) -> float:
    """Angle of a direction from forward towards outward [deg] (for polar plots)."""
    fwd, out = DIRECTIONS[name]
    return math.degrees(math.atan2(out, fwd))


def _phase_fraction(phase: str) -> float | None:
    """``ssNN`` -> NN / 100 of single support; ``ds`` -> None (mid double support)."""
    if phase == "ds":
        return None
    if phase.startswith("ss"):
        try:
            pct = float(phase[2:])
        except ValueError:
            pct = -1.0
        if 0.0 <= pct <= 100.0:
            return pct / 100.0
    raise InvalidParameterError("phase", phase, "'ssNN' (NN % of single support, 0-100) or 'ds'")


@dataclass(frozen=True)
class PushProtocol:
    """What to push (SI units): directions and phases (names above), push duration [s], the pushed step's
    index and the steps after it, the bisection's upper end and tolerance in velocity change [m/s]."""

    directions: tuple[str, ...] = tuple(DIRECTIONS)
    phases: tuple[str, ...] = PHASES
    duration_s: float = 0.1
    step_index: int = 2
    steps_after: int = 4
    max_dv_mps: float = 1.5
    tol_dv_mps: float = 0.02

    def __post_init__(self) -> None:
        if not self.directions:
            raise InvalidParameterError("directions", self.directions, f"some of {tuple(DIRECTIONS)}")
        for d in self.directions:
            if d not in DIRECTIONS:
                raise InvalidParameterError("direction", d, f"one of {tuple(DIRECTIONS)}")
        if not self.phases:
            raise InvalidParameterError("phases", self.phases, "some of 'ssNN' or 'ds'")
        for p in self.phases:
            _phase_fraction(p)
        for name in ("duration_s", "max_dv_mps", "tol_dv_mps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise InvalidParameterError(name, value, "a number > 0")
        for name, least in (("step_index", 1), ("steps_after", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise InvalidParameterError(name, value, f"an integer >= {least}")

    @property
    def n_steps(self) -> int:
        return self.step_index + 1 + self.steps_after


@dataclass(frozen=True)
class PushCase:
    """Where and when one protocol push lands: start [s, walk clock], unit direction in world axes."""

    start_s: float
    direction_w: tuple[float, float, float]
    stance_side: str


@functools.lru_cache(maxsize=8)
def _walker_geometry(robot: str) -> Any:
    """The planner's :class:`reference.WalkerGeometry` of a robot (by name), loaded once per process: every
    probe of a bisection plans its push with it (loading the robot each time cost 0.1 s a probe)."""
    from controller.walk import geometry_from_robot
    from robots import load_robot

    return geometry_from_robot(load_robot(robot))


def _timing(config: Any, protocol: PushProtocol, direction: str, phase: str) -> PushCase:
    from reference import plan

    the_plan = plan(config.gait, _walker_geometry(config.robot), t0_s=config.settle_s)
    steps = the_plan.footsteps
    fs = steps[protocol.step_index]
    stance_side = "right" if fs.side == "left" else "left"
    stance = next((s for s in reversed(steps[: protocol.step_index]) if s.side == stance_side), fs)
    fraction = _phase_fraction(phase)
    if fraction is None:
        t_before = steps[protocol.step_index - 1].t_touchdown_s
        start = 0.5 * (t_before + fs.t_liftoff_s) - 0.5 * protocol.duration_s
    else:
        start = fs.t_liftoff_s + fraction * (fs.t_touchdown_s - fs.t_liftoff_s)
    fwd, out = DIRECTIONS[direction]
    yaw = stance.yaw_rad
    forward_w = (math.cos(yaw), math.sin(yaw))
    left_w = (-math.sin(yaw), math.cos(yaw))
    outward_sign = -1.0 if stance_side == "left" else 1.0  # away from the stance foot's side
    x = fwd * forward_w[0] + out * outward_sign * left_w[0]
    y = fwd * forward_w[1] + out * outward_sign * left_w[1]
    return PushCase(max(start, 0.0), (x, y, 0.0), stance_side)


def push_config(config: Any, protocol: PushProtocol, direction: str, phase: str, dv_mps: float,
                *, mass_kg: float) -> Any:
    """``config`` pushed with velocity change ``dv_mps`` [m/s] (force = dv m / duration) per the protocol."""
    case = _timing(config, protocol, direction, phase)
    force_n = dv_mps * mass_kg / protocol.duration_s
    return apply_overrides(config, {"push.force_w": [force_n * c for c in case.direction_w],
                                    "push.start_s": case.start_s, "push.duration_s": protocol.duration_s})


def push_cells(base: Any, protocol: PushProtocol, variants: Mapping[str, Mapping[str, Any]] | None = None
               ) -> list[Cell]:
    """One bisection cell per variant x direction x phase; ``variants`` name config overrides (e.g. the
    constraint set, step adaptation) and are validated here, before any case runs."""
    from robots import load_robot

    base = with_field(base, "gait.n_steps", protocol.n_steps)
    mass_kg = load_robot(base.robot).mass_kg
    cells = []
    for variant, overrides in (variants or {"default": {}}).items():
        config = apply_overrides(base, overrides)
        check_kept_by_robot(config, overrides)
        for direction in protocol.directions:
            for phase in protocol.phases:
                def config_at(dv: float, _c: Any = config, _d: str = direction, _p: str = phase) -> Any:
                    return push_config(_c, protocol, _d, _p, dv, mass_kg=mass_kg)

                config_at(protocol.max_dv_mps)  # the strongest push must be a valid configuration
                labels = {"variant": variant, "direction": direction,
                          "direction_deg": direction_deg(direction), "phase": phase,
                          "duration_s": protocol.duration_s, "mass_kg": mass_kg}
                cells.append(Cell(labels, bisection=Bisection("push_dv_mps", 0.0, protocol.max_dv_mps,
                                                              protocol.tol_dv_mps, config_at)))
    return cells


@dataclass(frozen=True)
class PushResult:
    """One cell's result: the largest survived velocity change [m/s] and impulse [N s] (None on error)."""

    variant: str
    direction: str
    phase: str
    dv_mps: float | None
    impulse_ns: float | None
    error: str


def _results(report: SweepReport) -> list[PushResult]:
    out = []
    for c in report.cells:
        dv = c.get("bisect_survived")
        dv = None if dv is None else round(dv, 9)  # bisection midpoints: 0.30000000000000004 -> 0.3
        out.append(PushResult(c["cell.variant"], c["cell.direction"], c["cell.phase"], dv,
                              None if dv is None else dv * c["cell.mass_kg"], c["error"]))
    return out


def worst_by_direction(results: Sequence[PushResult], variant: str) -> dict[str, float | None]:
    """The survivable velocity change [m/s] of each direction, the worst over phases (None if any failed)."""
    out: dict[str, float | None] = {}
    for r in results:
        if r.variant != variant:
            continue
        prev = out.get(r.direction, math.inf)
        out[r.direction] = None if r.dv_mps is None or prev is None else min(prev, r.dv_mps)
    return out


def run_push_study(base: Any, protocol: PushProtocol, results_dir: Path, engine: Engine,
                   options: RunOptions | None = None, *,
                   variants: Mapping[str, Mapping[str, Any]] | None = None,
                   progress: bool = True) -> tuple[list[PushResult], SweepReport]:
    """Bisect every (variant, direction, phase) cell in parallel on ``engine``; rows go to ``results_dir``."""
    cells = push_cells(base, protocol, variants)
    report = run_cells(cells, results_dir, engine, options or RunOptions(), progress=progress)
    return _results(report), report


def format_push_table(results: Sequence[PushResult], phases: Sequence[str]) -> str:
    """Largest survived dv [m/s] by variant and direction, one column per phase, and the worst."""
    header = ["variant", "direction", *phases, "worst [m/s]"]
    rows = []
    keys = list(dict.fromkeys((r.variant, r.direction) for r in results))
    by = {(r.variant, r.direction, r.phase): r for r in results}
    for variant, direction in keys:
        values = [by[k].dv_mps if (k := (variant, direction, p)) in by else None for p in phases]
        worst = None if any(v is None for v in values) else min(values)
        rows.append([variant, direction, *("error" if v is None else f"{v:.2f}" for v in values),
                     "error" if worst is None else f"{worst:.2f}"])
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in [header, *rows])
