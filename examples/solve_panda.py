"""The one-call pose solve with restarts on the Panda: reachable targets from random
configurations, and one out of reach, which is reported as a failure with its residual.

    python examples/solve_panda.py [--targets 20]
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

import feedback_ik as fik


def main(targets: int = 20) -> dict[str, float]:
    robot = fik.load_robot("panda")
    rng = np.random.default_rng(1)
    solved, seconds = 0, []
    for _ in range(targets):
        target = robot.transform_frame_to_world(robot.random_configuration(rng))
        result = fik.solve(robot, target, max_seeds=20, rng=rng)  # restarts from random seeds when one stalls
        reached = robot.transform_frame_to_world(result.q)
        assert result.success == (np.linalg.norm(pin.log6(reached.actInv(target)).vector) <= 1e-5)
        solved += result.success
        seconds.append(result.seconds)
    far = pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.5]))  # 2 m away: no configuration reaches it
    unreachable = fik.solve(robot, far, max_seeds=5)
    figures = {
        "solved_share": solved / targets,
        "mean_ms": 1e3 * float(np.mean(seconds)),
        "unreachable_success": float(unreachable.success),
        "unreachable_residual": unreachable.error,
    }
    for name, value in figures.items():
        print(f"{name:>22}: {value:.3g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=20, help="random targets to solve; default: 20")
    main(parser.parse_args().targets)
