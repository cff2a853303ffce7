"""Test-suite settings: property-based tests run the same examples on every machine (CI included).

``HYPOTHESIS_PROFILE=explore pytest ...`` runs them with fresh random examples (more of them) instead.
"""

import os
import resource
import time

import pytest
from hypothesis import settings

settings.register_profile("saddlewalk", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, max_examples=200, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "saddlewalk"))

#: Groups that leave threads in their worker (a Dask client's IO loop and offload pool): started last, so
#: that no local pool is opened after them (a process with threads spawns its pool instead of forking it).
LAST_GROUPS = frozenset({"test_study_dask"})


def _group(item: pytest.Item) -> str:
    """The xdist group of a test: its module (its module-scoped fixtures are built once, on one worker;
    tests/test_notebooks.py runs all the notebooks in one kernel)."""
    return item.path.stem


@pytest.hookimpl(tryfirst=True)  # before xdist's own hook reads the groups (``--dist loadgroup``)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Group the tests for ``pytest -n N --dist loadgroup`` and put the groups holding a ``slow`` test
    first (in collection order otherwise), so the long physics runs start at once on every worker and the
    short tests fill the end; the ``LAST_GROUPS`` come after all others. Serial runs see the same tests
    in the same relative order within a group."""
    groups: dict[str, list[pytest.Item]] = {}
    for item in items:
        groups.setdefault(_group(item), []).append(item)
    heavy = {g for g, members in groups.items() if any(m.get_closest_marker("slow") for m in members)}
    rank = {g: 2 if g in LAST_GROUPS else 0 if g in heavy else 1 for g in groups}
    ordered = sorted(groups, key=rank.__getitem__)  # stable: collection order within a rank
    items[:] = [item for g in ordered for item in groups[g]]
    for item in items:
        item.add_marker(pytest.mark.xdist_group(_group(item)))


def _cpu_s() -> float:
    """CPU time [s] of this process and of its reaped children (pools, kernels, browsers), user + system."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None):  # type: ignore[no-untyped-def]
    """With ``SADDLEWALK_CPU_LOG=FILE``, append ``worker<TAB>cpu_s<TAB>test<TAB>start<TAB>end`` per test
    (setup, call and teardown; start and end in Unix seconds): the suite's cost by worker, independent of
    how loaded the machine is, and when each test ran (where a worker waited)."""
    log = os.environ.get("SADDLEWALK_CPU_LOG")
    before, start = _cpu_s(), time.time()
    yield
    if log:
        worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
        with open(log, "a", encoding="utf-8") as f:
            f.write(f"{worker}\t{_cpu_s() - before:.3f}\t{item.nodeid}\t{start:.3f}\t{time.time():.3f}\n")


@pytest.fixture(scope="session")
def kernels_loaded() -> None:
    """This worker with the numba kernels loaded from the disk cache (``controller.walk.warm``'s two groups):
    for the tests whose local pools fork real walks from this process, so that every case inherits the
    loaded kernels instead of loading them itself (about 1.2 s of CPU per forked case)."""
    from controller.walk.warm import warm_mpc_and_planner, warm_wbc

    warm_wbc()
    warm_mpc_and_planner()
