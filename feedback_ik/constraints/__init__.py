"""Hard constraints of the loop, one module each (see :mod:`feedback_ik.constraints.base`)."""

from .acceleration import JointAccelerationLimits
from .base import BoundConstraint, Constraint
from .half_spaces import JointHalfSpaces
from .velocity import JointVelocityLimits

__all__ = ["BoundConstraint", "Constraint", "JointAccelerationLimits", "JointHalfSpaces", "JointVelocityLimits"]
