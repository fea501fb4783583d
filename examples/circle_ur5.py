"""Track a 5 cm SE3 circle with the UR5's tool: the loop a user writes first.

python examples/circle_ur5.py [--duration 10]
"""

from __future__ import annotations

import argparse

import numpy as np

import feedback_ik as fik


def main(duration: float = 10.0) -> dict[str, float]:
    robot = fik.load_robot("ur5")
    start = robot.transform_frame_to_world(robot.home)  # the tool's pose at home, in the world
    circle = fik.CirclePoseTrajectory(start, radius=0.05, period=5.0, duration=duration)
    solver = fik.FeedbackIK(robot, fik.PoseTask("tool0"), dt=1e-3)  # the paper's PD+SMC law, J^T map
    result = solver.track(circle)
    figures = {
        "position_iae_m_s": float(result.position_iae.max()),
        "max_position_error_m": float(np.linalg.norm(result.position_d - result.position, axis=1).max()),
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
