"""Benchmark the MuJoCo test bed: real-time factor of a 1 kHz Python PD + gravity-compensation loop.

Usage: ``python bench/sim.py [--robot talos] [--duration 2.0] [--json]``. Prints, for one run, the
median and p99 of ``Sim.state()`` (first call after a step; a second call hits the per-step cache)
and of ``Sim.step``, next to reference numbers measured on the same states in the same run: the
pre-optimisation ``state()`` (general ``measure_contacts`` reader and the mapping without gather
indices), the pre-optimisation ``step()`` and a bare ``mujoco.mj_step`` (both on a scratch copy of
the data). Also the full loop tick (``state`` + PD torque + ``step``), the raw real-time factor
(simulated time / wall time of the loop; also for the median step alone) and the CPU model. With
``--json`` the last stdout line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np
from _bench import cpu_model  # before the project: drops bench/ (bench/reference.py) from sys.path

from robots import (
    RobotState,
    Sim,
    SimConfig,
    build_standing_pd,
    detect_fall,
    load_robot,
    measure_contacts,
    rotation_from_quat_xyzw,
)
from robots.sim import _DIVERGENCE_WARNINGS


def reference_state(sim: Sim) -> RobotState:
    """The pre-optimisation ``Sim.true_state`` (same numbers, general reader, no cache)."""
    mapping, data = sim.mapping, sim.data
    qpos, qvel = np.asarray(data.qpos, dtype=float), np.asarray(data.qvel, dtype=float)
    q = np.empty(mapping.nq)
    q[:3] = qpos[:3]
    q[3:7] = np.array([qpos[4], qpos[5], qpos[6], qpos[3]])
    q[7:] = qpos[mapping.qpos_adr]
    v = np.empty(mapping.nv)
    v[:3] = rotation_from_quat_xyzw(q[3:7]).T @ qvel[:3]
    v[3:6] = qvel[3:6]
    v[6:] = qvel[mapping.dof_adr]
    left, right, other = measure_contacts(sim.mj, data)
    return RobotState(float(data.time), q, v, left, right, other)


def reference_step(sim: Sim, data: mujoco.MjData, tau: np.ndarray) -> None:
    """The pre-optimisation ``Sim.step`` (checks, push reset, warning counts) on ``data``."""
    tau = np.asarray(tau, dtype=float)
    if tau.shape != (sim.robot.nu,) or not np.all(np.isfinite(tau)):
        raise ValueError("bad tau")
    data.xfrc_applied[:] = 0.0
    data.ctrl[:] = tau
    before = sum(int(data.warning[w].number) for w in _DIVERGENCE_WARNINGS)
    mujoco.mj_step(sim.model, data)
    if sum(int(data.warning[w].number) for w in _DIVERGENCE_WARNINGS) != before:
        raise RuntimeError("diverged")


def _stats(prefix: str, ns: np.ndarray) -> dict[str, float]:
    return {
        f"{prefix}_median_us": float(np.median(ns) * 1e-3),
        f"{prefix}_p99_us": float(np.percentile(ns, 99) * 1e-3),
    }


def main(argv: list[str] | None = None) -> dict[str, float | str]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="talos")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time [s]")
    parser.add_argument("--timestep", type=float, default=1e-3, help="physics step [s]")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)

    robot = load_robot(args.robot)
    sim = Sim(robot, SimConfig(timestep_s=args.timestep))
    pd = build_standing_pd(robot, timestep_s=args.timestep)
    data = robot.new_data()
    scratch = mujoco.MjData(sim.model)
    n = round(args.duration / sim.timestep_s)
    timers = {k: np.empty(n) for k in ("state", "step", "tick", "ref_state", "ref_step", "mj_step")}
    loop_ns = 0.0
    for k in range(n):
        t0 = time.perf_counter_ns()
        state = sim.state()
        t1 = time.perf_counter_ns()
        tau = pd.torque(robot, data, state)
        t2 = time.perf_counter_ns()
        sim.step(tau)
        t3 = time.perf_counter_ns()
        # references, outside the loop tick: right after the step (favouring them over state(),
        # which runs after the scratch steps), on the same states
        reference_state(sim)
        r1 = time.perf_counter_ns()
        mujoco.mj_copyData(scratch, sim.model, sim.data)
        r2 = time.perf_counter_ns()
        reference_step(sim, scratch, tau)
        r3 = time.perf_counter_ns()
        mujoco.mj_copyData(scratch, sim.model, sim.data)
        r4 = time.perf_counter_ns()
        mujoco.mj_step(sim.model, scratch)
        r5 = time.perf_counter_ns()
        for key, value in (
            ("state", t1 - t0),
            ("step", t3 - t2),
            ("tick", t3 - t0),
            ("ref_state", r1 - t3),
            ("ref_step", r3 - r2),
            ("mj_step", r5 - r4),
        ):
            timers[key][k] = value
        loop_ns += t3 - t0
    fell = detect_fall(sim.true_state(), robot)
    result: dict[str, float | str] = {
        "robot": robot.name,
        "sim_time_s": n * sim.timestep_s,
        "real_time_factor": n * sim.timestep_s / (loop_ns * 1e-9),
        "step_only_real_time_factor": sim.timestep_s / (float(np.median(timers["step"])) * 1e-9),
    }
    for key in ("step", "tick", "state", "ref_state", "ref_step", "mj_step"):
        result.update(_stats(key, timers[key]))
    result["fell"] = fell.fell
    result["cpu"] = cpu_model()
    print(f"robot {robot.name}, {n} steps of {sim.timestep_s * 1e3:.2f} ms, standing PD (fell: {fell.fell})")
    for key, label in (
        ("state", "Sim.state"),
        ("ref_state", "  reference (pre-optimisation) state"),
        ("step", "Sim.step"),
        ("ref_step", "  reference (pre-optimisation) step"),
        ("mj_step", "  bare mujoco.mj_step"),
        ("tick", "loop tick (state + PD + step)"),
    ):
        print(
            f"{label:38s} median {result[key + '_median_us']:8.1f} us   p99 {result[key + '_p99_us']:8.1f} us"
        )
    print(
        f"real-time factor  {result['real_time_factor']:.1f}x for the loop ticks, "
        f"{result['step_only_real_time_factor']:.1f}x for Sim.step alone   cpu: {result['cpu']}"
    )
    if args.json:
        print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
