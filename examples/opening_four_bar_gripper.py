"""Open and close a parallel-jaw gripper whose fingers are four-bar linkages.

Each finger is the coupler of a parallelogram four-bar; one motor drives the left crank and the
right crank is its mimic joint. A DistanceTask drives the distance between the fingertips (the
opening) along a commanded profile, and the loop closures keep both linkages closed: what the
motor is sent is the result's ``actuated_q``.

python examples/opening_four_bar_gripper.py [--duration 2]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import feedback_ik as fik
from feedback_ik.tasks import DistanceTask


def main(duration: float = 2.0, swing: float = 0.02) -> dict[str, float]:
    robot = fik.load_robot("four_bar_gripper")
    opening = DistanceTask("left_fingertip", "right_fingertip")
    left = robot.transform_frame_to_world(robot.home, "left_fingertip").translation
    right = robot.transform_frame_to_world(robot.home, "right_fingertip").translation
    start = float(np.linalg.norm(left - right))  # [m] at home
    # open by `swing` and close back, once per `duration` [s]
    command = fik.FunctionTrajectory(
        lambda t: np.array([start + swing * math.sin(2.0 * math.pi * t / duration)]), duration, name="opening"
    )
    result = fik.FeedbackIK(robot, [opening]).track({opening: command})
    motor = result.actuated_q[:, 0]  # [rad]: the one motor's angle
    figures = {
        "opening_max_error_m": float(np.abs(result.task_errors[opening.name]).max()),
        "worst_closure_m": float(result.closure_error.max()),
        "motor_range_rad": float(motor.max() - motor.min()),
    }
    for name, value in figures.items():
        print(f"{name:>20}: {value:.3g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0, help="seconds to open and close; default: 2")
    main(parser.parse_args().duration)
