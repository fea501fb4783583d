"""Your own robot by URDF path: load it, let feedback-ik pick a well-conditioned home and the
tip of its longest chain, then track a circle and solve a pose.

The URDF here is example-robot-data's Franka Panda, loaded by its path as any third-party
file would be; pass another with ``--urdf`` (and ``--frame`` for its end effector).

    python examples/urdf_path_panda.py [--urdf path/to/arm.urdf] [--frame tool] [--duration 5]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import feedback_ik as fik
from feedback_ik.inputs import suggest_end_effector
from feedback_ik.robots import robot_descriptor


def main(urdf: str | None = None, frame: str | None = None, duration: float = 5.0) -> dict[str, float]:
    path = Path(urdf) if urdf else robot_descriptor("panda").urdf_path
    robot = fik.load_urdf(path, end_effector=frame)
    if frame is None:  # the tip of the longest chain, not a gripper finger
        frame = suggest_end_effector(robot)
        robot = fik.load_urdf(path, end_effector=frame)  # its default home is conditioned for that frame
    print(robot)
    circle = fik.CirclePoseTrajectory(robot.transform_frame_to_world(robot.home), radius=0.05, duration=duration)
    result = fik.FeedbackIK(robot, fik.PoseTask(frame)).track(circle)
    target = robot.transform_frame_to_world(robot.random_configuration(np.random.default_rng(0)))
    solved = fik.solve(robot, target)
    figures = {
        "position_iae_m_s": float(result.position_iae.max()),
        "solve_error": solved.error,
        "solve_success": float(solved.success),
    }
    for name, value in figures.items():
        print(f"{name:>18}: {value:.3g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--urdf", help="a URDF file; default: example-robot-data's Panda")
    parser.add_argument("--frame", help="the end-effector frame; default: the tip of the longest chain")
    parser.add_argument("--duration", type=float, default=5.0, help="seconds of motion; default: 5")
    arguments = parser.parse_args()
    main(arguments.urdf, arguments.frame, arguments.duration)
