"""``feedback-ik inspect``: a robot's joints, limits and frames, and a suggested end effector."""

from __future__ import annotations

import argparse
from typing import Any

import pinocchio as pin

from ..inputs import robot_from_argument
from ..stance import find_feet
from ..standard_paths import stack_toml, starter_stack
from ._common import mimic_flag, strict_json, xacro_flag


def add_parser(commands: Any) -> None:
    """Add ``feedback-ik inspect`` to the subparsers ``commands``."""
    inspect = commands.add_parser(
        "inspect",
        help="list a robot's joints, limits and frames, and suggest an end effector",
        description="Load a stock robot or a URDF and list its joints (type, limits), frames and home.",
    )
    inspect.add_argument("robot", metavar="PATH|NAME", help="a .urdf or .xacro path, or a stock robot name")
    inspect.add_argument("--json", action="store_true", help="print the listing as JSON")
    inspect.add_argument(
        "--floating-base",
        action="store_true",
        help="for a URDF path: a free-flyer root joint; a robot with feet then gets a starter stack to run",
    )
    mimic_flag(inspect)
    xacro_flag(inspect)


def run_inspect(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``feedback-ik inspect``: the robot's joints, limits, frames and suggested end effector."""
    robot = robot_from_argument(
        args.robot, xacro_args=args.xacro_arg, mimic=not args.no_mimic, flag="inspect", floating_base=args.floating_base
    )
    model = robot.model
    joints = []
    for index in range(1, model.njoints):
        joint = model.joints[index]
        entry: dict[str, Any] = {"name": model.names[index], "type": joint.shortname().removeprefix("JointModel")}
        if joint.nq == joint.nv == 1:
            entry["lower"] = float(model.lowerPositionLimit[joint.idx_q])
            entry["upper"] = float(model.upperPositionLimit[joint.idx_q])
            entry["velocity"] = float(model.velocityLimit[joint.idx_v])
        joints.append(entry)
    frames = [frame.name for frame in model.frames if frame.type == pin.FrameType.BODY]
    return {
        "robot": robot.name,
        "nq": robot.nq,
        "nv": robot.nv,
        "floating_base": robot.floating_base,
        "joints": joints,
        "frames": frames,
        "end_effector": robot.end_effector,
        "home": robot.home.tolist(),
        "feet": list(find_feet(robot)),
        "starter_stack": starter_stack(robot) if robot.floating_base == "free-flyer" else [],
    }


def format_inspect(listing: dict[str, Any]) -> str:
    """The text listing of ``feedback-ik inspect``."""
    lines = [
        f"{listing['robot']}: nq = {listing['nq']}, nv = {listing['nv']}, floating base: {listing['floating_base']}"
    ]
    lines.append(f"{'joint':32}{'type':>14}{'lower':>11}{'upper':>11}{'velocity':>10}")
    for joint in listing["joints"]:
        limits = f"{joint['lower']:>11.4g}{joint['upper']:>11.4g}{joint['velocity']:>10.4g}" if "lower" in joint else ""
        lines.append(f"{joint['name']:32}{joint['type']:>14}{limits}")
    lines.append(f"frames ({len(listing['frames'])} bodies): {', '.join(listing['frames'])}")
    lines.append(f"suggested end effector: {listing['end_effector']}")
    lines.append("home: " + ",".join(f"{value:.6g}" for value in listing["home"]))
    if listing["starter_stack"]:
        lines.append(
            "a starter stack (save it as stack.toml; run it with feedback-ik track --robot PATH --floating-base "
            "--stack stack.toml):\n"
        )
        lines.append(stack_toml(listing["starter_stack"]))
    elif listing["feet"]:
        lines.append(f"feet: {', '.join(listing['feet'])}; with --floating-base, a starter stack to run")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run ``feedback-ik inspect`` and print its listing (or JSON); returns the exit code."""
    listing = run_inspect(args)
    print(strict_json(listing) if args.json else format_inspect(listing))
    return 0
