"""``feedback-ik robots``: the stock robots."""

from __future__ import annotations

import argparse
from typing import Any

from ..robots import list_robots, load_robot
from ._common import strict_json


def add_parser(commands: Any) -> None:
    """Add ``feedback-ik robots`` to the subparsers ``commands``."""
    robots = commands.add_parser("robots", help="list the stock robots")
    robots.add_argument("--json", action="store_true", help="print the list as JSON")


def run_robots(args: argparse.Namespace) -> list[dict[str, Any]]:
    """List the stock robots with their DOF, end-effector frame and default task."""
    rows = []
    for descriptor in list_robots():
        robot = load_robot(descriptor.name)
        rows.append(
            {
                "name": descriptor.name,
                "dof": robot.nv,
                "end_effector": descriptor.end_effector,
                "task": descriptor.task,
                "description": descriptor.description,
            }
        )
    return rows


def run(args: argparse.Namespace) -> int:
    """Run ``feedback-ik robots`` and print the list, a robot a line (or JSON); returns the exit code."""
    rows = run_robots(args)
    if args.json:
        print(strict_json(rows))
    else:
        for row in rows:
            print(
                f"{row['name']:10}{row['dof']:>4} DOF  frame {row['end_effector']:18} task {row['task']:13}"
                f" {row['description']}"
            )
    return 0
