"""Tasks: one module each, one class each. A solver composes a list of them.

Every task gives its error and its Jacobian from the step's kinematics context (see
:mod:`feedback_ik.tasks.base`). :data:`TASKS` lists them by kind, for the command line and
the robot descriptors.
"""

from __future__ import annotations

from typing import Any

from ..exceptions import InvalidParameterError
from ..kinematics import FRAME_JACOBIAN_REFERENCE
from .axis import AxisTask
from .base import Task, wrap_angle, wrap_angles, yaw_of
from .center_of_mass import CenterOfMassTask
from .distance import DistanceTask
from .gear import GearTask
from .joint import JointTask
from .orientation import OrientationTask
from .pose import PoseTask
from .position import PositionTask
from .position_yaw import PositionYawTask
from .relative_pose import RelativePoseTask

#: Every task class by its kind name.
TASKS: dict[str, type[Task]] = {
    cls.kind: cls
    for cls in (
        PositionTask,
        PositionYawTask,
        PoseTask,
        OrientationTask,
        AxisTask,
        RelativePoseTask,
        CenterOfMassTask,
        DistanceTask,
        JointTask,
        GearTask,
    )
}

#: The kinds that drive one frame and take its name as their first argument.
FRAME_TASKS = ("position", "position_yaw", "pose", "orientation", "axis")


def make_task(kind: str, frame: str | None = None, **options: Any) -> Task:
    """Build a task by its kind name (see :data:`TASKS`).

    Args:
        kind: ``"position"``, ``"position_yaw"``, ``"pose"``, ``"orientation"``, ``"axis"``,
            ``"relative_pose"``, ``"distance"``, ``"center_of_mass"``, ``"joint"`` or ``"gear"``.
        frame: The frame, for the frame tasks (and ``relative_pose`` and ``distance``).
        **options: The task's other arguments (``priority``, ``weight``, ``reference_frame``,
            ``other_frame``, ...).
    """
    if kind not in TASKS:
        raise InvalidParameterError(f"unknown task kind {kind!r}; expected one of {', '.join(TASKS)}")
    cls: Any = TASKS[kind]
    if kind in FRAME_TASKS or kind in ("relative_pose", "distance"):
        if frame is None:
            raise InvalidParameterError(f"a {kind} task needs a frame")
        return cls(frame, **options)
    if frame is not None:
        raise InvalidParameterError(f"a {kind} task takes no frame, got {frame!r}")
    return cls(**options)


__all__ = [
    "FRAME_JACOBIAN_REFERENCE",
    "TASKS",
    "AxisTask",
    "CenterOfMassTask",
    "DistanceTask",
    "GearTask",
    "JointTask",
    "OrientationTask",
    "PoseTask",
    "PositionTask",
    "PositionYawTask",
    "RelativePoseTask",
    "Task",
    "make_task",
    "wrap_angle",
    "wrap_angles",
    "yaw_of",
]
