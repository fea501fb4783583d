"""A mobile base that rolls without slipping sideways: a wheeled base's non-holonomic constraint."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import InvalidParameterError
from .base import BoundConstraint, Constraint, FloatArray

if TYPE_CHECKING:
    from ..robot import Robot


class RollingBase(Constraint):
    """A planar base (``floating_base="planar"``: ``x, y`` and heading) that moves only as
    wheels on a common axle let it: along its heading and turning, never sideways (a
    differential drive, TIAGo's).

    Pinocchio's planar joint takes its increment ``(v_x, v_y, w_z)`` in the base's own frame and
    integrates it on SE(2), so the constraint is the one row ``v_y = 0``: each step is then an
    arc tangent to the base's heading, which rolling wheels draw exactly (no side slip at any
    step, whatever its length). It is held as the rows ``v_y >= 0`` and ``-v_y >= 0``, and as
    rows on the motion it bounds no configuration (:attr:`bounds_configurations` is false).

    Args:
        joint: The planar joint; by default the root joint of a planar floating base.

    Raises:
        InvalidParameterError: at :meth:`bind`, for a joint that is not planar (a fixed base, a
            free flyer) or that the robot lacks.
    """

    def __init__(self, joint: str | None = None) -> None:
        if joint is not None and not isinstance(joint, str):
            raise InvalidParameterError(f"RollingBase joint is a joint name, got {joint!r:.80}")
        self.joint = joint

    def __repr__(self) -> str:
        return f"RollingBase({self.joint or 'the planar base'})"

    def bind(self, robot: Robot, dt: float) -> BoundConstraint:
        model = robot.model
        name = self.joint if self.joint is not None else (model.names[1] if model.njoints > 1 else "")
        if not model.existJointName(name) or model.joints[model.getJointId(name)].shortname() != "JointModelPlanar":
            kind = robot.floating_base or "fixed"
            raise InvalidParameterError(
                f"RollingBase needs a planar joint (a robot loaded with floating_base='planar'); {robot.name!r} has "
                + (f"a {kind} base" if self.joint is None else f"no planar joint {name!r}")
            )
        lateral = np.zeros((2, model.nv))
        column = model.joints[model.getJointId(name)].idx_v + 1  # v_y, in the base's frame
        lateral[0, column], lateral[1, column] = 1.0, -1.0
        return _BoundRollingBase(lateral)


class _BoundRollingBase(BoundConstraint):
    """:class:`RollingBase` on one robot's base columns."""

    bounds_configurations = False

    def __init__(self, lateral: FloatArray) -> None:
        self.lateral, self.zero = lateral, np.zeros(2)

    def rows(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray]:
        return self.lateral, self.zero
