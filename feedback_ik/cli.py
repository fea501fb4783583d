"""The ``feedback-ik`` command line.

``feedback-ik track`` runs the feedback IK loop. Its default is the paper's experiment: the
SCARA on the trajectory of eq. (20)-(22), with the paper's PD+SMC gains and the Jacobian
transpose map at dt = 1 ms, printed beside the paper's Table 2 together with the
reachable variant of the same trajectory.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .collision import CollisionAvoidance
from .exceptions import FeedbackIKError
from .inputs import read_targets, read_waypoints, robot_from_argument
from .integrator import FeedbackIK
from .laws import LAWS, FeedbackLaw
from .maps import MAPS, JointMap
from .progress import ProgressBar
from .results import TrackingResult
from .robot import Robot
from .robots import list_robots, load_robot, robot_descriptor
from .scene import load_scene
from .solve import solve
from .standard_paths import default_stack, se3_test_path
from .tasks import FRAME_TASKS, make_task
from .trajectories import (
    FunctionTrajectory,
    PaperTrajectory,
    PoseCoordinatesTrajectory,
    PoseTrajectory,
    Trajectory,
)

#: The paper's Table 2 (IAE over [0, 10 s]); "~0" is reported as 0.
PAPER_TABLE_2 = {"proposed": {"x": 0.0014, "y": 0.0020, "z": 0.0}, "nn": {"x": 0.0097, "y": 0.0048, "z": 0.0}}

TRAJECTORIES = ("paper", "paper-reachable", "circle")


def build_trajectory(name: str, robot: Robot, task_kind: str, duration: float | None) -> Trajectory:
    """The trajectory called ``name`` for a robot and task kind."""
    if name in ("paper", "paper-reachable"):
        if task_kind not in ("position", "position_yaw"):
            raise FeedbackIKError(
                f"trajectory {name!r} is a position (+ yaw) path; use --task position or position_yaw, "
                f"or --trajectory circle for a {task_kind} task"
            )
        yaw = 0.0 if task_kind == "position_yaw" else None
        return PaperTrajectory(reachable=name == "paper-reachable", yaw=yaw, duration=duration or 10.0)
    if name == "circle":
        path = se3_test_path(robot, duration=duration or 10.0)
        if task_kind in ("pose", "orientation"):
            return path
        if task_kind == "axis":  # the circle's tool z axis, a direction in the world
            return FunctionTrajectory(
                lambda t: path.poses(np.array([t]))[0].rotation[:, 2], duration=path.duration, name="circle-axis"
            )
        return PoseCoordinatesTrajectory(path, yaw=task_kind == "position_yaw")
    raise FeedbackIKError(f"unknown trajectory {name!r}; expected one of {', '.join(TRAJECTORIES)}")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="feedback-ik",
        description="Inverse kinematics solved online as a feedback loop (Kara & Mary's PD + sliding mode).",
    )
    commands = parser.add_subparsers(dest="command", required=True)

    track = commands.add_parser(
        "track",
        help="track a trajectory with the feedback loop (default: the paper's SCARA run and Table 2)",
        description=(
            "Run the feedback IK loop along a trajectory and print its per-axis IAE (eq. 23-26), "
            "RMS and max error. With the defaults it reproduces the paper's SCARA experiment and "
            "prints Table 2 beside our figures, on the literal trajectory and its reachable variant."
        ),
    )
    track.add_argument(
        "--robot",
        default="scara",
        help=(
            "a stock robot name (see `feedback-ik robots`) or a path to any .urdf file; default: scara. A robot "
            "whose descriptor names a stack (talos, baxter, allegro, tiago, solo12) runs that stack unless --task, "
            "--trajectory or --frame is given"
        ),
    )
    _robot_flags(track)
    track.add_argument(
        "--task",
        choices=FRAME_TASKS,
        help=(
            "task-space error of the end effector: position (3), position + yaw (4), full SE3 pose (6), "
            "orientation (3) or tool z axis (2); default: the robot's own"
        ),
    )
    track.add_argument(
        "--trajectory",
        metavar="NAME|FILE",
        help=(
            "reference: 'paper' is eq. (20)-(22) as printed (it leaves the SCARA's reach), 'paper-reachable' "
            "drops its 0.1 cos t offset, 'circle' is the robot's SE3 test circle in front of its home pose "
            "(its position, and yaw, for the position and position_yaw tasks); default: paper for the SCARA's "
            "position tasks, circle otherwise. Or a file of time-stamped waypoints: a .csv with a header "
            "t,x,y,z (position), t,x,y,z,yaw (position + yaw) or t,x,y,z,qx,qy,qz,qw (pose), or a .npz with "
            "an array t and one of position (N, 3), position_yaw (N, 4) or pose (N, 7); times in s, "
            "positions in m, yaw in rad, quaternions scalar last. The columns set the task unless --task does"
        ),
    )
    track.add_argument(
        "--law",
        choices=tuple(LAWS),
        default="pd-smc",
        help="feedback law: pd-smc (the paper's, eq. 14-19, with its gains), pd, or p; default: pd-smc",
    )
    track.add_argument(
        "--map",
        choices=tuple(MAPS),
        default="jt",
        help="joint map: jt (Jacobian transpose, inversion-free) or dls (adaptive damped least squares); default: jt",
    )
    track.add_argument("--dt", type=float, default=1e-3, help="control period in seconds; default: 0.001")
    track.add_argument("--duration", type=float, help="trajectory length in seconds; default: 10")
    track.add_argument(
        "--log-every",
        type=int,
        default=1,
        metavar="N",
        help="keep every N-th sample (and the last) of a long run; default: 1, every sample",
    )
    track.add_argument("--json", action="store_true", help="print the run's summary as one JSON object")
    track.add_argument("--save", metavar="FILE", help="write t, q, x, x_d and e to FILE (.npz or .csv)")
    track.add_argument(
        "--view",
        action="store_true",
        help="play the run in a meshcat viewer: starts a server on loopback and prints its URL",
    )
    track.add_argument("--loop", action="store_true", help="with --view: replay until interrupted (Ctrl-C)")
    track.add_argument(
        "--html", metavar="FILE", help="write the animated scene to one self-contained HTML file that plays offline"
    )
    track.add_argument(
        "--plot",
        metavar="FILE",
        help="draw the paper's Fig. 5-7 for the run to FILE (.png, .svg, .pdf; needs matplotlib)",
    )
    track.add_argument(
        "--scene",
        metavar="FILE",
        help="keep the robot clear of the obstacles of this TOML scene file ([[obstacle]] tables, see "
        "feedback_ik.scene) and of itself, as a hard constraint; the summary gains min_distance",
    )
    track.add_argument(
        "--avoid-collisions",
        action="store_true",
        help="keep the robot clear of itself (its SRDF's pairs left out), as a hard constraint",
    )
    track.add_argument(
        "--safety-distance",
        type=float,
        metavar="M",
        help="with --scene or --avoid-collisions: the distance kept [m]; default: 0.02 (pairs within it "
        "+ 6 cm, and at least 8 cm, are constrained)",
    )

    solve_command = _robot_command(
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

    inspect = commands.add_parser(
        "inspect",
        help="list a robot's joints, limits and frames, and suggest an end effector",
        description="Load a stock robot or a URDF and list its joints (type, limits), frames and home.",
    )
    inspect.add_argument("robot", metavar="PATH|NAME", help="a .urdf path or a stock robot name")
    inspect.add_argument("--json", action="store_true", help="print the listing as JSON")
    _mimic_flag(inspect)

    # The benchmarks are the feedback-ik-bench project (bench/): this only says so.
    commands.add_parser("bench", help="moved: the benchmarks are `feedback-ik-bench` (pip install -e ./bench)")

    robots = commands.add_parser("robots", help="list the stock robots")
    robots.add_argument("--json", action="store_true", help="print the list as JSON")

    reach = _robot_command(
        commands,
        "reach",
        "a reachability map: every voxel of the reach ball tried in many orientations",
        (
            "Solve the frame's pose at every voxel centre of a grid over its proven reach ball, in --orientations "
            "orientations spread evenly on SO(3) (feedback_ik.reach); on --workers local processes or a Dask cluster "
            "(--dask ADDRESS). With --out, each chunk is stored as it completes, and --resume goes on from there."
        ),
        default="panda",
    )
    reach.add_argument("--resolution", type=float, default=0.05, help="voxel edge [m]; default: 0.05")
    reach.add_argument("--orientations", type=int, default=32, help="orientations per voxel; default: 32")
    reach.add_argument("--max-seeds", type=int, default=8, help="seeds per pose; default: 8")
    reach.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="local worker processes; default: every core"
    )
    reach.add_argument("--dask", metavar="ADDRESS", help="a Dask scheduler to run the chunks on (the scale extra)")
    reach.add_argument("--out", type=Path, help="a directory to store the map in, chunk by chunk")
    reach.add_argument("--resume", action="store_true", help="with --out: go on from the chunks already stored")
    reach.add_argument("--plot", type=Path, help="draw slices of the reachability index to this image")
    reach.add_argument("--html", type=Path, help="write the map as coloured voxels around the robot, one HTML page")
    reach.add_argument("--json", action="store_true", help="print the summary as JSON")

    place = _robot_command(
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

    precompile = commands.add_parser(
        "precompile",
        help="compile the numba stages into numba's cache now, so that no first run pays it",
        description=(
            "Run short workloads that reach every compiled stage (feedback_ik.precompile), in --jobs processes. "
            "Once done, every later process loads the stages from numba's cache."
        ),
    )
    precompile.add_argument("--jobs", type=int, default=2, help="processes to compile in (default 2)")
    precompile.add_argument("--json", action="store_true", help="print the seconds per workload as JSON")
    return parser


#: Image formats every matplotlib build writes.
_IMAGE_SUFFIXES = (".png", ".svg", ".pdf", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff", ".webp")


def check_track_flags(args: argparse.Namespace) -> None:
    """Refuse, before any computation, flags that would be ignored or would lose output: a
    duration or dt that is not positive, --loop without --view, an output path that cannot be
    written or that two outputs share.

    Raises:
        FeedbackIKError: naming the flag and what was expected.
    """
    if args.duration is not None and not args.duration > 0.0:
        raise FeedbackIKError(f"--duration must be a positive number of seconds, got {args.duration}")
    if not args.dt > 0.0:
        raise FeedbackIKError(f"--dt must be a positive number of seconds, got {args.dt}")
    if args.log_every < 1:
        raise FeedbackIKError(f"--log-every must be a positive number of steps, got {args.log_every}")
    if args.loop and not args.view:
        raise FeedbackIKError("--loop replays a --view run; give --view too, or drop --loop")
    if args.safety_distance is not None and not (args.scene or args.avoid_collisions):
        raise FeedbackIKError("--safety-distance applies with --scene or --avoid-collisions; give one, or drop it")
    outputs = [
        (flag, value) for flag, value in (("--save", args.save), ("--html", args.html), ("--plot", args.plot)) if value
    ]
    seen: dict[Path, str] = {}
    for flag, value in outputs:
        path = Path(value).expanduser().resolve()
        if path in seen:
            raise FeedbackIKError(f"{seen[path]} and {flag} both write {value}; give each output its own file")
        seen[path] = flag
        if path.is_dir():
            raise FeedbackIKError(f"{flag} {value} is a directory; expected a file name")
        if not path.parent.is_dir():
            raise FeedbackIKError(f"{flag} {value}: the folder {path.parent} does not exist")
        if not os.access(path.parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
            raise FeedbackIKError(f"{flag} {value} cannot be written (permission denied)")
        if flag == "--save" and path.suffix not in (".npz", ".csv"):
            raise FeedbackIKError(f"--save {value}: expected a .npz or .csv file name")
        if flag == "--plot" and path.suffix.lower() not in _IMAGE_SUFFIXES:
            raise FeedbackIKError(f"--plot {value}: expected an image file name ({', '.join(_IMAGE_SUFFIXES)})")


def _robot_command(commands: Any, name: str, help_text: str, description: str, default: str) -> argparse.ArgumentParser:
    """A subcommand that takes a robot: ``--robot`` (``default``) and :func:`_robot_flags`."""
    command = commands.add_parser(name, help=help_text, description=description)
    command.add_argument("--robot", default=default, help=f"a stock robot name or a .urdf path; default: {default}")
    _robot_flags(command)
    return command


def _robot_flags(command: argparse.ArgumentParser) -> None:
    command.add_argument(
        "--frame", help="the end-effector frame; default: the descriptor's, or for a URDF the tip of its longest chain"
    )
    command.add_argument(
        "--home",
        metavar="Q1,Q2,...",
        help="the start configuration, nq numbers separated by commas; default: the descriptor's, or for a URDF "
        "a well-conditioned one within the limits",
    )
    _mimic_flag(command)


def _mimic_flag(command: argparse.ArgumentParser) -> None:
    command.add_argument(
        "--no-mimic",
        action="store_true",
        help="for a URDF path: build its mimic joints as independent joints (Pinocchio's mimic joints need each "
        "primary joint to come before its mimic joints in its tree); default: mimic joints follow their primary",
    )


def _is_stock(name: str) -> bool:
    return name in {descriptor.name for descriptor in list_robots()}


def run_track(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``feedback-ik track`` and return its JSON summary."""
    check_track_flags(args)
    robot = robot_from_argument(args.robot, args.frame, args.home, mimic=not args.no_mimic)
    stock = _is_stock(args.robot)
    chosen = args.task is not None or args.trajectory is not None or args.frame is not None
    if stock and not chosen and robot_descriptor(robot.name).stack:
        return _run_stack(args, robot)
    from_file: tuple[str, Trajectory] | None = None
    if args.trajectory is not None and args.trajectory not in TRAJECTORIES:
        if Path(args.trajectory).suffix.lower() not in (".csv", ".npz"):
            raise FeedbackIKError(
                f"--trajectory {args.trajectory!r} is neither one of {', '.join(TRAJECTORIES)} nor a .csv or .npz "
                "file of waypoints"
            )
        if args.duration is not None:
            raise FeedbackIKError("--duration does not apply to a waypoint file: its times set the run's length")
        from_file = read_waypoints(args.trajectory)
    task_kind = args.task or (from_file[0] if from_file else robot.default_task)
    # The paper's trajectory is the SCARA's; every other robot has its own test circle.
    trajectory_name = args.trajectory or ("paper" if robot.name == "scara" and task_kind != "pose" else "circle")
    law: FeedbackLaw = LAWS[args.law]()
    joint_map: JointMap = MAPS[args.map]()
    collisions = _collisions(args)

    def run(name: str) -> TrackingResult:
        trajectory = (
            _file_trajectory(from_file, task_kind, args.trajectory)
            if from_file is not None and name == args.trajectory
            else build_trajectory(name, robot, task_kind, args.duration)
        )
        task = make_task(task_kind, robot.end_effector)
        solver = FeedbackIK(robot, task, law, joint_map, dt=args.dt, collisions=collisions)
        return solver.track(trajectory, log_every=args.log_every)

    result = run(trajectory_name)
    summary = result.summary()
    summary["frame"] = robot.end_effector
    _collision_summary(result, summary)
    _outputs(args, result, summary)
    if robot.name == "scara" and trajectory_name == "paper":
        summary["reachable_variant"] = run("paper-reachable").summary()
        summary["paper_table_2"] = PAPER_TABLE_2
    return summary


def _file_trajectory(loaded: tuple[str, Trajectory], task_kind: str, path: str) -> Trajectory:
    """A waypoint file's trajectory for the task asked: a pose file also feeds the position
    (and position + yaw) tasks, from its poses' positions (and headings)."""
    kind, trajectory = loaded
    if kind == task_kind:
        return trajectory
    if kind == "pose" and task_kind in ("position", "position_yaw") and isinstance(trajectory, PoseTrajectory):
        return PoseCoordinatesTrajectory(trajectory, yaw=task_kind == "position_yaw")
    if kind == "pose" and task_kind == "orientation":
        return trajectory
    raise FeedbackIKError(f"--trajectory {path} holds {kind} waypoints, which a {task_kind} task cannot track")


def run_solve(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``feedback-ik solve`` and return its JSON summary."""
    robot = robot_from_argument(args.robot, args.frame, args.home, mimic=not args.no_mimic)
    rows = np.array([args.target], dtype=float) if args.target is not None else read_targets(args.target_file)
    solutions = []
    for index, row in enumerate(rows):
        norm = float(np.linalg.norm(row[3:]))
        if abs(norm - 1.0) > 1e-6:
            raise FeedbackIKError(
                f"target {index}: the quaternion (qx, qy, qz, qw) has norm {norm:.6g}; expected a unit quaternion"
            )
        target = pin.XYZQUATToSE3(np.concatenate([row[:3], row[3:] / norm]))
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


def run_inspect(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``feedback-ik inspect``: the robot's joints, limits, frames and suggested end effector."""
    robot = robot_from_argument(args.robot, mimic=not args.no_mimic)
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
    }


def format_inspect(listing: dict[str, Any]) -> str:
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
    return "\n".join(lines)


def format_solutions(summary: dict[str, Any]) -> str:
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


def _run_stack(args: argparse.Namespace, robot: Robot) -> dict[str, Any]:
    """``feedback-ik track`` on a robot whose descriptor names a stack: run that stack."""
    tasks, paths = default_stack(robot, duration=args.duration or 10.0)
    solver = FeedbackIK(robot, tasks, LAWS[args.law](), MAPS[args.map](), dt=args.dt, collisions=_collisions(args))
    result = solver.track(paths, log_every=args.log_every)
    summary = result.summary()
    _collision_summary(result, summary)
    summary["tasks"] = result.task_report()
    summary["priorities"] = {task.name: task.priority for task in tasks}
    _outputs(args, result, summary)
    return summary


#: How far beyond --safety-distance the influence distance reaches, at least [m].
INFLUENCE_BEYOND_MARGIN = 0.06


def _collisions(args: argparse.Namespace) -> CollisionAvoidance | None:
    """The collision avoidance that ``--scene``, ``--avoid-collisions`` and ``--safety-distance`` ask for."""
    if not (args.scene or args.avoid_collisions):
        return None
    scene = load_scene(args.scene) if args.scene else None
    if args.safety_distance is None:
        return CollisionAvoidance(scene)
    if not args.safety_distance >= 0.0:
        raise FeedbackIKError(f"--safety-distance must be a distance >= 0 [m], got {args.safety_distance}")
    # The influence distance keeps its default 6 cm beyond the margin: 8 cm for the default 2 cm.
    influence = max(CollisionAvoidance.influence_distance, args.safety_distance + INFLUENCE_BEYOND_MARGIN)
    return CollisionAvoidance(scene, safety_distance=args.safety_distance, influence_distance=influence)


def _collision_summary(result: TrackingResult, summary: dict[str, Any]) -> None:
    """The run's closest approach and margin, when it avoided collisions (``null`` for a
    robot left with no pair to check)."""
    if result.min_distance is not None:
        closest = float(result.min_distance.min())
        summary["min_distance"] = closest if math.isfinite(closest) else None
        summary["safety_distance"] = result.safety_distance


def _outputs(args: argparse.Namespace, result: TrackingResult, summary: dict[str, Any]) -> None:
    """Save, export, plot and play a run as the flags ask, noting each in the summary."""
    if args.save:
        result.save(args.save)
        summary["saved"] = args.save
    if args.html:
        from .viewer import save_html

        summary["html"] = {"file": args.html, "bytes": save_html(result, args.html).stat().st_size}
    if args.plot:
        from .plots import plot_result

        summary["plot"] = str(plot_result(result, args.plot))
    if args.view:
        _view(result, loop=args.loop)


def _view(result: TrackingResult, loop: bool) -> None:
    """Play a run live until it ends (or, with ``loop``, until Ctrl-C); always stop the server."""
    # On Ctrl-C, show() stops the server before passing the interrupt on.
    with contextlib.suppress(KeyboardInterrupt):
        from .viewer import show

        show(result, loop=loop).close()


def _format_figure(value: float) -> str:
    return f"{value:.2e}" if value != 0.0 else "0"


def format_track(summary: dict[str, Any]) -> str:
    """The human-readable report of a ``track`` run."""
    lines = [
        f"feedback-ik track: robot {summary['robot']}, task {summary['task']}, law {summary['law']}, "
        f"map {summary['map']}, dt = {summary['dt'] * 1e3:g} ms, {summary['steps']} steps",
        "",
    ]
    reachable = summary.get("reachable_variant")
    if reachable is not None:
        lines.append("Table 2: IAE = integral of |e| over [0, 10 s] (eq. 23-26)")
        lines.append(f"{'':8}{'paper PD+SMC':>14}{'paper NN':>12}{'ours, literal':>16}{'ours, reachable':>18}")

        def paper(value: float) -> str:
            return f"{value:.4f}" if value else "~0"

        for axis in ("x", "y", "z"):
            lines.append(
                f"{'Err_' + axis:8}{paper(PAPER_TABLE_2['proposed'][axis]):>14}{paper(PAPER_TABLE_2['nn'][axis]):>12}"
                f"{_format_figure(summary['iae'][axis]):>16}{_format_figure(reachable['iae'][axis]):>18}"
            )
        total = sum(summary["iae"][axis] for axis in ("x", "y", "z"))
        intervals = " and ".join(f"[{a:.3f}, {b:.3f}]" for a, b in summary["out_of_reach"])
        share = sum(b - a for a, b in summary["out_of_reach"]) / (summary["dt"] * (summary["steps"] - 1))
        lines += [
            "",
            f"The literal trajectory is out of reach for t in {intervals} s ({100 * share:.1f} % of the run).",
            f"Those intervals alone force IAE_x + IAE_y + IAE_z >= {summary['reach_lower_bound']:.4f} for any "
            f"method (ours: {total:.4f}; the paper's Table 2 sums to 0.0034).",
            f"Worst distance from the nearest reachable point of the reference: {summary['max_projected_error']:.4f}.",
            f"Reachable variant: max error {max(reachable['max'][a] for a in ('x', 'y', 'z')):.2e} m, "
            f"{reachable['us_per_step']:.1f} us per step.",
        ]
    elif summary.get("priorities"):
        lines.append(f"{'task':34}{'priority':>9}{'max |e|':>12}{'final |e|':>12}{'off target [s]':>16}")
        for name, report in summary["tasks"].items():
            lines.append(
                f"{name:34}{summary['priorities'][name]:>9}{report['max']:>12.2e}{report['residual']:>12.2e}"
                f"{report['out_of_reach_seconds']:>16.3f}"
            )
    else:
        lines.append(f"{'axis':10}{'IAE':>12}{'RMS':>12}{'max':>12}")
        for axis in summary["axes"]:
            lines.append(
                f"{axis:10}{summary['iae'][axis]:>12.3e}{summary['rms'][axis]:>12.3e}{summary['max'][axis]:>12.3e}"
            )
        if summary["out_of_reach"] is None:
            lines.append(f"Reach: {summary['reach_model']}; no out-of-reach time or error bound is claimed.")
        elif summary["out_of_reach"]:
            intervals = ", ".join(f"[{a:.3f}, {b:.3f}]" for a, b in summary["out_of_reach"])
            lines.append(f"Out of reach for t in {intervals} s; reach lower bound {summary['reach_lower_bound']:.4g}.")
    lines.append(
        f"Speed: {summary['us_per_step']:.1f} us per step; {summary['solver_iterations_per_step']:.3f} "
        "loop-solve iterations per step."
    )
    if "saved" in summary:
        lines.append(f"Saved the run's arrays to {summary['saved']}.")
    if "html" in summary:
        lines.append(
            f"Wrote the animated scene to {summary['html']['file']} ({summary['html']['bytes'] / 1e6:.1f} MB)."
        )
    if "plot" in summary:
        lines.append(f"Drew the paper's Fig. 5-7 to {summary['plot']}.")
    return "\n".join(lines)


def _reach_progress(total_solves_per_chunk: int) -> Any:
    """A progress callback drawing chunks done, solves per second and the time left."""
    bar: ProgressBar | None = None
    start = time.perf_counter()

    def update(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = ProgressBar(total, label="chunks")
        elapsed = time.perf_counter() - start
        rate = done * total_solves_per_chunk / elapsed if elapsed > 0 else 0.0
        left = (total - done) * elapsed / done if done else float("nan")
        bar.label = f"chunks  {rate:,.0f} solves/s  {left:.0f} s left"
        bar.update(done)
        if done == total:
            bar.close()

    return update


def run_reach(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``feedback-ik reach`` and return its JSON summary."""
    from .reach import ReachSettings, reachability_map

    robot = robot_from_argument(args.robot, args.frame, args.home, mimic=not args.no_mimic)
    if args.resume and args.out is None:
        raise FeedbackIKError("--resume goes on from a map stored with --out: give --out DIR")
    if args.plot is not None and args.plot.suffix.lower() not in _IMAGE_SUFFIXES:
        raise FeedbackIKError(f"--plot {args.plot}: expected an image file ({', '.join(_IMAGE_SUFFIXES)})")
    if args.html is not None and args.html.suffix.lower() not in (".html", ".htm"):
        raise FeedbackIKError(f"--html {args.html}: expected a .html file")
    settings = ReachSettings(
        resolution=args.resolution, orientations=args.orientations, frame=robot.end_effector, max_seeds=args.max_seeds
    )
    result = reachability_map(
        robot,
        settings,
        workers=args.workers,
        client=args.dask,
        out=args.out,
        resume=args.resume,
        progress=_reach_progress(settings.chunk_voxels * settings.orientations),
    )
    if args.plot is not None:
        from .plots import plot_reach_slices

        plot_reach_slices(result, args.plot)
    if args.html is not None:
        from .viewer import Viewer

        with Viewer(robot) as viewer:
            viewer.save_reach_html(result, args.html)
    index = result.reachability_index
    return {
        "robot": robot.name,
        "frame": robot.end_effector,
        "resolution": settings.resolution,
        "orientations": settings.orientations,
        "voxels": int(index.size),
        "solves": result.solves,
        "solved": int(result.solved.sum()),
        "reachable_voxels": int((index > 0).sum()),
        "seconds": result.seconds,
        "solves_per_second": result.solves_per_second,
        "computed_chunks": result.computed_chunks,
        "backend": f"dask {args.dask}"
        if args.dask
        else f"{args.workers} local worker{'s' if args.workers != 1 else ''}",
        "out": None if args.out is None else str(args.out),
    }


def format_reach(summary: dict[str, Any]) -> str:
    """The text summary of ``feedback-ik reach``."""
    return (
        f"{summary['robot']} {summary['frame']}: {summary['voxels']} voxels of {summary['resolution']:g} m x "
        f"{summary['orientations']} orientations = {summary['solves']} solves, {summary['solved']} solved; "
        f"{summary['reachable_voxels']} voxels reachable in some orientation\n"
        f"{summary['seconds']:.1f} s on {summary['backend']} ({summary['computed_chunks']} chunks computed), "
        f"{summary['solves_per_second']:,.0f} solves per second"
    )


def run_place(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``feedback-ik place`` and return its JSON summary."""
    from .reach import ReachSettings, place_base, reachability_map

    robot = robot_from_argument(args.robot, args.frame, args.home, mimic=not args.no_mimic)
    rows = read_targets(args.tasks)
    poses = []
    for index, row in enumerate(rows):
        norm = float(np.linalg.norm(row[3:]))
        if abs(norm - 1.0) > 1e-6:
            raise FeedbackIKError(f"task pose {index}: the quaternion has norm {norm:.6g}; expected a unit quaternion")
        poses.append(pin.XYZQUATToSE3(np.concatenate([row[:3], row[3:] / norm])))
    if args.map is not None:
        header = args.map / "map.json"
        if not header.exists():
            raise FeedbackIKError(f"--map {args.map}: no map.json there; make one with feedback-ik reach --out")
        stored = json.loads(header.read_text())["settings"]
        if stored.pop("avoid_collisions", None) is not None:
            raise FeedbackIKError(f"--map {args.map} counts only collision-free solutions; place reads plain maps")
        if stored.get("region") is not None:
            stored["region"] = tuple(tuple(corner) for corner in stored["region"])
        settings = ReachSettings(**stored)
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


def _plain(value: Any) -> Any:
    """``value`` with NaN and infinities as ``None`` and NumPy scalars and arrays as Python values."""
    if isinstance(value, dict):
        return {str(key): _plain(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(item) for item in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def strict_json(value: Any) -> str:
    """Strict JSON (RFC 8259): an undefined number is ``null``, never ``NaN`` or ``Infinity``."""
    return json.dumps(_plain(value), allow_nan=False)


def _terminated(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


def _end_on_sigterm() -> None:
    """End on SIGTERM as on Ctrl-C: by an exception, so that the viewer's server is stopped
    on the way out (in the main thread only; elsewhere Python cannot install handlers)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminated)


def _show_warning(
    message: Warning | str, category: type[Warning], filename: str, lineno: int, file: Any = None, line: Any = None
) -> None:
    """A warning on the command line: one line, ``feedback-ik: warning: ...``."""
    print(f"feedback-ik: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``feedback-ik``; returns the exit code."""
    arguments = sys.argv[1:] if argv is None else list(argv)
    if arguments[:1] == ["bench"]:  # its flags are the other command's: say where it went
        print(
            "feedback-ik: error: the benchmarks moved to their own project: `pip install -e ./bench` in this "
            f"repository, then `{' '.join(['feedback-ik-bench', *arguments[1:]])}` (the same flags)",
            file=sys.stderr,
        )
        return 2
    args = _parser().parse_args(arguments)
    _end_on_sigterm()
    shown, warnings.showwarning = warnings.showwarning, _show_warning
    try:
        return _main(args)
    finally:
        warnings.showwarning = shown


def _main(args: argparse.Namespace) -> int:
    try:
        if args.command == "track":
            summary = run_track(args)
            print(strict_json(summary) if args.json else format_track(summary))
        elif args.command == "solve":
            summary = run_solve(args)
            print(strict_json(summary) if args.json else format_solutions(summary))
            if not all(solution["success"] for solution in summary["solutions"]):
                sys.stdout.flush()
                return 1
        elif args.command == "inspect":
            listing = run_inspect(args)
            print(strict_json(listing) if args.json else format_inspect(listing))
        elif args.command == "reach":
            summary = run_reach(args)
            print(strict_json(summary) if args.json else format_reach(summary))
        elif args.command == "place":
            summary = run_place(args)
            print(strict_json(summary) if args.json else format_place(summary))
        elif args.command == "precompile":
            from .precompile import precompile

            start = time.perf_counter()
            seconds = precompile(args.jobs)
            if args.json:
                print(strict_json(seconds))
            else:
                for name, value in seconds.items():
                    print(f"{name:14} {value:7.1f} s")
                print(f"compiled in {time.perf_counter() - start:.1f} s" if seconds else "numba is not installed")
        elif args.command == "robots":
            rows = run_robots(args)
            if args.json:
                print(strict_json(rows))
            else:
                for row in rows:
                    print(
                        f"{row['name']:10}{row['dof']:>4} DOF  frame {row['end_effector']:18} task {row['task']:13}"
                        f" {row['description']}"
                    )
        sys.stdout.flush()  # here, so that a closed pipe is met inside the handlers below
    except FeedbackIKError as error:
        print(f"feedback-ik: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("feedback-ik: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader closed the pipe (``feedback-ik robots --json | head``): stop quietly,
        # with the shells' code for SIGPIPE, and keep Python from flushing into it again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
