"""Joint velocity limits: each step scaled down as a whole so that no joint outruns its limit."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..checks import check_real
from ..exceptions import InvalidParameterError, ShapeMismatchError
from .base import BoundConstraint, Constraint, FloatArray, joint_limits

if TYPE_CHECKING:
    from ..robot import Robot


class JointVelocityLimits(Constraint):
    """``|dq_i| <= v_max,i dt`` on every joint: a step whose increment would move a joint
    faster than its velocity limit is scaled down as a whole,
    ``dq <- dq / max_i(|dq_i| / (v_max,i dt))``, so that it keeps its direction (the task
    space motion slows down, it does not turn).

    Unlike a constraint of rows, it is a bound per joint on the step: every compiled stage
    carries it (its ``step_limit`` table), so it keeps a run in compiled code.
    ``FeedbackIK(..., velocity_limits=True)`` is the shorthand for
    ``constraints=[JointVelocityLimits()]``.

    Args:
        limits: ``v_max`` [rad/s or m/s]: ``None`` for the URDF's (``<limit velocity=...>``),
            one positive number for every joint, or one per joint (``nv`` numbers).
        scale: A factor in ``(0, 1]`` on the limits (0.5: half the robot's rated speed).

    Raises:
        InvalidParameterError: if a limit is not a positive finite number, or ``scale`` is not
            in ``(0, 1]``; at :meth:`bind`, if the URDF lacks a limit (naming the joint).
        ShapeMismatchError: if per-joint limits do not match the robot's ``nv`` (at :meth:`bind`).
    """

    def __init__(self, limits: float | ArrayLike | None = None, scale: float = 1.0) -> None:
        values = None if limits is None else joint_limits(limits, "joint velocity limits", "rad/s or m/s")
        factor = check_real(scale, "the velocity limits' scale", positive=True, expected="a number in (0, 1]")
        if not factor <= 1.0:
            raise InvalidParameterError(f"the velocity limits' scale must be in (0, 1], got {factor!r}")
        self.limits, self.scale = values, factor

    def __repr__(self) -> str:
        if self.limits is None:
            shown = "None"
        elif self.limits.size == 1:
            shown = repr(float(self.limits.reshape(-1)[0]))
        else:
            shown = repr(self.limits.tolist())
        return f"JointVelocityLimits({shown}, scale={self.scale!r})"

    def velocities(self, robot: Robot) -> FloatArray:
        """The limits ``v_max`` [rad/s or m/s] for ``robot``, one per joint (``nv``), scaled."""
        if self.limits is None:
            limits = np.array(robot.model.velocityLimit, dtype=float)
            bad = ~(np.isfinite(limits) & (limits > 0.0))
            if bad.any():
                names = _velocity_names(robot)
                missing = ", ".join(f"{names[i]} ({limits[i]:g})" for i in np.flatnonzero(bad)[:5])
                raise InvalidParameterError(
                    f"velocity limits need a positive, finite velocity limit on every joint of {robot.name!r}; "
                    f"the URDF gives none for {missing}: give JointVelocityLimits(limits=...) instead"
                )
        else:
            limits = self.limits.reshape(-1)
            if limits.size == 1:
                limits = np.full(robot.nv, float(limits[0]))
            if limits.shape != (robot.nv,):
                raise ShapeMismatchError(
                    f"joint velocity limits give {limits.size} values; {robot.name!r} has nv = {robot.nv} joints"
                )
        return self.scale * limits

    def bind(self, robot: Robot, dt: float) -> BoundConstraint:
        return _BoundVelocityLimits(self.velocities(robot))


class _BoundVelocityLimits(BoundConstraint):
    """:class:`JointVelocityLimits` for one robot: no rows, a bound per joint."""

    has_rows = False

    def __init__(self, velocities: FloatArray) -> None:
        self.velocity_limit = velocities

    def rows(self, q: FloatArray, t: float) -> None:
        return None


def _velocity_names(robot: Robot) -> list[str]:
    """A name for each velocity index: the joint's, with its index within a joint of several."""
    names = []
    for joint, name in zip(robot.model.joints[1:], robot.model.names[1:], strict=True):
        names += [name] if joint.nv == 1 else [f"{name}[{i}]" for i in range(joint.nv)]
    return names
