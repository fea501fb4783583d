"""Stock robots: the descriptors in ``robots/`` and loading a robot by name.

A descriptor is a small TOML file, ``robots/<name>.toml``::

    name = "ur5"
    description = "Universal Robots UR5, 6-DOF arm"
    end_effector = "tool0"          # frame the default task drives
    task = "pose"                   # position | position_yaw | pose
    home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]   # nq values, or nv joint angles
    locked_joints = []              # joints fixed at their home value (grippers)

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
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import tomllib

from ._resources import descriptor_dir, example_robot_data_dir, urdf_dir
from .exceptions import FeedbackIKError, RobotNotFoundError, unknown_name_message
from .integrator import FeedbackIK
from .robot import Robot
from .tasks import PositionTask
from .trajectories import CirclePoseTrajectory, PoseTrajectory, SampledPoseTrajectory, WaypointTrajectory
from .urdf import build_model, read_urdf
from .workspace import Ball, CylindricalShell, Workspace

TASK_KINDS = ("position", "position_yaw", "pose")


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
        home: The home configuration, before joints are locked.
        locked_joints: Joints removed from the model, fixed at their home value.
        workspace: The reach model's parameters, or ``None``.
        test_path: Parameters of the robot's SE3 test circle (see :func:`se3_test_path`).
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

    @property
    def urdf_path(self) -> Path:
        """The URDF file on this machine."""
        if self.urdf_source == "project":
            return urdf_dir() / self.urdf_relative_path
        return example_robot_data_dir() / self.urdf_relative_path


def _parse_descriptor(file: Path) -> RobotDescriptor:
    try:
        raw = tomllib.loads(file.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise FeedbackIKError(f"cannot read robot descriptor {file}: {error}") from error
    try:
        descriptor = RobotDescriptor(
            name=str(raw["name"]),
            description=str(raw.get("description", "")),
            urdf_source=str(raw["urdf"]["source"]),
            urdf_relative_path=str(raw["urdf"]["path"]),
            end_effector=str(raw["end_effector"]),
            task=str(raw.get("task", "pose")),
            home=tuple(float(v) for v in raw["home"]),
            locked_joints=tuple(str(j) for j in raw.get("locked_joints", ())),
            workspace=raw.get("workspace"),
            test_path=dict(raw.get("test_path", {})),
            file=file,
        )
    except (KeyError, TypeError, ValueError) as error:
        raise FeedbackIKError(f"robot descriptor {file} is missing or mistypes {error}") from error
    if descriptor.urdf_source not in ("project", "example-robot-data"):
        raise FeedbackIKError(
            f"robot descriptor {file}: urdf.source is {descriptor.urdf_source!r}, expected "
            "'project' or 'example-robot-data'"
        )
    if descriptor.task not in TASK_KINDS:
        raise FeedbackIKError(f"robot descriptor {file}: task is {descriptor.task!r}, expected one of {TASK_KINDS}")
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


def robot_descriptor(name: str) -> RobotDescriptor:
    """The descriptor of a stock robot.

    Raises:
        RobotNotFoundError: if there is none of that name; the message lists them all.
    """
    descriptors = _descriptors()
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
        URDFError: if its URDF is missing or broken.
    """
    descriptor = robot_descriptor(name)
    document = read_urdf(descriptor.urdf_path)
    model = build_model(document)
    home = np.array(descriptor.home, dtype=float)
    if home.shape == (model.nv,) and model.nv != model.nq:
        # Joint angles, for models with continuous joints (stored as cos, sin).
        home = np.array(pin.integrate(model, pin.neutral(model), home))
    if home.shape != (model.nq,):
        raise FeedbackIKError(
            f"robot descriptor {descriptor.file}: home has {home.size} values, the URDF's "
            f"model has nq = {model.nq} (or give nv = {model.nv} joint angles)"
        )
    full_home = home
    if descriptor.locked_joints:
        missing = [j for j in descriptor.locked_joints if not model.existJointName(j)]
        if missing:
            raise FeedbackIKError(
                unknown_name_message("joint", missing[0], list(model.names)[1:])
                + f" (in locked_joints of {descriptor.file})"
            )
        locked = [model.getJointId(j) for j in descriptor.locked_joints]
        kept = np.ones(model.nq, dtype=bool)
        for joint_id in locked:
            joint = model.joints[joint_id]
            kept[joint.idx_q : joint.idx_q + joint.nq] = False
        model = pin.buildReducedModel(model, locked, home)
        home = home[kept]
    return Robot(
        model=model,
        data=model.createData(),
        name=descriptor.name,
        end_effector=descriptor.end_effector,
        home=home,
        urdf_path=document.path,
        urdf_xml=document.xml,
        workspace_model=_workspace(descriptor.workspace),
        default_task=descriptor.task,
        description=descriptor.description,
        locked_joints=descriptor.locked_joints,
        locked_configuration=full_home,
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
    descriptor = _descriptors().get(robot.name)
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
