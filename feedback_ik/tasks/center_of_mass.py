"""The robot's centre of mass."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .base import FloatArray, VectorTask

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext


class CenterOfMassTask(VectorTask):
    """The centre of mass in the world [m]: ``x = c(q)``, ``e = c_d - c``, and ``J_x`` is
    Pinocchio's centre-of-mass Jacobian (``jacobianCenterOfMass``, from the step's one
    kinematics pass).

    Args:
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name``
            (see :class:`~feedback_ik.tasks.base.Task`).
    """

    dim = 3
    coordinate_dim = 3
    axis_labels = ("com x [m]", "com y [m]", "com z [m]")
    kind = "center_of_mass"
    position_in_coordinates = True
    needs_center_of_mass = True

    def __init__(self, **options: Any) -> None:
        super().__init__(**options)

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        return np.array(context.center_of_mass()[0])

    def error(self, context: KinematicsContext, target: FloatArray) -> FloatArray:
        return target - context.center_of_mass()[0]

    def jacobian(self, context: KinematicsContext, target: Any = None) -> FloatArray:
        return context.center_of_mass()[1]
