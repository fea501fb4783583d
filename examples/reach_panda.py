"""The Panda's reachability map, checked two ways, and a base placed for task poses on a table.

The map (feedback_ik.reach) is stored chunk by chunk in --out, so that a killed run resumes.
Then: every stored solution is re-checked by forward kinematics, and random configurations
show which (voxel, nearest orientation) bins are reachable (a solve from the configuration's own
joints reaches the bin's pose): the map must have solved them. Last, 50 task poses pointing
down at a table, and the base placement that reaches them, checked by solving each again.

    python examples/reach_panda.py [--resolution 0.05] [--orientations 32] [--out panda-map]
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

import feedback_ik as fik
from feedback_ik.reach import ReachSettings, place_base, reachability_map


def main(
    resolution: float = 0.05, orientations: int = 32, out: str | None = None, samples: int = 3000, workers: int = 2
) -> dict[str, float]:
    robot = fik.load_robot("panda")
    settings = ReachSettings(resolution=resolution, orientations=orientations, frame=robot.end_effector)
    reach = reachability_map(robot, settings, workers=workers, out=out, resume=out is not None and Path(out).exists())
    # Every stored solution, by our own forward kinematics.
    worst = 0.0
    for voxel, orientation in np.argwhere(reach.solved):
        target = pin.SE3(reach.orientations[orientation], reach.centres[voxel])
        reached = robot.transform_frame_to_world(reach.q[voxel, orientation])
        worst = max(worst, float(np.linalg.norm(pin.log6(reached.actInv(target)).vector)))
    # Bins that a random configuration shows reachable, against the map.
    rng = np.random.default_rng(7)
    shown = found = 0
    for _ in range(samples):
        q = robot.random_configuration(rng)
        pose = robot.transform_frame_to_world(q)
        voxel = int(np.argmin(np.abs(reach.centres - pose.translation).max(axis=1)))
        orientation = int(np.argmax(np.einsum("nij,ij->n", reach.orientations, pose.rotation)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", fik.FeedbackIKWarning)  # a voxel centre just beyond the reach ball
            local = fik.solve(robot, pin.SE3(reach.orientations[orientation], reach.centres[voxel]), q0=q, max_seeds=1)
        if local.success:
            shown += 1
            found += bool(reach.solved[voxel, orientation])
    # Task poses on a table 1.2-1.5 m away, pointing down, and a base that reaches them.
    down = pin.utils.rpyToMatrix(np.pi, 0.0, 0.0)
    tasks = [
        pin.SE3(down @ pin.utils.rpyToMatrix(0.0, 0.0, rng.uniform(-np.pi, np.pi)), np.array([x, y, 0.4]))  # [m]
        for x, y in zip(rng.uniform(1.2, 1.5, 50), rng.uniform(-0.2, 0.2, 50), strict=True)
    ]
    placement = place_base(robot, tasks, reach)
    figures = {
        "voxels": float(len(reach.centres)),
        "solves": float(reach.solves),
        "solved": float(reach.solved.sum()),
        "seconds": reach.seconds,
        "solves_per_second": reach.solves_per_second,
        "worst_stored_error": worst,
        "bins_shown_reachable": float(shown),
        "share_of_them_in_the_map": found / max(shown, 1),
        "base_verified_share": placement.verified,
    }
    for name, value in figures.items():
        print(f"{name:>26}: {value:.6g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=float, default=0.05, help="voxel edge [m]; default: 0.05")
    parser.add_argument("--orientations", type=int, default=32, help="orientations per voxel; default: 32")
    parser.add_argument("--out", help="a directory to store the map in (resumed if it exists)")
    parser.add_argument("--samples", type=int, default=3000, help="random configurations for the check")
    arguments = parser.parse_args()
    main(arguments.resolution, arguments.orientations, arguments.out, arguments.samples)
