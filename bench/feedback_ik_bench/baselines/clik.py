"""Pinocchio's classic closed-loop inverse kinematics, as a baseline.

The algorithm of Pinocchio's IK examples, extended with the reference's feed-forward so
that it can track: at each step, with the tangent Jacobian at ``q_k``,

    dq/dt = J^T (J J^T + damping I)^-1 (xi_d + gain e),     q_{k+1} = integrate(q_k, dq/dt dt),

where ``e`` is the position error, or ``log6(T^-1 T_d)`` with ``J = Jlog6 J_local`` for a
pose, and ``xi_d`` the reference's rate as the same error sees it. Explicit Euler, no loop
solve, joint limits by clamping.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from feedback_ik.kinematics import KinematicsContext
from feedback_ik.limits import clamp_bounds
from feedback_ik.results import TrackingResult
from feedback_ik.robot import Robot
from feedback_ik.tasks import Task
from feedback_ik.trajectories import Trajectory

from .common import result_from_configurations, sample_targets


def run_clik(
    robot: Robot,
    task: Task,
    trajectory: Trajectory,
    dt: float = 1e-3,
    q0: ArrayLike | None = None,
    gain: float = 100.0,
    damping: float = 1e-6,
) -> TrackingResult:
    """Track a trajectory with classic damped least-squares CLIK.

    Args:
        robot: The robot.
        task: Position, position + yaw or pose task (its error and Jacobian are used).
        trajectory: The reference.
        dt: Control period [s].
        q0: Start configuration; the robot's home by default.
        gain: Error feedback gain [1/s].
        damping: ``lambda^2`` of the least squares [task units^2].
    """
    model = robot.model
    context = KinematicsContext(robot, task.frames)
    q = robot.check_configuration(robot.home if q0 is None else q0)
    t = trajectory.sample_times(dt)
    targets = sample_targets(task, trajectory, t)
    lower, upper = clamp_bounds(model)
    identity = np.eye(task.dim)
    log = np.empty((t.size, robot.nq))
    start = time.perf_counter()
    for k in range(t.size - 1):
        context.update(q)
        jacobian = task.jacobian(context, targets[k])
        e = task.error(context, targets[k])
        feedforward = task.reference_rate(context, targets[k], targets[k + 1], dt)
        velocity = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + damping * identity, feedforward + gain * e)
        log[k] = q
        q = np.clip(pin.integrate(model, q, velocity * dt), lower, upper)
    log[-1] = q
    seconds = time.perf_counter() - start
    return result_from_configurations(robot, task, trajectory, t, log, "clik (pinocchio)", seconds, dt)
