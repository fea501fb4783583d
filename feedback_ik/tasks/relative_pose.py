"""One frame held relative to another: two hands carrying a box."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..checks import check_text
from ..exceptions import InvalidParameterError
from .base import FloatArray, FrameTask, PoseTargetTask, world_to_local

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext


class RelativePoseTask(FrameTask, PoseTargetTask):
    """The pose of ``frame`` in ``reference_frame``, ``T_rel = T_ref^-1 T``:
    ``e = log6(T_rel^-1 T_rel_d)`` [m, rad], linear part first, in ``frame``'s axes.

    The velocity of ``frame`` relative to ``reference_frame``, in ``frame``'s axes, is
    ``T_rel^-1 dT_rel/dt = V - Ad(T_rel^-1) V_ref`` with ``V`` and ``V_ref`` the two frames'
    body twists (``LOCAL`` Jacobians ``J_local = diag(R^T, R^T) J_world_aligned``). As for
    :class:`~feedback_ik.tasks.pose.PoseTask`,

        J_x = Jlog6(T_rel_d^-1 T_rel) (J_local - Ad(T_rel^-1) J_ref_local).

    Both frames move with the joints, so a two-arm robot shares the task between its arms.
    Task coordinates are ``[p, quaternion (x, y, z, w)]`` of ``T_rel``.

    Args:
        frame: The frame held.
        reference_frame: The frame it is held relative to.
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name``
            (see :class:`~feedback_ik.tasks.base.Task`).
    """

    dim = 6
    axis_labels = ("vx [m]", "vy [m]", "vz [m]", "wx [rad]", "wy [rad]", "wz [rad]")
    kind = "relative_pose"
    position_in_coordinates = True
    rate_depends_on_state = True

    def __init__(self, frame: str, reference_frame: str, **options: Any) -> None:
        super().__init__(frame, **options)
        self.reference_frame = check_text(reference_frame, "RelativePoseTask reference_frame")
        if self.reference_frame == frame:
            raise InvalidParameterError(
                f"RelativePoseTask's frame and reference_frame are both {frame!r}: a frame's pose relative to itself "
                "is the identity whatever the joints do; expected two different frames"
            )

    @property
    def frames(self) -> tuple[str, ...]:
        return (self.frame, self.reference_frame)

    def relative_transform(self, context: KinematicsContext) -> pin.SE3:
        """``T_rel = T_ref^-1 T``: ``frame`` in ``reference_frame``."""
        return context.transform_frame_to_world(self.reference_frame).actInv(
            context.transform_frame_to_world(self.frame)
        )

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        return pin.SE3ToXYZQUAT(self.relative_transform(context))

    def current_target(self, context: KinematicsContext) -> pin.SE3:
        return self.relative_transform(context)

    def error(self, context: KinematicsContext, target: pin.SE3) -> FloatArray:
        return pin.log6(self.relative_transform(context).actInv(target)).vector

    def jacobian(self, context: KinematicsContext, target: pin.SE3) -> FloatArray:
        relative = self.relative_transform(context)
        local = world_to_local(
            context.transform_frame_to_world(self.frame).rotation, context.frame_jacobian(self.frame)
        )
        reference_local = world_to_local(
            context.transform_frame_to_world(self.reference_frame).rotation,
            context.frame_jacobian(self.reference_frame),
        )
        relative_local = local - np.dot(relative.inverse().action, reference_local)
        return np.dot(pin.Jlog6(target.actInv(relative)), relative_local)
