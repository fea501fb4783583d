"""The discrete loop converges to the continuous one: a table of max |e - e_continuous|.

The continuous-time loop is integrated by RK4 at dt = 1e-5 s (feedback_ik.continuous); the
discrete loop runs at dt = 4, 2, 1 and 0.5 ms from the same start, offset 2-3 cm from the
SCARA's paper trajectory (reachable variant) so that the transient counts too.

    python examples/convergence_scara.py
"""

from __future__ import annotations

import numpy as np

import feedback_ik as fik
from feedback_ik.continuous import continuous_loop


def main() -> None:
    robot = fik.load_robot("scara")
    task, law, joint_map = fik.PositionYawTask("tool"), fik.PDSMCLaw(), fik.JacobianTranspose()
    trajectory = fik.PaperTrajectory(reachable=True, duration=1.0)
    q0 = robot.home + np.array([0.02, -0.03, 0.01, 0.02])
    t_ref, _, e_ref = continuous_loop(robot, task, law, joint_map, trajectory, q0, dt=1e-5, sample_every=50)
    print(f"{'dt [ms]':>8}{'max |e - e_cont|':>20}{'ratio to previous':>20}")
    previous = None
    for dt in (4e-3, 2e-3, 1e-3, 5e-4):
        result = fik.FeedbackIK(robot, task, law, joint_map, dt=dt).track(trajectory, q0)
        difference = float(np.abs(result.e - e_ref[:: round(dt / (t_ref[1] - t_ref[0]))]).max())
        ratio = f"{previous / difference:.2f}" if previous else ""
        print(f"{dt * 1e3:>8g}{difference:>20.3e}{ratio:>20}")
        previous = difference


if __name__ == "__main__":
    main()
