"""The walk's batch path into the whole-body QP: ``WbcReference.from_packed`` equals the checked
constructor row for row and rejects what it rejects, naming the field and the row."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from controller.wbc import WbcReference
from reference.errors import InvalidParameterError


def _packed(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    vectors = rng.normal(size=(n, 9, 3))
    scalars = rng.normal(size=(n, 6))
    scalars[:, 4:] = rng.uniform(0.0, 0.5, size=(n, 2))
    scalars[::2, 4] = math.inf  # no lift-off left
    contacts = rng.integers(0, 2, size=(n, 2)).astype(bool)
    return vectors, scalars, contacts


def _by_constructor(vectors: np.ndarray, scalars: np.ndarray, contacts: np.ndarray, i: int) -> WbcReference:
    fields = {name: vectors[i, j] for j, name in enumerate(WbcReference.PACKED_VECTORS)}
    fields |= {name: float(scalars[i, j]) for j, name in enumerate(WbcReference.PACKED_SCALARS)}
    fields |= {name: bool(contacts[i, j]) for j, name in enumerate(WbcReference.PACKED_FLAGS)}
    return WbcReference(**fields)


def test_from_packed_equals_the_constructor_row_for_row() -> None:
    vectors, scalars, contacts = _packed(7)
    refs = WbcReference.from_packed(vectors, scalars, contacts)
    assert len(refs) == 7
    for i, ref in enumerate(refs):
        expected = _by_constructor(vectors, scalars, contacts, i)
        for name in (*WbcReference.PACKED_VECTORS, *WbcReference.PACKED_SCALARS, *WbcReference.PACKED_FLAGS,
                     "torso_yaw_rad"):
            a, b = getattr(ref, name), getattr(expected, name)
            assert np.array_equal(a, b), name
            assert type(a) is type(b), name
        assert ref.torso_yaw == expected.torso_yaw
        with pytest.raises(ValueError):  # read-only, like the constructor's arrays
            ref.com_pos_w[0] = 1.0


def test_from_packed_copies_so_the_caller_may_reuse_its_buffer() -> None:
    vectors, scalars, contacts = _packed(3)
    refs = WbcReference.from_packed(vectors, scalars, contacts)
    before = refs[1].left_foot_pos_w.copy()
    vectors[:] = 0.0
    assert np.array_equal(refs[1].left_foot_pos_w, before)


@pytest.mark.parametrize(
    ("where", "value", "name"),
    [
        (("v", 2, 3, 1), math.nan, "left_foot_pos_w[2]"),
        (("v", 0, 0, 0), math.inf, "com_pos_w[0]"),
        (("s", 1, 2), math.nan, "right_foot_yaw_rad[1]"),
        (("s", 3, 5), -0.1, "right_liftoff_in_s[3]"),
        (("s", 4, 4), math.nan, "left_liftoff_in_s[4]"),
    ],
)
def test_from_packed_names_the_bad_field_and_row(where, value, name) -> None:
    vectors, scalars, contacts = _packed(5)
    target = vectors if where[0] == "v" else scalars
    target[where[1:]] = value
    with pytest.raises(InvalidParameterError, match=re.escape(name)):
        WbcReference.from_packed(vectors, scalars, contacts)


def test_from_packed_rejects_bad_shapes_and_flags() -> None:
    vectors, scalars, contacts = _packed(4)
    with pytest.raises(InvalidParameterError, match="vectors_w"):
        WbcReference.from_packed(vectors[:, :8], scalars, contacts)
    with pytest.raises(InvalidParameterError, match="scalars"):
        WbcReference.from_packed(vectors, scalars[:3], contacts)
    with pytest.raises(InvalidParameterError, match="contacts"):
        WbcReference.from_packed(vectors, scalars, contacts.astype(float))
    assert WbcReference.from_packed(vectors[:0], scalars[:0], contacts[:0]) == ()
