"""The full SE3 pose of a frame."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .. import _compiled, _compiled_poses
from ..poses import exp6, homogeneous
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

    def poses_from_errors(self, target_matrices: FloatArray, errors: FloatArray) -> FloatArray:
        """The frame's poses ``T`` of a run, ``(N, 4, 4)``, from its targets ``T_d`` and errors:
        ``e = log6(T^-1 T_d)`` gives ``T = T_d exp6(-e)`` (to round-off: ``exp6`` inverts
        ``log6`` on its principal range). Compiled where numba is installed
        (:func:`feedback_ik._compiled_poses.poses_from_errors_into`); :meth:`poses_from_errors_reference`
        is its numpy twin."""
        if not _compiled.AVAILABLE:
            return self.poses_from_errors_reference(target_matrices, errors)
        out = np.empty((target_matrices.shape[0], 4, 4))
        _compiled_poses.poses_from_errors_into(
            np.ascontiguousarray(target_matrices, dtype=float), np.ascontiguousarray(errors, dtype=float), out
        )
        return out

    def poses_from_errors_reference(self, target_matrices: FloatArray, errors: FloatArray) -> FloatArray:
        """:meth:`poses_from_errors` in numpy."""
        rotations, translations = exp6(-errors)
        target_rotations, target_translations = target_matrices[:, :3, :3], target_matrices[:, :3, 3]
        world_rotations = np.matmul(target_rotations, rotations)
        world_translations = target_translations + np.matmul(target_rotations, translations[:, :, None])[:, :, 0]
        return homogeneous(world_rotations, world_translations)

    def current_target(self, context: KinematicsContext) -> pin.SE3:
        return context.transform_frame_to_world(self.frame).copy()

    def error(self, context: KinematicsContext, target: pin.SE3) -> FloatArray:
        return pin.log6(context.transform_frame_to_world(self.frame).actInv(target)).vector

    def jacobian(self, context: KinematicsContext, target: pin.SE3) -> FloatArray:
        transform = context.transform_frame_to_world(self.frame)
        jlog = pin.Jlog6(target.actInv(transform))
        return np.dot(jlog, world_to_local(transform.rotation, context.frame_jacobian(self.frame)))
