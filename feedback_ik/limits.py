"""Joint limits: the position bounds the loop clamps to, the joints held on a limit, and
the velocity limits a step is scaled to."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def within_velocity_limits(step: FloatArray, limit: FloatArray) -> FloatArray:
    """Scale a joint step down as a whole so that no joint exceeds its limit, ``|step_i| <= limit_i``."""
    ratio = float(np.max(np.abs(step) / limit))
    return step / ratio if ratio > 1.0 else step


def clamp_bounds(model: pin.Model) -> tuple[FloatArray, FloatArray]:
    """Position bounds to clamp each configuration entry to.

    Joints whose configuration is a plain vector (revolute, prismatic, ...) get their URDF
    limits; entries of other joints (continuous joints stored as cos/sin, free flyers,
    spherical joints) are left free (``-inf, inf``).
    """
    lower = np.full(model.nq, -np.inf)
    upper = np.full(model.nq, np.inf)
    for joint in model.joints[1:]:
        if joint.nq == joint.nv:
            span = slice(joint.idx_q, joint.idx_q + joint.nq)
            lower[span] = model.lowerPositionLimit[span]
            upper[span] = model.upperPositionLimit[span]
    return lower, upper


def limits_by_velocity(model: pin.Model) -> FloatArray:
    """``(3, nv)``: per velocity index, the configuration index of its joint (-1 for joints
    that are not plain vectors), and its lower and upper position limits (``-inf, inf``
    where there are none). It tells which joints sit on a limit."""
    table = np.empty((3, model.nv))
    table[0], table[1], table[2] = -1.0, -np.inf, np.inf
    lower, upper = clamp_bounds(model)
    for joint in model.joints[1:]:
        if joint.nq == joint.nv:
            for offset in range(joint.nv):
                index_q = joint.idx_q + offset
                table[:, joint.idx_v + offset] = (index_q, lower[index_q], upper[index_q])
    return table


@dataclass(frozen=True)
class LimitedJoints:
    """The velocity indices of the joints with position limits, their configuration indices
    and their limits, gathered once from :func:`limits_by_velocity`: what the step checks to
    keep every joint within its limits (see :meth:`feedback_ik.stepper.Stepper.increment`)."""

    velocity_index: NDArray[np.intp]
    configuration_index: NDArray[np.intp]
    lower: FloatArray
    upper: FloatArray
    nv: int

    @classmethod
    def of(cls, limits: FloatArray) -> LimitedJoints:
        limited = np.flatnonzero(limits[0] >= 0)
        return cls(limited, limits[0, limited].astype(np.intp), limits[1, limited], limits[2, limited], limits.shape[1])

    def held(self, configurations: FloatArray, tolerance: float = 1e-9) -> NDArray[np.bool_]:
        """``(N, nv)``: whether each velocity index sits on one of its limits (within
        ``tolerance`` of its range) in each configuration (rows): the joints that the loop
        holds there, which cannot move the tasks."""
        held = np.zeros((len(configurations), self.nv), dtype=bool)
        if self.velocity_index.size:
            values = configurations[:, self.configuration_index]
            span = np.where(np.isfinite(self.upper - self.lower), self.upper - self.lower, 1.0)
            margin = tolerance * np.maximum(span, 1.0)
            held[:, self.velocity_index] = (values <= self.lower + margin) | (values >= self.upper - margin)
        return held


@dataclass(frozen=True)
class JointLimits:
    """A model's limit tables, built once per robot (:attr:`feedback_ik.robot.Robot.joint_limits`).

    Attributes:
        lower, upper: :func:`clamp_bounds`, per configuration entry.
        by_velocity: :func:`limits_by_velocity`'s ``(3, nv)`` table.
        limited: :class:`LimitedJoints` of that table.
    """

    lower: FloatArray
    upper: FloatArray
    by_velocity: FloatArray
    limited: LimitedJoints

    @classmethod
    def of(cls, model: pin.Model) -> JointLimits:
        lower, upper = clamp_bounds(model)
        table = limits_by_velocity(model)
        return cls(lower, upper, table, LimitedJoints.of(table))


class _LimitedRobot(Protocol):
    """What :func:`nominal_configuration` needs of a :class:`~feedback_ik.robot.Robot`."""

    model: pin.Model

    def _cached_for_limits(self, key: str, make: Callable[[], FloatArray]) -> FloatArray: ...


def nominal_configuration(robot: _LimitedRobot) -> FloatArray:
    """The middle of the joint limits (TRAC-IK's nominal seed); continuous joints at 0.

    ``q_nominal = (q_lower + q_upper) / 2`` for each bounded coordinate, Pinocchio's neutral
    configuration elsewhere; cached on the robot, a copy returned."""
    return robot._cached_for_limits("nominal configuration", lambda: _nominal(robot.model)).copy()


def _nominal(model: pin.Model) -> FloatArray:
    lower, upper = clamp_bounds(model)
    bounded = np.isfinite(lower) & np.isfinite(upper)
    nominal = np.array(pin.neutral(model))
    nominal[bounded] = 0.5 * (lower[bounded] + upper[bounded])
    return nominal
