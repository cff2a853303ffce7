"""Test-suite settings: property-based tests run the same examples on every machine (CI included).

``HYPOTHESIS_PROFILE=explore pytest ...`` runs them with fresh random examples (more of them) instead.
"""

import hashlib
import os
import resource
import subprocess
import sys
from importlib import metadata
from pathlib import Path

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


ROOT = Path(__file__).resolve().parents[1]
#: The modules whose numba kernels are cached on disk (``cache=True``); tests/warm_kernels.py warms them all.
KERNEL_SOURCES = ("controller/wbc/kernels.py", "controller/mpc/step_kernels.py", "reference/_kernels.py",
                  "robots/contacts.py")


def _kernel_stamp() -> str:
    """What numba's cache is valid for: the kernels' sources (numba's own test: modification time and size),
    this Python and this numba."""
    parts = [sys.version, metadata.version("numba"), os.environ.get("NUMBA_CACHE_DIR", "")]
    for name in KERNEL_SOURCES:
        st = (ROOT / name).stat()
        parts.append(f"{name}:{st.st_mtime_ns}:{st.st_size}")
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def _warm_kernels() -> None:
    """Compile numba's kernels once, both halves at once (tests/warm_kernels.py), unless a previous run did
    for these sources: else every process that needs a kernel before it is cached compiles it itself."""
    cache = Path(os.environ.get("NUMBA_CACHE_DIR") or ROOT / "controller" / "wbc" / "__pycache__")
    stamp_file, stamp = cache / "saddlewalk-warm-kernels.stamp", _kernel_stamp()
    if stamp_file.is_file() and stamp_file.read_text() == stamp:
        return
    from warm_kernels import PARTS

    script = str(ROOT / "tests" / "warm_kernels.py")
    procs = [subprocess.Popen([sys.executable, script, part]) for part in PARTS]
    if all(p.wait() == 0 for p in procs):
        cache.mkdir(parents=True, exist_ok=True)
        stamp_file.write_text(stamp)


def pytest_configure(config: pytest.Config) -> None:
    """In the main process (not in the xdist workers, started after this): warm numba's cache."""
    if not hasattr(config, "workerinput") and not config.option.collectonly:
        _warm_kernels()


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


def _cpu_s() -> float:
    """CPU time [s] of this process and of its reaped children (pools, kernels, browsers), user + system."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None):  # type: ignore[no-untyped-def]
    """With ``SADDLEWALK_CPU_LOG=FILE``, append ``worker<TAB>cpu_s<TAB>test`` per test (setup, call and
    teardown): the suite's cost by worker, independent of how loaded the machine is."""
    log = os.environ.get("SADDLEWALK_CPU_LOG")
    before = _cpu_s()
    yield
    if log:
        worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
        with open(log, "a", encoding="utf-8") as f:
            f.write(f"{worker}\t{_cpu_s() - before:.3f}\t{item.nodeid}\n")
