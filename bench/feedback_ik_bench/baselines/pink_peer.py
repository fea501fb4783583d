"""pink as a peer: its FrameTask, solved as a QP by daqp, at the same dt (optional extra ``pink``)."""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from feedback_ik.exceptions import FeedbackIKError
from feedback_ik.results import TrackingResult
from feedback_ik.robot import Robot
from feedback_ik.tasks import PoseTask, PositionTask, PositionYawTask, Task, wrap_angle, yaw_of
from feedback_ik.trajectories import Trajectory

from .common import result_from_configurations, sample_targets


def _target_pose(task: Task, target: np.ndarray | pin.SE3, current: pin.SE3) -> pin.SE3:
    """The SE3 target pink's FrameTask gets for one of our task targets."""
    if isinstance(task, PoseTask):
        return target
    pose = current.copy()
    pose.translation = np.asarray(target[:3], dtype=float)
    if isinstance(task, PositionYawTask):
        # Turn the current orientation about world z by the yaw error.
        yaw_error = wrap_angle(float(target[3]) - yaw_of(current.rotation))
        pose.rotation = pin.exp3(np.array([0.0, 0.0, yaw_error])) @ current.rotation
    return pose


def run_pink(
    robot: Robot, task: Task, trajectory: Trajectory, dt: float = 1e-3, q0: ArrayLike | None = None
) -> TrackingResult:
    """Track a trajectory with pink: at each step the FrameTask's target is the reference at
    the end of the step, and ``solve_ik`` (daqp, with the model's configuration limits) gives
    the velocity.

    Position tasks weight only the position (orientation cost 0). For a position + yaw task
    the target keeps the current roll and pitch and turns the yaw to the reference's, so the
    full orientation cost only asks for the yaw.

    Raises:
        FeedbackIKError: if pink or daqp is not installed.
    """
    try:
        import pink
        from pink.tasks import FrameTask
    except ImportError as error:
        raise FeedbackIKError("the pink baseline needs the 'pink' extra: pip install -e './bench[pink]'") from error
    frame_task = FrameTask(
        task.frame, position_cost=1.0, orientation_cost=0.0 if isinstance(task, PositionTask) else 1.0
    )
    q = robot.check_configuration(robot.home if q0 is None else q0)
    data = robot.model.createData()
    configuration = pink.Configuration(robot.model, data, q)
    t = trajectory.sample_times(dt)
    targets = sample_targets(task, trajectory, t)
    frame_id = robot.frame_id(task.frame)
    log = np.empty((t.size, robot.nq))
    start = time.perf_counter()
    for k in range(t.size - 1):
        log[k] = configuration.q
        current = data.oMf[frame_id]
        frame_task.set_target(_target_pose(task, targets[k + 1], current))
        velocity = pink.solve_ik(configuration, [frame_task], dt, solver="daqp")
        configuration.integrate_inplace(velocity, dt)
    log[-1] = configuration.q
    seconds = time.perf_counter() - start
    return result_from_configurations(robot, task, trajectory, t, log, "pink (daqp)", seconds, dt)
