"""A tool axis pointing along a direction, free to turn about it."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..checks import real_array
from ..exceptions import InvalidParameterError
from ..trajectories import Trajectory
from .base import FloatArray, FrameTask, VectorTask

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext


class AxisTask(FrameTask, VectorTask):
    """Point a tool axis along a world direction, leaving the rotation about it free
    (drilling, welding, 5-axis machining): 2 error coordinates.

    Let ``a = R a_local`` be the tool axis in the world, ``b_1 = R b1_local`` and
    ``b_2 = R b2_local`` the two tool axes orthogonal to it, and ``d`` the unit target
    direction. The axis is aligned when ``d`` has no component along ``b_1`` or ``b_2``, so

        x = (b_1 . d, b_2 . d),     e = x_d - x = -(b_1 . d, b_2 . d)     [-],

    which is ``(sin)`` of the tilt about each orthogonal axis for small tilts. From
    ``db_i/dt = omega x b_i``, ``d(b_i . d)/dt = omega . (b_i x d)``, so

        J_x = [(b_1 x d)^T; (b_2 x d)^T] J_omega,

    with ``J_omega`` the angular rows of the world-aligned frame Jacobian. (The axis turned
    exactly away, ``a = -d``, is also a zero of ``e``, but an unstable one: the loop leaves it.)
    Targets are directions in the world (normalised when sampled); coordinates in results
    are the tool axis ``a`` in the world.

    Args:
        frame: The tool frame.
        axis: The tool axis in the frame's own axes; ``z`` by default.
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name``
            (see :class:`~feedback_ik.tasks.base.Task`).
    """

    dim = 2
    coordinate_dim = 3
    axis_labels = ("tilt_1 [-]", "tilt_2 [-]")
    kind = "axis"
    rate_depends_on_state = True

    def __init__(self, frame: str, axis: ArrayLike = (0.0, 0.0, 1.0), **options: Any) -> None:
        super().__init__(frame, **options)
        local = real_array(axis, "AxisTask axis", shape=(3,))
        norm = float(np.linalg.norm(local))
        if norm < 1e-9:
            raise InvalidParameterError(f"AxisTask axis must be a non-zero, finite 3-vector, got {axis!r}")
        local = local / norm
        helper = np.eye(3)[int(np.argmin(np.abs(local)))]
        first = np.cross(local, helper)
        first /= np.linalg.norm(first)
        self.axis_local = local
        self._orthogonal_local = np.vstack((first, np.cross(local, first)))  # rows b1, b2

    def check_target(self, target: Any, what: str = "target") -> FloatArray:
        direction = super().check_target(target, what)
        norm = float(np.linalg.norm(direction))
        if norm < 1e-9:
            raise InvalidParameterError(f"{what} of an axis task must be a non-zero direction, got {direction}")
        return direction / norm

    def sample(self, trajectory: Trajectory, t: FloatArray) -> FloatArray:
        directions = super().sample(trajectory, t)
        norms = np.linalg.norm(directions, axis=1)
        if np.any(norms < 1e-9):
            index = int(np.argmax(norms < 1e-9))
            raise InvalidParameterError(
                f"reference {trajectory.name!r} is not a direction at t = {t[index]:.6g} s: {directions[index]}"
            )
        return directions / norms[:, None]

    def target_rates(self, targets: FloatArray, dt: float) -> None:
        return None

    def coordinates_from_errors(self, targets: FloatArray, errors: FloatArray) -> FloatArray:
        raise NotImplementedError("axis-task errors do not invert to coordinates")

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        return np.dot(context.transform_frame_to_world(self.frame).rotation, self.axis_local)

    def error(self, context: KinematicsContext, target: FloatArray) -> FloatArray:
        orthogonal_world = np.dot(context.transform_frame_to_world(self.frame).rotation, self._orthogonal_local.T).T
        return -np.dot(orthogonal_world, target)

    def jacobian(self, context: KinematicsContext, target: FloatArray) -> FloatArray:
        orthogonal_world = np.dot(context.transform_frame_to_world(self.frame).rotation, self._orthogonal_local.T).T
        return np.dot(np.cross(orthogonal_world, target), context.frame_jacobian(self.frame)[3:])
