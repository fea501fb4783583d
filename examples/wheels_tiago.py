"""Reach to the side with TIAGo when its base rolls on wheels and cannot slide sideways.

TIAGo's planar base would slide sideways to bring the hand over; RollingBase makes it move only
as its wheels allow (along its heading, and turning), so the base turns and drives instead.

python examples/wheels_tiago.py [--side 0.3]
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

import feedback_ik as fik
from feedback_ik.constraints import RollingBase


def main(side: float = 0.3, duration: float = 3.0) -> dict[str, float]:
    robot = fik.load_robot("tiago")
    start = robot.transform_frame_to_world(robot.home)  # transform_tool_to_world at home
    goal = start.translation + np.array([0.0, side, 0.0])  # [m], to the robot's left

    def pose(t: float) -> pin.SE3:
        share = min(t / (0.7 * duration), 1.0)
        share = share * share * (3.0 - 2.0 * share)  # from rest to rest
        return pin.SE3(start.rotation, (1.0 - share) * start.translation + share * goal)

    task = fik.PoseTask(robot.end_effector)
    result = fik.FeedbackIK(robot, task, constraints=[RollingBase()]).track(fik.PoseFunctionTrajectory(pose, duration))
    x, y, cos, sin = result.q.T[:4]  # the planar base: position [m] and heading (cos, sin)
    heading = np.unwrap(np.arctan2(sin, cos))
    middle = 0.5 * (heading[1:] + heading[:-1])
    sideways = -np.sin(middle) * np.diff(x) + np.cos(middle) * np.diff(y)  # [m] per step, across the heading
    figures = {
        "tool_error_m": float(np.linalg.norm(robot.transform_frame_to_world(result.q[-1]).translation - goal)),
        "largest_side_slip_m": float(np.abs(sideways).max()),
        "base_turn_deg": float(np.degrees(heading[-1] - heading[0])),
    }
    for name, value in figures.items():
        print(f"{name:>20}: {value:.3g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=float, default=0.3, help="how far to the left [m]; default: 0.3")
    main(parser.parse_args().side)
