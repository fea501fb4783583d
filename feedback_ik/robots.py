"""Stock robots: the descriptors in ``robots/`` and loading a robot by name.

A descriptor is a small TOML file, ``robots/<name>.toml``::

    name = "ur5"
    description = "Universal Robots UR5, 6-DOF arm"
    end_effector = "tool0"          # frame the default task drives
    task = "pose"                   # position | position_yaw | pose | orientation | axis
    home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]   # nq values, or nv joint angles
    locked_joints = []              # joints fixed at their home value (grippers)
    floating_base = "free-flyer"    # optional: "free-flyer" or "planar"; absent: a fixed base
    mimic = true                    # optional: Pinocchio mimic joints (false: independent joints)
    reference_posture = { srdf = "robots/talos_data/srdf/talos.srdf", name = "half_sitting" }
                                    # optional, instead of home: an SRDF group state
    collision_srdf = "robots/ur_description/srdf/ur5.srdf"
                                    # optional: the self-collision pairs it disables

    [urdf]
    source = "example-robot-data"   # or "project", for the URDFs in urdf/
    path = "robots/ur_description/urdf/ur5_robot.urdf"

    [workspace]                     # optional; a ball is estimated when absent
    kind = "cylindrical_shell"
    ...

    [test_path]                     # optional: the SE3 circle of `feedback-ik track`
    radius = 0.05                   # [m]
    period = 5.0                    # [s]
    wobble = 0.1                    # [rad]
    plane_axes = [0, 1]             # tool-frame axes spanning the circle's plane
    feasible = false                # true: keep the orientation the arm can reach

    actuated_joints = ["crank_joint"]   # optional: a closed chain's motors (the others are passive)
    joint_limits = { crank_joint = [-1.0, 1.0] }  # optional: limits that replace the file's [rad or m]

    [[loop]]                        # optional, one per closure of a closed chain (the URDF its tree)
    frames = ["coupler_tip", "rocker_tip"]
    kind = "ball"                   # or "weld"

    [[stack]]                       # optional: the robot's default task stack, stored raw
    kind = "pose"                   # a non-empty string: pose, position, center_of_mass, joint...
    frame = "tool0"                 # optional: a frame of the model
    priority = 0                    # an integer >= 0; 0 is the highest priority
    weight = 1.0                    # optional: a positive number
    path = "circle"                 # optional target path keys: strings, numbers, booleans or
    radius = 0.05                   # lists of numbers (path, radius, period, ...)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import tomllib

from ._resources import descriptor_dir, example_robot_data_dir, urdf_dir
from .exceptions import FeedbackIKError, FrameNotFoundError, RobotNotFoundError, unknown_name_message
from .robot import Robot, build_robot
from .tasks import FRAME_TASKS
from .urdf import FLOATING_BASES, read_urdf
from .workspace import Ball, CylindricalShell, Workspace

#: Keys of a ``[[stack]]`` entry that have a meaning of their own; any other key is a
#: parameter of the entry's target path (``path``, ``radius``, ``period``, ...).
STACK_KEYS = ("kind", "frame", "priority", "weight")


@dataclass(frozen=True)
class RobotDescriptor:
    """What ``robots/<name>.toml`` says about one stock robot.

    Attributes:
        name: The name to load it by.
        description: One line for humans.
        urdf_source: ``"project"`` (this project's ``urdf/``) or ``"example-robot-data"``.
        urdf_relative_path: The URDF's path inside that source.
        end_effector: The frame the default task drives.
        task: The default task kind.
        home: The home configuration, before joints are locked; empty when the home comes
            from ``reference_posture``.
        locked_joints: Joints removed from the model, fixed at their home value.
        workspace: The reach model's parameters, or ``None``.
        test_path: Parameters of the robot's SE3 test circle (see :func:`se3_test_path`).
        file: The descriptor file.
        floating_base: ``"free-flyer"``, ``"planar"`` or ``None`` (a fixed base).
        mimic: Whether the URDF's mimic joints are built as Pinocchio mimic joints.
        reference_posture: ``{"srdf": <path in example-robot-data>, "name": <group state>}``
            to take the home from, or ``None``.
        collision_srdf: The SRDF (a path in example-robot-data) whose disabled pairs the
            self-collision check leaves out, or ``None``.
        stack: The default task stack, raw: one table per task, each with ``kind`` (a
            non-empty string), ``priority`` (an integer, 0 the highest), optionally ``frame``
            and ``weight``, and the target path's parameters (see :data:`STACK_KEYS`).
    """

    name: str
    description: str
    urdf_source: str
    urdf_relative_path: str
    end_effector: str
    task: str
    home: tuple[float, ...]
    locked_joints: tuple[str, ...] = ()
    workspace: dict[str, Any] | None = field(default=None, hash=False, compare=False)
    test_path: dict[str, Any] = field(default_factory=dict, hash=False, compare=False)
    file: Path | None = None
    floating_base: str | None = None
    mimic: bool = True
    reference_posture: dict[str, str] | None = field(default=None, hash=False, compare=False)
    stack: tuple[dict[str, Any], ...] = field(default=(), hash=False, compare=False)
    collision_srdf: str | None = None
    loops: tuple[tuple[str, str, str], ...] = ()
    actuated_joints: tuple[str, ...] = ()
    joint_limits: dict[str, list[float]] | None = field(default=None, hash=False, compare=False)

    @property
    def urdf_path(self) -> Path:
        """The URDF file on this machine."""
        if self.urdf_source == "project":
            return urdf_dir() / self.urdf_relative_path
        return example_robot_data_dir() / self.urdf_relative_path


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def stack_entry(entry: object, index: int, file: Path) -> dict[str, Any]:
    """Check one ``[[stack]]`` table (of a descriptor or a stack file); returns a copy of it."""
    where = f"{file}: stack entry {index}"
    if not isinstance(entry, dict):
        raise FeedbackIKError(f"{where} is {entry!r}; expected a table ([[stack]])")
    kind = entry.get("kind")
    if not isinstance(kind, str) or not kind.strip():
        raise FeedbackIKError(f"{where}: kind is {kind!r}; expected a non-empty string such as 'pose' or 'joint'")
    priority = entry.get("priority")
    if not isinstance(priority, int) or isinstance(priority, bool) or priority < 0:
        raise FeedbackIKError(
            f"{where} ({kind}): priority is {priority!r}; expected an integer >= 0 (0 is the highest)"
        )
    if "frame" in entry and (not isinstance(entry["frame"], str) or not entry["frame"]):
        raise FeedbackIKError(f"{where} ({kind}): frame is {entry['frame']!r}; expected a frame name")
    if "weight" in entry and not (_is_number(entry["weight"]) and entry["weight"] > 0):
        raise FeedbackIKError(f"{where} ({kind}): weight is {entry['weight']!r}; expected a positive number")
    for key, value in entry.items():
        scalar = isinstance(value, str | bool) or _is_number(value)
        numbers = isinstance(value, list) and all(_is_number(v) for v in value)
        if not (scalar or numbers):
            raise FeedbackIKError(
                f"{where} ({kind}): {key} is {value!r}; expected a string, a number, a boolean or a list of numbers"
            )
    return dict(entry)


def _loop_entry(entry: Any, index: int, file: Path) -> tuple[str, str, str]:
    """Check one ``[[loop]]`` table: ``frames = [a, b]`` and an optional ``kind``."""
    frames = entry.get("frames") if isinstance(entry, dict) else None
    kind = entry.get("kind", "ball") if isinstance(entry, dict) else None
    if not (isinstance(frames, list) and len(frames) == 2 and all(isinstance(f, str) for f in frames)):
        raise FeedbackIKError(f"{file}: loop entry {index} is {entry!r:.80}; expected frames = [frame_a, frame_b]")
    if kind not in ("ball", "weld"):
        raise FeedbackIKError(f"{file}: loop entry {index} has kind {kind!r}; expected 'ball' or 'weld'")
    return frames[0], frames[1], kind


def _parse_descriptor(file: Path) -> RobotDescriptor:
    try:
        raw = tomllib.loads(file.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise FeedbackIKError(f"cannot read robot descriptor {file}: {error}") from error
    try:
        reference = raw.get("reference_posture")
        if reference is not None:
            reference = {"srdf": str(reference["srdf"]), "name": str(reference["name"])}
        if "home" not in raw and reference is None:
            raise KeyError("home")
        stack = raw.get("stack", [])
        if not isinstance(stack, list):
            raise TypeError(f"stack must be an array of tables ([[stack]]), not {stack!r}")
        descriptor = RobotDescriptor(
            name=str(raw["name"]),
            description=str(raw.get("description", "")),
            urdf_source=str(raw["urdf"]["source"]),
            urdf_relative_path=str(raw["urdf"]["path"]),
            end_effector=str(raw["end_effector"]),
            task=str(raw.get("task", "pose")),
            home=tuple(float(v) for v in raw.get("home", ())),
            locked_joints=tuple(str(j) for j in raw.get("locked_joints", ())),
            workspace=raw.get("workspace"),
            test_path=dict(raw.get("test_path", {})),
            file=file,
            floating_base=raw.get("floating_base"),
            mimic=raw.get("mimic", True),
            reference_posture=reference,
            stack=tuple(stack_entry(entry, i, file) for i, entry in enumerate(stack)),
            collision_srdf=None if raw.get("collision_srdf") is None else str(raw["collision_srdf"]),
            loops=tuple(_loop_entry(entry, i, file) for i, entry in enumerate(raw.get("loop", []))),
            actuated_joints=tuple(str(j) for j in raw.get("actuated_joints", ())),
            joint_limits=None if raw.get("joint_limits") is None else dict(raw["joint_limits"]),
        )
    except (KeyError, TypeError, ValueError) as error:
        raise FeedbackIKError(f"robot descriptor {file} is missing or mistypes {error}") from error
    if descriptor.urdf_source not in ("project", "example-robot-data"):
        raise FeedbackIKError(
            f"robot descriptor {file}: urdf.source is {descriptor.urdf_source!r}, expected "
            "'project' or 'example-robot-data'"
        )
    if descriptor.task not in FRAME_TASKS:
        raise FeedbackIKError(f"robot descriptor {file}: task is {descriptor.task!r}, expected one of {FRAME_TASKS}")
    if descriptor.floating_base is not None and descriptor.floating_base not in FLOATING_BASES:
        raise FeedbackIKError(
            f"robot descriptor {file}: floating_base is {descriptor.floating_base!r}; expected one of "
            f"{FLOATING_BASES}, or no floating_base for a fixed base"
        )
    if not isinstance(descriptor.mimic, bool):
        raise FeedbackIKError(f"robot descriptor {file}: mimic is {descriptor.mimic!r}; expected true or false")
    if descriptor.home and descriptor.reference_posture is not None:
        raise FeedbackIKError(f"robot descriptor {file}: it has both home and reference_posture; give one of them")
    return descriptor


@cache
def _descriptors() -> dict[str, RobotDescriptor]:
    found = {}
    for file in sorted(descriptor_dir().glob("*.toml")):
        descriptor = _parse_descriptor(file)
        found[descriptor.name] = descriptor
    return found


def list_robots() -> list[RobotDescriptor]:
    """Every stock robot's descriptor, sorted by name."""
    return list(_descriptors().values())


def stock_descriptor(name: str) -> RobotDescriptor | None:
    """The descriptor of the stock robot ``name``, or ``None`` for a robot that is not stock."""
    return _descriptors().get(name)


def robot_descriptor(name: str) -> RobotDescriptor:
    """The descriptor of a stock robot.

    Raises:
        RobotNotFoundError: if there is none of that name; the message lists them all.
    """
    descriptors = _descriptors()
    if not isinstance(name, str):
        raise RobotNotFoundError(f"a stock robot is named by a string, got {type(name).__name__} {name!r:.80}")
    if name not in descriptors:
        raise RobotNotFoundError(unknown_name_message("robot", name, descriptors))
    return descriptors[name]


def _workspace(spec: dict[str, Any] | None) -> Workspace | None:
    if spec is None:
        return None
    kind = spec.get("kind")
    params = {k: v for k, v in spec.items() if k != "kind"}
    try:
        if kind == "cylindrical_shell":
            return CylindricalShell(center_xy=tuple(params.pop("center_xy", (0.0, 0.0))), **params)
        if kind == "ball":
            return Ball(center=tuple(params["center"]), radius=float(params["radius"]))
    except TypeError as error:
        raise FeedbackIKError(f"workspace {spec} has wrong parameters: {error}") from error
    raise FeedbackIKError(f"unknown workspace kind {kind!r}; expected 'cylindrical_shell' or 'ball'")


def load_robot(name: str) -> Robot:
    """Load a stock robot by name (see :func:`list_robots`).

    Args:
        name: A descriptor name such as ``"scara"``, ``"ur5"`` or ``"panda"``.

    Returns:
        A new :class:`Robot`, with its own data buffer.

    Raises:
        RobotNotFoundError: if no descriptor has that name.
        URDFError: if its URDF or SRDF is missing or broken.
        FeedbackIKError: if the descriptor does not fit the URDF (its home or locked joints).
        FrameNotFoundError: if the frame of its end effector or of a stack entry is not in the model.
    """
    descriptor = robot_descriptor(name)
    reference = descriptor.reference_posture
    posture = None if reference is None else (example_robot_data_dir() / reference["srdf"], reference["name"])
    with warnings.catch_warnings():  # what an SDF reader tells of a file, the descriptor has judged
        warnings.filterwarnings("ignore", message=".*(attach the model to the world|are held as ball closures)")
        document = read_urdf(descriptor.urdf_path)
    robot = build_robot(
        document,
        end_effector=descriptor.end_effector,
        home=descriptor.home or None,
        name=descriptor.name,
        floating_base=descriptor.floating_base,
        locked_joints=descriptor.locked_joints,
        mimic=descriptor.mimic,
        reference_posture=posture,
        where=f"robot descriptor {descriptor.file}",
        workspace_model=_workspace(descriptor.workspace),
        default_task=descriptor.task,
        description=descriptor.description,
        collision_srdf=(
            None if descriptor.collision_srdf is None else example_robot_data_dir() / descriptor.collision_srdf
        ),
        loops=descriptor.loops or document.loops,
        actuated_joints=descriptor.actuated_joints,
        joint_limits=descriptor.joint_limits,
    )
    for index, entry in enumerate(descriptor.stack):
        if "frame" in entry and entry["frame"] not in robot.frame_names:
            message = unknown_name_message("frame", entry["frame"], robot.frame_names)
            raise FrameNotFoundError(f"{message} (in stack entry {index} of robot descriptor {descriptor.file})")
    return robot
