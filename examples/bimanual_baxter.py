"""Bimanual IK on Baxter: the left hand draws a 5 cm circle while the right hand holds its
pose, on one priority level, with the posture below.

    python examples/bimanual_baxter.py [--duration 10]
"""

from __future__ import annotations

import argparse

import numpy as np

import feedback_ik as fik


def main(duration: float = 10.0) -> dict[str, float]:
    robot = fik.load_robot("baxter")
    left, right = fik.PoseTask("left_gripper"), fik.PoseTask("right_gripper")
    solver = fik.FeedbackIK(robot, [left, right])  # one level; the posture comes below
    circle = fik.CirclePoseTrajectory(
        robot.transform_frame_to_world(robot.home, "left_gripper"), 0.05, duration=duration
    )
    result = solver.track({left: circle})  # the right hand holds where it starts
    errors = result.task_errors
    figures = {
        "left_position_iae_m_s": float(np.trapezoid(np.abs(errors[left.name][:, :3]), result.t, axis=0).max()),
        "right_max_error": float(np.abs(errors[right.name]).max()),
        "wall_us_per_step": result.wall_us_per_step,  # around the track() call
        "loop_us_per_step": result.us_per_step,
    }
    for name, value in figures.items():
        print(f"{name:>22}: {value:.3g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="seconds of motion; default: 10")
    main(parser.parse_args().duration)
