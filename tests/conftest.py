"""Test-suite settings: property-based tests run the same examples on every machine (CI included).

``HYPOTHESIS_PROFILE=explore pytest ...`` runs them with fresh random examples (more of them) instead.
"""

import os

import pytest
from hypothesis import settings

settings.register_profile("saddlewalk", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, max_examples=200, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "saddlewalk"))


#: Module-scoped fixtures of tests/test_notebooks.py, one notebook each: a worker group per notebook.
NOTEBOOK_FIXTURES = ("saddle_space", "mpc_study", "talos_walk", "constraint_study")


def _group(item: pytest.Item) -> str:
    """The xdist group of a test: its module (its module-scoped fixtures are built once, on one worker),
    or, in tests/test_notebooks.py, its notebook."""
    module = item.path.stem
    notebook = [name for name in NOTEBOOK_FIXTURES if name in getattr(item, "fixturenames", ())]
    return f"{module}:{notebook[0]}" if module == "test_notebooks" and notebook else module


@pytest.hookimpl(tryfirst=True)  # before xdist's own hook reads the groups (``--dist loadgroup``)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Group the tests for ``pytest -n N --dist loadgroup`` and put the groups holding a ``slow`` test
    first (in collection order otherwise), so the long physics runs start at once on every worker and the
    short tests fill the end. Serial runs see the same tests in the same relative order within a group."""
    groups: dict[str, list[pytest.Item]] = {}
    for item in items:
        groups.setdefault(_group(item), []).append(item)
    heavy = {g for g, members in groups.items() if any(m.get_closest_marker("slow") for m in members)}
    ordered = [g for g in groups if g in heavy] + [g for g in groups if g not in heavy]
    items[:] = [item for g in ordered for item in groups[g]]
    for item in items:
        item.add_marker(pytest.mark.xdist_group(_group(item)))
