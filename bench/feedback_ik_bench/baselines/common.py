"""Score any joint trajectory against a reference: the shared result of every baseline."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from feedback_ik.kinematics import KinematicsContext
from feedback_ik.results import TrackingResult
from feedback_ik.robot import Robot
from feedback_ik.tasks import PoseTask, Task
from feedback_ik.trajectories import PoseTrajectory, Trajectory, VectorTrajectory

FloatArray = NDArray[np.float64]


def sample_targets(task: Task, trajectory: Trajectory, t: FloatArray) -> Any:
    """The trajectory's targets at ``t``: an ``(N, d)`` array, or SE3 poses for a pose task."""
    if isinstance(task, PoseTask):
        assert isinstance(trajectory, PoseTrajectory)
        return trajectory.poses(t)
    assert isinstance(trajectory, VectorTrajectory)
    return np.asarray(trajectory.positions(t), dtype=float)


def result_from_configurations(
    robot: Robot,
    task: Task,
    trajectory: Trajectory,
    t: FloatArray,
    q: FloatArray,
    method: str,
    loop_seconds: float,
    dt: float,
) -> TrackingResult:
    """A :class:`TrackingResult` for joint configurations ``q[k]`` at times ``t[k]``.

    The error, the coordinates and the world-frame positions come from Pinocchio's forward
    kinematics of ``q`` and the task's own error (eq. 17), exactly as for the feedback loop.
    """
    targets = sample_targets(task, trajectory, t)
    context = KinematicsContext(robot, task.frames)
    placements, errors, coordinates = [], [], []
    for configuration, target in zip(q, targets, strict=True):
        context.update(configuration)
        placements.append(context.transform_frame_to_world(task.frame).copy())
        errors.append(task.error(context, target))
        coordinates.append(task.coordinates(context))
    e, x = np.array(errors), np.array(coordinates)
    position = np.array([placement.translation for placement in placements])
    orientation_error = None
    if isinstance(task, PoseTask):
        x_d = np.array([pin.SE3ToXYZQUAT(target) for target in targets])
        position_d = x_d[:, :3]
        orientation_error = np.array(
            [pin.log3(p.rotation.T @ target.rotation) for p, target in zip(placements, targets, strict=True)]
        )
    else:
        x_d = targets
        position_d = targets[:, :3]
    return TrackingResult(
        t=np.asarray(t, dtype=float),
        q=np.asarray(q, dtype=float),
        x=x,
        x_d=np.asarray(x_d, dtype=float),
        e=e,
        axis_labels=task.axis_labels,
        position=position,
        position_d=np.array(position_d, dtype=float),
        robot=robot.name,
        task=task.kind,
        law=method,
        joint_map="-",
        trajectory=trajectory.name,
        dt=dt,
        loop_seconds=loop_seconds,
        workspace=robot.reach_model(task.frame)[0],
        reach_note=robot.reach_model(task.frame)[1],
        orientation_error=orientation_error,
        source_robot=robot,
    )


def stack_errors(stepper: Any, targets: list[Any], configurations: FloatArray, moving: set[int]) -> tuple[Any, float]:
    """A stack run's largest errors by our own forward kinematics: over the tasks of the top
    level that hold their target (``None`` when there is none) and over the ``moving`` tasks
    (by index), at every sample of ``configurations`` against the stepper's sampled ``targets``."""
    errors = np.array([stepper.errors(q, [sampled[k] for sampled in targets]) for k, q in enumerate(configurations)])
    top = [i for i, task in enumerate(stepper.tasks) if task.priority == 0 and i not in moving]

    def largest(indices: Any) -> Any:
        return max((float(np.abs(errors[:, stepper.rows[i]]).max()) for i in indices), default=None)

    return largest(top), largest(moving)
