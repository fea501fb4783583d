"""Drive a Delta robot's platform around a circle and read the motor angles that do it.

The Delta is a closed chain: three motors, three parallelogram arms, one platform. Its URDF is
the spanning tree and its descriptor's [[loop]] tables close the five rods that do not carry
the platform; every run holds those closures as equalities above the tasks. The result's
``actuated_q`` is what the motors are sent.

python examples/closed_chain_delta.py [--duration 4]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import feedback_ik as fik


def main(duration: float = 4.0, radius: float = 0.05) -> dict[str, float]:
    robot = fik.load_robot("delta")
    print(
        f"{robot.name}: {robot.nq} joints, {len(robot.loops)} loop closures, motors {', '.join(robot.actuated_joints)}"
    )
    start = robot.transform_frame_to_world(robot.home, "tool").translation.copy()  # [m], in the world
    omega = 2.0 * math.pi / duration  # one turn [rad/s]

    def position(t: float) -> np.ndarray:  # a horizontal circle through the tool's home position
        return start + radius * np.array([math.cos(omega * t) - 1.0, math.sin(omega * t), 0.0])

    circle = fik.FunctionTrajectory(position, duration, name="circle")
    task = fik.PositionTask("tool")
    result = fik.FeedbackIK(robot, [task], posture=None, dt=1e-3).track({task: circle})
    motors = result.actuated_q  # (samples, 3) [rad]: the motor commands
    figures = {
        "position_iae_m_s": float(result.position_iae.max()),
        "worst_closure_m": float(result.closure_error.max()),  # both sides' FK on the logged q
        "motor_range_rad": float((motors.max(axis=0) - motors.min(axis=0)).max()),
        "wall_us_per_step": result.wall_us_per_step,
    }
    for name, value in figures.items():
        print(f"{name:>18}: {value:.3g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="seconds for one turn; default: 4")
    main(parser.parse_args().duration)
