"""Benchmarks that print measured figures: never typed in, always as ratios or rates.

* :func:`bench_step` times the feedback loop's step on a tracking run and, in the same
  process, a bare Pinocchio ``framesForwardKinematics`` + ``computeFrameJacobian`` pair on
  the same model, and reports their ratio (these machines are noisy; the ratio travels).
* :func:`bench_solve` runs TRAC-IK's protocol for the one-call pose solve: random joint
  configurations within the limits, forward kinematics gives the target, the solve starts
  from the mid-limit nominal configuration, success means a pose error ``<= 1e-5`` within
  a 5 ms budget, and the time of every solve, failures included, is counted.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np
import pinocchio as pin

from .integrator import FeedbackIK
from .laws import PDSMCLaw
from .maps import JacobianTranspose
from .robot import Robot
from .robots import load_robot
from .solve import nominal_configuration, solve
from .tasks import PositionYawTask
from .trajectories import PaperTrajectory

#: TRAC-IK's published figures (its README): solve rate [%] and mean time [ms], timeouts included.
TRAC_IK_PUBLISHED = {"ur5": (99.17, 0.37), "panda": (99.88, 0.37)}


def bare_pair_us(robot: Robot, configurations: list[np.ndarray]) -> float:
    """Mean time of one ``framesForwardKinematics`` + ``computeFrameJacobian`` pair [us]."""
    model, data = robot.model, robot.data
    frame_id = robot.frame_id(robot.end_effector)
    frames_forward, frame_jacobian, world_aligned = (
        pin.framesForwardKinematics,
        pin.computeFrameJacobian,
        pin.LOCAL_WORLD_ALIGNED,
    )
    start = time.perf_counter()
    for q in configurations:
        frames_forward(model, data, q)
        frame_jacobian(model, data, q, frame_id, world_aligned)
    return 1e6 * (time.perf_counter() - start) / len(configurations)


def bench_step(repeats: int = 7, compiled: bool = True) -> dict[str, Any]:
    """The SCARA paper run (PD+SMC, J^T, dt = 1 ms, 10,001 samples): us per step, median of
    ``repeats``, against the bare kinematics pair timed between those runs."""
    robot = load_robot("scara")
    solver = FeedbackIK(robot, PositionYawTask("tool"), PDSMCLaw(), JacobianTranspose(), dt=1e-3, compiled=compiled)
    trajectory = PaperTrajectory(reachable=False)
    rng = np.random.default_rng(0)
    configurations = [robot.random_configuration(rng) for _ in range(10_001)]
    solver.track(PaperTrajectory(duration=0.01))  # warm-up: loads the compiled step
    step_us, pair_us = [], []
    steps = 0
    for _ in range(repeats):
        result = solver.track(trajectory)
        steps = result.steps
        step_us.append(result.us_per_step)
        pair_us.append(bare_pair_us(robot, configurations))
    return {
        "robot": "scara",
        "trajectory": trajectory.name,
        "steps": steps,
        "compiled": solver.uses_compiled_step,
        "us_per_step": statistics.median(step_us),
        "us_per_bare_pair": statistics.median(pair_us),
        "ratio": statistics.median(step_us) / statistics.median(pair_us),
        "repeats": repeats,
    }


def bench_solve(name: str, samples: int = 10_000, seed: int = 0, timeout: float = 5e-3) -> dict[str, Any]:
    """TRAC-IK's protocol on one stock robot (see the module docstring)."""
    robot = load_robot(name)
    rng = np.random.default_rng(seed)
    targets = [robot.transform_frame_to_world(robot.random_configuration(rng)) for _ in range(samples)]
    nominal = nominal_configuration(robot)
    warm_up = time.perf_counter()
    solve(robot, robot.transform_frame_to_world(robot.home), q0=nominal)  # loads the compiled step
    warm_up = time.perf_counter() - warm_up
    results = [solve(robot, target, q0=nominal, timeout=timeout, rng=rng) for target in targets]
    seconds = np.array([r.seconds for r in results])
    successes = sum(r.success for r in results)
    figures = {
        "robot": name,
        "samples": samples,
        "tolerance": 1e-5,
        "timeout_ms": 1e3 * timeout,
        "success_rate": 100.0 * successes / samples,
        "mean_ms": 1e3 * float(seconds.mean()),
        "median_ms": 1e3 * float(np.median(seconds)),
        "p99_ms": 1e3 * float(np.percentile(seconds, 99)),
        "mean_iterations": float(np.mean([r.iterations for r in results])),
        "mean_seeds": float(np.mean([r.seeds for r in results])),
        "warm_up_ms": 1e3 * warm_up,
    }
    if name in TRAC_IK_PUBLISHED:
        rate, mean_ms = TRAC_IK_PUBLISHED[name]
        figures["trac_ik_published"] = {"success_rate": rate, "mean_ms": mean_ms}
    return figures


def format_solve(figures: dict[str, Any]) -> str:
    """One line for a :func:`bench_solve` result."""
    line = (
        f"{figures['robot']:10} {figures['success_rate']:7.2f} % solved, mean {figures['mean_ms']:.3f} ms, "
        f"median {figures['median_ms']:.3f} ms, p99 {figures['p99_ms']:.3f} ms, "
        f"{figures['mean_iterations']:.1f} iterations, {figures['mean_seeds']:.2f} seeds "
        f"({figures['samples']} samples)"
    )
    if "trac_ik_published" in figures:
        published = figures["trac_ik_published"]
        line += f"; TRAC-IK published: {published['success_rate']:.2f} % / {published['mean_ms']:.2f} ms"
    return line


def format_step(figures: dict[str, Any]) -> str:
    """One line for a :func:`bench_step` result."""
    path = "compiled" if figures["compiled"] else "numpy"
    return (
        f"SCARA paper run ({path}), {figures['steps']} samples: {figures['us_per_step']:.2f} us per step; "
        f"bare framesForwardKinematics + computeFrameJacobian {figures['us_per_bare_pair']:.2f} us; "
        f"ratio {figures['ratio']:.2f} (median of {figures['repeats']})"
    )
