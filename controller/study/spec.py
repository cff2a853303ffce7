"""A sweep spec (TOML file or command-line axes) and its expansion into validated cells.

Format (every key a dotted :class:`controller.walk.WalkConfig` path, quoted, or as nested tables)::

    name = "constraint-sets"            # optional; also timeout_s = 900, retries = 1
    [base]                              # overrides of the default configuration, for every case
    "gait.n_steps" = 4
    [axes]                              # the cartesian product of these
    "mpc.problem.constraint_set" = ["zmp", "zmp+mos"]
    "mpc.problem.mos_margin_m" = { start = 0.0, stop = 0.02, num = 3 }     # inclusive linspace
    "gait.speed_mps" = { start = 0.2, stop = 0.6, step = 0.2 }     # stop included
    [[cases]]                           # explicit cases, each crossed with the axes
    name = "turn"                       # optional: the case's name (column cell.case)
    "gait.turn_rate_rps" = 0.3
    [bisect]                            # per cell: the largest value that survives
    field = "push.force_w"
    direction = [0.0, 1.0, 0.0]         # a vector field is probed as value * direction
    lo = 0.0
    hi = 800.0
    tol = 25.0

The string ``"null"`` stands for None (TOML has no null). Every case's configuration is built, so checked,
before any case runs: an unknown field, an empty axis or a rejected value raises
:class:`reference.errors.InvalidParameterError` naming the field and the value.
"""

from __future__ import annotations

import itertools
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from controller.study.fields import apply_overrides, check_kept_by_robot, get_field, with_field
from controller.study.runner import Bisection, Cell
from reference.errors import InvalidParameterError

__all__ = ["Axis", "BisectSpec", "SweepSpec", "build_cells", "load_spec", "parse_assignment",
           "parse_overrides", "spec_from_mapping"]

_SPEC_KEYS = ("name", "timeout_s", "retries", "base", "axes", "cases", "bisect")
_RANGE_KEYS = {"start", "stop", "num", "step"}
_BISECT_KEYS = {"field", "lo", "hi", "tol", "direction"}
#: How far past ``stop`` a ``step`` range may land and still include ``stop`` (relative to the step).
_RANGE_STOP_TOL = 1e-9


@dataclass(frozen=True)
class Axis:
    """One swept field: its dotted path and the values it takes."""

    path: str
    values: tuple[Any, ...]


@dataclass(frozen=True)
class BisectSpec:
    """The largest survivable value of ``path`` in [lo, hi] to ``tol``; a vector field is v * direction."""

    path: str
    lo: float
    hi: float
    tol: float
    direction: tuple[float, ...] | None = None

    def value(self, v: float) -> Any:
        return v if self.direction is None else [v * d for d in self.direction]


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: fixed overrides, axes (cartesian product), explicit cases, an optional bisection."""

    base: tuple[tuple[str, Any], ...] = ()
    axes: tuple[Axis, ...] = ()
    cases: tuple[tuple[tuple[str, Any], ...], ...] = ()
    case_names: tuple[str, ...] = ()
    bisect: BisectSpec | None = None
    name: str = "sweep"
    timeout_s: float = 900.0
    retries: int = 1

    @property
    def n_cells(self) -> int:
        return math.prod(len(a.values) for a in self.axes) * max(1, len(self.cases))


def _null(value: Any) -> Any:
    if isinstance(value, list):
        return [_null(v) for v in value]
    return None if value == "null" else value


def _flatten(table: Mapping[str, Any], prefix: str = "", *, stop_at_ranges: bool = False) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = prefix + key
        if isinstance(value, Mapping) and not (stop_at_ranges and set(value) <= _RANGE_KEYS):
            out.update(_flatten(value, path + ".", stop_at_ranges=stop_at_ranges))
        else:
            out[path] = _null(value)
    return out


def _range(path: str, r: Mapping[str, Any]) -> tuple[float, ...]:
    where = f"axes.{path}"
    if not ({"start", "stop"} <= set(r) and len({"num", "step"} & set(r)) == 1):
        raise InvalidParameterError(where, dict(r), "{start, stop} with one of num or step")
    start, stop = r["start"], r["stop"]
    for k in ("start", "stop"):
        if isinstance(r[k], bool) or not isinstance(r[k], (int, float)) or not math.isfinite(r[k]):
            raise InvalidParameterError(f"{where}.{k}", r[k], "a finite number")
    if "num" in r:
        num = r["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise InvalidParameterError(f"{where}.num", num, "an integer >= 1")
        return tuple(float(start) if num == 1 else _tidy(start + i * (stop - start) / (num - 1))
                     for i in range(num))
    step = r["step"]
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not step > 0 or stop < start:
        raise InvalidParameterError(f"{where}.step", step, "a number > 0 with start <= stop")
    n = math.floor((stop - start) / step + _RANGE_STOP_TOL) + 1
    return tuple(_tidy(start + i * step) for i in range(n))


def _tidy(x: float) -> float:
    """0.6000000000000001 -> 0.6: range points as a person writes them (12 significant digits)."""
    return float(f"{x:.12g}")


def _axis(path: str, values: Any) -> Axis:
    if isinstance(values, Mapping):
        values = _range(path, values)
    if not isinstance(values, (list, tuple)):
        values = [values]
    if len(values) == 0:
        raise InvalidParameterError(f"axes.{path}", list(values), "a non-empty list of values or a range")
    return Axis(path, tuple(values))


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InvalidParameterError(name, value, "a finite number")
    return float(value)


def _bisect(table: Mapping[str, Any]) -> BisectSpec:
    unknown = set(table) - _BISECT_KEYS
    if unknown or not {"field", "lo", "hi", "tol"} <= set(table):
        raise InvalidParameterError("bisect", dict(table), f"keys field, lo, hi, tol (and direction); "
                                                           f"unknown: {sorted(unknown)}")
    direction = table.get("direction")
    if direction is not None:
        if not isinstance(direction, list) or not direction:
            raise InvalidParameterError("bisect.direction", direction, "a list of numbers")
        norm = math.sqrt(sum(_number("bisect.direction", d) ** 2 for d in direction))
        if norm == 0:
            raise InvalidParameterError("bisect.direction", direction, "a non-zero vector")
        direction = tuple(float(d) / norm for d in direction)
    lo, hi = _number("bisect.lo", table["lo"]), _number("bisect.hi", table["hi"])
    return BisectSpec(str(table["field"]), lo, hi, _number("bisect.tol", table["tol"]), direction)


def spec_from_mapping(data: Mapping[str, Any]) -> SweepSpec:
    """A :class:`SweepSpec` from a parsed TOML document (structure checked; fields checked by build_cells)."""
    unknown = sorted(set(data) - set(_SPEC_KEYS))
    if unknown:
        raise InvalidParameterError("spec key", unknown[0], f"one of {_SPEC_KEYS}")
    base = tuple(_flatten(data.get("base", {})).items())
    axes = tuple(_axis(p, v) for p, v in _flatten(data.get("axes", {}), stop_at_ranges=True).items())
    cases = data.get("cases", [])
    if not isinstance(cases, list) or not all(isinstance(c, Mapping) and c for c in cases):
        raise InvalidParameterError("cases", cases, "a list of non-empty tables ([[cases]])")
    bisect = _bisect(data["bisect"]) if "bisect" in data else None
    timeout_s = _number("timeout_s", data.get("timeout_s", SweepSpec.timeout_s))
    if timeout_s <= 0:
        raise InvalidParameterError("timeout_s", timeout_s, "a number > 0 [s]")
    retries = data.get("retries", SweepSpec.retries)
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise InvalidParameterError("retries", retries, "an integer >= 0")
    names = tuple(str(c.get("name", f"case {i}")) for i, c in enumerate(cases))
    groups = tuple(tuple(_flatten({k: v for k, v in c.items() if k != "name"}).items()) for c in cases)
    return SweepSpec(base, axes, groups, names, bisect, str(data.get("name", SweepSpec.name)), timeout_s,
                     retries)


def load_spec(path: Path) -> SweepSpec:
    """Read a TOML sweep spec."""
    try:
        data = tomllib.loads(Path(path).read_text())
    except tomllib.TOMLDecodeError as err:
        raise InvalidParameterError("spec", str(path), f"valid TOML ({err})") from err
    return spec_from_mapping(data)


def _split_top_level(text: str) -> list[str]:
    """Split on commas outside brackets and quotes: ``a,[1,2],b`` -> ``a``, ``[1,2]``, ``b``."""
    parts, depth, quote, cur = [], 0, "", ""
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        cur += ch
    parts.append(cur)
    return [p.strip() for p in parts]


def _literal(token: str) -> Any:
    """A command-line value: a TOML literal (number, boolean, quoted string, list) or else a bare string."""
    try:
        return _null(tomllib.loads(f"v = {token}")["v"])
    except tomllib.TOMLDecodeError:
        return _null(token)


def parse_overrides(items: list[str], *, option: str) -> dict[str, Any]:
    """``PATH=VALUE`` items (a CLI's repeated ``option``) as {dotted path: value}, one value each."""
    out = {}
    for item in items:
        path, values = parse_assignment(item, option=option)
        if len(values) != 1:
            raise InvalidParameterError(option, item, "PATH=VALUE (one value)")
        out[path] = values[0]
    return out


def parse_assignment(text: str, *, option: str) -> tuple[str, list[Any]]:
    """``PATH=V1,V2,...`` or ``PATH=START:STOP:STEP`` (stop included) from the command line."""
    path, sep, rhs = text.partition("=")
    if not sep or not path.strip() or not rhs.strip():
        raise InvalidParameterError(option, text, "PATH=V1,V2,... or PATH=START:STOP:STEP")
    path = path.strip()
    pieces = rhs.split(":")
    if len(pieces) == 3 and "[" not in rhs:
        try:
            start, stop, step = (float(p) for p in pieces)
        except ValueError:
            pass
        else:
            return path, list(_range(path, {"start": start, "stop": stop, "step": step}))
    return path, [_literal(t) for t in _split_top_level(rhs)]


def _check_robot(config: Any, where: str) -> None:
    from robots import ROBOT_CONFIGS

    if config.robot not in ROBOT_CONFIGS:
        raise InvalidParameterError(where, config.robot, f"one of {sorted(ROBOT_CONFIGS)}")


def build_cells(spec: SweepSpec, base_config: Any = None) -> list[Cell]:
    """Every cell of ``spec``, each configuration built (hence validated) before anything runs.

    Raises:
        InvalidParameterError: naming the dotted field and the value that the configuration rejects.
    """
    from controller.walk import WalkConfig

    start = base_config if base_config is not None else WalkConfig()
    base = apply_overrides(start, dict(spec.base))
    for axis in spec.axes:
        get_field(base, axis.path)
    groups: Sequence[tuple[tuple[str, Any], ...]] = spec.cases or ((),)
    names: Sequence[str | None] = spec.case_names or (None,) * len(groups)
    cells: list[Cell] = []
    for point in itertools.product(*(axis.values for axis in spec.axes)):
        for name, group in zip(names, groups, strict=True):
            overrides = {**dict(zip((a.path for a in spec.axes), point, strict=True)), **dict(group)}
            config = apply_overrides(start, {**dict(spec.base), **overrides})  # all at once: see fields
            _check_robot(config, "robot")
            check_kept_by_robot(config, overrides)
            labels = {**({"case": name} if name is not None else {}), **overrides}
            cells.append(_cell(spec.bisect, labels, config))
    return cells


def _cell(bisect: BisectSpec | None, labels: dict[str, Any], config: Any) -> Cell:
    if bisect is None:
        return Cell(labels, config)
    current = get_field(config, bisect.path)
    if isinstance(current, tuple) != (bisect.direction is not None):
        raise InvalidParameterError("bisect.direction", bisect.direction,
                                    f"a direction exactly when {bisect.path} is a vector (it is {current!r})")

    def config_at(value: float, _config: Any = config) -> Any:
        return with_field(_config, bisect.path, bisect.value(value))

    for v in (bisect.lo, bisect.hi):
        config_at(v)  # both ends must be configurations the walk accepts
    return Cell(labels, bisection=Bisection(bisect.path, bisect.lo, bisect.hi, bisect.tol, config_at))
