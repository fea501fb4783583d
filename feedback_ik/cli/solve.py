"""``feedback-ik solve``: the one-call pose solve of one target or a file of them."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..checks import pose_from_xyzquat
from ..inputs import read_targets, robot_from_argument
from ..solve import solve
from ._common import robot_command, strict_json


def add_parser(commands: Any) -> None:
    """Add ``feedback-ik solve`` to the subparsers ``commands``."""
    solve_command = robot_command(
        commands,
        "solve",
        "one-call pose solve: a configuration whose end effector reaches a target pose",
        (
            "Solve for a configuration whose --frame reaches a pose: Levenberg-Marquardt iterations with random "
            "restarts within the joint limits (feedback_ik.solve). Prints q, the residual and whether it met the "
            "tolerance; exit code 1 when it did not."
        ),
        default="ur5",
    )
    goal = solve_command.add_mutually_exclusive_group(required=True)
    goal.add_argument(
        "--target",
        nargs=7,
        type=float,
        metavar=("X", "Y", "Z", "QX", "QY", "QZ", "QW"),
        help="the target pose in the world: position [m] and unit quaternion, scalar last",
    )
    goal.add_argument(
        "--target-file",
        metavar="FILE",
        help="targets, one per row: a .csv with the header x,y,z,qx,qy,qz,qw or a .npz with an array pose (N, 7)",
    )
    solve_command.add_argument("--tolerance", type=float, default=1e-5, help="pose error to meet; default: 1e-5")
    solve_command.add_argument("--json", action="store_true", help="print the solutions as JSON")


def run_solve(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``feedback-ik solve`` and return its JSON summary."""
    robot = robot_from_argument(args.robot, args.frame, args.home, xacro_args=args.xacro_arg, mimic=not args.no_mimic)
    rows = np.array([args.target], dtype=float) if args.target is not None else read_targets(args.target_file)
    solutions = []
    for index, row in enumerate(rows):
        target = pose_from_xyzquat(row, f"target {index}")
        result = solve(robot, target, frame=robot.end_effector, tolerance=args.tolerance)
        solutions.append(
            {
                "target": row.tolist(),
                "q": result.q.tolist(),
                "error": result.error,
                "success": result.success,
                "iterations": result.iterations,
                "seeds": result.seeds,
                "seconds": result.seconds,
            }
        )
    return {"robot": robot.name, "frame": robot.end_effector, "tolerance": args.tolerance, "solutions": solutions}


def format_solutions(summary: dict[str, Any]) -> str:
    """The text report of ``feedback-ik solve``: each target's status, residual and q."""
    lines = []
    for solution in summary["solutions"]:
        status = "solved" if solution["success"] else "NOT solved"
        q = ",".join(f"{value:.6g}" for value in solution["q"])
        lines.append(
            f"{status}: residual {solution['error']:.3g} (tolerance {summary['tolerance']:g}), "
            f"{solution['iterations']} iterations, {solution['seeds']} seeds, "
            f"{solution['seconds'] * 1e3:.3g} ms\nq = {q}"
        )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run ``feedback-ik solve`` and print its solutions (or JSON); returns 1 when a target was not met."""
    summary = run_solve(args)
    print(strict_json(summary) if args.json else format_solutions(summary))
    return 0 if all(solution["success"] for solution in summary["solutions"]) else 1
