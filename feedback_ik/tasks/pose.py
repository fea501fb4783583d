"""The full SE3 pose of a frame."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .base import FloatArray, FrameTask, PoseTargetTask, world_to_local

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext


class PoseTask(FrameTask, PoseTargetTask):
    """Full SE3 pose: ``e = log6(T^-1 T_d)``, the twist in the frame (tool) that takes the
    current pose ``T`` to the target ``T_d`` in unit time, linear part first [m, rad].

    With ``X = T^-1 T_d``, a joint motion moves ``T`` by ``T exp(J_local dq)``, and
    ``log6(X^-1 exp(xi)) = log6(X^-1) + Jlog6(X^-1) xi + O(xi^2)`` gives
    ``J_x = Jlog6(X^-1) J_local``, with ``J_local = diag(R^T, R^T) J_world_aligned``. Both
    ``log6`` and ``Jlog6`` are Pinocchio's.
    Task coordinates are ``[p, quaternion (x, y, z, w)]``.

    Args:
        frame: The driven frame.
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name``
            (see :class:`~feedback_ik.tasks.base.Task`).
    """

    dim = 6
    axis_labels = ("vx [m]", "vy [m]", "vz [m]", "wx [rad]", "wy [rad]", "wz [rad]")
    kind = "pose"
    position_in_coordinates = True
    compiled_prologue = "pose"
    rate_depends_on_state = True

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        return pin.SE3ToXYZQUAT(context.transform_frame_to_world(self.frame))

    def current_target(self, context: KinematicsContext) -> pin.SE3:
        return context.transform_frame_to_world(self.frame).copy()

    def error(self, context: KinematicsContext, target: pin.SE3) -> FloatArray:
        return pin.log6(context.transform_frame_to_world(self.frame).actInv(target)).vector

    def jacobian(self, context: KinematicsContext, target: pin.SE3) -> FloatArray:
        transform = context.transform_frame_to_world(self.frame)
        jlog = pin.Jlog6(target.actInv(transform))
        return np.dot(jlog, world_to_local(transform.rotation, context.frame_jacobian(self.frame)))
