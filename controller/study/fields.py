"""A :class:`controller.walk.WalkConfig` seen as dotted field paths: read, override, flatten, hash.

Paths are resolved through the nested frozen dataclasses (``gait.speed_mps``, ``mpc.problem.constraint_set``,
``push.force_w``), so a field renamed or added elsewhere only changes the strings of a spec, never this code.
An override rebuilds the path's dataclasses with :func:`dataclasses.replace`, so every ``__post_init__``
check runs; its error is re-raised naming the dotted path and the value.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import types
import typing
from collections.abc import Mapping
from typing import Any

from reference.errors import InvalidParameterError, SaddlewalkError

__all__ = [
    "apply_overrides",
    "config_hash",
    "field_names",
    "flatten_config",
    "get_field",
    "stable_hash",
    "with_field",
]


def _fields(obj_or_type: Any) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(obj_or_type)}


def _dataclass_type(hint: Any) -> type | None:
    """The dataclass in a type hint (``BosParams`` for ``BosParams | None``), or None."""
    if dataclasses.is_dataclass(hint) and isinstance(hint, type):
        return hint
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        for arg in typing.get_args(hint):
            if dataclasses.is_dataclass(arg) and isinstance(arg, type):
                return arg
    return None


def _default_constructible(cls: type) -> bool:
    return all(f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
               for f in dataclasses.fields(cls) if f.init)


def field_names(config_type: type) -> list[str]:
    """Every leaf field's dotted path of a dataclass type, nested (also optional) dataclasses expanded."""
    hints = typing.get_type_hints(config_type)
    names: list[str] = []
    for name in _fields(config_type):
        sub = _dataclass_type(hints[name])
        names.extend(f"{name}.{n}" for n in field_names(sub)) if sub else names.append(name)
    return names


def get_field(config: Any, path: str) -> Any:
    """The value at dotted ``path`` (an unset optional dataclass reads as its default instance)."""
    obj = config
    for i, part in enumerate(path.split(".")):
        if not dataclasses.is_dataclass(obj) or part not in _fields(obj):
            raise InvalidParameterError("field", path, _expected_fields(config, path.split(".")[:i]))
        value = getattr(obj, part)
        if value is None and i < path.count("."):
            sub = _dataclass_type(typing.get_type_hints(type(obj))[part])
            if sub is not None and not _default_constructible(sub):
                return None  # unset, and no defaults to read (e.g. a StepAdaptation needs its limits)
            value = sub() if sub is not None else None
        obj = value
    return obj


def _expected_fields(config: Any, prefix: list[str]) -> str:
    obj = config
    for part in prefix:
        obj = get_field(obj, part)
    if not dataclasses.is_dataclass(obj):
        return f"no sub-field: {'.'.join(prefix)} is a plain value"
    return "one of " + ", ".join(sorted(".".join([*prefix, n]) for n in _fields(obj)))


def _coerce(current: Any, value: Any) -> Any:
    """TOML and JSON give lists and ints: a list for a tuple field becomes a tuple, an int for a float field a
    float (so ``1`` and ``1.0`` are one configuration, with one hash)."""
    if isinstance(current, tuple) and isinstance(value, (list, tuple)):
        if len(current) == len(value):
            return tuple(_coerce(c, v) for c, v in zip(current, value, strict=True))
        return tuple(value)
    if isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def with_field(config: Any, path: str, value: Any) -> Any:
    """A copy of ``config`` with dotted ``path`` set to ``value``; see :func:`apply_overrides`."""
    return apply_overrides(config, {path: value})


def apply_overrides(config: Any, overrides: Mapping[str, Any]) -> Any:
    """``config`` with every ``path: value`` of ``overrides`` set, each nested dataclass rebuilt once with
    :func:`dataclasses.replace` (so every ``__post_init__`` check runs on the new values together).

    A field whose default is None and whose value is what ``__post_init__`` derives from the others (the
    gait's step length from its speed) is derived again from the new values, unless it is overridden too.

    Raises:
        InvalidParameterError: a path names no field (the message lists the fields there), or the
            configuration rejects a value (named by its dotted path).
    """
    tree: dict[str, Any] = {}
    for path, value in overrides.items():
        get_field(config, path)  # an unknown path fails here, naming the fields that exist
        node = tree
        *heads, leaf = path.split(".")
        for head in heads:
            node = node.setdefault(head, {})
        node[leaf] = _Leaf(path, value)
    return _apply_tree(config, tree, "")


@dataclasses.dataclass(frozen=True)
class _Leaf:
    path: str
    value: Any


def _apply_tree(config: Any, tree: dict[str, Any], prefix: str) -> Any:
    hints = typing.get_type_hints(type(config))
    changes: dict[str, Any] = {}
    for head, node in tree.items():
        current = getattr(config, head)
        if isinstance(node, _Leaf):
            changes[head] = _coerce(current, node.value)
        else:
            sub_type = _dataclass_type(hints[head])
            if current is None and not _default_constructible(sub_type):
                raise InvalidParameterError(f"{prefix}{head}", None, f"a {sub_type.__name__} set as a whole "
                                            "before its fields (it has required fields)")
            child = current if current is not None else sub_type()
            changes[head] = _apply_tree(child, node, f"{prefix}{head}.")
    try:
        return dataclasses.replace(config, **_derived_fields(config, changes), **changes)
    except InvalidParameterError as err:
        if err.name.startswith(prefix) and err.name.count(".") > prefix.count("."):
            raise  # already named by its dotted path (a nested dataclass)
        leaf = tree.get(err.name)
        value = leaf.value if isinstance(leaf, _Leaf) else err.value
        raise InvalidParameterError(f"{prefix}{err.name}", value, err.expected) from err
    except (SaddlewalkError, TypeError, ValueError) as err:
        where = prefix.rstrip(".") or type(config).__name__
        raise InvalidParameterError(where, {k: getattr(n, "value", n) for k, n in tree.items()},
                                    f"values the configuration accepts ({err})") from err


def _derived_fields(config: Any, changes: Mapping[str, Any]) -> dict[str, None]:
    """The None-default fields of ``config`` not in ``changes`` that hold the value ``__post_init__`` derives:
    reset to None so that they follow the changed fields."""
    derived: dict[str, None] = {}
    for f in dataclasses.fields(config):
        if f.name in changes or f.default is not None or getattr(config, f.name) is None:
            continue
        try:
            again = getattr(dataclasses.replace(config, **{f.name: None}), f.name)
        except (SaddlewalkError, TypeError, ValueError):
            continue
        if again == getattr(config, f.name):
            derived[f.name] = None
    return derived


def _leaf_value(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_leaf_value(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def flatten_config(config: Any, prefix: str = "") -> dict[str, Any]:
    """Every leaf field as ``{dotted path: value}`` (tuples as lists; an unset optional dataclass gives its
    fields' paths with None)."""
    out: dict[str, Any] = {}
    hints = typing.get_type_hints(type(config))
    for name in _fields(config):
        value = getattr(config, name)
        key = prefix + name
        if dataclasses.is_dataclass(value):
            out.update(flatten_config(value, key + "."))
        elif value is None and (sub := _dataclass_type(hints[name])) is not None:
            out.update(dict.fromkeys((f"{key}.{n}" for n in field_names(sub)), None))  # unset: same columns
        else:
            out[key] = _leaf_value(value)
    return out


def stable_hash(obj: Any) -> str:
    """16 hex digits of the SHA-256 of ``obj`` as sorted JSON (the same in every process and host)."""
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def config_hash(config: Any) -> str:
    """A configuration's identity: :func:`stable_hash` of its flattened fields."""
    return stable_hash(flatten_config(config))


def check_kept_by_robot(config: Any, overrides: Mapping[str, Any]) -> None:
    """Raise if the walk would not run ``config`` (a ``WalkConfig``) with ``overrides`` as set: the walk
    fills in the robot's ``RobotConfig.mpc_overrides`` / ``wbc_overrides`` where a field holds its class
    default (:func:`controller.walk.config.for_robot`), so a study cell asking for that default on a robot
    that overrides the field (``mpc.problem.constraint_set = "zmp+mos"`` on a robot whose config sets
    ``"zmp"``) would run the robot's value under the requested label.

    Raises:
        InvalidParameterError: naming the dotted path, the requested value and what would run instead.
    """
    from controller.walk.config import for_robot
    from robots import ROBOT_CONFIGS

    effective = for_robot(config, ROBOT_CONFIGS[config.robot])
    for path in overrides:
        requested, runs = get_field(config, path), get_field(effective, path)
        if requested != runs:
            raise InvalidParameterError(
                path, requested, f"a value the {config.robot}'s own defaults do not replace: its RobotConfig "
                f"sets it where the field holds its class default, so this walk would run {runs!r} "
                "(a field its config replaces cannot be studied at the class default)")
