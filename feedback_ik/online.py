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

import math
import threading
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ._compiled_run import TICK_NON_FINITE
from .exceptions import InvalidParameterError, NonFiniteStateError, ShapeMismatchError, SolverError
from .integrator import FeedbackIK
from .stepper import BoundStep
from .tasks.base import PoseTargetTask

FloatArray = NDArray[np.float64]

_SE3, _FLOAT = pin.SE3, np.dtype(np.float64)


def _is_vector(value: Any, shape: tuple[int]) -> bool:
    """Whether ``value`` is a contiguous float array of ``shape``, as the compiled vector tick
    reads it (another layout would compile the tick again, mid-run)."""
    return type(value) is np.ndarray and value.dtype == _FLOAT and value.shape == shape and value.flags.c_contiguous


class FeedbackController:
    """A :class:`~feedback_ik.integrator.FeedbackIK` solver run one control period at a time.

    Args:
        solver: The robot, tasks, laws, maps and ``dt`` [s] to run.
        q0: The start configuration; the robot's home by default.

    Attributes:
        solver: The solver.
        q: The current configuration ``q_k`` (a copy is returned by :meth:`step`).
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
        start = robot.check_configuration(robot.home if q0 is None else q0, what="start configuration q0")
        self.steps = 0
        self._stopped: str | None = None
        stepper = solver.make_stepper()
        self._stepper = stepper
        self._stepping = threading.Lock()
        # q_k, held in place: in the compiled tick's tables where the tick is one compiled call
        tick_tables = stepper.tick_tables
        self._tick_views = None if tick_tables is None else tick_tables.views
        self._q: FloatArray = np.empty(robot.nq) if self._tick_views is None else self._tick_views["q"]
        self._q[:] = start
        self._errors_pending = False  # the compiled tick left the last errors in its tables
        self._tick: Callable[[FloatArray, FloatArray], int] | None = None  # the bound step's compiled tick
        stepper.context.update(start)
        tasks = stepper.tasks
        self._held = [task.check_target(task.current_target(stepper.context)) for task in tasks]
        stepper.reset(held=frozenset(range(1, len(tasks))))  # as track: the run does not depend on earlier ones
        self._q_log = np.zeros((1, robot.nq))
        self._e_log = np.zeros((1, stepper.dim))
        self._errors_row = self._e_log[0]
        self._primary = tasks[0]
        self._pose_tick = isinstance(tasks[0], PoseTargetTask)  # the compiled tick's targets: SE3 or (m,) floats
        self._vector_shape = (tasks[0].dim,)
        self._last_errors: FloatArray | None = None  # the stacked errors of the last step taken
        # One two-sample target sequence per task, bound once and written in place each tick:
        # (target_k, target_k+1), with its secant rate where that does not depend on the state.
        self._sequences: list[Any] = []
        self._given_rates: list[FloatArray | None] = []
        self._held_rates = [np.zeros((1, task.dim)) for task in tasks]  # a held target does not move
        for task, held in zip(tasks, self._held, strict=True):
            if isinstance(held, np.ndarray):
                sequence: Any = np.ascontiguousarray([held, held])
                rate = task.target_rates(sequence, stepper.dt)
                self._given_rates.append(None if rate is None else np.array(rate, dtype=float))
            else:
                sequence = [held, held]
                self._given_rates.append(None)
            self._sequences.append(sequence)
        #: Each task's last reference given (its ``target_next``, else its ``target``), which a
        #: tick that gives it none holds; ``None`` until one is given (the task then holds the
        #: target it met at the start).
        self._last: list[Any] = [None] * len(tasks)
        self._names = {task.name: index for index, task in reversed(list(enumerate(tasks)))}
        self._every_task = frozenset(range(len(tasks)))
        self._all_but_primary = frozenset(range(1, len(tasks)))
        self._bound_held: frozenset[int] | None = None
        self._bound = self._bind(self._all_but_primary)  # the common tick: a target for the primary task

    @property
    def q(self) -> FloatArray:
        """The current configuration ``q_k``, a copy; setting it moves the controller there
        (checked as ``q0`` is)."""
        return self._q.copy()

    @q.setter
    def q(self, value: ArrayLike) -> None:
        robot = self.solver.robot
        self._q[:] = robot.check_configuration(value, what="configuration q")

    def _recorded_errors(self) -> FloatArray | None:
        """The stacked errors of the last step taken; after compiled ticks, taken from the
        tick's tables, the posture's rows written as the stepper's ``finish`` writes them."""
        if self._errors_pending:
            views = self._tick_views
            assert views is not None and self._last_errors is not None
            errors = self._last_errors
            task_errors = views["errors"]
            errors[: task_errors.size] = task_errors
            self._stepper.finish(views["errors_q"].reshape(1, -1), errors.reshape(1, -1))
            self._errors_pending = False
        return self._last_errors

    @property
    def start_targets(self) -> dict[str, Any]:
        """The target each task met at ``q0``, by task name (copies): what a task given no
        target holds until it is given one."""
        tasks = self._stepper.tasks
        return {task.name: held.copy() for task, held in zip(tasks, self._held, strict=True)}

    @property
    def error(self) -> FloatArray | None:
        """The primary task's error ``e_k`` of the last step, ``None`` before the first."""
        errors = self._recorded_errors()
        return None if errors is None else errors[self._stepper.rows[0]].copy()

    @property
    def errors(self) -> dict[str, FloatArray]:
        """Every task's error of the last step, by task name (empty before the first)."""
        errors = self._recorded_errors()
        if errors is None:
            return {}
        stepper = self._stepper
        return {task.name: errors[rows].copy() for task, rows in zip(stepper.tasks, stepper.rows, strict=True)}

    def _bind(self, held: frozenset[int]) -> BoundStep:
        """The stepper bound to the tick's sequences for this set of held tasks, made again
        only when the set changes; a held task shows its last reference, or its start target
        before it was given one, at rest."""
        stepper = self._stepper
        for index in held:
            last = self._last[index]
            target = self._held[index] if last is None else last
            self._sequences[index][0] = target
            self._sequences[index][1] = target
        rates = [self._held_rates[i] if i in held else self._given_rates[i] for i in range(len(stepper.tasks))]
        stepper.reset_held(held)
        self._bound = stepper.bind(self._sequences, rates, self._q_log, self._e_log)
        self._bound_held = held
        self._tick = None
        if self._bound.can_tick and held == self._all_but_primary:
            self._bound.warm_tick()
            self._tick = self._bound.tick
        return self._bound

    def step(
        self, target: Any = None, target_next: Any | None = None, targets: Mapping[Any, Any] | None = None
    ) -> FloatArray:
        """Take one control period: from ``q_k`` and the targets, ``q_{k+1}``.

        Args:
            target: The primary task's reference at this tick: task coordinates of shape
                ``(coordinate_dim,)`` for a vector task, a ``pinocchio.SE3`` for a pose task;
                ``None`` holds its last reference (the last tick's ``target_next``, else its
                ``target``), or, before any, the target it met at the start.
            target_next: The reference one period later, for the feed-forward (its secant
                rate); ``None`` holds ``target`` for the tick.
            targets: Targets of other tasks this tick, by task or task name: a target, or a
                ``(target, target_next)`` pair. A task given none holds its last reference.

        Returns:
            ``q_{k+1}``, a new array.

        Raises:
            ShapeMismatchError: if a target does not match its task.
            InvalidParameterError: if a target is not finite, or names no task.
            NonFiniteStateError: if the step leaves a non-finite state. :attr:`q` and
                :attr:`error` stay those of step ``k``, and the controller is stopped:
                every later call raises too (make a new controller to go on).
        """
        if not self._stepping.acquire(False):  # no wait
            raise SolverError(
                "this FeedbackController is taking a step in another thread: a controller holds one run's "
                "state, so give each thread its own controller (they may share the solver)"
            )
        try:
            if target is None:  # hold the primary task's last reference (its start, before any)
                target, target_next = self._last[0], None
            # The common tick, a target for the primary task, in one compiled call where the
            # targets are of the types it reads (BoundStep.tick); else the generic tick.
            tick = self._tick
            if tick is not None and targets is None and self._stopped is None:
                if self._pose_tick:
                    if type(target) is _SE3 and (target_next is None or type(target_next) is _SE3):
                        now = target.homogeneous
                        outcome = tick(now, now if target_next is None else target_next.homogeneous)
                        if outcome > 0:
                            self._last[0] = target if target_next is None else target_next
                            return self._ticked()
                        self._tick_left(outcome)
                else:
                    following = target if target_next is None else target_next
                    if _is_vector(target, self._vector_shape) and _is_vector(following, self._vector_shape):
                        outcome = tick(target, following)
                        if outcome > 0:
                            self._last[0] = following
                            return self._ticked()
                        self._tick_left(outcome)
            return self._step(target, target_next, targets)
        finally:
            self._stepping.release()

    def _ticked(self) -> FloatArray:
        """After a compiled tick took its step: count it; its errors are in the tick's tables."""
        self.steps += 1
        if self._last_errors is None:
            self._last_errors = np.zeros(self._stepper.dim)
        self._errors_pending = True
        return self._q.copy()

    def _tick_left(self, outcome: int) -> None:
        """After a compiled tick that did not take its step: stop on a non-finite state (the
        configuration back to ``q_k``); the generic tick takes any other."""
        if outcome == TICK_NON_FINITE:
            left = self._q.copy()
            self._q[:] = self._tick_views["q_log"][0]  # type: ignore[index]
            self._stop(left)

    def _stop(self, q_next: FloatArray) -> None:
        """Stop the controller after a step that left a non-finite state."""
        self._stopped = (
            f"step {self.steps} left a non-finite state (q = {q_next}); the controller stopped at the "
            "configuration before it. Check the gains, dt and the targets, and make a new controller."
        )
        raise NonFiniteStateError(self._stopped)

    def _step(self, target: Any, target_next: Any | None, targets: Mapping[Any, Any] | None) -> FloatArray:
        if self._stopped is not None:
            raise NonFiniteStateError(self._stopped)
        if targets is not None:
            checked, held = self._given(target, target_next, targets)
        elif target is None:
            checked, held = (), self._every_task
        else:  # the common tick: a target for the primary task
            checked, held = (self._checked(0, target, target_next),), self._all_but_primary
        bound = self._bound if held == self._bound_held else self._bind(held)
        rates = self._given_rates
        for index, _, following in checked:
            self._last[index] = following
        for index, now, following in checked:
            bound.write_targets(index, now, following)
            rate = rates[index]
            if rate is not None:
                rate[:] = self._stepper.tasks[index].target_rates(self._sequences[index], self._stepper.dt)
        q_next = bound.take(self._q.copy(), 0)
        # A sum of Python floats: NaN or infinite if any entry is (and for a state beyond 1e308)
        if not math.isfinite(sum(q_next.tolist()) + sum(self._errors_row.tolist())):
            self._stop(q_next)
        self._stepper.finish(self._q_log, self._e_log)
        self._last_errors = self._errors_row.copy()
        self._errors_pending = False
        self._q[:] = q_next
        self.steps += 1
        return q_next

    def _given(
        self, target: Any, target_next: Any | None, targets: Mapping[Any, Any]
    ) -> tuple[list[tuple[int, Any, Any]], frozenset[int]]:
        """The checked ``(task index, target, target_next)`` of a tick with ``targets`` for
        other tasks, and the set of tasks held."""
        if not isinstance(targets, Mapping):
            raise InvalidParameterError(
                f"targets must be a mapping from tasks (or task names) to targets, got {type(targets).__name__}"
            )
        given: dict[int, tuple[Any, Any]] = {}
        if target is not None:
            given[0] = (target, target_next)
        for key, value in targets.items():
            index = self._task_index(key)
            if isinstance(value, tuple) and len(value) != 2:
                raise ShapeMismatchError(
                    f"the target of {key!r} is a tuple of {len(value)}; expected a target or (target, target_next)"
                )
            given[index] = value if isinstance(value, tuple) else (value, None)
        checked = [self._checked(index, now, following) for index, (now, following) in given.items()]
        return checked, self._every_task.difference(given)

    def _checked(self, index: int, target: Any, target_next: Any | None) -> tuple[int, Any, Any]:
        """``(index, target, target_next)`` checked by task ``index``; no ``target_next`` holds
        ``target`` for the tick."""
        task = self._stepper.tasks[index]
        now = task.check_target(target, "target")
        return index, now, now if target_next is None else task.check_target(target_next, "target_next")

    def _task_index(self, key: Any) -> int:
        """The index of the task given as a task object or by its name."""
        for index, task in enumerate(self._stepper.tasks):
            if task is key:
                return index
        index = self._names.get(key) if isinstance(key, str) else None
        if index is None:
            names = ", ".join(task.name for task in self._stepper.tasks)
            raise InvalidParameterError(f"a target was given for {key!r:.80}, which is not a task here ({names})")
        return index
