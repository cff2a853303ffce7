"""Dotted WalkConfig paths: read, override through dataclasses.replace (validated), flatten, hash."""

from __future__ import annotations

import pytest

from controller.study.fields import (
    apply_overrides,
    config_hash,
    field_names,
    flatten_config,
    get_field,
    with_field,
)
from controller.walk import PushConfig, WalkConfig
from reference import GaitRequest
from reference.bos import BosParams
from reference.errors import InvalidParameterError


def test_every_leaf_field_is_named_by_its_dotted_path() -> None:
    names = field_names(WalkConfig)
    wanted = {"robot", "gait.speed_mps", "mpc.problem.constraint_set", "push.force_w", "sim.friction",
              "bos.p"}
    assert wanted <= set(names)
    # every name can be read back, and the flat view has exactly these keys
    config = WalkConfig()
    assert set(flatten_config(config)) == set(names)
    for name in names:
        get_field(config, name)


def test_override_rebuilds_the_nested_dataclasses() -> None:
    config = apply_overrides(WalkConfig(), {"gait.speed_mps": 0.3, "push.force_w": [0, 100, 0],
                                             "mpc.problem.constraint_set": "zmp", "bos.p": 2.0})
    assert config.gait == GaitRequest(speed_mps=0.3)
    assert config.push == PushConfig(force_w=(0.0, 100.0, 0.0))
    assert config.mpc.problem.constraint_set == "zmp"
    assert config.bos == BosParams(p=2.0)  # an unset optional dataclass starts from its defaults
    assert WalkConfig().gait.speed_mps == 0.4  # the original is untouched (frozen, replaced)


@pytest.mark.parametrize(("path", "value", "named"), [
    ("gait.sped_mps", 0.3, "field='gait.sped_mps'"),
    ("gait.speed_mps.x", 0.3, "field='gait.speed_mps.x'"),
    ("gait.speed_mps", -0.4, "gait.speed_mps=-0.4"),
    ("mpc.problem.constraint_set", "zmp+foo", "mpc.problem.constraint_set='zmp+foo'"),
    ("push.force_w", [1.0, 2.0], "push.force_w=[1.0, 2.0]"),
    ("wbc_period_s", 0.0015, "wbc_period_s=0.0015"),
    ("sim.noise_seed", 1.5, "sim.noise_seed=1.5"),
])
def test_bad_overrides_name_the_dotted_field_and_value(path: str, value: object, named: str) -> None:
    with pytest.raises(InvalidParameterError) as err:
        with_field(WalkConfig(), path, value)
    assert named in str(err.value)


def test_derived_defaults_follow_the_new_values_unless_set() -> None:
    # GaitRequest derives its step length from the speed (0.25 m at 0.4 m/s, 0.30 m at 0.6 m/s)
    assert apply_overrides(WalkConfig(), {"gait.speed_mps": 0.6}).gait.step_length_m == pytest.approx(0.30)
    both = apply_overrides(WalkConfig(), {"gait.speed_mps": 0.6, "gait.step_length_m": 0.25})
    assert both.gait.step_length_m == 0.25


def test_unknown_field_lists_the_fields_that_exist() -> None:
    with pytest.raises(InvalidParameterError, match=r"gait\.speed_mps"):
        with_field(WalkConfig(), "gait.sped_mps", 0.3)


def test_hash_identifies_the_configuration() -> None:
    a = apply_overrides(WalkConfig(), {"push.force_w": [0, 100, 0]})
    b = apply_overrides(WalkConfig(), {"push.force_w": (0.0, 100.0, 0.0)})  # ints and floats: one config
    assert config_hash(a) == config_hash(b)
    assert config_hash(a) != config_hash(WalkConfig())
    assert config_hash(WalkConfig()) == config_hash(WalkConfig(gait=GaitRequest(step_length_m=0.25)))
    assert len(config_hash(a)) == 16


def test_every_public_name_of_the_study_package_resolves() -> None:
    import controller.study as study

    assert study.__all__ and all(getattr(study, name) is not None for name in study.__all__)
    with pytest.raises(AttributeError):
        study.no_such_name  # noqa: B018
