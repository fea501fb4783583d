"""Joint-space half-spaces: ``A q <= b`` on named joints, held at every step."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..checks import real_array
from ..exceptions import InvalidParameterError, ShapeMismatchError
from .base import BoundConstraint, Constraint, FloatArray

if TYPE_CHECKING:
    from ..robot import Robot


class JointHalfSpaces(Constraint):
    """``A q <= b``: linear inequalities on the values of some joints (a coupled range, a
    keep-out wedge of two joints' space, one joint's tighter limit), held at every step.

    With ``q_s`` the values of ``joints`` at ``q_k`` and ``s = b - A q_s`` the slack, the step's
    increment obeys ``A dq_s <= s``; as rows of the step, ``-A dq_s >= -s`` on the joints'
    columns. A configuration that starts outside is brought back inside in one step, if the
    other rows allow.

    Args:
        matrix: ``A``, one row per inequality and one column per joint of ``joints``.
        bound: ``b``, one value per row [rad or m].
        joints: The joints ``A``'s columns are, by name: revolute or prismatic joints (one
            coordinate each); by default every joint of the robot's, in ``robot.joint_names``
            order (a robot whose joints all have one coordinate).

    Raises:
        InvalidParameterError: for a non-finite entry, a row of zeros, or joints that are not
            names.
        ShapeMismatchError: if ``A``, ``b`` and ``joints`` disagree in size.
    """

    def __init__(self, matrix: ArrayLike, bound: ArrayLike, joints: Sequence[str] | None = None) -> None:
        self.matrix = np.atleast_2d(real_array(matrix, "JointHalfSpaces matrix A"))
        self.bound = np.atleast_1d(real_array(bound, "JointHalfSpaces bound b"))
        if self.matrix.ndim != 2 or self.bound.ndim != 1 or self.bound.shape[0] != self.matrix.shape[0]:
            raise ShapeMismatchError(
                f"JointHalfSpaces: A is {self.matrix.shape} and b is {self.bound.shape}; expected A of shape "
                "(rows, joints) and b of shape (rows,)"
            )
        if not np.all(np.any(self.matrix != 0.0, axis=1)):
            zero = int(np.flatnonzero(~np.any(self.matrix != 0.0, axis=1))[0])
            raise InvalidParameterError(f"JointHalfSpaces: row {zero} of A is all zeros; expected a constraint")
        if joints is not None and (isinstance(joints, str) or not all(isinstance(name, str) for name in joints)):
            raise InvalidParameterError(f"JointHalfSpaces joints must be a sequence of joint names, got {joints!r:.80}")
        self.joints = None if joints is None else tuple(joints)
        if self.joints is not None and len(self.joints) != self.matrix.shape[1]:
            raise ShapeMismatchError(
                f"JointHalfSpaces: A has {self.matrix.shape[1]} columns for {len(self.joints)} joints; expected one "
                "column per joint"
            )

    def __repr__(self) -> str:
        return f"JointHalfSpaces({self.matrix.shape[0]} rows on {self.joints or 'every joint'})"

    def bind(self, robot: Robot, dt: float) -> BoundConstraint:
        model = robot.model
        names = self.joints if self.joints is not None else tuple(robot.joint_names)
        if len(names) != self.matrix.shape[1]:
            raise ShapeMismatchError(
                f"JointHalfSpaces: A has {self.matrix.shape[1]} columns; {robot.name!r} has {len(names)} joints "
                f"({', '.join(names)}): give joints= to name the columns"
            )
        q_columns, v_columns = [], []
        for name in names:
            if not model.existJointName(name):
                raise InvalidParameterError(
                    f"JointHalfSpaces: {robot.name!r} has no joint {name!r}; its joints: {', '.join(robot.joint_names)}"
                )
            joint = model.joints[model.getJointId(name)]
            if not (joint.nq == joint.nv == 1):
                raise InvalidParameterError(
                    f"JointHalfSpaces: joint {name!r} has {joint.nq} coordinates; expected a revolute or prismatic "
                    "joint with one"
                )
            q_columns.append(joint.idx_q)
            v_columns.append(joint.idx_v)
        increment = np.zeros((self.matrix.shape[0], robot.nv))
        increment[:, v_columns] = -self.matrix
        return _BoundHalfSpaces(self.matrix, self.bound, np.array(q_columns), increment)


class _BoundHalfSpaces(BoundConstraint):
    """:class:`JointHalfSpaces` on one robot's columns."""

    def __init__(self, matrix: FloatArray, bound: FloatArray, q_columns: np.ndarray, rows: FloatArray) -> None:
        self.matrix, self.bound, self.q_columns, self.increment_rows = matrix, bound, q_columns, rows

    def rows(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray]:
        slack = self.bound - self.matrix @ q[self.q_columns]
        return self.increment_rows, -slack
