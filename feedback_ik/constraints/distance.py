"""A distance between two frames kept within bounds: ``d_min <= |p_a - p_b| <= d_max``."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..checks import check_real
from ..exceptions import InvalidParameterError
from .base import BoundConstraint, Constraint, FloatArray

if TYPE_CHECKING:
    from ..robot import Robot

#: Below this distance [m] the direction between the frames is not defined: no row.
_COINCIDENT = 1e-9


class FrameDistance(Constraint):
    """``d_min <= d(q) <= d_max`` with ``d(q) = |p_a(q) - p_b(q)|``, the distance between the
    origins of two frames (a hand kept within reach of the other, a tool kept off the body).

    With ``n = (p_a - p_b) / d`` and ``J_a``, ``J_b`` the frames' world-aligned position
    Jacobians, the distance after the step is ``d + n^T (J_a - J_b) dq`` to first order; the
    rows are ``n^T (J_a - J_b) dq >= d_min - d`` and ``-n^T (J_a - J_b) dq >= d - d_max``. They
    hold to second order in the step: within 1e-6 m on the loop's 1 ms steps.

    Args:
        frame_a: One frame.
        frame_b: The other.
        minimum: ``d_min`` [m], or ``None`` for no lower bound.
        maximum: ``d_max`` [m], or ``None`` for no upper bound.

    Raises:
        InvalidParameterError: if both bounds are ``None``, a bound is negative or not finite,
            ``minimum > maximum``, or the frames are one frame.
        FrameNotFoundError: if the robot lacks a frame (at :meth:`bind`).
    """

    def __init__(self, frame_a: str, frame_b: str, minimum: float | None = None, maximum: float | None = None) -> None:
        if not isinstance(frame_a, str) or not isinstance(frame_b, str):
            raise InvalidParameterError(f"FrameDistance frames are names, got {frame_a!r:.40} and {frame_b!r:.40}")
        if frame_a == frame_b:
            raise InvalidParameterError(f"FrameDistance of {frame_a!r} and itself is always 0; expected two frames")
        if minimum is None and maximum is None:
            raise InvalidParameterError("FrameDistance needs minimum=, maximum= or both [m]")
        for name, value in (("minimum", minimum), ("maximum", maximum)):
            if value is not None:
                check_real(value, f"FrameDistance {name}", nonnegative=True, expected="a distance >= 0 [m]")
        if minimum is not None and maximum is not None and minimum > maximum:
            raise InvalidParameterError(
                f"FrameDistance minimum {minimum} m is above its maximum {maximum} m; expected minimum <= maximum"
            )
        self.frame_a, self.frame_b = frame_a, frame_b
        self.minimum = None if minimum is None else float(minimum)
        self.maximum = None if maximum is None else float(maximum)

    def __repr__(self) -> str:
        return f"FrameDistance({self.frame_a!r}, {self.frame_b!r}, minimum={self.minimum}, maximum={self.maximum})"

    def bind(self, robot: Robot, dt: float) -> BoundConstraint:
        return _BoundDistance(robot, robot.frame_id(self.frame_a), robot.frame_id(self.frame_b), self)


class _BoundDistance(BoundConstraint):
    """:class:`FrameDistance` with its own Pinocchio data."""

    def __init__(self, robot: Robot, frame_a: int, frame_b: int, spec: FrameDistance) -> None:
        self.model, self.data = robot.model, robot.model.createData()
        self.frames = (frame_a, frame_b)
        self.minimum, self.maximum = spec.minimum, spec.maximum

    def distance(self, q: FloatArray) -> tuple[float, FloatArray]:
        """``d(q)`` [m] and ``n^T (J_a - J_b)`` (``nv``)."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        a, b = self.frames
        apart = data.oMf[a].translation - data.oMf[b].translation
        distance = math.sqrt(float(apart @ apart))
        if distance < _COINCIDENT:
            return distance, np.zeros(model.nv)
        jacobian = (
            pin.getFrameJacobian(model, data, a, pin.LOCAL_WORLD_ALIGNED)[:3]
            - pin.getFrameJacobian(model, data, b, pin.LOCAL_WORLD_ALIGNED)[:3]
        )
        return distance, (apart / distance) @ jacobian

    def rows(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray] | None:
        distance, gradient = self.distance(q)
        if distance < _COINCIDENT:
            return None
        matrix, bound = [], []
        if self.minimum is not None:
            matrix.append(gradient)
            bound.append(self.minimum - distance)
        if self.maximum is not None:
            matrix.append(-gradient)
            bound.append(distance - self.maximum)
        return np.array(matrix), np.array(bound)
