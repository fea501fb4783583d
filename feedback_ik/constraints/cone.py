"""An axis of a frame kept within a cone about a world direction."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..checks import check_real, real_array
from ..exceptions import InvalidParameterError
from .base import BoundConstraint, Constraint, FloatArray

if TYPE_CHECKING:
    from ..robot import Robot

#: The axes of a frame, by name.
AXES = {"x": 0, "y": 1, "z": 2}


class AxisInCone(Constraint):
    """The angle between a frame's axis ``a`` and a world direction ``r`` stays at most
    ``half_angle``: ``a . r >= cos(half_angle)`` (a tool kept pointing down within 20
    degrees, a camera kept level, a foot's sole kept facing the floor).

    ``a`` turns with the frame's angular velocity, ``da = w x a dt``, so after the step
    ``a . r`` is ``a . r + (a x r) . J_w dq`` to first order, with ``J_w`` the frame's
    world-aligned angular Jacobian; the row is ``(a x r)^T J_w dq >= cos(half_angle) - a . r``.
    It holds to second order in the step (1e-6 in the cosine on 1 ms steps).

    Args:
        frame: The frame.
        axis: Which of its axes: ``"x"``, ``"y"`` or ``"z"``.
        direction: ``r``, the cone's axis in the world frame (normalised here).
        half_angle: The cone's half-angle [rad], in ``[0, pi)``.

    Raises:
        InvalidParameterError: for an unknown axis, a direction of zero length or not finite,
            or a half-angle outside ``[0, pi)``.
        FrameNotFoundError: if the robot lacks the frame (at :meth:`bind`).
    """

    def __init__(self, frame: str, axis: str = "z", direction: ArrayLike = (0.0, 0.0, 1.0), half_angle: float = 0.3):
        if axis not in AXES:
            raise InvalidParameterError(f"AxisInCone axis {axis!r}; expected one of {', '.join(AXES)}")
        reference = real_array(direction, "AxisInCone direction", shape=(3,))
        length = float(np.linalg.norm(reference))
        if length < 1e-12:
            raise InvalidParameterError(
                f"AxisInCone direction {reference.tolist()} has no length; expected a direction"
            )
        angle = check_real(half_angle, "AxisInCone half_angle", nonnegative=True, expected="an angle in [0, pi) [rad]")
        if angle >= math.pi:
            raise InvalidParameterError(f"AxisInCone half_angle {angle} rad; expected an angle in [0, pi) [rad]")
        self.frame, self.axis = frame, axis
        self.direction = reference / length
        self.half_angle = angle

    def __repr__(self) -> str:
        return f"AxisInCone({self.frame!r}, {self.axis!r}, {self.direction.tolist()}, half_angle={self.half_angle})"

    def bind(self, robot: Robot, dt: float) -> BoundConstraint:
        return _BoundCone(robot, robot.frame_id(self.frame), AXES[self.axis], self.direction, math.cos(self.half_angle))


class _BoundCone(BoundConstraint):
    """:class:`AxisInCone` with its own Pinocchio data."""

    def __init__(self, robot: Robot, frame_id: int, axis: int, direction: FloatArray, cosine: float) -> None:
        self.model, self.data = robot.model, robot.model.createData()
        self.frame_id, self.axis, self.direction, self.cosine = frame_id, axis, direction, cosine

    def alignment(self, q: FloatArray) -> float:
        """``a . r`` at ``q``: the cosine of the axis's angle from the cone's axis."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return float(self.data.oMf[self.frame_id].rotation[:, self.axis] @ self.direction)

    def rows(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray]:
        jacobian = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        axis = self.data.oMf[self.frame_id].rotation[:, self.axis]
        gradient = np.cross(axis, self.direction) @ jacobian[3:]
        return gradient.reshape(1, -1), np.array([self.cosine - float(axis @ self.direction)])
