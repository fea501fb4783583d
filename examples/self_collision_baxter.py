"""Baxter's two hands swap places on crossing paths, 3 cm apart in height: self-collision
avoidance keeps every pair of its bodies 2 cm apart (the SRDF's disabled pairs left out),
where the unguarded loop drives one gripper through the other.

    python examples/self_collision_baxter.py [--duration 4]
"""

from __future__ import annotations

import argparse

import numpy as np

import feedback_ik as fik
from feedback_ik.collision import CollisionModel


def main(duration: float = 4.0) -> dict[str, float]:
    robot = fik.load_robot("baxter")
    left = robot.transform_frame_to_world(robot.home, "left_gripper").translation
    right = robot.transform_frame_to_world(robot.home, "right_gripper").translation
    lift = np.array([0.0, 0.0, 0.03])  # [m]

    def ease(t: float) -> float:  # 0 -> 1, smooth at both ends
        return 0.5 - 0.5 * np.cos(np.pi * min(t, duration) / duration)

    tasks = [fik.PositionTask("left_gripper"), fik.PositionTask("right_gripper")]
    paths = [
        fik.FunctionTrajectory(lambda t: left + ease(t) * (right - left) + lift, duration),
        fik.FunctionTrajectory(lambda t: right + ease(t) * (left - right) - lift, duration),
    ]
    avoid = fik.CollisionAvoidance(safety_distance=0.02)  # no scene: the robot against itself
    guarded = fik.FeedbackIK(robot, tasks, collisions=avoid).track(paths)
    model = CollisionModel(robot)  # the same pairs, to measure the unguarded run
    unguarded = fik.FeedbackIK(robot, tasks).track(paths)
    figures = {
        "guarded_min_distance_m": float(guarded.min_distance.min()),
        "unguarded_min_distance_m": float(min(model.min_distance(q) for q in unguarded.q[::10])),
        "wall_us_per_step": guarded.wall_us_per_step,  # around the track() call
        "loop_us_per_step": guarded.us_per_step,
    }
    for name, value in figures.items():
        print(f"{name:>24}: {value:.4g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="seconds of motion; default: 4")
    main(parser.parse_args().duration)
