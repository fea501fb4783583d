"""Hard constraints of the loop, one module each (see :mod:`feedback_ik.constraints.base`)."""

from .acceleration import JointAccelerationLimits
from .base import BoundConstraint, Constraint
from .closure import LoopClosure
from .cone import AxisInCone
from .distance import FrameDistance
from .half_spaces import JointHalfSpaces
from .rolling_base import RollingBase
from .support import CenterOfMassInSupport
from .velocity import JointVelocityLimits

__all__ = [
    "AxisInCone",
    "BoundConstraint",
    "CenterOfMassInSupport",
    "Constraint",
    "FrameDistance",
    "JointAccelerationLimits",
    "JointHalfSpaces",
    "JointVelocityLimits",
    "LoopClosure",
    "RollingBase",
]
