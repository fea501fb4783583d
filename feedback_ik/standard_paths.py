"""The stock robots' standard motions: the SE3 test circle of ``feedback-ik track`` and each
robot's own task stack, both read from its descriptor (``robots/<name>.toml``: its
``[test_path]`` and ``[[stack]]`` tables, :mod:`feedback_ik.robots`)."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import tomllib

from .checks import check_instance
from .exceptions import FeedbackIKError
from .files import check_input_file
from .integrator import FeedbackIK
from .kinematics import KinematicsContext
from .laws import ProportionalLaw
from .robot import Robot
from .robots import stack_entry, stock_descriptor
from .stance import find_feet
from .tasks import DistanceTask, PoseTask, PositionTask, Task, make_task
from .trajectories import (
    CirclePoseTrajectory,
    FunctionTrajectory,
    PoseCoordinatesTrajectory,
    PoseTrajectory,
    SampledPoseTrajectory,
    Trajectory,
    WaypointTrajectory,
)


def se3_test_path(robot: Robot, duration: float = 10.0) -> PoseTrajectory:
    """The robot's standard SE3 test path: a circle in front of its home pose.

    The circle lies in the plane of two axes of the tool frame at home (by default x and
    y, the plane facing the tool's approach axis z), passes through the home pose and turns
    once per ``period``, while the orientation wobbles by ``wobble`` rad; the descriptor's
    ``[test_path]`` table sets these. For an arm with fewer than 6 DOF a 6-D path is
    generally not reachable; with ``feasible = true`` the position circle is tracked first
    (position task) and the path keeps the orientations the arm reached, so that the pose
    path is feasible by construction.
    """
    check_instance(robot, Robot, "se3_test_path robot")
    descriptor = stock_descriptor(robot.name)
    spec = dict(descriptor.test_path) if descriptor is not None else {}
    start = robot.transform_frame_to_world(robot.home)
    circle = CirclePoseTrajectory(
        start,
        radius=float(spec.get("radius", 0.05)),
        period=float(spec.get("period", 5.0)),
        wobble=0.0 if spec.get("feasible", False) else float(spec.get("wobble", 0.1)),
        duration=duration,
        plane_axes=tuple(spec.get("plane_axes", (0, 1))),
        name="circle",
    )
    if not spec.get("feasible", False):
        return circle
    times = circle.sample_times(1e-3)
    positions = np.array([pose.translation for pose in circle.poses(times)])
    reference = WaypointTrajectory(times, positions, name="circle-position")
    run = FeedbackIK(robot, PositionTask(robot.end_effector), dt=1e-3).track(reference)
    poses = [robot.transform_frame_to_world(q) for q in run.q]
    return SampledPoseTrajectory(run.t, poses, name="circle-feasible")


#: The paths a ``[[stack]]`` entry can name, and the keys each reads.
STACK_PATHS = {
    "circle": ("radius", "period", "wobble", "plane", "plane_axes"),
    "body-wobble": ("amplitude", "angle", "period"),
    "sine": ("amplitude", "period"),
}


def default_stack(robot: Robot, duration: float = 10.0) -> tuple[list[Task], dict[Task, Trajectory]]:
    """The stock robot's own stack (its descriptor's ``[[stack]]`` tables) and the
    trajectories of the tasks that move; the others hold where the robot starts
    (:func:`stack_from_entries`).

    Raises:
        FeedbackIKError: if the robot has no descriptor with a stack, or an entry names an
            unknown kind or path.
    """
    descriptor = stock_descriptor(robot.name)
    if descriptor is None or not descriptor.stack:
        raise FeedbackIKError(f"robot {robot.name!r} has no [[stack]] in its descriptor; give its tasks yourself")
    return stack_from_entries(robot, descriptor.stack, f"robot descriptor {descriptor.file}", duration)


def read_stack_file(path: str | Path) -> list[dict[str, Any]]:
    """The ``[[stack]]`` tables of a TOML file, in the stock descriptors' format (see
    :func:`stack_from_entries`), each checked as a descriptor's are.

    Raises:
        FeedbackIKError: for a file that cannot be read, is not TOML, or holds no ``[[stack]]``
            table or a bad one (named by its index).
    """
    file = check_input_file(Path(path).expanduser(), "stack file", STACK_FILE_BYTES)
    try:
        raw = tomllib.loads(file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise FeedbackIKError(f"cannot read stack file {str(file)!r}: {error}") from None
    entries = raw.get("stack")
    if not isinstance(entries, list) or not entries:
        raise FeedbackIKError(f"stack file {str(file)!r} holds no [[stack]] table; expected one per task")
    return [stack_entry(entry, index, file) for index, entry in enumerate(entries)]


#: The largest stack file read [bytes].
STACK_FILE_BYTES = 2**20


def stack_from_entries(
    robot: Robot, entries: Sequence[dict[str, Any]], origin: str, duration: float = 10.0
) -> tuple[list[Task], dict[Task, Trajectory]]:
    """The tasks of ``[[stack]]`` tables and the trajectories of the tasks that move; the
    others hold where the robot starts.

    Each entry names a task ``kind`` (:data:`feedback_ik.tasks.TASKS`), its ``frame``,
    ``priority`` and ``weight``, and optionally a ``path``:

    * ``"circle"``: a circle of ``radius`` [m] through the frame's home pose, one turn per
      ``period`` [s], with the orientation wobbling by ``wobble`` [rad] (0.1 by default);
    * ``"body-wobble"``: the same circle of ``amplitude`` [m] with a wobble of ``angle`` [rad].

    A circle lies in the plane of the frame's x and y axes (the test circle's), of two other axes
    with ``plane_axes = [0, 2]`` (x and z: a biped's pelvis in its sagittal plane), or with ``plane = "strongest"``
    in the plane of the two strongest directions of the frame's position Jacobian at home
    (its two largest singular vectors): where a short chain such as a finger moves best.

    A ``"joint"`` entry is the null-space posture toward home (the rate-free P law with
    ``kp = 1`` and the Jacobian transpose, as :class:`~feedback_ik.posture.Posture`). A
    ``"gear"`` entry names its ``primary`` and ``follower`` joints, and optionally its
    ``ratio`` and ``offset`` (:class:`~feedback_ik.tasks.GearTask`). A ``"distance"`` entry
    names its ``frame`` and ``other_frame`` (:class:`~feedback_ik.tasks.DistanceTask`), and
    with ``path = "sine"`` its distance swings by ``amplitude`` [m] (0.02 by default) about
    the home's, one swing per ``period`` [s] (a gripper opening and closing).

    Args:
        robot: The robot.
        entries: The tables, checked (:func:`read_stack_file`).
        origin: Where they come from, for messages.
        duration: The run's length [s].

    Raises:
        FeedbackIKError: if an entry names an unknown kind, frame or path (with ``origin``).
    """
    tasks: list[Task] = []
    paths: dict[Task, Trajectory] = {}
    for entry in entries:
        kind = entry["kind"]
        options: dict[str, Any] = {"priority": entry["priority"]}
        if "weight" in entry:
            options["weight"] = float(entry["weight"])
        if kind == "joint":
            options["law"] = ProportionalLaw(kp=1.0, feedforward=False, midpoint=False)
            task = make_task(kind, configuration=robot.home, name="posture", **options)
        elif kind == "gear":
            gear = {key: entry[key] for key in ("primary", "follower", "ratio", "offset") if key in entry}
            if "primary" not in gear or "follower" not in gear:
                raise FeedbackIKError(f"{origin}: a gear entry needs primary = and follower = (joint names)")
            task = make_task(kind, **gear, **options)
        elif kind == "distance":
            if not isinstance(entry.get("other_frame"), str):
                raise FeedbackIKError(f"{origin}: a distance entry needs frame = and other_frame = (frame names)")
            task = make_task(kind, entry.get("frame"), other_frame=entry["other_frame"], **options)
        else:
            task = make_task(kind, entry.get("frame"), **options)
        tasks.append(task)
        path = entry.get("path")
        if path is None:
            continue
        if isinstance(task, DistanceTask) and path == "sine":
            paths[task] = _swing(
                robot, task, float(entry.get("amplitude", 0.02)), float(entry.get("period", 2.0)), duration
            )
            continue
        if path not in STACK_PATHS or path == "sine" or not isinstance(task, PoseTask | PositionTask):
            raise FeedbackIKError(
                f"{origin}: path {path!r} of a {kind} task; expected one of "
                "circle or body-wobble on a pose or position task, or sine on a distance task"
            )
        start = robot.transform_frame_to_world(robot.home, task.frame)
        if entry.get("plane") == "strongest":
            context = KinematicsContext(robot, (task.frame,))
            context.update(robot.home)
            directions = np.linalg.svd(context.frame_jacobian(task.frame)[:3])[0]
            plane = np.column_stack([directions[:, 0], directions[:, 1], np.cross(directions[:, 0], directions[:, 1])])
            start = pin.SE3(plane, start.translation.copy())
        elif entry.get("plane") is not None:
            raise FeedbackIKError(f"{origin}: plane {entry['plane']!r}; expected 'strongest' or none")
        if path == "circle":
            radius, wobble = float(entry.get("radius", 0.05)), float(entry.get("wobble", 0.1))
        else:
            radius, wobble = float(entry.get("amplitude", 0.03)), float(entry.get("angle", 0.1))
        axes = entry.get("plane_axes", [0, 1])
        if not (isinstance(axes, list) and len(axes) == 2 and all(isinstance(a, int) and 0 <= a <= 2 for a in axes)):
            raise FeedbackIKError(f"{origin}: plane_axes {axes!r}; expected two of the frame's axes 0, 1, 2 (x, y, z)")
        circle = CirclePoseTrajectory(
            start,
            radius=radius,
            period=float(entry.get("period", 5.0)),
            wobble=wobble,
            duration=duration,
            name=path,
            plane_axes=(axes[0], axes[1]),
        )
        paths[task] = circle if isinstance(task, PoseTask) else PoseCoordinatesTrajectory(circle)
    return tasks, paths


def _swing(robot: Robot, task: DistanceTask, amplitude: float, period: float, duration: float) -> Trajectory:
    """The distance of ``task`` at home, swung by ``amplitude`` [m] once per ``period`` [s]:
    ``d(t) = d_home + amplitude sin(2 pi t / period)``."""
    if not (amplitude > 0.0 and period > 0.0 and np.isfinite(amplitude + period)):
        raise FeedbackIKError(
            f"a sine path needs amplitude > 0 [m] and period > 0 [s], got {amplitude!r} and {period!r}"
        )
    context = KinematicsContext(robot, task.frames)
    context.update(robot.home)
    start = float(task.coordinates(context)[0])
    omega = 2.0 * np.pi / period
    return FunctionTrajectory(
        lambda t: np.array([start + amplitude * np.sin(omega * t)]),
        duration,
        velocity=lambda t: np.array([amplitude * omega * np.cos(omega * t)]),
        name="sine",
    )


#: Word pairs a frame's name swaps to name the same frame on the robot's other side.
_SIDES = (("left", "right"), ("Left", "Right"), ("LEFT", "RIGHT"))
_SIDE_AFFIXES = re.compile(r"(?<![A-Za-z])([lLrR])(?=[_A-Z])|(?<=_)([lLrR])(?![A-Za-z0-9])")


def mirrored_frame(robot: Robot, frame: str) -> str | None:
    """The frame on the robot's other side: ``left`` and ``right`` swapped, or an ``l_``/``r_``
    prefix, a ``_l``/``_r`` suffix, an ``L``/``R`` before a capital (``LHand``); ``None`` if
    the robot has no such frame."""
    candidates = []
    for left, right in _SIDES:
        if left in frame or right in frame:
            candidates.append(frame.replace(left, "\0").replace(right, left).replace("\0", right))
    swap = {"l": "r", "r": "l", "L": "R", "R": "L"}
    candidates.append(_SIDE_AFFIXES.sub(lambda match: swap[match.group(0)], frame))
    return next((name for name in candidates if name != frame and name in robot.frame_names), None)


def starter_stack(robot: Robot) -> list[dict[str, Any]]:
    """A first ``[[stack]]`` for a robot with feet and hands, in the stock descriptors' format:
    every foot (:func:`~feedback_ik.stance.find_feet`) and the centre of mass held first, the
    end effector and its mirror on the other side on a 5 cm circle second, the posture last.

    Returns:
        The tables, for :func:`stack_from_entries` (and ``feedback-ik track --stack``); none
        for a robot without feet.
    """
    feet = find_feet(robot)
    if not feet:
        return []
    entries: list[dict[str, Any]] = [{"kind": "pose", "frame": foot, "priority": 0} for foot in feet]
    entries.append({"kind": "center_of_mass", "priority": 0})
    hands = [robot.end_effector]
    other = mirrored_frame(robot, robot.end_effector)
    if other is not None and other not in feet:
        hands.append(other)
    circle = {"path": "circle", "radius": 0.05, "period": 5.0}
    entries += [{"kind": "pose", "frame": hand, "priority": 1, **circle} for hand in hands if hand not in feet]
    entries.append({"kind": "joint", "priority": 2})
    return entries


def stack_toml(entries: Sequence[dict[str, Any]]) -> str:
    """``[[stack]]`` tables as TOML text, for a stack file."""

    def value(item: Any) -> str:
        return f'"{item}"' if isinstance(item, str) else repr(item)

    return "\n".join(
        "[[stack]]\n" + "".join(f"{key} = {value(item)}\n" for key, item in entry.items()) for entry in entries
    )
