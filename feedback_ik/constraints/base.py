"""The interface of a constraint: rows of linear inequalities on a step's joint increment.

A task asks the loop for a motion; a constraint bounds the motion the loop may take. At step
``k``, from ``q_k``, a bound constraint gives rows ``A dq >= b`` on the step's joint increment
``dq = q_{k+1} (-) q_k`` (``nv`` columns, in the tangent space). The step holds every row above
every task: it solves the stack, and where a row is broken it holds that row as an equality
and solves the stack again in what the held rows leave free (the active set of
:meth:`feedback_ik.stepper.Stepper.increment`, shared with the joint limits and the collision
rows), so that the tasks give way exactly and the priorities hold among them.

A constraint object is a specification (its limits, its frames): :meth:`Constraint.bind` makes
the :class:`BoundConstraint` that a stepper owns, with whatever it carries from step to step,
so that one constraint may serve several solvers and controllers at once.

Compiled stages do not carry constraint rows yet: a stepper with a constraint of rows takes
the numpy step, with the same results. A constraint that bounds each joint's speed instead
(:class:`~feedback_ik.constraints.JointVelocityLimits`) is carried by every stage.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import real_array
from ..exceptions import InvalidParameterError, ShapeMismatchError

if TYPE_CHECKING:
    from ..robot import Robot

FloatArray = NDArray[np.float64]


class BoundConstraint(ABC):
    """A constraint bound to one robot and one control period, owned by one stepper.

    Attributes:
        has_rows: Whether :meth:`rows` may give rows (the compiled stages take no rows: a
            stepper with such a constraint takes the numpy step).
        velocity_limit: A bound per joint on the step's speed [rad/s or m/s] (``nv``), that
            every stage carries (the step scaled down as a whole), or ``None``.
        bounds_configurations: Whether the rows bound where the robot may be: at an allowed
            ``q`` no row needs a step (``b <= 0``), so :func:`~feedback_ik.solve` can check a
            solution by them. ``False`` for rows on the motion itself (acceleration limits).
        is_equality: Whether the constraint is an equality ``h(q) = 0`` (:meth:`equality`)
            that the run projects each step's ``q_{k+1}`` back onto, so that it holds to
            round-off rather than to the second order of the step.
    """

    has_rows: bool = True
    velocity_limit: FloatArray | None = None
    bounds_configurations: bool = True
    is_equality: bool = False

    def start_run(self) -> None:  # noqa: B027 - a constraint with no state has nothing to do
        """A run (or a controller) starts, at rest."""

    @abstractmethod
    def rows(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray] | None:
        """The rows ``A dq >= b`` at ``q_k`` and time ``t`` [s], or ``None`` where none applies.

        Returns:
            ``A`` of shape ``(r, nv)`` and ``b`` of shape ``(r,)``, on the step's joint
            increment ``dq`` (not its rate).
        """

    def equality(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Where :attr:`is_equality`: ``(H, h)`` at ``q``, the equality's value ``h(q)`` and its
        derivative ``H = dh/dq`` in the tangent space (``nv`` columns), so that
        ``h(q (+) dq) = h + H dq`` to first order."""
        raise NotImplementedError(f"{type(self).__name__} is not an equality")

    def step_taken(self, q: FloatArray, dq: FloatArray) -> None:  # noqa: B027 - as start_run
        """The step from ``q`` took the increment ``dq``: a constraint with memory keeps it."""


class Constraint(ABC):
    """A hard constraint of the loop (see the module docstring): one module each under
    :mod:`feedback_ik.constraints`, given to :class:`~feedback_ik.FeedbackIK`,
    :class:`~feedback_ik.FeedbackController` (through its solver) and :func:`~feedback_ik.solve`
    as ``constraints=[...]``."""

    @abstractmethod
    def bind(self, robot: Robot, dt: float) -> BoundConstraint:
        """This constraint for ``robot`` at the control period ``dt`` [s].

        Raises:
            FeedbackIKError: if the constraint does not fit the robot (a frame it lacks, a
                limit per joint of another length).
        """

    @classmethod
    def bind_together(cls, constraints: Sequence[Constraint], robot: Robot, dt: float) -> BoundConstraint | None:
        """Several constraints of this class bound as one (a class that evaluates them in one
        kinematics pass says how), or ``None``: each binds alone (:func:`bind_constraints`)."""
        return None


def bind_constraints(constraints: Sequence[Constraint], robot: Robot, dt: float) -> tuple[BoundConstraint, ...]:
    """Every constraint bound for ``robot`` at ``dt`` [s]: those of a class that binds several
    together (:meth:`Constraint.bind_together`) as one, in the place of the first of them, and
    the others one by one, in order."""
    classes: dict[type, list[Constraint]] = {}
    for constraint in constraints:
        classes.setdefault(type(constraint), []).append(constraint)
    together = {}
    for cls, members in classes.items():
        joined = cls.bind_together(members, robot, dt) if len(members) > 1 else None
        if joined is not None:
            together[cls] = joined
    bound: list[BoundConstraint] = []
    for constraint in constraints:
        joined = together.get(type(constraint))
        if joined is None:
            bound.append(constraint.bind(robot, dt))
        elif classes[type(constraint)][0] is constraint:
            bound.append(joined)
    return tuple(bound)


def joint_limits(limits: float | ArrayLike, what: str, units: str) -> FloatArray:
    """Limits given as one positive finite number for every joint or one per joint, as an
    array, or a clear error naming ``what`` and its ``units``."""
    values = real_array(limits, what)
    if values.ndim > 1 or values.size == 0:
        raise ShapeMismatchError(f"{what} must be one number or one per joint, got shape {values.shape}")
    if not np.all(np.isfinite(values) & (values > 0.0)):
        raise InvalidParameterError(f"{what} must be positive and finite [{units}], got {values.tolist()}")
    return values
