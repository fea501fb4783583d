"""Whole-body IK on Talos: both feet and the centre of mass held on the top level, both hands
on 5 cm SE3 circles below them, the posture below all, on a floating base at dt = 1 ms.

Run ``python examples/whole_body_talos.py`` (10 s of motion); ``--duration`` shortens it.
"""

from __future__ import annotations

import argparse

import numpy as np

import feedback_ik as fik


def main(duration: float = 10.0) -> dict[str, float]:
    robot = fik.load_robot("talos")
    feet = [fik.PoseTask("left_sole_link"), fik.PoseTask("right_sole_link")]
    com = fik.CenterOfMassTask()
    hands = [fik.PoseTask("gripper_left_base_link", priority=1), fik.PoseTask("gripper_right_base_link", priority=1)]
    solver = fik.FeedbackIK(robot, [*feet, com, *hands])  # the posture comes below, automatically
    circles = {
        hand: fik.CirclePoseTrajectory(robot.transform_frame_to_world(robot.home, hand.frame), 0.05, duration=duration)
        for hand in hands
    }
    result = solver.track(circles)  # tasks without a trajectory hold where they start
    errors = result.task_errors
    figures = {
        "feet_max_error": max(float(np.abs(errors[foot.name]).max()) for foot in feet),
        "com_max_error_m": float(np.linalg.norm(errors[com.name], axis=1).max()),
        "hands_position_iae_m_s": max(
            float(np.trapezoid(np.abs(errors[hand.name][:, :3]), result.t, axis=0).max()) for hand in hands
        ),
        "wall_us_per_step": result.wall_us_per_step,  # around the track() call
        "loop_us_per_step": result.us_per_step,
    }
    for name, value in figures.items():
        print(f"{name:>24}: {value:.3g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=10.0, help="seconds of motion; default: 10")
    main(parser.parse_args().duration)
