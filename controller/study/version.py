"""The code a study's walks run, as one fingerprint: what a resumed sweep compares before reusing a row.

A finished case is identified by its configuration (``fields.config_hash``), but a walk's outcome also
depends on code that no configuration field names: the defaults a walk fills in (a robot's ``RobotConfig``,
``controller.mpc.StepAdaptation``'s fields), the planner, the controllers, the physics engine. A results
folder resumed after any such change would mix rows of two programs under one label, silently. The
fingerprint hashes the bytes of every ``.py`` file of the packages that run a walk (``controller``,
``reference``, ``robots``) and the versions of the libraries whose numbers enter it; a rerun reuses only
the rows written under the same fingerprint (``runner.run_cells``) and runs the others again.
"""

from __future__ import annotations

import functools
import hashlib
from importlib import metadata
from pathlib import Path

__all__ = ["PACKAGES", "code_version"]

#: The packages whose source is fingerprinted (the walk's planner, controllers, robot models and test bed).
PACKAGES = ("controller", "reference", "robots")
#: Distributions whose versions enter the fingerprint (physics, dynamics, solvers, numerics).
_DISTRIBUTIONS = ("mujoco", "pin", "example-robot-data", "casadi", "osqp", "daqp", "numpy", "numba")


def _version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "-"


@functools.cache
def code_version() -> str:
    """16 hex digits: SHA-256 over the sorted relative paths and bytes of the packages' ``.py`` files and the
    distributions' versions. The same for the same code in every process on every host with the same
    libraries; computed once per process (a few ms)."""
    import importlib

    h = hashlib.sha256()
    for package in PACKAGES:
        root = Path(importlib.import_module(package).__file__).parent
        for path in sorted(root.rglob("*.py")):
            h.update(f"{package}/{path.relative_to(root).as_posix()}\0".encode())
            h.update(path.read_bytes())
            h.update(b"\0")
    for name in _DISTRIBUTIONS:
        h.update(f"{name}=={_version(name)}\0".encode())
    return h.hexdigest()[:16]
