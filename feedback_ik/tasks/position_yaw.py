"""The paper's task coordinates: a frame's position and its yaw (eq. 12)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import FloatArray, FrameTask, VectorTask, wrap_angle, wrap_angles, yaw_of

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext


class PositionYawTask(FrameTask, VectorTask):
    """Position [m] and yaw [rad]: the paper's ``x = [X, Y, Z, phi_z]`` (eq. 12).

    The yaw is the heading of the frame's x axis ``a = R e_x`` about world z,
    ``psi = atan2(a_y, a_x)``, and its error is wrapped to ``(-pi, pi]``. Its Jacobian row
    follows from ``da/dt = omega x a``:

        dpsi/dt = omega_z - a_z (a_x omega_x + a_y omega_y) / (a_x^2 + a_y^2),

    which is ``omega_z`` whenever the x axis is horizontal (always, on a SCARA). The yaw is
    undefined when the x axis is vertical; ``a_x^2 + a_y^2`` is floored at
    :attr:`min_horizontal_norm_squared` there, so the row stays finite.

    Args:
        frame: The driven frame.
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name``
            (see :class:`~feedback_ik.tasks.base.Task`).
    """

    dim = 4
    coordinate_dim = 4
    axis_labels = ("x [m]", "y [m]", "z [m]", "yaw [rad]")
    kind = "position_yaw"
    position_in_coordinates = True
    compiled_prologue = "vector"
    min_horizontal_norm_squared = 1e-12

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        transform = context.transform_frame_to_world(self.frame)
        p = transform.translation
        return np.array([p[0], p[1], p[2], yaw_of(transform.rotation)])

    def error(self, context: KinematicsContext, target: FloatArray) -> FloatArray:
        transform = context.transform_frame_to_world(self.frame)
        px, py, pz = transform.translation.tolist()
        rotation = transform.rotation
        x_d, y_d, z_d, yaw_d = target.tolist()
        yaw = math.atan2(rotation[1, 0], rotation[0, 0])
        return np.array([x_d - px, y_d - py, z_d - pz, wrap_angle(yaw_d - yaw)])

    def jacobian(self, context: KinematicsContext, target: Any = None) -> FloatArray:
        frame_jacobian = context.frame_jacobian(self.frame)
        ax, ay, az = context.transform_frame_to_world(self.frame).rotation[:, 0].tolist()
        jacobian = np.empty((4, frame_jacobian.shape[1]))
        jacobian[:3] = frame_jacobian[:3]
        if az == 0.0:  # horizontal x axis (a SCARA): the yaw rate is omega_z
            jacobian[3] = frame_jacobian[5]
        else:
            scale = -az / max(ax * ax + ay * ay, self.min_horizontal_norm_squared)
            jacobian[3] = frame_jacobian[5] + scale * (ax * frame_jacobian[3] + ay * frame_jacobian[4])
        return jacobian

    def coordinates_from_errors(self, targets: FloatArray, errors: FloatArray) -> FloatArray:
        coordinates = targets - errors
        coordinates[:, 3] = wrap_angles(coordinates[:, 3])
        return coordinates

    def target_rates(self, targets: FloatArray, dt: float) -> FloatArray:
        rates = np.diff(targets, axis=0)
        rates[:, 3] = wrap_angles(rates[:, 3])
        return rates / dt
