"""The position of a frame's origin in the world."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .base import FloatArray, FrameTask, VectorTask

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext


class PositionTask(FrameTask, VectorTask):
    """Position of a frame's origin in the world frame [m]: ``x = p``, ``e = p_d - p``.

    ``J_x`` is the linear part of the world-aligned frame Jacobian.

    Args:
        frame: The driven frame.
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name``
            (see :class:`~feedback_ik.tasks.base.Task`).
    """

    dim = 3
    coordinate_dim = 3
    axis_labels = ("x [m]", "y [m]", "z [m]")
    kind = "position"
    position_in_coordinates = True
    compiled_prologue = "vector"

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        return np.array(context.transform_frame_to_world(self.frame).translation)

    def error(self, context: KinematicsContext, target: FloatArray) -> FloatArray:
        return target - context.transform_frame_to_world(self.frame).translation

    def jacobian(self, context: KinematicsContext, target: Any = None) -> FloatArray:
        return context.frame_jacobian(self.frame)[:3]
