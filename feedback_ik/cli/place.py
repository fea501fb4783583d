"""``feedback-ik place``: the base placement that reaches the most task poses."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import pose_from_xyzquat
from ..exceptions import FeedbackIKError
from ..inputs import read_targets, robot_from_argument
from ._common import robot_command, strict_json


def add_parser(commands: Any) -> None:
    """Add ``feedback-ik place`` to the subparsers ``commands``."""
    place = robot_command(
        commands,
        "place",
        "base placement: a floor pose of the base from which the most task poses are reached",
        (
            "Compute (or --map: read) the robot's reachability map, then rank base poses on the floor by the share "
            "of --tasks they reach, and check the best by solving every task pose from it (feedback_ik.reach)."
        ),
        default="panda",
    )
    place.add_argument("--tasks", required=True, help="task poses: a .csv with the header x,y,z,qx,qy,qz,qw, or .npz")
    place.add_argument("--map", type=Path, help="a map directory made by feedback-ik reach --out (same robot)")
    place.add_argument("--resolution", type=float, default=0.1, help="without --map: voxel edge [m]; default: 0.1")
    place.add_argument("--orientations", type=int, default=32, help="without --map: orientations; default: 32")
    place.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local worker processes")
    place.add_argument("--json", action="store_true", help="print the summary as JSON")


def run_place(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``feedback-ik place`` and return its JSON summary."""
    from ..reach import ReachSettings, place_base, reachability_map, read_map_header

    robot = robot_from_argument(args.robot, args.frame, args.home, xacro_args=args.xacro_arg, mimic=not args.no_mimic)
    rows = read_targets(args.tasks)
    poses = []
    for index, row in enumerate(rows):
        poses.append(pose_from_xyzquat(row, f"task pose {index}"))
    if args.map is not None:
        if not (args.map / "map.json").exists():
            raise FeedbackIKError(f"--map {args.map}: no map.json there; make one with feedback-ik reach --out")
        header = read_map_header(args.map)
        if header.get("robot") != robot.name:
            raise FeedbackIKError(f"--map {args.map} is a map of robot {header.get('robot')!r}, not of {robot.name!r}")
        stored = header["settings"]
        if stored.pop("avoid_collisions", None) is not None:
            raise FeedbackIKError(f"--map {args.map} counts only collision-free solutions; place reads plain maps")
        if isinstance(stored.get("region"), list):
            stored["region"] = tuple(tuple(corner) for corner in stored["region"])
        try:
            settings = ReachSettings(**stored)
        except TypeError as error:  # keys that are not settings: a header edited by hand, or of another tool
            raise FeedbackIKError(f"--map {args.map}: its map.json's settings are not a map's: {error}") from None
        reach_map = reachability_map(robot, settings, workers=args.workers, out=args.map, resume=True)
    else:
        settings = ReachSettings(resolution=args.resolution, orientations=args.orientations, frame=robot.end_effector)
        reach_map = reachability_map(robot, settings, workers=args.workers)
    placement = place_base(robot, poses, reach_map)
    xyz = placement.base.translation
    yaw = float(np.arctan2(placement.base.rotation[1, 0], placement.base.rotation[0, 0]))
    return {
        "robot": robot.name,
        "tasks": len(poses),
        "base": {"x": float(xyz[0]), "y": float(xyz[1]), "z": float(xyz[2]), "yaw": yaw},
        "predicted_share": placement.predicted,
        "verified_share": placement.verified,
    }


def format_place(summary: dict[str, Any]) -> str:
    """The text summary of ``feedback-ik place``."""
    base = summary["base"]
    return (
        f"{summary['robot']}: base at x = {base['x']:.3f} m, y = {base['y']:.3f} m, yaw = {base['yaw']:.3f} rad; "
        f"the map predicts {100 * summary['predicted_share']:.1f} % of the {summary['tasks']} task poses, and "
        f"{100 * summary['verified_share']:.1f} % solve from it"
    )


def run(args: argparse.Namespace) -> int:
    """Run ``feedback-ik place`` and print its summary (or JSON); returns the exit code."""
    summary = run_place(args)
    print(strict_json(summary) if args.json else format_place(summary))
    return 0
