"""Online IK on the UR5: a set point streamed tick by tick, as a robot's controller gets it.

The target is not known in advance: at each control period the script computes it, a
figure-eight 4 cm wide in front of the home pose with a slow turn about the tool axis, and
hands it with the next tick's target to ``FeedbackController.step``. It prints the tracking
error and the measured cost of a tick.

    python examples/online_ur5.py [--duration 5]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import pinocchio as pin

import feedback_ik as fik


def figure_eight(start: pin.SE3, t: float) -> pin.SE3:
    """The streamed set point at ``t`` [s]: a 4 cm figure-eight in the tool's x-y plane and a
    0.2 rad turn about its z axis, both with a 4 s period."""
    phase = 2.0 * math.pi * t / 4.0
    offset = np.array([0.02 * math.sin(phase), 0.02 * math.sin(2.0 * phase), 0.0])
    turn = pin.exp3(np.array([0.0, 0.0, 0.2 * math.sin(phase)]))
    return start * pin.SE3(turn, offset)


def main(duration: float = 5.0) -> dict[str, float]:
    """Run the stream for ``duration`` seconds of robot time and print its figures."""
    robot = fik.load_robot("ur5")
    solver = fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector), fik.ProportionalLaw(), fik.DampedLeastSquares())
    start = robot.transform_frame_to_world(robot.home)
    controller = fik.FeedbackController(solver)
    dt, ticks = solver.dt, round(duration / solver.dt)
    worst = 0.0
    began = time.perf_counter()
    for k in range(ticks):
        controller.step(figure_eight(start, k * dt), figure_eight(start, (k + 1) * dt))
        if k * dt >= 0.1:  # after the first 0.1 s
            worst = max(worst, float(np.linalg.norm(controller.error)))
    us_per_tick = 1e6 * (time.perf_counter() - began) / ticks
    figures = {"ticks": ticks, "worst_error_after_0.1_s": worst, "us_per_tick": us_per_tick}
    print(
        f"UR5, {ticks} ticks of {dt * 1e3:g} ms: worst |log6 error| after 0.1 s {worst:.2e}; "
        f"{us_per_tick:.1f} us per tick, the target's computation included"
    )
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="robot time in seconds; default: 5")
    main(parser.parse_args().duration)
