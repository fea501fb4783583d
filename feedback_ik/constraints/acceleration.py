"""Joint acceleration limits: the joint velocities change by at most ``a_max dt`` per step."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import ShapeMismatchError
from .base import BoundConstraint, Constraint, FloatArray, joint_limits

if TYPE_CHECKING:
    from ..robot import Robot


class JointAccelerationLimits(Constraint):
    """``|dq_k / dt - dq_{k-1} / dt| <= a_max dt`` on every joint: the velocity of each joint
    changes by at most its acceleration limit times the control period from one step to the
    next, starting from rest.

    As rows on the increment ``dq_k``: ``dq_k >= dq_{k-1} - a_max dt^2`` and
    ``-dq_k >= -(dq_{k-1} + a_max dt^2)``, two per joint. A run starts at rest
    (``dq_{-1} = 0``), so its first steps ramp up instead of jumping to the reference's speed:
    a jerk-free start.

    Args:
        limits: ``a_max`` [rad/s^2 or m/s^2]: one positive number for every joint, or one per
            joint (``nv`` numbers).

    Raises:
        InvalidParameterError: if a limit is not a positive finite number.
        ShapeMismatchError: if per-joint limits do not match the robot's ``nv`` (at :meth:`bind`).
    """

    def __init__(self, limits: float | ArrayLike) -> None:
        self.limits = joint_limits(limits, "joint acceleration limits", "rad/s^2 or m/s^2")

    def __repr__(self) -> str:
        shown = float(self.limits[0]) if self.limits.ndim == 0 or self.limits.size == 1 else self.limits.tolist()
        return f"JointAccelerationLimits({shown})"

    def bind(self, robot: Robot, dt: float) -> BoundConstraint:
        limits = np.broadcast_to(self.limits.reshape(-1), (robot.nv,)) if self.limits.size == 1 else self.limits
        if limits.shape != (robot.nv,):
            raise ShapeMismatchError(
                f"joint acceleration limits give {limits.size} values; {robot.name!r} has nv = {robot.nv} joints"
            )
        return _BoundAccelerationLimits(np.array(limits, dtype=float) * dt * dt)


class _BoundAccelerationLimits(BoundConstraint):
    """:class:`JointAccelerationLimits` with the previous step's increment."""

    bounds_configurations = False  # rows on the motion, not on where the robot is

    def __init__(self, change: FloatArray) -> None:
        self.change = change  # a_max dt^2 per joint: the most an increment may differ from the last
        nv = change.shape[0]
        self.previous = np.zeros(nv)
        self.matrix = np.vstack([np.eye(nv), -np.eye(nv)])

    def start_run(self) -> None:
        self.previous[:] = 0.0

    def rows(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray]:
        return self.matrix, np.concatenate([self.previous - self.change, -(self.previous + self.change)])

    def step_taken(self, q: FloatArray, dq: FloatArray) -> None:
        self.previous[:] = dq
