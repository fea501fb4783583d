"""The orientation of a frame in the world."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .base import FloatArray, FrameTask, PoseTargetTask

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext


class OrientationTask(FrameTask, PoseTargetTask):
    """Orientation only: ``e = log3(R^T R_d)``, the rotation vector in the frame's axes that
    takes the current rotation ``R`` to the target ``R_d`` [rad].

    A joint motion turns ``R`` into ``R exp(omega_local)``, with
    ``omega_local = R^T J_omega dq`` (``J_omega`` the angular rows of the world-aligned frame
    Jacobian), and ``log3((R exp(w))^T R_d) = log3(R^T R_d) - Jlog3(R_d^T R) w + O(w^2)``
    gives ``J_x = Jlog3(R_d^T R) R^T J_omega``. The target is a ``pinocchio.SE3`` whose
    rotation is used (its translation is ignored), so any pose trajectory can drive it.
    Task coordinates are the quaternion ``(x, y, z, w)``.

    Args:
        frame: The driven frame.
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name``
            (see :class:`~feedback_ik.tasks.base.Task`).
    """

    dim = 3
    coordinate_dim = 4
    axis_labels = ("wx [rad]", "wy [rad]", "wz [rad]")
    kind = "orientation"
    rate_depends_on_state = True

    def target_coordinates(self, target: pin.SE3) -> FloatArray:
        return pin.SE3ToXYZQUAT(target)[3:]

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        return pin.SE3ToXYZQUAT(context.transform_frame_to_world(self.frame))[3:]

    def current_target(self, context: KinematicsContext) -> pin.SE3:
        return context.transform_frame_to_world(self.frame).copy()

    def error(self, context: KinematicsContext, target: pin.SE3) -> FloatArray:
        rotation = context.transform_frame_to_world(self.frame).rotation
        return pin.log3(np.dot(rotation.T, target.rotation))

    def jacobian(self, context: KinematicsContext, target: pin.SE3) -> FloatArray:
        rotation = context.transform_frame_to_world(self.frame).rotation
        angular_world = context.frame_jacobian(self.frame)[3:]
        jlog = pin.Jlog3(np.dot(target.rotation.T, rotation))
        return np.dot(np.dot(jlog, rotation.T), angular_world)
