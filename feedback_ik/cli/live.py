"""``feedback-ik live``: drag a task's target in the browser; the online controller follows.

It builds the robot and its tasks as ``feedback-ik track`` does (a stock robot's own stack, a
``--stack`` file, or one task on the end effector), starts a
:class:`~feedback_ik.live.LiveSession` and prints the page's address.
"""

from __future__ import annotations

import argparse
from typing import Any

from ..exceptions import FeedbackIKError
from ..inputs import is_stock_robot, robot_from_argument
from ..integrator import FeedbackIK
from ..laws import LAWS
from ..live import LiveSession, draggable_tasks
from ..maps import MAPS
from ..robots import robot_descriptor
from ..standard_paths import default_stack, read_stack_file, stack_from_entries
from ..tasks import FRAME_TASKS, Task, make_task
from ._common import robot_flags, strict_json


def add_parser(commands: Any) -> None:
    """Add ``feedback-ik live`` to the subparsers ``commands``."""
    live = commands.add_parser(
        "live",
        help="drag a task's target in the browser and watch the online controller follow, in real time",
        description=(
            "Run the online controller in real time (one tick per --dt of the wall clock) and open a page on "
            "127.0.0.1 that draws the robot and an orange ball at a task's target: drag the ball, the robot "
            "follows. Runs until Ctrl-C, or for --duration seconds."
        ),
    )
    live.add_argument(
        "--robot", default="ur5", help="a stock robot name or a path to a .urdf, .xacro or MJCF file; default: ur5"
    )
    robot_flags(live)
    live.add_argument("--task", choices=FRAME_TASKS, help="the one task on the end effector; default: the robot's own")
    live.add_argument(
        "--stack",
        metavar="FILE",
        help="the tasks of this TOML file's [[stack]] tables (as for track); a stock robot with a stack runs its own",
    )
    live.add_argument(
        "--drag",
        metavar="TASK",
        help="the name of the task whose target is dragged, such as pose:gripper_left_base_link; default: the "
        "first task of the stack with a point for a target",
    )
    live.add_argument("--floating-base", action="store_true", help="with --robot PATH: a free-flyer root joint")
    live.add_argument("--law", choices=tuple(LAWS), default="pd-smc", help="feedback law; default: pd-smc")
    live.add_argument("--map", choices=tuple(MAPS), default="jt", help="joint map; default: jt")
    live.add_argument("--dt", type=float, default=1e-3, help="control period in seconds; default: 0.001")
    live.add_argument("--port", type=int, default=0, help="the page's port on 127.0.0.1; default: a free one")
    live.add_argument("--duration", type=float, help="stop after this many seconds; default: run until Ctrl-C")
    live.add_argument("--json", action="store_true", help="print the page's address, then a summary, as JSON")


def _tasks(args: argparse.Namespace, robot: Any) -> list[Task]:
    if args.stack is not None:
        return stack_from_entries(robot, read_stack_file(args.stack), args.stack, 10.0)[0]
    stock = is_stock_robot(args.robot)
    if stock and args.task is None and args.frame is None and robot_descriptor(robot.name).stack:
        return default_stack(robot)[0]
    return [make_task(args.task or robot.default_task, robot.end_effector)]


def run(args: argparse.Namespace) -> int:
    """Run ``feedback-ik live``; returns the exit code."""
    if args.duration is not None and not args.duration > 0.0:
        raise FeedbackIKError(f"--duration must be a positive number of seconds, got {args.duration}")
    robot = robot_from_argument(
        args.robot,
        args.frame,
        args.home,
        xacro_args=args.xacro_arg,
        mimic=not args.no_mimic,
        floating_base=args.floating_base,
    )
    tasks = _tasks(args, robot)
    if args.drag is None and not draggable_tasks(tasks):
        raise FeedbackIKError("no task of the stack has a point for a target to drag")
    solver = FeedbackIK(robot, tasks, LAWS[args.law](), MAPS[args.map](), dt=args.dt)
    session = LiveSession(solver, task=args.drag, port=args.port)
    with session:
        if args.json:  # the address first, while the loop runs
            print(strict_json({"url": session.url, "task": session.task.name}))
        else:
            print(
                f"Drag the orange ball at {session.url} (the target of {session.task.name}); Ctrl-C stops.", flush=True
            )
        session.wait(args.duration)
        summary = {
            "url": session.url,
            "task": session.task.name,
            "ticks": session.ticks,
            "targets_received": session.received,
            "dt": solver.dt,
        }
    print(strict_json(summary) if args.json else f"Ran {summary['ticks']} ticks; {session.received} targets received.")
    return 0
