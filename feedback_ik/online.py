"""The loop one control tick at a time, for online use.

:meth:`FeedbackIK.track <feedback_ik.integrator.FeedbackIK.track>` runs a whole trajectory
known in advance. A robot's controller instead receives its set point tick by tick: at each
control period ``dt`` it has the target for now and, when it is known, the target for the
next tick, and it needs the next joint configuration. :class:`FeedbackController` does that
with the same step as ``track`` (the same compiled step where one applies), so a run of
``step`` calls along a trajectory's samples gives ``track``'s joint trajectory exactly::

    controller = fik.FeedbackController(solver, q0)
    for target, target_next in stream:  # one pair per control period
        q = controller.step(target, target_next)

Without ``target_next`` the target is held for the tick: no feed-forward.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from . import _compiled
from .exceptions import InvalidParameterError, NonFiniteStateError, ShapeMismatchError
from .integrator import FeedbackIK
from .tasks import FRAME_JACOBIAN_REFERENCE, PoseTask

FloatArray = NDArray[np.float64]


class FeedbackController:
    """A :class:`~feedback_ik.integrator.FeedbackIK` solver run one control period at a time.

    Args:
        solver: The robot, task, law, map and ``dt`` [s] to run.
        q0: The start configuration; the robot's home by default.

    Attributes:
        solver: The solver.
        q: The current configuration ``q_k`` (a copy is returned by :meth:`step`).
        error: The task error ``e_k`` of the last step, ``None`` before the first.
        steps: How many steps were taken.

    Raises:
        JointLimitError: if ``q0`` is outside the joint limits.

    The controller shares the solver's robot data buffer and law state, so run one
    controller (or one ``track``) of a solver at a time.
    """

    def __init__(self, solver: FeedbackIK, q0: ArrayLike | None = None) -> None:
        if not isinstance(solver, FeedbackIK):
            raise InvalidParameterError(f"FeedbackController needs a FeedbackIK solver, got {type(solver).__name__}")
        robot = solver.robot
        self.solver = solver
        self.q = robot.check_configuration(robot.home if q0 is None else q0, what="start configuration q0")
        self.error: FloatArray | None = None
        self.steps = 0
        self._stopped: str | None = None
        self._kind = solver._compiled_kind()
        solver.bound_law.reset()  # as track does: the run does not depend on earlier ones
        task_dim = solver.task.dim
        if self._kind is not None:
            _compiled.warm_up(self._kind, robot.nv, task_dim)
            self._tables = solver._step_tables(self._kind)
            self._previous_jacobian = self._tables.previous_jacobian
        else:
            self._previous_jacobian = np.full((task_dim, robot.nv), np.nan)
        self._q_log = np.empty((1, robot.nq))
        self._e_log = np.empty((1, task_dim))
        self._no_piece = np.zeros((5, task_dim))

    def _checked_target(self, target: Any, what: str) -> Any:
        task = self.solver.task
        if isinstance(task, PoseTask):
            if not isinstance(target, pin.SE3):
                raise ShapeMismatchError(f"{what} of a pose task must be a pinocchio.SE3, got {type(target).__name__}")
            if not np.isfinite(target.homogeneous).all():
                raise InvalidParameterError(f"{what} is not finite: {target}")
            return target
        try:
            values = np.array(target, dtype=float)
        except (TypeError, ValueError) as error:
            raise ShapeMismatchError(
                f"{what} of a {task.kind} task must be {task.coordinate_dim} numbers "
                f"({', '.join(task.axis_labels)}), got {target!r}"
            ) from error
        if values.shape != (task.coordinate_dim,):
            raise ShapeMismatchError(
                f"{what} of a {task.kind} task must have shape ({task.coordinate_dim},) "
                f"({', '.join(task.axis_labels)}), got {values.shape}"
            )
        if not np.isfinite(values).all():
            raise InvalidParameterError(f"{what} is not finite: {values}")
        return values

    def step(self, target: Any, target_next: Any | None = None) -> FloatArray:
        """Take one control period: from ``q_k`` and the targets, ``q_{k+1}``.

        Args:
            target: The reference at this tick: task coordinates of shape
                ``(coordinate_dim,)`` for a vector task, a ``pinocchio.SE3`` for a pose task.
            target_next: The reference one period later, for the feed-forward (its secant
                rate); ``None`` holds ``target`` for the tick.

        Returns:
            ``q_{k+1}``, a new array.

        Raises:
            ShapeMismatchError: if a target does not match the task.
            InvalidParameterError: if a target is not finite.
            NonFiniteStateError: if the step leaves a non-finite state. :attr:`q` and
                :attr:`error` stay those of step ``k``, and the controller is stopped:
                every later call raises too (make a new controller to go on).
        """
        if self._stopped is not None:
            raise NonFiniteStateError(self._stopped)
        target = self._checked_target(target, "target")
        target_next = target if target_next is None else self._checked_target(target_next, "target_next")
        solver, robot = self.solver, self.solver.robot
        model, data, q = robot.model, robot.data, self.q
        jacobian_frame = pin.computeFrameJacobian(model, data, q, solver.frame_id, FRAME_JACOBIAN_REFERENCE)
        placement = pin.updateFramePlacement(model, data, solver.frame_id)
        is_pose = isinstance(solver.task, PoseTask)
        if is_pose:
            targets, rate = [target, target_next], None
        else:
            targets = np.ascontiguousarray([target, target_next])
            rate = solver.task.target_rates(targets, solver.dt)[0]
        error = self.error
        q_next = self._compiled_step(jacobian_frame, placement, targets, rate)
        if q_next is None:
            step, self.error = solver._generic_step(
                q, placement, jacobian_frame, target, target_next, rate, self._previous_jacobian
            )
            q_next = np.minimum(np.maximum(pin.integrate(model, q, step), solver._lower), solver._upper)
        if not (np.isfinite(q_next).all() and np.isfinite(self.error).all()):
            self.error = error
            self._stopped = (
                f"step {self.steps} left a non-finite state (q = {q_next}); the controller stopped at the "
                "configuration before it. Check the gains, dt and the targets, and make a new controller."
            )
            raise NonFiniteStateError(self._stopped)
        self.q = q_next
        self.steps += 1
        return q_next.copy()

    def _compiled_step(
        self, jacobian_frame: FloatArray, placement: pin.SE3, targets: Any, rate: FloatArray | None
    ) -> FloatArray | None:
        """The compiled step, if one applies and takes this step: ``q_{k+1}``, or ``None``."""
        if self._kind is None:
            return None
        solver, tables = self.solver, self._tables
        sliding = not self._kind.endswith("-dls")
        piece = solver.bound_law.piece if sliding else self._no_piece
        q = self.q.copy()  # the step may write q_{k+1} into it
        if solver.posture is not None and tables.parameters[_compiled.OWNS_CONFIGURATION] == 0.0:
            pull = solver.posture.gain * pin.difference(solver.robot.model, q, solver._posture_reference)
        else:
            pull = np.zeros(0)
        if self._kind.startswith("pose"):
            target_to_frame = targets[0].actInv(placement)
            head = (
                placement.rotation,
                pin.Jlog6(target_to_frame),
                pin.log6(target_to_frame).vector,
                pin.log6(placement.actInv(targets[1])).vector,
            )
        else:
            head = (placement.homogeneous, targets, rate.reshape(1, -1))
        taken = _compiled.STEPS[self._kind](
            jacobian_frame,
            *head,
            0,
            piece,
            tables.parameters,
            pull,
            tables.state,
            tables.scratch,
            q,
            self._q_log,
            self._e_log,
        )
        if taken == _compiled.DECLINED:
            return None
        if sliding:
            solver.bound_law.total_iterations += 1
        self.error = self._e_log[0].copy()
        if taken == _compiled.TAKEN:
            return q
        increment = tables.increment
        return np.minimum(np.maximum(pin.integrate(solver.robot.model, q, increment), solver._lower), solver._upper)
