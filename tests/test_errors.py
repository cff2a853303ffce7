import math

import pytest

from reference import InvalidParameterError, SaddlewalkError
from reference.validation import check_finite, check_in_range, check_positive


@pytest.mark.parametrize("bad", [float("nan"), math.inf, -1.0, 0.0, "x", True])
def test_check_positive_names_value(bad):
    with pytest.raises(InvalidParameterError) as err:
        check_positive("speed", bad)
    assert "speed" in str(err.value)
    assert isinstance(err.value, SaddlewalkError)
    assert isinstance(err.value, ValueError)


def test_check_positive_allow_zero():
    check_positive("x", 0.0, allow_zero=True)
    with pytest.raises(InvalidParameterError):
        check_positive("x", -1e-9, allow_zero=True)


def test_check_finite_and_range():
    with pytest.raises(InvalidParameterError, match="share"):
        check_finite("share", [1.0, float("nan")])
    check_in_range("share", 0.2, 0.0, 1.0)
    with pytest.raises(InvalidParameterError, match=r"\(0.0, 1.0\)"):
        check_in_range("share", 1.0, 0.0, 1.0, closed=False)


@pytest.mark.parametrize("bad", ["abc", None, [1.0, "x"]])
def test_check_finite_rejects_non_numbers_with_our_error(bad):
    with pytest.raises(InvalidParameterError, match="t0"):
        check_finite("t0", bad)


@pytest.mark.parametrize("bad", ["0.1", [0.1, 0.2], True, float("inf")])
def test_check_real_wants_one_finite_number(bad):
    from reference.validation import check_real

    with pytest.raises(InvalidParameterError, match="turn"):
        check_real("turn", bad)
