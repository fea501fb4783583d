"""The continuous-time closed loop, integrated by classic RK4 at a fine step: the reference
that the discrete loop of :mod:`feedback_ik.integrator` converges to, and the tests' oracle.

It shares nothing with the discrete scheme but the law's exact loop solve: it uses the
continuous-time law (no midpoint correction), the tangent Jacobian at each RK4 stage and
the analytic reference rate ``dx_d/dt``, so its only error is RK4's, ``O(dt^4)``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .kinematics import KinematicsContext
from .laws import FeedbackLaw
from .maps import JointMap
from .robot import Robot
from .tasks import Task
from .trajectories import VectorTrajectory


def continuous_loop(
    robot: Robot,
    task: Task,
    law: FeedbackLaw,
    joint_map: JointMap,
    trajectory: VectorTrajectory,
    q0: np.ndarray,
    dt: float,
    sample_every: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate ``dq/dt = M(q) u*(q, t)`` with RK4, where ``u*`` solves the law exactly.

    Args:
        robot, task, law, joint_map, trajectory: As for :class:`~feedback_ik.FeedbackIK`.
        q0: Start configuration.
        dt: RK4 step [s]; 1e-5 makes it exact to plotting and testing precision.
        sample_every: Keep one sample every this many steps.

    Returns:
        ``(t, q, e)`` at the kept samples.
    """
    model = robot.model
    context = KinematicsContext(robot, task.frames)
    resolver = law.bind(task.dim)
    steps = round(trajectory.duration / dt)
    times = np.arange(steps + 1) * dt
    positions = trajectory.positions(times)
    velocities = trajectory.velocities(times)
    half_times = times[:-1] + 0.5 * dt
    half_positions = trajectory.positions(half_times)
    half_velocities = trajectory.velocities(half_times)

    def error(q: np.ndarray, target: np.ndarray) -> np.ndarray:
        context.update(q)
        return task.error(context, target)

    def rate(q: np.ndarray, target: np.ndarray, target_rate: np.ndarray) -> np.ndarray:
        context.update(q)
        jacobian = task.jacobian(context, target)
        e = task.error(context, target)
        M, A = joint_map.compute(jacobian)
        return M @ resolver.resolve(e, target_rate, A)

    q = np.array(q0, dtype=float)
    samples_t, samples_q, samples_e = [], [], []
    for k in range(steps + 1):
        if k % sample_every == 0:
            samples_t.append(times[k])
            samples_q.append(q.copy())
            samples_e.append(error(q, positions[k]))
        if k == steps:
            break
        k1 = rate(q, positions[k], velocities[k])
        k2 = rate(pin.integrate(model, q, 0.5 * dt * k1), half_positions[k], half_velocities[k])
        k3 = rate(pin.integrate(model, q, 0.5 * dt * k2), half_positions[k], half_velocities[k])
        k4 = rate(pin.integrate(model, q, dt * k3), positions[k + 1], velocities[k + 1])
        q = pin.integrate(model, q, dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
    return np.array(samples_t), np.array(samples_q), np.array(samples_e)
