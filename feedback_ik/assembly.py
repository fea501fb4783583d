"""A closed chain's configuration: its loops closed from an open guess (assembly).

A closed chain is a spanning tree and its closures (:attr:`feedback_ik.robot.Robot.loops`).
A configuration of the tree, such as a default home drawn within the joint limits, is
generally open. :func:`assembled_configuration` closes it by a few ticks of the loop with the
closures above a joint task that holds the guess: the closures' rows carry their error, so it
falls quadratically, and the joints move as little as the closure needs.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .constraints.base import bind_constraints
from .constraints.closure import robot_closures
from .exceptions import FeedbackIKError
from .integrator import FeedbackIK
from .online import FeedbackController
from .robot import Robot
from .tasks import JointTask

FloatArray = NDArray[np.float64]

__all__ = ["ASSEMBLY_TOLERANCE", "assembled_configuration", "loop_residual"]

#: How closed an assembled configuration's loops are [m, rad].
ASSEMBLY_TOLERANCE = 1e-10
_MOST_TICKS = 200


def loop_residual(robot: Robot, q: ArrayLike) -> float:
    """The largest error of the robot's loops at ``q`` (the closures' ``delta`` and ``r``)."""
    return _residual(_closures(robot), np.asarray(q, dtype=float))


def _closures(robot: Robot) -> list[Any]:
    """The robot's loop closures, bound (each with its own Pinocchio data)."""
    return list(bind_constraints(robot_closures(robot), robot, 1.0))


def _residual(closures: list[Any], q: FloatArray) -> float:
    return max((float(np.abs(bound.residual(q)).max()) for bound in closures), default=0.0)


def assembled_configuration(robot: Robot, guess: ArrayLike) -> FloatArray:
    """``guess`` with the robot's loops closed.

    Raises:
        FeedbackIKError: if the loops do not close within the joint limits from this guess
            (the closure's geometry out of reach of the tree, or a guess on the other side of a
            limit); the message gives the error left.
    """
    guess = robot.check_configuration(guess, what="assembly guess")
    closures = _closures(robot)
    if _residual(closures, guess) <= ASSEMBLY_TOLERANCE:
        return np.array(guess)
    controller = FeedbackController(FeedbackIK(robot, [JointTask(configuration=guess)], posture=None), guess)
    for _ in range(_MOST_TICKS):
        q = controller.step(guess)
        if _residual(closures, q) <= ASSEMBLY_TOLERANCE:
            return q
    raise FeedbackIKError(
        f"{robot.name}: its loops did not close from the guess within the joint limits ({_residual(closures, q):.3g} "
        "left after 200 ticks); give a home near a closed configuration"
    )
