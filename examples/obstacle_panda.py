"""The Panda's tool circles through a 10 cm box: collision avoidance keeps every body 2 cm
from it (a hard constraint above the pose task), and the pose is back on the circle once the
arm at the target clears the box (``catch_up_s``: from the moment the unguarded run's arm is
2 cm clear of the box to a pose error below 1e-4; NaN in a run too short for it to clear).
Writes the animated scene and the plot.

    python examples/obstacle_panda.py [--duration 10] [--html panda_box.html] [--plot panda_box.png]
"""

from __future__ import annotations

import argparse

import numpy as np

import feedback_ik as fik
from feedback_ik.collision import CollisionModel
from feedback_ik.plots import plot_result
from feedback_ik.viewer import save_html


def main(duration: float = 10.0, html: str | None = None, plot: str | None = None) -> dict[str, float]:
    robot = fik.load_robot("panda")
    circle = fik.se3_test_path(robot, duration=duration)  # a 5 cm circle, once every 5 s
    box_centre = circle.poses(np.array([2.5]))[0].translation  # the circle's point opposite the start

    scene = fik.Scene()
    scene.add_box("box", size=(0.1, 0.1, 0.1), position=box_centre)
    avoid = fik.CollisionAvoidance(scene, safety_distance=0.02)  # d_s [m]; self-collisions too
    solver = fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector), collisions=avoid)
    result = solver.track(circle)

    if html:
        save_html(result, html)  # the box, the closest pair's points and the run, offline
    if plot:
        plot_result(result, plot)  # with the minimum distance against d_s
    pose_error = np.linalg.norm(result.e, axis=1)
    # When does the arm at the target clear the box? The unguarded run is at the target.
    free = fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector)).track(circle, progress=False)
    box_only = CollisionModel(robot, scene, self_collisions=False)
    clear = np.array([box_only.min_distance(q) >= avoid.safety_distance for q in free.q])
    cleared = np.flatnonzero(~clear[:-1] & clear[1:]) + 1  # the free arm leaves the margin
    caught_up = [np.flatnonzero(pose_error[k:] < 1e-4) for k in cleared]
    figures = {
        "min_distance_m": float(result.min_distance.min()),
        "max_pose_error": float(pose_error.max()),
        "final_pose_error": float(pose_error[-1]),
        "catch_up_s": max((float(late[0]) * result.dt for late in caught_up if late.size), default=float("nan")),
        "wall_us_per_step": result.wall_us_per_step,  # around the track() call
        "loop_us_per_step": result.us_per_step,
    }
    for name, value in figures.items():
        print(f"{name:>18}: {value:.4g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="seconds of motion; default: 10")
    parser.add_argument("--html", help="write the animated scene to this HTML file")
    parser.add_argument("--plot", help="write the figure (with the distance panel) to this image")
    arguments = parser.parse_args()
    main(arguments.duration, arguments.html, arguments.plot)
