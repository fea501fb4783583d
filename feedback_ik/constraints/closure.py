"""A loop closure: two frames of a spanning tree held together, so that the tree is a closed chain."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidParameterError
from .base import BoundConstraint, Constraint, FloatArray

if TYPE_CHECKING:
    from ..robot import Robot

#: The closures, by the number of rows each holds.
KINDS = {"ball": 3, "weld": 6}


class LoopClosure(Constraint):
    """A closed chain as a spanning tree and a closure: ``p_a(q) = p_b(q)`` (``"ball"``, a
    spherical or, in a planar mechanism, a revolute joint that the tree cuts), and with
    ``"weld"`` ``R_a(q) = R_b(q)`` too. It is an equality above every task.

    With ``delta = p_a - p_b`` and ``r = R_a log3(R_a^T R_b)`` (the rotation from ``a`` to
    ``b``, in world axes), the step must give ``delta + (J_a - J_b) dq = 0`` and
    ``r + (J_w,b - J_w,a) dq = 0`` to first order; each is held as two rows,
    ``(J_a - J_b) dq >= -delta`` and ``-(J_a - J_b) dq >= delta``, which the step's active set
    holds as an equality. The rows include the closure's error, so a tree that starts open is
    closed at the first step (assembly). A step leaves an error of second order in the step
    (1e-9 to 1e-7 m at 1 ms), so the closure is also an equality (:attr:`is_equality`) that the
    run projects each ``q_{k+1}`` back onto by Gauss-Newton, ``q <- q (-) H^+ h``: the loop
    stays closed to round-off (1e-13 m) while the tasks track.

    Args:
        frame_a: The frame at one side of the cut.
        frame_b: The frame at the other side, that ``frame_a`` coincides with.
        kind: ``"ball"`` (3 rows: the positions) or ``"weld"`` (6: the poses).

    Raises:
        InvalidParameterError: for an unknown kind or one frame twice.
        FrameNotFoundError: for a frame the robot lacks (at :meth:`bind`).
    """

    def __init__(self, frame_a: str, frame_b: str, kind: str = "ball") -> None:
        if kind not in KINDS:
            raise InvalidParameterError(f"LoopClosure kind {kind!r}; expected one of {', '.join(KINDS)}")
        if not isinstance(frame_a, str) or not isinstance(frame_b, str) or frame_a == frame_b:
            raise InvalidParameterError(
                f"LoopClosure closes two frames, got {frame_a!r:.40} and {frame_b!r:.40}; expected two frame names"
            )
        self.frame_a, self.frame_b, self.kind = frame_a, frame_b, kind

    def __repr__(self) -> str:
        return f"LoopClosure({self.frame_a!r}, {self.frame_b!r}, kind={self.kind!r})"

    def bind(self, robot: Robot, dt: float) -> BoundConstraint:
        return _BoundClosures(robot, [self])

    @classmethod
    def bind_together(cls, constraints: Sequence[Constraint], robot: Robot, dt: float) -> BoundConstraint:
        """Several closures of one robot as one bound equality: one kinematics pass and one
        stack of rows for all of them (a Delta's five)."""
        return _BoundClosures(robot, constraints)


def robot_closures(robot: Robot) -> list[LoopClosure]:
    """The closures of a robot's loops (:attr:`~feedback_ik.robot.Robot.loops`), one
    :class:`LoopClosure` each: what every stepper of the robot holds above its tasks."""
    return [LoopClosure(frame_a, frame_b, kind) for frame_a, frame_b, kind in robot.loops]


class _BoundClosures(BoundConstraint):
    """:class:`LoopClosure` objects on their robot's thread-local Jacobians
    (:meth:`~feedback_ik.robot.Robot.thread_jacobians`), their rows stacked in order."""

    is_equality = True

    def __init__(self, robot: Robot, closures: Sequence[Any]) -> None:
        self.robot, self.model = robot, robot.model
        self.closures = [
            (robot.frame_id(closure.frame_a), robot.frame_id(closure.frame_b), KINDS[closure.kind] == 6)
            for closure in closures
        ]
        self.count = sum(KINDS[closure.kind] for closure in closures)
        # the last two configurations' (H, h): a step reads them at q_k and projects at q_{k+1},
        # and the next step (or the solve's check) reads q_{k+1} again
        self._recent: dict[bytes, tuple[FloatArray, FloatArray]] = {}

    def residual(self, q: FloatArray) -> FloatArray:
        """The closures' errors at ``q``: each ``delta`` [m], and with a weld ``r`` [rad]."""
        return self._linearised(q)[1]

    def _linearised(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(H, h)`` at ``q``, read-only (kept for the next call at the same ``q``)."""
        key = np.asarray(q, dtype=float).tobytes()
        known = self._recent.get(key)
        if known is not None:
            return known
        model, data = self.model, self.robot.thread_jacobians(q)
        jacobian, error, row = np.empty((self.count, model.nv)), np.empty(self.count), 0
        placements, frame_jacobian, world = data.oMf, pin.getFrameJacobian, pin.LOCAL_WORLD_ALIGNED
        for a, b, weld in self.closures:
            placement_a, placement_b = placements[a], placements[b]
            jacobian_a, jacobian_b = frame_jacobian(model, data, a, world), frame_jacobian(model, data, b, world)
            error[row : row + 3] = placement_a.translation - placement_b.translation
            jacobian[row : row + 3] = jacobian_a[:3] - jacobian_b[:3]
            if weld:
                rotation_a = placement_a.rotation
                error[row + 3 : row + 6] = rotation_a @ pin.log3(rotation_a.T @ placement_b.rotation)
                jacobian[row + 3 : row + 6] = jacobian_b[3:] - jacobian_a[3:]
            row += 6 if weld else 3
        jacobian.flags.writeable = error.flags.writeable = False
        if len(self._recent) >= 2:
            del self._recent[next(iter(self._recent))]
        self._recent[key] = (jacobian, error)
        return jacobian, error

    def equality(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        return self._linearised(q)

    def rows(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray]:
        jacobian, error = self._linearised(q)
        return np.vstack([jacobian, -jacobian]), np.concatenate([-error, error])
