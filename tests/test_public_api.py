"""Every name a package exports exists, is documented, and errors share one root."""

from __future__ import annotations

import importlib
import inspect

import pytest

PACKAGES = ("reference", "robots", "controller")


@pytest.mark.parametrize("package", PACKAGES)
def test_all_exports_exist_and_are_documented(package):
    mod = importlib.import_module(package)
    assert mod.__doc__
    assert len(set(mod.__all__)) == len(mod.__all__), "duplicate names in __all__"
    for name in mod.__all__:
        obj = getattr(mod, name)  # raises if a name is listed but missing
        if inspect.isclass(obj) or inspect.isfunction(obj):
            assert inspect.getdoc(obj), f"{package}.{name} has no docstring"


def test_one_exception_root():
    import reference

    for name in ("InvalidParameterError", "GeometryError", "RobotModelError", "SolverError"):
        assert issubclass(getattr(reference, name), reference.SaddlewalkError)
    with pytest.raises(reference.SaddlewalkError):
        import robots

        robots.load_robot("no_such_robot")
