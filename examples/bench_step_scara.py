"""Speed of one feedback step on the paper's SCARA run, against bare Pinocchio kinematics.

Runs the paper's experiment (PD+SMC, J^T map, dt = 1 ms, 10 s, 10,001 samples) several
times and, in the same process and between those runs, times a bare loop of one
``framesForwardKinematics`` + ``computeFrameJacobian`` pair per step on the same model.
It prints the median of each and their ratio; the ratio is what to compare across
machines, since these machines are noisy.

    python examples/bench_step_scara.py [--repeats 7] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import pinocchio as pin

import feedback_ik as fik


def bare_pair_us(robot: fik.Robot, configurations: list[np.ndarray]) -> float:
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="runs of each measurement; the median is kept")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args()

    robot = fik.load_robot("scara")
    solver = fik.FeedbackIK(robot, fik.PositionYawTask("tool"), fik.PDSMCLaw(), fik.JacobianTranspose(), dt=1e-3)
    trajectory = fik.PaperTrajectory(reachable=False)
    rng = np.random.default_rng(0)
    configurations = [robot.random_configuration(rng) for _ in range(10_001)]

    step_us, pair_us = [], []
    for _ in range(args.repeats):
        result = solver.track(trajectory)
        step_us.append(result.us_per_step)
        pair_us.append(bare_pair_us(robot, configurations))
    figures = {
        "robot": "scara",
        "trajectory": trajectory.name,
        "steps": result.steps,
        "us_per_step": statistics.median(step_us),
        "us_per_bare_pair": statistics.median(pair_us),
        "ratio": statistics.median(step_us) / statistics.median(pair_us),
        "repeats": args.repeats,
    }
    if args.json:
        print(json.dumps(figures))
    else:
        print(
            f"SCARA paper run, {figures['steps']} samples: {figures['us_per_step']:.2f} us per step; "
            f"bare framesForwardKinematics + computeFrameJacobian: {figures['us_per_bare_pair']:.2f} us; "
            f"ratio {figures['ratio']:.2f} (median of {args.repeats})"
        )


if __name__ == "__main__":
    main()
