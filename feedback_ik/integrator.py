"""The feedback IK solver: a robot and a stack of tasks, run along trajectories.

The continuous-time loop of the paper (Fig. 4) is, for every task of the stack,

    e = x_d(t) - x(q),     u = law(e, de/dt),     dq/dt = M(q) u,     de/dt = dx_d/dt - J_x(q) dq/dt,

with the algebraic loop in ``de/dt`` resolved exactly by each law (:mod:`feedback_ik.laws`)
and the tasks combined by priority (:mod:`feedback_ik.stack`). :class:`FeedbackIK` composes
them; its :class:`~feedback_ik.stepper.Stepper` holds the one discretised step (see there),
which :meth:`FeedbackIK.track`, the online controller and the pose solve all run.
"""

from __future__ import annotations

import math
import numbers
import threading
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .checks import check_flag, check_instance
from .collision import CollisionAvoidance, CollisionConstraint, DistanceRecord
from .conditioning import warn_if_missed_while_held, warn_if_singular
from .constraints.base import Constraint
from .exceptions import (
    FeedbackIKError,
    FeedbackIKWarning,
    InvalidParameterError,
    MemoryBudgetError,
    NonFiniteStateError,
    ShapeMismatchError,
    SolverError,
)
from .laws import FeedbackLaw, PDSMCLaw, ProportionalLaw
from .limits import clamp_bounds, limits_by_velocity, within_velocity_limits
from .maps import JacobianTranspose, JointMap
from .memory import budget_text, memory_budget
from .poses import log3, pose_matrices, xyzquat
from .posture import Posture
from .progress import ProgressBar
from .results import TrackingResult
from .robot import Robot
from .stepper import Stepper
from .tasks.base import FrameTask, Task, VectorTask
from .tasks.joint import JointTask
from .trajectories import SampleGrid, Trajectory

FloatArray = NDArray[np.float64]

__all__ = ["FeedbackIK", "clamp_bounds", "limits_by_velocity", "track", "within_velocity_limits"]

_FINITE_CHECK_EVERY = 512  # compiled steps between checks that the state is still finite
_WINDOW_STEPS = 65_536  # steps per window of references and full logs, when not every sample is kept
# Bytes per number of a kept sample while the result is written (measured peak: 32-46 B a number
# for CSV, on the UR5 and Talos), and per body and frame of an HTML animation (1,000 B on the UR5,
# 1,780 B on Talos, whose bodies carry several geometries).
_OUTPUT_BYTES_PER_NUMBER = {"npz": 16.0, "csv": 64.0}
_HTML_BYTES_PER_BODY_FRAME = 2_000.0


TrajectoryLike = Trajectory | Mapping[Any, Trajectory | None] | Sequence[Trajectory | None]


@dataclass
class FeedbackIK:
    """A robot and a stack of tasks, with their laws and maps, composed into one solver.

    Attributes:
        robot: The robot.
        task: One task, or a list of tasks; their ``priority`` sets the stack's levels and
            their ``weight`` the balance within a level (see :mod:`feedback_ik.stack`).
        law: The law of the tasks that have none of their own; the paper's PD+SMC by default.
        joint_map: The map of the tasks that have none of their own; the Jacobian transpose
            by default.
        dt: Control period [s].
        compiled: Whether to use the compiled stage (numba, the ``fast`` extra) where it
            applies; the results are the same to round-off either way.
        posture: The null-space posture (:class:`~feedback_ik.posture.Posture`), a
            :class:`~feedback_ik.tasks.joint.JointTask` below every other level; ``"auto"``
            turns it on, toward the robot's home, when the robot has more DOF than the tasks
            have dimensions, and ``None`` turns it off.
        velocity_limits: Whether to honour the URDF's joint velocity limits: a step whose
            joint velocity exceeds one is scaled down as a whole, keeping its direction. The
            shorthand of ``constraints=[JointVelocityLimits()]``, whose limits may also be
            given per joint or scaled.
        collisions: Keep the robot clear of itself and of a scene's obstacles, as a hard
            constraint above every task (:class:`~feedback_ik.collision.CollisionAvoidance`);
            ``None`` for none. A run's result then has ``min_distance`` at every sample.
        constraints: Hard constraints above every task (:mod:`feedback_ik.constraints`), such
            as :class:`~feedback_ik.constraints.JointAccelerationLimits`,
            :class:`~feedback_ik.constraints.JointVelocityLimits` or your own
            :class:`~feedback_ik.constraints.Constraint`: a step never breaks their rows.

    Setting any of these after construction rebuilds the stepper, so nothing stays bound to
    an old value.

    Threads: solvers on one :class:`~feedback_ik.robot.Robot` may run in different threads at
    once (each has its own stepper and Pinocchio data). One solver runs one run at a time: a
    second concurrent :meth:`track` raises :class:`~feedback_ik.exceptions.SolverError`.
    """

    robot: Robot
    task: Task | Sequence[Task]
    law: FeedbackLaw = field(default_factory=PDSMCLaw)
    joint_map: JointMap = field(default_factory=JacobianTranspose)
    dt: float = 1e-3
    compiled: bool = True
    posture: Posture | str | None = "auto"
    velocity_limits: bool = False
    collisions: CollisionAvoidance | None = None
    constraints: Sequence[Constraint] = ()

    def __post_init__(self) -> None:
        self._bind()

    def __setattr__(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)
        if name in _CONFIGURATION and "stepper" in self.__dict__:
            self._bind()

    def _bind(self) -> None:
        """Build the stepper from the configuration (see the class docstring)."""
        check_instance(self.robot, Robot, "FeedbackIK robot")
        if isinstance(self.task, Task):
            given = [self.task]
        elif isinstance(self.task, Sequence) and not isinstance(self.task, str):
            given = list(self.task)
        else:
            given = []
        if not given or not all(isinstance(task, Task) for task in given):
            hint = "; call the class: PositionTask('tool')" if isinstance(self.task, type) else ""
            raise InvalidParameterError(
                f"task must be a Task or a non-empty list of Tasks, got {self.task!r:.80}{hint}"
            )
        check_instance(self.law, FeedbackLaw, "FeedbackIK law")
        check_instance(self.joint_map, JointMap, "FeedbackIK joint_map")
        check_flag(self.compiled, "FeedbackIK compiled")
        check_flag(self.velocity_limits, "FeedbackIK velocity_limits")
        posture = self.posture
        if isinstance(posture, str) and posture == "auto":
            for task in given:
                task.bind(self.robot)
            posture = Posture() if self.robot.nv > sum(task.dim for task in given) else None
        elif posture is not None and not isinstance(posture, Posture):
            raise InvalidParameterError(f"posture must be a Posture, 'auto' or None, got {posture!r}")
        tasks = list(given)
        regularization = 1e-9
        if posture is not None:
            reference = (  # None: the posture holds each run's start configuration
                None
                if posture.configuration is None
                else self.robot.check_configuration(posture.configuration, what="posture configuration")
            )
            lowest = max(task.priority for task in given) + 1
            tasks.append(
                JointTask(
                    reference,
                    priority=lowest,
                    law=ProportionalLaw(kp=posture.gain, feedforward=False, midpoint=False),
                    name="posture",
                )
            )
            regularization = posture.regularization
        object.__setattr__(self, "_stepper_arguments", (tasks, regularization))
        stepper = self.make_stepper()
        if "_running" not in self.__dict__:
            object.__setattr__(self, "_running", threading.Lock())
        object.__setattr__(self, "active_posture", posture)
        object.__setattr__(self, "tasks", tuple(given))
        object.__setattr__(self, "stepper", stepper)
        object.__setattr__(self, "dt", stepper.dt)

    def make_stepper(self) -> Stepper:
        """A new stepper of this solver's configuration, with its own Pinocchio data and run
        state (what each :class:`~feedback_ik.online.FeedbackController` runs), so that it can
        run beside :meth:`track` and other controllers of the solver."""
        tasks, regularization = self._stepper_arguments
        return Stepper(
            self.robot,
            tasks,
            self.law,
            self.joint_map,
            self.dt,
            velocity_limits=self.velocity_limits,
            compiled=self.compiled,
            regularization=regularization,
            collisions=self.collisions,
            constraints=self.constraints,
        )

    @property
    def primary_task(self) -> Task:
        """The first task given: the one whose coordinates fill a result's ``x`` and ``e``."""
        return self.tasks[0]

    @property
    def bound_law(self) -> Any:
        """The bound law of the primary task's level (its Newton iterations are reported)."""
        return self.stepper.levels[0].law

    @property
    def uses_compiled_step(self) -> bool:
        """Whether :meth:`track` runs the compiled stage (see :mod:`feedback_ik.stepper`)."""
        return self.stepper.uses_compiled_stage

    @property
    def compiled_kind(self) -> str | None:
        """Which compiled step runs (``"vector"``, ``"vector-dls"``, ``"pose"``, ``"pose-dls"``), or ``None``."""
        stage = self.stepper.compiled_stage
        return None if stage is None else stage.kind

    def _trajectories(self, trajectory: TrajectoryLike) -> dict[int, Trajectory]:
        """Trajectories by task index: one for the primary task, a mapping from tasks (or
        task names) to trajectories, or a sequence aligned with the tasks."""
        tasks = self.stepper.tasks
        if isinstance(trajectory, Trajectory):
            return {0: trajectory}
        values = list(trajectory.values()) if isinstance(trajectory, Mapping) else trajectory
        if isinstance(values, Sequence) and not isinstance(values, str):
            for value in values:
                if value is not None and not isinstance(value, Trajectory):
                    raise ShapeMismatchError(
                        f"track's trajectories must be Trajectory objects (or None), got {type(value).__name__} "
                        f"{value!r:.80}"
                    )
        if isinstance(trajectory, Mapping):
            chosen = {}
            for key, value in trajectory.items():
                matches = [i for i, task in enumerate(tasks) if task is key or task.name == key]
                if not matches:
                    names = ", ".join(task.name for task in tasks)
                    raise InvalidParameterError(f"trajectory given for {key!r}, which is not a task here ({names})")
                if value is not None:
                    chosen[matches[0]] = value
            return chosen
        if isinstance(trajectory, Sequence) and not isinstance(trajectory, str):
            if len(trajectory) > len(self.tasks):
                raise ShapeMismatchError(f"{len(trajectory)} trajectories for {len(self.tasks)} tasks")
            return {i: value for i, value in enumerate(trajectory) if value is not None}
        raise ShapeMismatchError(
            f"track needs a Trajectory, a mapping from tasks to trajectories or a list of them, got {trajectory!r}"
        )

    def track(
        self,
        trajectory: TrajectoryLike,
        q0: ArrayLike | None = None,
        progress: ProgressBar | bool | None = None,
        log_every: int = 1,
    ) -> TrackingResult:
        """Run the loop along trajectories.

        Args:
            trajectory: The primary task's reference, or references for several tasks (a
                mapping from tasks or task names, or a list aligned with the tasks). A task
                without one holds the target it meets at ``q0`` (feet stay planted). Every
                trajectory given must have the same duration.
            q0: The start configuration; the robot's home by default.
            progress: A progress bar; by default one on standard error, which draws only on
                a terminal and only for runs longer than about a second; ``False`` for none.
            log_every: Keep every ``log_every``-th sample of the run in the result, and the
                last one: for long runs at a small ``dt``. The loop still steps every ``dt``;
                the references are sampled in windows, so memory grows with the samples kept.
                The result's figures (IAE, RMS, max) are then over the samples kept.

        Returns:
            The sampled run and its metrics; ``task_errors`` holds every task's errors.

        Raises:
            ShapeMismatchError: if a trajectory does not match its task.
            InvalidParameterError: if a reference is not finite, none is given, or
                ``log_every`` is not a positive integer.
            MemoryBudgetError: if the run's logs would need more than
                :func:`~feedback_ik.memory.memory_budget` (:meth:`check_memory`).
            JointLimitError: if ``q0`` is outside the joint limits.
            NonFiniteStateError: if the state stops being finite (names the step and time).
        """
        if isinstance(log_every, bool) or not isinstance(log_every, numbers.Integral) or log_every < 1:
            raise InvalidParameterError(f"log_every must be a positive integer number of steps, got {log_every!r}")
        log_every = min(int(log_every), 2**62)  # beyond the run's length, only the first and last samples are kept
        if not self._running.acquire(blocking=False):
            raise SolverError(
                "this FeedbackIK is already running (in another thread): a solver's stepper holds one run's "
                "state, so give each thread its own FeedbackIK (they may share the Robot)"
            )
        try:
            called = time.perf_counter()
            result = self._track(trajectory, q0, progress, int(log_every))
            result.call_seconds = time.perf_counter() - called
            return result
        finally:
            self._running.release()

    def _track(
        self, trajectory: TrajectoryLike, q0: ArrayLike | None, progress: ProgressBar | bool | None, log_every: int
    ) -> TrackingResult:
        robot, stepper = self.robot, self.stepper
        q = robot.check_configuration(robot.home if q0 is None else q0, what="start configuration q0")
        chosen = self._trajectories(trajectory)
        if not chosen:
            raise InvalidParameterError("track needs at least one trajectory, to set the run's duration")
        grids = [value.sample_grid(self.dt) for value in chosen.values()]
        grid = grids[0]
        if any(not other.matches(grid) for other in grids[1:]):
            durations = ", ".join(
                f"{value.name} {other.duration:.6g} s" for value, other in zip(chosen.values(), grids, strict=True)
            )
            raise ShapeMismatchError(f"the trajectories of one run must have the same duration; got {durations}")
        self.check_memory(grid.duration, log_every)
        stepper.reset()  # a run does not depend on the runs before it
        if stepper.collisions is not None:
            stepper.collisions.recording = True  # the steps shown free, for the record's margin check
        held = stepper.held_targets(chosen, q)
        steps = grid.steps
        kept = np.arange(0, steps + 1, min(log_every, steps + 1))
        if kept[-1] != steps:
            kept = np.append(kept, steps)  # the last sample is always kept
        q_log = np.empty((kept.size, robot.nq))
        e_log = np.empty((kept.size, stepper.dim))
        # One window is the whole run when every sample is kept. Otherwise the run steps
        # through windows of at most _WINDOW_STEPS steps, each sampled and logged in full,
        # and the kept rows of each are copied out.
        window = steps if log_every == 1 else min(steps, _WINDOW_STEPS)
        q_window, e_window = q_log, e_log
        if log_every > 1:
            q_window, e_window = np.empty((window + 1, robot.nq)), np.empty((window + 1, stepper.dim))
        law = self.bound_law
        iterations_before = getattr(law, "total_iterations", 0)
        if progress is None or progress is True:
            progress = ProgressBar(steps)
        bar = progress if isinstance(progress, ProgressBar) else None
        check_every = _FINITE_CHECK_EVERY if stepper.uses_compiled_stage else 1
        loop_seconds = 0.0
        targets: list[Any] = []
        k = 0
        try:
            for first in range(0, steps, window):
                last = min(first + window, steps)  # this window steps from sample `first` to sample `last`
                targets, rates = stepper.sample(chosen, grid.window(first, last), held=held)
                if log_every == 1:
                    q_window, e_window = q_log[first : last + 1], e_log[first : last + 1]
                bound = stepper.bind(targets, rates, q_window, e_window)
                runs = bound.has_run  # many compiled steps per call, where the stage can
                start = time.perf_counter()
                taken = 0  # steps of this window taken
                try:
                    while taken < last - first:
                        k = first + taken
                        if runs:
                            reached = bound.advance(q, taken, min(last - first, taken + _FINITE_CHECK_EVERY))
                            if reached > taken:
                                taken, k = reached, first + reached - 1
                                if not np.isfinite(q).all():
                                    break
                                if bar is not None:
                                    bar.update(k)
                                continue
                        q = bound.step(q, taken)
                        taken += 1
                        if k % check_every == 0:
                            if not np.isfinite(q).all():
                                break
                            if bar is not None and k % _FINITE_CHECK_EVERY == 0:
                                bar.update(k)
                except FeedbackIKError as error:
                    raise type(error)(f"at step {k} (t = {grid.time(k):.6g} s): {error}") from error
                except np.linalg.LinAlgError as error:
                    raise NonFiniteStateError(
                        f"the loop's linear algebra failed at step {k} (t = {grid.time(k):.6g} s): {error}; the "
                        "state is probably no longer finite. Check the gains, dt and the reference."
                    ) from error
                loop_seconds += time.perf_counter() - start
                j = max(taken - 1, 0)  # the window's last step taken
                stepper.finish(q_window[: j + 1], e_window[: j + 1])
                _check_finite(q_window, e_window, q, grid, j, first)
                if log_every > 1:
                    rows = kept[(kept >= first) & (kept < last)]
                    slots = np.searchsorted(kept, rows)
                    q_log[slots] = q_window[rows - first]
                    e_log[slots] = e_window[rows - first]
        finally:
            if bar is not None:
                bar.close()
            if stepper.collisions is not None:
                stepper.collisions.recording = False
        q_log[-1] = q
        e_log[-1] = stepper.errors(q, [sampled[-1] for sampled in targets])
        if log_every > 1:
            targets, _ = stepper.sample(chosen, grid.times(kept), held=held)
        return self._result(
            trajectory, chosen, grid.times(kept), q_log, e_log, targets, loop_seconds, law, iterations_before, steps,
            log_every, kept,
        )  # fmt: skip

    def check_memory(self, duration: float, log_every: int = 1, outputs: Sequence[str] = ()) -> None:
        """Refuse a run whose logs, and the outputs written from them, would not fit in
        :func:`~feedback_ik.memory.memory_budget`, estimated before anything is allocated.

        :meth:`track` calls it for the logs; call it with ``outputs`` before a run whose result
        is then saved or exported, as ``feedback-ik track`` does for ``--save`` and ``--html``.

        Args:
            duration: The run's length [s].
            log_every: The samples kept, as in :meth:`track`.
            outputs: What is written from the result: ``"npz"`` and ``"csv"``
                (:meth:`~feedback_ik.results.TrackingResult.save`), ``"html"``
                (:func:`feedback_ik.viewer.save_html`, 30 frames a second of run time).

        Raises:
            MemoryBudgetError: with the estimate, the limit that applies and a ``log_every``
                that fits (or none, when only a longer ``dt`` or a shorter run would).
            InvalidParameterError: for an unknown output.
        """
        unknown = [kind for kind in outputs if kind not in _OUTPUT_BYTES_PER_NUMBER and kind != "html"]
        if unknown:
            raise InvalidParameterError(f"unknown outputs {unknown}; expected 'npz', 'csv' or 'html'")
        duration = float(duration)
        samples = duration / self.dt + 1.0
        windowed = min(samples, _WINDOW_STEPS + 1.0)  # one window of references and full logs
        window = 0.0 if log_every == 1 else windowed
        robot, tasks = self.robot, self.stepper.tasks
        task_columns = sum(task.dim + 2 * task.coordinate_dim for task in tasks)
        # The logs, the result's arrays and their temporaries (measured: 480 B a sample on the
        # UR5's pose run, 1,740 B on Talos's, against 784 and 2,104 here).
        per_sample = 8 * (5 * robot.nq + task_columns + 16) + 256 * len(tasks)
        saved_numbers = 1 + robot.nq + task_columns
        per_kept = per_sample + sum(_OUTPUT_BYTES_PER_NUMBER.get(kind, 0.0) for kind in outputs) * saved_numbers
        fixed = 0.0
        if "html" in outputs:  # the animation's frames, 30 a second: a pose of each body's geometries
            fixed = _HTML_BYTES_PER_BODY_FRAME * 30.0 * duration * max(robot.model.nbodies, 1)
        kept = samples / log_every + 1.0
        needed = kept * per_kept + window * per_sample + fixed
        available = memory_budget()
        if needed <= available:  # a NaN or infinite estimate is refused too
            return
        room = (available - fixed - windowed * per_sample) / per_kept - 1.0  # a log_every > 1 runs in windows
        fits = math.isfinite(room) and room > 1.0
        written = f" and the {', '.join(outputs)} written from them" if outputs else ""
        if fits:
            advice = f", or keep fewer samples (log_every = {math.ceil(samples / room)} or more)"
        else:
            advice = f", or write fewer outputs than the {', '.join(outputs)}" if outputs else ""
        raise MemoryBudgetError(
            f"a {duration:g} s run at dt = {self.dt:g} s has {samples:.3g} samples"
            + (f", {kept:.3g} of them kept (log_every = {log_every})" if log_every > 1 else "")
            + f", whose logs{written} need about {needed / 2**30:.3g} GiB, more than {budget_text()}; use a "
            f"longer dt or a shorter run{advice}"
        )

    def _result(
        self,
        trajectory: Any,
        chosen: dict[int, Trajectory],
        t: FloatArray,
        q_log: FloatArray,
        e_log: FloatArray,
        targets: list[Any],
        loop_seconds: float,
        law: Any,
        iterations_before: int,
        loop_steps: int,
        log_every: int,
        kept: FloatArray,
    ) -> TrackingResult:
        """The run's result, with the primary task's coordinates (kept out of the loop);
        ``kept`` are the steps of the samples kept."""
        robot, stepper = self.robot, self.stepper
        task = self.primary_task
        rows = stepper.rows[0]
        e = np.ascontiguousarray(e_log[:, rows])
        primary_targets = targets[0]
        orientation_error = None
        if task.kind == "pose":  # every sample's pose at once: x, and log3(R^T R_d)
            target_matrices = pose_matrices(primary_targets)
            if task.compiled_twin() == "pose":  # PoseTask's own error, e = log6(T^-1 T_d), which inverts
                x = xyzquat(task.poses_from_errors(target_matrices, e))  # type: ignore[attr-defined]
                orientation_error = e[:, 3:].copy()  # log6's angular part is log3 of T^-1 T_d's rotation
            else:
                context = stepper.context
                actual = np.empty((t.size, 4, 4))
                for index, configuration in enumerate(q_log):
                    context.update(configuration, jacobians=False)
                    actual[index] = context.transform_frame_to_world(task.frame).homogeneous  # type: ignore[attr-defined]
                x = xyzquat(actual)
                orientation_error = log3(np.matmul(actual[:, :3, :3].transpose(0, 2, 1), target_matrices[:, :3, :3]))
        elif task.rate_depends_on_state or not isinstance(task, VectorTask) or isinstance(task, JointTask):
            context = stepper.context
            x = np.empty((t.size, task.coordinate_dim))
            for index, configuration in enumerate(q_log):
                context.update(configuration, jacobians=False)  # placements only, unless the task asks
                x[index] = task.coordinates(context)
        else:
            x = task.coordinates_from_errors(np.asarray(primary_targets), e)
        x_d = task.targets_coordinates(primary_targets)
        if task.position_in_coordinates:
            position, position_d = x[:, :3], x_d[:, :3]
        else:
            position = position_d = np.zeros((t.size, 3))
        task_errors = {
            candidate.name: np.ascontiguousarray(e_log[:, span])
            for candidate, span in zip(stepper.tasks, stepper.rows, strict=True)
        }
        names = [value.name for value in chosen.values()]
        if len(self.tasks) == 1 and isinstance(task, FrameTask):
            warn_if_singular(robot, task.frame, task.kind, q_log, t, stacklevel=5)
        for candidate in self.tasks:  # the user's tasks, not the posture
            warn_if_missed_while_held(robot, candidate.name, task_errors[candidate.name], q_log, stacklevel=5)
        workspace, reach_note = None, "no reach model: the run has several tasks"
        if len(self.tasks) == 1:
            if task.position_in_coordinates and isinstance(task, FrameTask):
                workspace, reach_note = robot.reach_model(task.frame)
            else:
                reach_note = f"no reach model: a {task.kind} task's coordinates hold no position"
        result = TrackingResult(
            t=t,
            q=q_log,
            x=x,
            x_d=x_d,
            e=e,
            axis_labels=task.axis_labels,
            position=np.array(position),
            position_d=np.array(position_d),
            robot=robot.name,
            task=task.kind if len(stepper.tasks) == 1 or len(self.tasks) == 1 else "stack",
            law=self.law.name,
            joint_map=self.joint_map.name,
            trajectory=names[0] if len(names) == 1 else "+".join(names),
            dt=self.dt,
            loop_seconds=loop_seconds,
            solver_iterations=getattr(law, "total_iterations", 0) - iterations_before,
            workspace=workspace,
            reach_note=reach_note,
            orientation_error=orientation_error,
            source_robot=robot,
            task_errors=task_errors,
            loop_steps=loop_steps,
            log_every=log_every,
        )
        if stepper.collisions is not None:
            self._record_distances(result, stepper.collisions, kept)
        intervals = result.out_of_reach
        if intervals:
            spans = ", ".join(f"[{start:.4g}, {end:.4g}]" for start, end in intervals[:3])
            more = f" and {len(intervals) - 3} more" if len(intervals) > 3 else ""
            warnings.warn(
                FeedbackIKWarning(
                    f"the reference of {task.name} is out of reach for t in {spans}{more} s ({reach_note}): no "
                    f"configuration reaches it there; any method's error is at least {result.reach_lower_bound:.3g} "
                    "m s in IAE (reach_lower_bound)"
                ),
                stacklevel=4,
            )
        return result

    def _record_distances(self, result: TrackingResult, constraint: CollisionConstraint, kept: FloatArray) -> None:
        """Give ``result`` its distance record (measured when first read), and warn where a
        pair's margin was broken (the joint limits, or an obstacle faster than the arm, can
        make it impossible to keep).

        Every sample whose step the loop started in free space (every watched pair outside
        ``d_i``, shown by (C3) or by its distance) is inside no margin; every other sample is
        checked exactly, by coal, here."""
        result.distance_record = DistanceRecord(constraint, result.q, result.t)
        result.safety_distance = constraint.settings.safety_distance
        result.scene = constraint.model.scene if constraint.model.obstacles else None
        free = np.zeros(result.t.size, dtype=bool)
        for first, last in constraint.free_steps:
            free[(kept >= first) & (kept < last)] = True
        checked = np.flatnonzero(~free)
        measure = constraint  # the run is over: its data are free
        clearance = np.full(result.t.size, np.inf)
        for index in checked.tolist():
            clearance[index] = measure.clearance(result.q[index], float(result.t[index]))[1]
        broken = clearance < -MARGIN_TOLERANCE
        if broken.any():
            model = measure.model
            worst = int(np.argmin(clearance))
            pair, distance = model.closest_pair(result.q[worst], float(result.t[worst])) or (None, 0.0)
            between = "" if pair is None else f"; the closest pair then is {pair.first} and {pair.second}"
            warnings.warn(
                FeedbackIKWarning(
                    f"the collision margin ({result.safety_distance:g} m) was broken at {int(broken.sum())} samples, "
                    f"first at t = {result.t[np.argmax(broken)]:.4g} s, by up to {-clearance[worst]:.3g} m at "
                    f"t = {result.t[worst]:.4g} s{between} ({distance:.4g} m apart)"
                ),
                stacklevel=5,
            )


#: How far below the safety distance a logged sample may be before the run warns [m]: the
#: rows (C2) are linear in the step, so the distance can dip by the step's second-order term.
MARGIN_TOLERANCE = 1e-3

_CONFIGURATION = frozenset(f.name for f in fields(FeedbackIK))


def _check_finite(
    q_log: FloatArray, e_log: FloatArray, q_last: FloatArray, grid: SampleGrid, j: int, first: int
) -> None:
    """Stop with the first non-finite step of a window, rather than return NaN: its rows
    ``0 .. j`` are steps ``first .. first + j``, and ``q_last`` the state after them."""
    # A sum is finite when every entry is (a finite sum that overflows goes to the check below)
    if math.isfinite(float(np.sum(q_log[: j + 1])) + float(np.sum(e_log[: j + 1])) + float(np.sum(q_last))):
        return
    finite = np.isfinite(q_log[: j + 1]).all(axis=1) & np.isfinite(e_log[: j + 1]).all(axis=1)
    if not finite.all() or not np.isfinite(q_last).all():
        bad = first + (int(np.argmin(finite)) if not finite.all() else j + 1)
        raise NonFiniteStateError(
            f"the loop produced a non-finite state at step {bad} (t = {grid.time(bad):.6g} s); "
            "the run was stopped. Check the gains, dt and the reference."
        )


def track(
    robot: Robot,
    task: Task | Sequence[Task],
    trajectory: TrajectoryLike,
    law: FeedbackLaw | None = None,
    joint_map: JointMap | None = None,
    dt: float = 1e-3,
    q0: ArrayLike | None = None,
) -> TrackingResult:
    """Track a trajectory with feedback IK: :class:`FeedbackIK` in one call.

    Args:
        robot: The robot.
        task: The task, or the stack's tasks.
        trajectory: The reference (see :meth:`FeedbackIK.track`).
        law: The feedback law; the paper's PD+SMC by default.
        joint_map: The joint-space map; the Jacobian transpose by default.
        dt: Control period [s].
        q0: Start configuration; the robot's home by default.

    Returns:
        The run, with its metrics.
    """
    solver = FeedbackIK(
        robot=robot,
        task=task,
        law=law if law is not None else PDSMCLaw(),
        joint_map=joint_map if joint_map is not None else JacobianTranspose(),
        dt=dt,
    )
    return solver.track(trajectory, q0)
