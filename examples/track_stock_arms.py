"""Every stock arm on its SE3 test circle, with each law and map: the DOF-independence claim.

For each arm of robots/ (the SCARA aside), the same code tracks its test path (a 5 cm
circle in front of the home pose, with a 0.1 rad orientation wobble; for the 5-DOF SO-101
the orientations it can reach) for 10 s at dt = 1 ms, and prints the worst per-axis
position IAE [m s] and orientation IAE [rad s] and the time per step.

    python examples/track_stock_arms.py [--duration 10] [--json]
"""

from __future__ import annotations

import argparse
import json

import feedback_ik as fik
from feedback_ik.standard_paths import se3_test_path

METHODS = {
    "pd-smc + jt (paper)": (fik.PDSMCLaw, fik.JacobianTranspose),
    "pd-smc + dls": (fik.PDSMCLaw, fik.DampedLeastSquares),
    "p + dls (CLIK)": (fik.ProportionalLaw, fik.DampedLeastSquares),
    "pd + dls": (fik.PDLaw, fik.DampedLeastSquares),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="path length [s]")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args()
    rows = []
    for descriptor in fik.list_robots():
        if descriptor.task != "pose":
            continue
        robot = fik.load_robot(descriptor.name)
        trajectory = se3_test_path(robot, duration=args.duration)
        for method, (law, joint_map) in METHODS.items():
            result = fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector), law(), joint_map()).track(trajectory)
            rows.append(
                {
                    "robot": robot.name,
                    "dof": robot.nv,
                    "method": method,
                    "position_iae_max": float(result.position_iae.max()),
                    "orientation_iae_max": float(result.orientation_iae.max()),
                    "wall_us_per_step": result.wall_us_per_step,  # around the track() call
                    "loop_us_per_step": result.us_per_step,
                }
            )
    if args.json:
        print(json.dumps(rows))
        return
    print(f"{'robot':10}{'DOF':>4}  {'method':22}{'pos IAE max':>13}{'ori IAE max':>13}{'us/step':>9}")
    for row in rows:
        print(
            f"{row['robot']:10}{row['dof']:>4}  {row['method']:22}{row['position_iae_max']:>13.2e}"
            f"{row['orientation_iae_max']:>13.2e}{row['wall_us_per_step']:>9.1f}"
        )


if __name__ == "__main__":
    main()
