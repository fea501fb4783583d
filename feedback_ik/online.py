"""The loop one control tick at a time, for online use.

:meth:`FeedbackIK.track <feedback_ik.integrator.FeedbackIK.track>` runs a whole trajectory
known in advance. A robot's controller instead receives its set point tick by tick: at each
control period ``dt`` it has the target for now and, when it is known, the target for the
next tick, and it needs the next joint configuration. :class:`FeedbackController` runs the
solver's one :class:`~feedback_ik.stepper.Stepper`, so a run of ``step`` calls along a
trajectory's samples gives ``track``'s joint trajectory exactly::

    controller = fik.FeedbackController(solver, q0)
    for target, target_next in stream:  # one pair per control period
        q = controller.step(target, target_next)

Without ``target_next`` the target is held for the tick: no feed-forward. With a stack, the
tasks not given a target hold what they met at ``q0`` (feet stay planted).
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import InvalidParameterError, NonFiniteStateError, ShapeMismatchError, SolverError
from .integrator import FeedbackIK
from .tasks.base import Task

FloatArray = NDArray[np.float64]


class FeedbackController:
    """A :class:`~feedback_ik.integrator.FeedbackIK` solver run one control period at a time.

    Args:
        solver: The robot, tasks, laws, maps and ``dt`` [s] to run.
        q0: The start configuration; the robot's home by default.

    Attributes:
        solver: The solver.
        q: The current configuration ``q_k`` (a copy is returned by :meth:`step`).
        error: The primary task's error ``e_k`` of the last step, ``None`` before the first.
        errors: Every task's error of the last step, by task name.
        steps: How many steps were taken.

    Raises:
        JointLimitError: if ``q0`` is outside the joint limits.

    Threads: each controller has a stepper of its own (:meth:`FeedbackIK.make_stepper
    <feedback_ik.integrator.FeedbackIK.make_stepper>`: its Pinocchio data and law state), so
    controllers of one solver, and the solver's own ``track``, may run in different threads at
    once, each with the results it would have alone. One controller takes one step at a time:
    a :meth:`step` called while another thread is inside one raises
    :class:`~feedback_ik.exceptions.SolverError`. The solver's configuration is read when the
    controller is made; changing the solver later does not change the controller.
    """

    def __init__(self, solver: FeedbackIK, q0: ArrayLike | None = None) -> None:
        if not isinstance(solver, FeedbackIK):
            raise InvalidParameterError(f"FeedbackController needs a FeedbackIK solver, got {type(solver).__name__}")
        robot = solver.robot
        self.solver = solver
        self.q = robot.check_configuration(robot.home if q0 is None else q0, what="start configuration q0")
        self.error: FloatArray | None = None
        self.errors: dict[str, FloatArray] = {}
        self.steps = 0
        self._stopped: str | None = None
        stepper = solver.make_stepper()
        self._stepper = stepper
        self._stepping = threading.Lock()
        stepper.context.update(self.q)
        self._held = [task.check_target(task.current_target(stepper.context)) for task in stepper.tasks]
        stepper.reset(held=frozenset(range(1, len(stepper.tasks))))  # as track: the run does not depend on earlier ones
        self._q_log = np.empty((1, robot.nq))
        self._e_log = np.empty((1, stepper.dim))

    def _pair(self, task: Task, target: Any, target_next: Any) -> tuple[Any, FloatArray | None]:
        """The two-sample target sequence of one tick and its secant rate."""
        if isinstance(target, np.ndarray):
            targets = np.ascontiguousarray([target, target_next])
            return targets, task.target_rates(targets, self._stepper.dt)
        return [target, target_next], None

    def step(
        self, target: Any = None, target_next: Any | None = None, targets: Mapping[Any, Any] | None = None
    ) -> FloatArray:
        """Take one control period: from ``q_k`` and the targets, ``q_{k+1}``.

        Args:
            target: The primary task's reference at this tick: task coordinates of shape
                ``(coordinate_dim,)`` for a vector task, a ``pinocchio.SE3`` for a pose task;
                ``None`` holds it.
            target_next: The reference one period later, for the feed-forward (its secant
                rate); ``None`` holds ``target`` for the tick.
            targets: Targets of other tasks this tick, by task or task name: a target, or a
                ``(target, target_next)`` pair.

        Returns:
            ``q_{k+1}``, a new array.

        Raises:
            ShapeMismatchError: if a target does not match its task.
            InvalidParameterError: if a target is not finite, or names no task.
            NonFiniteStateError: if the step leaves a non-finite state. :attr:`q` and
                :attr:`error` stay those of step ``k``, and the controller is stopped:
                every later call raises too (make a new controller to go on).
        """
        if not self._stepping.acquire(blocking=False):
            raise SolverError(
                "this FeedbackController is taking a step in another thread: a controller holds one run's "
                "state, so give each thread its own controller (they may share the solver)"
            )
        try:
            return self._step(target, target_next, targets)
        finally:
            self._stepping.release()

    def _step(self, target: Any, target_next: Any | None, targets: Mapping[Any, Any] | None) -> FloatArray:
        if self._stopped is not None:
            raise NonFiniteStateError(self._stopped)
        stepper = self._stepper
        given: dict[int, tuple[Any, Any]] = {}
        if target is not None:
            given[0] = (target, target_next)
        if targets is not None and not isinstance(targets, Mapping):
            raise InvalidParameterError(
                f"targets must be a mapping from tasks (or task names) to targets, got {type(targets).__name__}"
            )
        for key, value in (targets or {}).items():
            matches = [i for i, task in enumerate(stepper.tasks) if task is key or task.name == key]
            if not matches:
                names = ", ".join(task.name for task in stepper.tasks)
                raise InvalidParameterError(f"a target was given for {key!r:.80}, which is not a task here ({names})")
            if isinstance(value, tuple) and len(value) != 2:
                raise ShapeMismatchError(
                    f"the target of {key!r} is a tuple of {len(value)}; expected a target or (target, target_next)"
                )
            given[matches[0]] = value if isinstance(value, tuple) else (value, None)
        sequences, rates = [], []
        for index, task in enumerate(stepper.tasks):
            if index in given:
                now, following = given[index]
                now = task.check_target(now, "target")
                following = now if following is None else task.check_target(following, "target_next")
                pair, rate = self._pair(task, now, following)
            else:
                pair, rate = self._pair(task, self._held[index], self._held[index])
                rate = np.zeros((1, task.dim))
            sequences.append(pair)
            rates.append(rate)
        stepper.reset_held(frozenset(i for i in range(len(stepper.tasks)) if i not in given))
        q_next = stepper.step(self.q.copy(), 0, sequences, rates, self._q_log, self._e_log)
        stepper.finish(self._q_log, self._e_log)
        errors = self._e_log[0]
        if not (np.isfinite(q_next).all() and np.isfinite(errors).all()):
            self._stopped = (
                f"step {self.steps} left a non-finite state (q = {q_next}); the controller stopped at the "
                "configuration before it. Check the gains, dt and the targets, and make a new controller."
            )
            raise NonFiniteStateError(self._stopped)
        self.error = errors[stepper.rows[0]].copy()
        self.errors = {task.name: errors[rows].copy() for task, rows in zip(stepper.tasks, stepper.rows, strict=True)}
        self.q = q_next
        self.steps += 1
        return q_next.copy()
