"""``feedback-ik track``: the feedback IK loop along a trajectory.

Its default is the paper's experiment: the SCARA on the trajectory of eq. (20)-(22), with the
paper's PD+SMC gains and the Jacobian transpose map at dt = 1 ms, printed beside the paper's
Table 2 together with the reachable variant of the same trajectory.
"""

from __future__ import annotations

import argparse
import contextlib
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..collision import CollisionAvoidance
from ..exceptions import FeedbackIKError
from ..inputs import is_stock_robot, read_waypoints, robot_from_argument
from ..integrator import FeedbackIK
from ..laws import LAWS, FeedbackLaw
from ..maps import MAPS, JointMap
from ..results import TrackingResult
from ..robot import Robot
from ..robots import robot_descriptor
from ..scene import load_scene
from ..standard_paths import default_stack, read_stack_file, se3_test_path, stack_from_entries
from ..tasks import FRAME_TASKS, Task, make_task
from ..trajectories import (
    FunctionTrajectory,
    PaperTrajectory,
    PoseCoordinatesTrajectory,
    PoseTrajectory,
    Trajectory,
)
from ._common import IMAGE_SUFFIXES, check_outputs, robot_flags, strict_json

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


def add_parser(commands: Any) -> None:
    """Add ``feedback-ik track`` to the subparsers ``commands``."""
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
    robot_flags(track)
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
        "--stack",
        metavar="FILE",
        help="run the tasks of this TOML file's [[stack]] tables (the stock descriptors' format: kind, frame, "
        "priority, weight, and path = 'circle' with radius, period, wobble for the tasks that move); the others "
        "hold where the robot starts",
    )
    track.add_argument(
        "--floating-base",
        action="store_true",
        help="with --robot PATH: a free-flyer root joint (a humanoid or a quadruped), for a stack that holds its feet",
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
    if args.stack is not None and (args.task is not None or args.trajectory is not None):
        raise FeedbackIKError("--stack sets the tasks and their paths; drop --task and --trajectory")
    if args.safety_distance is not None and not (args.scene or args.avoid_collisions):
        raise FeedbackIKError("--safety-distance applies with --scene or --avoid-collisions; give one, or drop it")
    check_outputs(
        [
            ("--save", args.save, "a .npz or .csv file name", (".npz", ".csv")),
            ("--html", args.html, "", ()),
            ("--plot", args.plot, f"an image file name ({', '.join(IMAGE_SUFFIXES)})", IMAGE_SUFFIXES),
        ]
    )


def run_track(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``feedback-ik track`` and return its JSON summary."""
    check_track_flags(args)
    robot = robot_from_argument(
        args.robot,
        args.frame,
        args.home,
        xacro_args=args.xacro_arg,
        mimic=not args.no_mimic,
        floating_base=args.floating_base,
    )
    if args.stack is not None:
        return _run_stack(
            args, robot, stack_from_entries(robot, read_stack_file(args.stack), args.stack, args.duration or 10.0)
        )
    stock = is_stock_robot(args.robot)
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
        solver.check_memory(trajectory.duration, args.log_every, _written(args))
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


def _written(args: argparse.Namespace) -> tuple[str, ...]:
    """The outputs that ``--save`` and ``--html`` write from the result, for its memory budget."""
    kinds = (Path(args.save).suffix.lower().lstrip("."),) if args.save else ()
    return kinds + (("html",) if args.html else ())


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


def _run_stack(
    args: argparse.Namespace, robot: Robot, stack: tuple[list[Task], dict[Task, Trajectory]] | None = None
) -> dict[str, Any]:
    """``feedback-ik track`` on a stack: ``--stack``'s, or the one the robot's descriptor names."""
    tasks, paths = default_stack(robot, duration=args.duration or 10.0) if stack is None else stack
    if not paths:
        raise FeedbackIKError("the stack has no task with a path (path = 'circle'): nothing would move")
    solver = FeedbackIK(robot, tasks, LAWS[args.law](), MAPS[args.map](), dt=args.dt, collisions=_collisions(args))
    solver.check_memory(max(path.duration for path in paths.values()), args.log_every, _written(args))
    result = solver.track(paths, log_every=args.log_every)
    summary = result.summary()
    _collision_summary(result, summary)
    summary["tasks"] = result.task_report()
    summary["priorities"] = {task.name: task.priority for task in solver.stepper.tasks}  # the posture too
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
        from ..viewer import save_html

        summary["html"] = {"file": args.html, "bytes": save_html(result, args.html).stat().st_size}
    if args.plot:
        from ..plots import plot_result

        summary["plot"] = str(plot_result(result, args.plot))
    if args.view:
        _view(result, loop=args.loop)


def _view(result: TrackingResult, loop: bool) -> None:
    """Play a run live until it ends (or, with ``loop``, until Ctrl-C); always stop the server."""
    # On Ctrl-C, show() stops the server before passing the interrupt on.
    with contextlib.suppress(KeyboardInterrupt):
        from ..viewer import show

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
            f"{reachable['wall_us_per_step']:.1f} us per step (the loop alone {reachable['us_per_step']:.1f} us).",
        ]
    elif summary.get("priorities"):
        width = max(34, *(len(name) + 2 for name in summary["tasks"]))
        lines.append(f"{'task':{width}}{'priority':>9}{'max |e|':>12}{'final |e|':>12}{'off target [s]':>16}")
        for name, report in summary["tasks"].items():
            lines.append(
                f"{name:{width}}{summary['priorities'][name]:>9}{report['max']:>12.2e}{report['residual']:>12.2e}"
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
    if summary.get("max_closure_error") is not None:
        lines.append(
            f"Loop closures: worst error {summary['max_closure_error']:.2e} over the run (both sides' forward "
            f"kinematics on the logged q); actuated joints: {', '.join(summary['actuated_joints'])}."
        )
    lines.append(
        f"Speed: {summary['wall_us_per_step']:.1f} us per step by the wall clock around track() (the loop alone "
        f"{summary['us_per_step']:.1f} us); {summary['solver_iterations_per_step']:.3f} loop-solve iterations per step."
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


def run(args: argparse.Namespace) -> int:
    """Run ``feedback-ik track`` and print its report (or JSON); returns the exit code."""
    summary = run_track(args)
    print(strict_json(summary) if args.json else format_track(summary))
    return 0
