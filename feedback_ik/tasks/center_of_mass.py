"""The robot's centre of mass."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InvalidParameterError
from .base import FloatArray, VectorTask

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext
    from ..robot import Robot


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

    def bind(self, robot: Robot) -> None:
        """Refuse a robot without mass, whose centre of mass is undefined (Pinocchio's is then
        NaN, and the run would stop on a non-finite state far from the cause)."""
        super().bind(robot)
        mass = float(sum(inertia.mass for inertia in robot.model.inertias))
        if not mass > 0.0:
            raise InvalidParameterError(
                f"robot {robot.name!r} has no mass (its links' <inertial> masses sum to {mass:g} kg): its centre "
                "of mass is undefined; give the links their masses, or drop the centre-of-mass task"
            )

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        return np.array(context.center_of_mass()[0])

    def error(self, context: KinematicsContext, target: FloatArray) -> FloatArray:
        return target - context.center_of_mass()[0]

    def jacobian(self, context: KinematicsContext, target: Any = None) -> FloatArray:
        return context.center_of_mass()[1]
