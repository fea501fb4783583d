"""Hold Cassie's feet on the ground and sway its pelvis: a biped whose legs are closed chains.

Cassie's SDF (example-robot-data) is read as its spanning tree and four loop closures, the
achilles and plantar rods of each leg; every run holds them above the tasks. With both feet
held, a Cassie leg (five motors, no ankle roll) lets the pelvis move in its sagittal plane: here
on a 3 cm circle with a 0.1 rad pitch sway.

python examples/closed_chain_cassie.py [--duration 4]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import pinocchio as pin

import feedback_ik as fik


def main(duration: float = 4.0) -> dict[str, float]:
    robot = fik.load_robot("cassie")
    feet = [fik.PoseTask("left-foot"), fik.PoseTask("right-foot")]  # priority 0: held where they stand
    pelvis = fik.PoseTask("pelvis", priority=1)
    start = robot.transform_frame_to_world(robot.home, "pelvis")  # transform_pelvis_to_world at home

    def pose(t: float) -> pin.SE3:
        phase = 2.0 * math.pi * t / duration  # one turn [rad]
        sway = pin.rpy.rpyToMatrix(0.0, 0.1 * math.sin(phase), 0.0)  # pitch [rad]
        move = 0.03 * np.array([math.cos(phase) - 1.0, 0.0, math.sin(phase)])  # [m], in the x-z plane
        return pin.SE3(sway @ start.rotation, start.translation + move)

    result = fik.FeedbackIK(robot, [*feet, pelvis]).track({pelvis: fik.PoseFunctionTrajectory(pose, duration)})
    report = result.task_report()
    figures = {
        "feet_max_error": max(report["pose:left-foot"]["max"], report["pose:right-foot"]["max"]),
        "pelvis_max_error": report["pose:pelvis"]["max"],
        "worst_closure_m": float(result.closure_error.max()),
        "knee_range_rad": float(np.ptp(result.actuated_q[:, robot.actuated_joints.index("left-knee-op")])),
    }
    for name, value in figures.items():
        print(f"{name:>17}: {value:.3g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="seconds for one sway; default: 4")
    main(parser.parse_args().duration)
