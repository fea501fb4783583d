"""The one step of the loop: a robot, a stack of tasks, their laws and maps, and ``dt``.

A :class:`Stepper` is built once from a frozen configuration and then takes steps. Every
caller runs it: :meth:`FeedbackIK.track <feedback_ik.integrator.FeedbackIK.track>` along a
sampled trajectory, :class:`~feedback_ik.online.FeedbackController` one tick at a time and
:func:`~feedback_ik.solve.solve` toward a constant target. There is no second copy of the
loop body.

At step ``k``, from ``q_k``:

1. one kinematics pass (:class:`~feedback_ik.kinematics.KinematicsContext`);
2. each task's error ``e_k = x_d(t_k) - x(q_k)`` (eq. 17), its reference rate, the secant
   ``c_k = (x_d(t_{k+1}) - x_d(t_k)) / dt`` (for tasks whose error lives in a moving frame, the
   secant of the error at fixed ``q_k``), and its Jacobian ``J_x`` extrapolated to the midpoint
   of the step from the last two steps, ``(3 J_x(q_k) - J_x(q_{k-1})) / 2 + O(dt^2)``, so that
   ``x(q_{k+1}) - x(q_k) = J_x (q_{k+1} - q_k) + O(dt^3)``: the chord, not the tangent;
3. the stack's joint velocity (:mod:`feedback_ik.stack`), each level's loop solved exactly by
   its law (:mod:`feedback_ik.laws`); a joint whose step would cross a position limit is moved
   exactly onto it and held (its column of every Jacobian removed, its motion in every
   level's rate) and the stack solved again, so that the laws see the motion they get and
   the priorities hold. In the step where a joint newly stops, and the one after, the joint
   velocities change abruptly and the extrapolated midpoint Jacobian is wrong by
   ``O(dt |dq_k - dq_{k-1}|)``: those two steps take the Jacobians at the step's true midpoint
   (one more kinematics pass) and solve again;
4. the step ``dq dt``, scaled down as a whole to the velocity limits when they are on;
5. ``q_{k+1} = integrate(q_k, dq dt)`` on the configuration manifold (Pinocchio's), clamped to
   the joint position limits, which are therefore never violated.

As ``dt -> 0`` the scheme converges to the continuous loop; the tests compare it with an
RK4 integration at ``dt = 1e-5`` s.

**Compiled stage.** Where numba is installed (the ``fast`` extra), a stack of one task whose
error has a compiled twin (:meth:`~feedback_ik.tasks.base.Task.compiled_twin`), a law and map
pair that :mod:`feedback_ik._compiled` computes, and optionally the null-space posture below
it, is stepped by one compiled call. It is chosen when the stepper is built, from what each
stage declares it can do. It computes the same step as the numpy path here, which is its
test oracle, and hands a step back to it whenever it cannot take it (a joint newly stops on
a limit, and the step after; a joint that stays on its limit the PD+SMC stage holds itself,
and the law changes its linear piece in compiled code too).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from . import _compiled, _compiled_kinematics, _compiled_run, _compiled_stack
from .checks import LARGEST, RIGID_TOLERANCE, check_instance, check_real
from .collision import CollisionAvoidance
from .constraints.base import Constraint, bind_constraints
from .constraints.closure import robot_closures
from .constraints.velocity import JointVelocityLimits
from .exceptions import InvalidParameterError
from .kinematics import FRAME_JACOBIAN_REFERENCE, KinematicsContext, frame_jacobian_calls
from .laws import FeedbackLaw, LinearResolver, PDSMCLaw, RateFreeProportional, SlidingModeResolver
from .limits import within_velocity_limits
from .maps import JacobianTranspose, JointMap
from .poses import pose_matrices
from .robot import Robot
from .stack import MAX_TASKS, StackSolver, build_levels
from .tasks.base import Task
from .tasks.joint import JointTask

FloatArray = NDArray[np.float64]

_DECLINED, _TAKEN = _compiled.DECLINED, _compiled.TAKEN

#: A collision row broken by less than this [m] per step is met (round-off).
CONSTRAINT_TOLERANCE = 1e-12
#: The run projects a step's end onto the equality constraints until they hold to this [m, rad] ...
PROJECTION_TOLERANCE = 1e-13
#: ... in at most this many Gauss-Newton iterations ...
PROJECTION_ITERATIONS = 4
#: ... where they are broken by at most this [m, rad] (beyond it, the step's rows close them).
PROJECTION_REACH = 1e-4
#: The projection's damping, relative to the trace of ``H H^T`` (a rank-deficient ``H``).
PROJECTION_DAMPING = 1e-14


class _RunState:
    """What a stepper carries from step to step of a run (reset by :meth:`Stepper.reset`), and
    the one place where a step ends: integrate, clamp to the position limits, project onto the
    equality constraints, count.

    Attributes:
        held_tasks: The tasks (by index) whose targets stay constant (for the compiled stages).
        step: Steps taken since the reset (a controller's ticks count as a run's steps).
        held_at: The step whose held joints the stepper's ``_held_joints`` records.
        event_at: The last step at which a joint newly stopped on a limit.
        equalities: The bound constraints that are equalities ``h(q) = 0`` (loop closures).
    """

    __slots__ = ("equalities", "event_at", "held_at", "held_tasks", "lower", "model", "step", "upper")

    def __init__(
        self, model: pin.Model, lower: FloatArray, upper: FloatArray, equalities: tuple[Any, ...] = ()
    ) -> None:
        self.model, self.lower, self.upper, self.equalities = model, lower, upper, equalities
        self.held_tasks: frozenset[int] = frozenset()
        self.step, self.held_at, self.event_at = 0, -2, -2

    def integrate(self, q: FloatArray, dq: FloatArray) -> FloatArray:
        """End a step: ``q_{k+1} = integrate(q_k, dq)`` on the configuration manifold, clamped
        to the joint position limits, projected onto the equalities (:meth:`project`), and one
        more step counted."""
        self.step += 1
        q_next = np.minimum(np.maximum(pin.integrate(self.model, q, dq), self.lower), self.upper)
        return self.project(q_next) if self.equalities else q_next

    def project(self, q: FloatArray) -> FloatArray:
        """``q`` moved onto the equalities ``h(q) = 0`` by Gauss-Newton with the least joint
        motion, ``q <- q (-) H^+ h``, which converges quadratically from the second-order error
        that a step leaves. Where ``h`` is larger than :data:`PROJECTION_REACH` (an open chain
        that the step's rows are still closing), ``q`` is left to the rows."""
        model, lower, upper = self.model, self.lower, self.upper
        for _ in range(PROJECTION_ITERATIONS):
            parts = [bound.equality(q) for bound in self.equalities]
            value = parts[0][1] if len(parts) == 1 else np.concatenate([h for _, h in parts])
            worst = float(np.abs(value).max())
            if worst <= PROJECTION_TOLERANCE or worst > PROJECTION_REACH:
                break
            derivative = parts[0][0] if len(parts) == 1 else np.vstack([jacobian for jacobian, _ in parts])
            # the least-norm correction H^T (H H^T + eps I)^-1 h: eps leaves rows that vanish
            # (a planar mechanism's out-of-plane ones) at zero
            normal = derivative @ derivative.T
            normal[np.diag_indices_from(normal)] += PROJECTION_DAMPING * (1.0 + float(np.trace(normal)))
            correction = derivative.T @ np.linalg.solve(normal, value)
            q = np.minimum(np.maximum(pin.integrate(model, q, -correction), lower), upper)
        return q

    def after_limit_event(self) -> bool:
        """Whether a joint stopped on a limit in the step before this one (whose successor
        takes the numpy step's midpoint rule)."""
        return self.event_at == self.step - 1


class Stepper:
    """One step of the feedback loop for a stack of tasks (see the module docstring).

    Args:
        robot: The robot.
        tasks: The tasks; their ``priority`` sets the levels.
        law: The law of the tasks that have none; the paper's PD+SMC by default.
        joint_map: The map of the tasks that have none; the Jacobian transpose by default.
        dt: Control period [s].
        velocity_limits: Whether to scale each step to the URDF's joint velocity limits: the
            shorthand of ``constraints=[JointVelocityLimits()]``.
        compiled: Whether to use the compiled stage where one applies.
        regularization: ``eps`` of the stack's projectors, > 0.
        midpoint: Whether task Jacobians are extrapolated to the step's midpoint (step 2 of
            the module docstring); ``False`` takes them at ``q_k``, as a fixed-point iteration
            toward a constant target (the pose solve) wants.
        hold_limits: Whether a joint whose step would cross a position limit is moved onto
            it and held, with the stack solved again without it (step 3 of the module
            docstring); ``False`` only clamps the configuration after the step, which makes a
            fixed-point iteration a projected Newton method (the pose solve's).
        collisions: Keep the robot clear of itself and of a scene's obstacles, as a hard
            constraint above every task (:mod:`feedback_ik.collision`); ``None`` for none.
        constraints: Hard constraints above every task (:mod:`feedback_ik.constraints`), each
            bound here for this stepper.

    The configuration is frozen: a stepper's attributes cannot be set after it is built
    (build a new one; :class:`~feedback_ik.integrator.FeedbackIK` does so when one of its
    fields changes).

    Raises:
        InvalidParameterError: for a bad ``dt``, an empty task list or a bad velocity limit.
        FrameNotFoundError: if a task names a frame the robot does not have.
    """

    def __init__(
        self,
        robot: Robot,
        tasks: Sequence[Task],
        law: FeedbackLaw | None = None,
        joint_map: JointMap | None = None,
        dt: float = 1e-3,
        *,
        velocity_limits: bool = False,
        compiled: bool = True,
        regularization: float = 1e-9,
        midpoint: bool = True,
        hold_limits: bool = True,
        collisions: CollisionAvoidance | None = None,
        constraints: Sequence[Constraint] = (),
    ) -> None:
        dt = check_real(dt, "dt", positive=True, expected="a positive number of seconds")
        tasks = tuple(tasks)
        if not tasks:
            raise InvalidParameterError("a stepper needs at least one task")
        if len(tasks) > MAX_TASKS:
            raise InvalidParameterError(
                f"a stack of {len(tasks)} tasks: at most {MAX_TASKS}; put the targets of one frame into one task"
            )
        if robot.nv == 0:
            raise InvalidParameterError(
                f"robot {robot.name!r} has no movable joint (nv = 0): there is nothing for the loop to move"
            )
        for task in tasks:
            if not isinstance(task, Task):
                raise InvalidParameterError(
                    f"tasks must be feedback_ik Task objects, got {type(task).__name__}: {task!r}"
                )
            task.bind(robot)
        named: dict[str, int] = {}
        for index, task in enumerate(tasks):
            if task.name in named:
                raise InvalidParameterError(
                    f"tasks {named[task.name]} and {index} are both named {task.name!r}: reports and the "
                    "controller's errors are by task name; give one a name of its own (name=...)"
                    + (" or pass each task once" if tasks[named[task.name]] is task else "")
                )
            named[task.name] = index
        set_ = object.__setattr__
        set_(self, "robot", robot)
        set_(self, "tasks", tasks)
        set_(self, "dt", float(dt))
        set_(self, "midpoint", bool(midpoint))
        set_(self, "hold_limits", bool(hold_limits))
        if collisions is not None:
            check_instance(collisions, CollisionAvoidance, "collisions")
        if isinstance(constraints, Constraint) or not isinstance(constraints, Sequence):
            constraints = [constraints]  # type: ignore[list-item]
        for constraint in constraints:
            if not isinstance(constraint, Constraint):
                raise InvalidParameterError(
                    f"constraints must be feedback_ik Constraint objects, got {type(constraint).__name__}: "
                    f"{constraint!r:.80}"
                )
        # A closed chain's loops come first, above everything the user gives.
        constraints = [*robot_closures(robot), *constraints]
        if velocity_limits:  # the shorthand of JointVelocityLimits()
            constraints = [*constraints, JointVelocityLimits()]
        if collisions is not None:  # the shorthand of constraints=[collisions]
            constraints = [*constraints, collisions]
        bound = bind_constraints(constraints, robot, float(dt))
        guards = [constraint for constraint in bound if getattr(constraint, "guards_collisions", False)]
        if len(guards) > 1:
            raise InvalidParameterError(
                f"collision avoidance was given {len(guards)} times (in collisions= and constraints=); "
                "give one CollisionAvoidance, with every obstacle in its scene"
            )
        set_(self, "collisions", guards[0] if guards else None)
        bound = tuple(constraint for constraint in bound if not getattr(constraint, "guards_collisions", False))
        # the constraints of rows; those that bound each joint's speed go to every stage's step limit
        set_(self, "constraints", tuple(constraint for constraint in bound if constraint.has_rows))
        speeds = [constraint.velocity_limit for constraint in bound if constraint.velocity_limit is not None]
        set_(self, "levels", build_levels(tasks, law or PDSMCLaw(), joint_map or JacobianTranspose(), float(dt)))
        set_(self, "stack", StackSolver(self.levels, regularization))
        set_(self, "dim", sum(task.dim for task in tasks))
        frames = {frame for task in tasks for frame in task.frames}
        set_(self, "context", KinematicsContext(robot, frames, any(task.needs_center_of_mass for task in tasks)))
        model = robot.model
        limits = robot.joint_limits
        set_(self, "lower", limits.lower)
        set_(self, "upper", limits.upper)
        set_(self, "limits_table", limits.by_velocity)
        set_(self, "limited_joints", limits.limited)
        set_(self, "velocity_limit", np.minimum.reduce(speeds) if speeds else None)
        # Rows of each task in the stacked error log, in the order of `tasks`.
        rows, row = [], 0
        for task in tasks:
            rows.append(slice(row, row + task.dim))
            row += task.dim
        set_(self, "rows", tuple(rows))
        position = {id(task): index for index, task in enumerate(tasks)}
        set_(self, "_level_members", [[position[id(task)] for task in level.tasks] for level in self.levels])
        set_(self, "_held_joints", np.zeros(model.nv, dtype=bool))  # held on a limit in the last step
        set_(self, "_demanded", np.zeros(model.nv))  # what the active collision rows demand of the step
        set_(self, "_escape", np.zeros(1, dtype=bool))  # whether one of them demands an escape (b > 0)
        equalities = tuple(constraint for constraint in self.constraints if constraint.is_equality)
        set_(self, "_run", _RunState(model, self.lower, self.upper, equalities))
        set_(self, "_previous", [np.full((task.dim, model.nv), np.nan) for task in tasks])
        stage: _CompiledStage | _CompiledStack | None = None
        if compiled and _compiled.AVAILABLE and not self.constraints:  # the compiled stages have no rows of theirs
            stage = _CompiledStage.build(self) or _CompiledStack.build(self)
            if isinstance(stage, _CompiledStage):
                # The steps the one-task stage declines go to the numpy step: one midpoint memory
                self._previous[0] = stage.tables.previous_jacobian
        set_(self, "compiled_stage", stage)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"a Stepper is frozen: build a new one to change {name!r}")

    @property
    def tick_tables(self) -> _compiled_run.TickTables | None:
        """The compiled stage's online-tick tables, where a tick can be one compiled call."""
        return getattr(self.compiled_stage, "tick_tables", None)

    @property
    def uses_compiled_stage(self) -> bool:
        """Whether steps go through the compiled stage."""
        return self.compiled_stage is not None

    def reset(self, held: frozenset[int] = frozenset()) -> None:
        """Start a run: the laws forget their warm start and the midpoint rule its last
        Jacobian, so that a run does not depend on the runs before it.

        Args:
            held: The tasks (by index) whose targets stay where the run starts.
        """
        for level in self.levels:
            level.law.reset()
        for previous in self._previous:
            previous[:] = np.nan
        forget = getattr(self.compiled_stage, "reset", None)  # a stage with counts of its own
        if forget is not None:
            forget()
        self._held_joints[:] = False
        self._run.held_at = self._run.event_at = -2
        self._run.step = 0
        if self.collisions is not None:
            self.collisions.start_run()
        for constraint in self.constraints:
            constraint.start_run()
        self.reset_held(held)

    def reset_held(self, held: frozenset[int]) -> None:
        """Say which tasks (by index) hold a constant target in the steps to come."""
        self._run.held_tasks = held

    def held_targets(self, trajectories: dict[int, Any], q0: FloatArray) -> dict[int, Any]:
        """The targets of the tasks without a trajectory: each holds the target it meets at
        ``q0`` (:meth:`~feedback_ik.tasks.base.Task.current_target`) for the whole run.

        Args:
            trajectories: A trajectory per task index.
            q0: The start configuration.

        Returns:
            The held target of each task (by index) that has no trajectory.
        """
        self.context.update(q0)
        return {
            index: task.check_target(task.current_target(self.context), f"held target of {task.name}")
            for index, task in enumerate(self.tasks)
            if trajectories.get(index) is None
        }

    def sample(
        self,
        trajectories: dict[int, Any],
        t: FloatArray,
        q0: FloatArray | None = None,
        held: dict[int, Any] | None = None,
    ) -> tuple[list[Sequence[Any]], list[FloatArray | None]]:
        """Every task's targets at the times ``t`` and their state-free secant rates.

        Args:
            trajectories: A trajectory per task index; a task without one holds the target
                it meets at ``q0`` (:meth:`held_targets`).
            t: The sample times [s]: the whole run, or a window of it.
            q0: The start configuration, for the held targets.
            held: The held targets, when a window of a run is sampled (instead of ``q0``).
        """
        if held is None:
            if q0 is None:
                raise InvalidParameterError("sample needs the start configuration q0 or the held targets")
            held = self.held_targets(trajectories, q0)
        targets, rates = [], []
        for index, task in enumerate(self.tasks):
            if index in held:
                target = held[index]
                sampled: Sequence[Any] = (
                    [target] * t.size if isinstance(target, pin.SE3) else np.tile(target, (t.size, 1))
                )
                rate = np.zeros((max(t.size - 1, 0), task.dim))  # a held target does not move
            else:
                sampled = task.sample(trajectories[index], t)
                rate = task.target_rates(sampled, self.dt)
            targets.append(sampled)
            rates.append(rate)
        self.reset_held(frozenset(held))
        return targets, rates

    def finish(self, q_log: FloatArray, e_log: FloatArray) -> None:
        """Complete the logs of the steps taken (rows ``0 .. len(q_log) - 1``): the compiled
        stage leaves the posture's error rows to be written here, out of the loop."""
        if self.compiled_stage is not None:
            self.compiled_stage.finish(q_log, e_log)

    def errors(self, q: FloatArray, targets: Sequence[Any]) -> FloatArray:
        """Every task's error at ``q`` against one target each, stacked in task order."""
        self.context.update(q)
        return np.concatenate(
            [task.error(self.context, target) for task, target in zip(self.tasks, targets, strict=True)]
        )

    def step(
        self,
        q: FloatArray,
        k: int,
        targets: Sequence[Sequence[Any]],
        rates: Sequence[FloatArray | None],
        q_log: FloatArray,
        e_log: FloatArray,
    ) -> FloatArray:
        """Take step ``k`` once: :meth:`bind`, then :meth:`BoundStep.take`. A loop binds once
        and takes its steps from the bound step instead.

        Args:
            q: ``q_k``; the compiled stage may write ``q_{k+1}`` into it.
            k: The step: targets ``[k]`` and ``[k + 1]`` are used.
            targets: Each task's sampled targets.
            rates: Each task's secant rates ``(N - 1, dim)``, or ``None`` where they depend on
                the state.
            q_log, e_log: Row ``k`` receives ``q_k`` and the stacked errors.

        Returns:
            ``q_{k+1}`` (``q`` itself when the compiled stage integrated in place).
        """
        return self.bind(targets, rates, q_log, e_log).take(q, k)

    def bind(
        self,
        targets: Sequence[Sequence[Any]],
        rates: Sequence[FloatArray | None],
        q_log: FloatArray,
        e_log: FloatArray,
    ) -> BoundStep:
        """This stepper bound to one run's targets, rates and logs: the object a loop calls at
        every step (:class:`BoundStep`). Everything constant over the run is bound once here.

        The sequences are held, not copied: the online tick writes each tick's targets into
        them through :meth:`BoundStep.write_targets` and steps on."""
        stage = self.compiled_stage
        if stage is None:
            return BoundStep(self, targets, rates, q_log, e_log)
        if self.collisions is None:
            return stage.bind(targets, rates, q_log, e_log)
        return _GuardedStep(self, targets, rates, q_log, e_log)

    def increment(
        self,
        q: FloatArray,
        k: int,
        targets: Sequence[Sequence[Any]],
        rates: Sequence[FloatArray | None],
        errors_out: FloatArray,
    ) -> FloatArray:
        """The numpy step: the joint increment ``dq dt`` at ``q_k`` (steps 1-4 of the module
        docstring), with the stacked errors written to ``errors_out``. Any task, law and map."""
        context, dt = self.context, self.dt
        context.update(q)
        jacobians, errors, level_rates = [], [], []
        for level, members in zip(self.levels, self._level_members, strict=True):
            level_jacobian = np.empty((level.dim, self.robot.nv))
            level_error = np.empty(level.dim)
            level_rate = np.empty(level.dim)
            for task, rows, index in zip(level.tasks, level.slices, members, strict=True):
                target, target_next = targets[index][k], targets[index][k + 1]
                jacobian_now = task.jacobian(context, target)
                previous = self._previous[index]
                if self.midpoint:
                    jacobian = jacobian_now if math.isnan(previous[0, 0]) else 1.5 * jacobian_now - 0.5 * previous
                    previous[:] = jacobian_now
                else:
                    jacobian = jacobian_now
                e = task.error(context, target)
                errors_out[self.rows[index]] = e
                rate = rates[index]
                c = task.reference_rate(context, target, target_next, dt) if rate is None else rate[k]
                level_jacobian[rows] = jacobian
                level_error[rows] = e
                level_rate[rows] = c
            if level.weighted:
                level_jacobian *= level.scales[:, None]
                level_error *= level.scales
                level_rate *= level.scales
            jacobians.append(level_jacobian)
            errors.append(level_error)
            level_rates.append(level_rate)
        # A joint whose step would cross a position limit is moved exactly onto it and held
        # there: it leaves every Jacobian, and every level's rate sees its fixed motion, so the
        # priorities hold through the limit (clamping after the fact would break them).
        constraint = self._constraint_rows(q, self._run.step * dt)
        step, stopped = self._limited_velocity(q, jacobians, errors, level_rates, constraint)
        if not np.isfinite(step).all():
            return step  # the loop stops on it and names the step
        run = self._run
        now = run.step
        held_before = self._held_joints if run.held_at == now - 1 else False
        event = stopped is not None and bool((stopped & ~held_before).any())
        if self.midpoint and (event or run.event_at == now - 1):
            # A joint stopped on its limit in this step or the one before: the joint velocities
            # changed abruptly, so the Jacobians extrapolated from the last two steps miss the
            # step's midpoint. Take them at the midpoint itself and solve again (the errors and
            # rates stay those of q_k).
            context.update(pin.integrate(self.robot.model, q, 0.5 * step))
            jacobians = [
                np.vstack(
                    [
                        targeted.jacobian(context, targets[index][k])
                        for targeted, index in zip(level.tasks, members, strict=True)
                    ]
                )
                * level.scales[:, None]
                for level, members in zip(self.levels, self._level_members, strict=True)
            ]
            step, stopped = self._limited_velocity(q, jacobians, errors, level_rates, constraint)
        self._held_joints[:] = False if stopped is None else stopped
        run.held_at = now
        if event:
            run.event_at = now
        guarded = self.collisions is not None and self.collisions.active > 0
        if self.velocity_limit is not None and not guarded:
            step = within_velocity_limits(step, self.velocity_limit * dt)
        if guarded:
            assert self.collisions is not None
            # With a pair within d_i, the speed limit scales the step as a whole, which keeps the
            # priorities and every row that allows an approach (b <= 0: a share of the step
            # approaches less). A row that demands an escape (b > 0, from an obstacle closing
            # in) would get only its share: the part of the step that the active rows demand is
            # put back in full, which meets them exactly again (the tasks' part lies in their
            # null space).
            limit = (self.velocity_limit if self.velocity_limit is not None else self.collisions.joint_speeds) * dt
            scaled = within_velocity_limits(step, limit)
            if self._escape[0] and scaled is not step:
                share = float(np.linalg.norm(scaled)) / float(np.linalg.norm(step))
                scaled = scaled + (1.0 - share) * self._demanded
            step = self.collisions.safe_step(q, scaled, run.step * dt, dt)
        for bound in self.constraints:
            bound.step_taken(q, step)
        return step

    def _constraint_rows(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray, int] | None:
        """The equality constraints' rows, the collision rows and every other constraint's rows
        at ``q`` and ``t``, stacked as ``(A, b, equalities)`` with ``A dq >= b dt`` (the
        collision rows' form), the first ``equalities`` rows held as ``A dq = b dt`` (an
        equality's ``H dq = -h``), or ``None`` for none."""
        dt = self.dt
        equal, parts = 0, []
        for bound in self.constraints:
            if bound.is_equality:
                derivative, value = bound.equality(q)
                parts.append((np.asarray(derivative, dtype=float), -np.asarray(value, dtype=float) / dt))
                equal += len(value)
        if self.collisions is not None:
            rows = self.collisions.rows(q, t)
            if rows is not None:
                parts.append(rows)
        for bound in self.constraints:
            rows = None if bound.is_equality else bound.rows(q, t)
            if rows is not None:
                matrix, lower = rows
                parts.append((np.asarray(matrix, dtype=float), np.asarray(lower, dtype=float) / dt))
        if not parts:
            return None
        if len(parts) == 1:
            return parts[0][0], parts[0][1], equal
        return np.vstack([rows for rows, _ in parts]), np.concatenate([lower for _, lower in parts]), equal

    def _limited_velocity(
        self,
        q: FloatArray,
        jacobians: list[FloatArray],
        errors: list[FloatArray],
        level_rates: list[FloatArray],
        constraint: tuple[FloatArray, FloatArray, int] | None = None,
    ) -> tuple[FloatArray, NDArray[np.bool_] | None]:
        """The stack's step ``dq dt`` within the joint limits and the collision rows, and which
        joints it holds on a limit (``None`` for none).

        An active set, grown until the step breaks nothing: a joint whose step would cross a
        limit is held on it, and a collision row ``a dq >= b dt`` (C2 of
        :mod:`feedback_ik.collision`) that the step breaks is held as an equality. With the
        held joints' motion ``f`` and the active rows ``A`` (their held joints' columns ``A_F``
        zeroed), the step is ``dq = f + A_F^+ (b dt - A f) + P_0 (stack)``, where
        ``P_0 = F - A_F^+ A_F`` is what the active rows leave free; every level's rate sees
        the fixed part, so the tasks give way exactly (see :mod:`feedback_ik.stack`). The
        equality rows (loop closures) are active from the start."""
        dt = self.dt
        self._demanded[:] = 0.0
        self._escape[0] = False
        if not self.hold_limits and constraint is None:
            return self.stack.velocity(jacobians, errors, level_rates, None) * dt, None
        nv = self.robot.nv
        limited = self.limited_joints
        free: FloatArray | None = None
        fixed = np.zeros(nv)
        velocity_index, configuration_index = limited.velocity_index, limited.configuration_index
        rows, bounds = (None, None) if constraint is None else (constraint[0], constraint[1] * dt)
        equal = 0 if constraint is None else constraint[2]
        active: list[int] = list(range(equal))
        while True:
            base, top = fixed, None
            if active:
                assert rows is not None and bounds is not None
                held_rows = rows[active] if free is None else rows[active] * free
                pseudo_inverse = np.linalg.pinv(held_rows, rcond=1e-6)
                base = fixed + pseudo_inverse @ (bounds[active] - rows[active] @ fixed)
                top = (np.eye(nv) if free is None else np.diag(free)) - pseudo_inverse @ held_rows
            rates_now = level_rates
            if free is not None or active:
                base_rate = base / dt
                rates_now = [c - np.dot(j, base_rate) for c, j in zip(level_rates, jacobians, strict=True)]
            step = self.stack.velocity(jacobians, errors, rates_now, free, top) * dt
            if free is not None:
                step = step * free
            step = step + base
            self._demanded[:] = base - fixed
            self._escape[0] = len(active) > equal and bool((bounds[active[equal:]] > 0.0).any())
            if self.hold_limits:
                reached = q[configuration_index] + step[velocity_index]
                below, above = reached < limited.lower, reached > limited.upper
                if free is not None:  # a joint already fixed on its limit stays as it is
                    still_free = free[velocity_index] > 0.0
                    below, above = below & still_free, above & still_free
                if True in below.tolist() or True in above.tolist():
                    if free is None:
                        free = np.ones(nv)
                    crossing = velocity_index[below | above]
                    bound = np.where(below, limited.lower, limited.upper)[below | above]
                    fixed[crossing] = bound - q[configuration_index[below | above]]
                    free[crossing] = 0.0
                    continue
            if rows is not None and bounds is not None and len(active) < rows.shape[0]:
                slack = rows @ step - bounds
                slack[active] = np.inf
                worst = int(np.argmin(slack))
                if slack[worst] < -CONSTRAINT_TOLERANCE:
                    active.append(worst)
                    continue
            break
        return step, None if free is None else free == 0.0


class BoundStep:
    """A :class:`Stepper` bound to one run's targets, rates and logs (:meth:`Stepper.bind`):
    what a loop calls at every step. This class is the numpy step, the reference of every
    compiled stage; a compiled stage's bound step derives from it and hands it each step that
    it declines.

    Args:
        stepper: The stepper.
        targets: Each task's sampled targets, held (not copied).
        rates: Each task's secant rates ``(N - 1, dim)``, or ``None`` where they depend on the state.
        q_log, e_log: Row ``k`` of each receives ``q_k`` and the stacked errors ``e_k``.
        stage: The compiled stage whose step this is; the stepper's by default.
    """

    def __init__(
        self,
        stepper: Stepper,
        targets: Sequence[Sequence[Any]],
        rates: Sequence[FloatArray | None],
        q_log: FloatArray,
        e_log: FloatArray,
        stage: Any = None,
    ) -> None:
        self.stepper, self.targets, self.rates, self.q_log, self.e_log = stepper, targets, rates, q_log, e_log
        self.stage = stepper.compiled_stage if stage is None else stage
        self.run = stepper._run
        self._bind()

    def _bind(self) -> None:
        """Bind what a step needs beyond the run's sequences (a compiled stage's tables)."""

    def step(self, q: FloatArray, k: int) -> FloatArray:
        """Take step ``k``: log ``q_k`` and ``e_k``, and return ``q_{k+1}``.

        Args:
            q: ``q_k``; a compiled stage may write ``q_{k+1}`` into it.
            k: The step: targets ``[k]`` and ``[k + 1]`` are used.

        Returns:
            ``q_{k+1}`` (``q`` itself when a compiled stage integrated in place).
        """
        dq = self.stepper.increment(q, k, self.targets, self.rates, self.e_log[k])
        self.q_log[k] = q
        return self.run.integrate(q, dq)

    def advance(self, q: FloatArray, first: int, last: int) -> int:
        """Take steps ``first .. last - 1`` in one compiled call, ``q`` updated in place, up to
        the first step the compiled stage declines.

        Returns:
            The first step not taken, for :meth:`step` to take: ``first`` here, since the
            numpy step has no compiled run.
        """
        return first

    #: Whether :meth:`advance` can take steps (a compiled run); dispatch on it, not on the class.
    has_run = False

    #: Whether :meth:`tick` can take an online tick in one compiled call.
    can_tick = False

    def tick(self, now: FloatArray, following: FloatArray) -> int:
        """An online tick of the primary task in one compiled call, where :attr:`can_tick`:
        its targets of steps 0 and 1 (``4 x 4`` poses or ``(m,)`` coordinates), checked,
        and step 0 from the tick's configuration (:class:`~feedback_ik._compiled_run.TickTables`).

        Returns:
            A ``TICK_*`` outcome of :mod:`feedback_ik._compiled_run`; on any but a step
            taken, the caller takes the tick by :meth:`write_targets` and :meth:`take`.
        """
        return _compiled_run.TICK_DECLINED

    def take(self, q: FloatArray, k: int) -> FloatArray:
        """Take step ``k`` by the fastest way that can: :meth:`advance` over one step, else
        :meth:`step`. Returns ``q_{k+1}`` (``q`` itself when it was updated in place)."""
        if self.advance(q, k, k + 1) == k + 1:
            return q
        return self.step(q, k)

    def write_targets(self, index: int, now: Any, following: Any) -> None:
        """Write task ``index``'s targets of steps 0 and 1 into the bound sequences, in place:
        the online tick binds a two-sample sequence per task once and writes each tick's
        targets into it. A stage that keeps its own copy of them (the compiled run's ``4 x 4``
        poses) writes that too."""
        sequence = self.targets[index]
        sequence[0] = now
        sequence[1] = following


class _GuardedStep(BoundStep):
    """A compiled stage's bound step under collision avoidance: the compiled stages have no
    collision rows (C2 of :mod:`feedback_ik.collision`), so they take the steps where no pair
    is within ``d_i`` (free space), and the numpy step, with the rows, the others. A compiled
    run is bounded by the travel that (C3) proves free, and proved again where it runs out."""

    def _bind(self) -> None:
        stepper, stage = self.stepper, self.stage
        assert stage is not None
        compiled = stage.bind(self.targets, self.rates, self.q_log, self.e_log)
        self.compiled = compiled
        self.collisions = stepper.collisions
        self.slack = getattr(stage, "travel_slack", None)
        self.moved = getattr(stage, "travel_moved", None)
        self.weights = None if self.collisions is None else self.collisions.travel_weights
        self.proven = -1  # the run's step up to which the last proof's travel was counted
        self.near = False  # whether the last attempt found a pair within d_i
        self.has_run = compiled.has_run and self.slack is not None and self.weights is not None

    def step(self, q: FloatArray, k: int) -> FloatArray:
        collisions, run = self.collisions, self.run
        assert collisions is not None
        if collisions.near(q, run.step * self.stepper.dt):
            return super().step(q, k)
        collisions.mark_free(run.step, run.step + 1)
        return self.compiled.step(q, k)

    def advance(self, q: FloatArray, first: int, last: int) -> int:
        # Free space at q_first, and as many steps as (C3) proves stay in it, proved again
        # where the proof runs out; the proof of the last call holds on while no other step
        # has been taken since. Near an obstacle, the step's own distances (near(), kept for
        # its rows) say when free space is back.
        slack, moved, weights, collisions, run = self.slack, self.moved, self.weights, self.collisions, self.run
        if not self.has_run or slack is None or moved is None or weights is None or collisions is None:
            return first
        dt, compiled = self.stepper.dt, self.compiled
        reached = first
        while reached < last:
            if self.proven != run.step:
                t = run.step * dt
                if self.near and collisions.near(q, t):
                    return reached  # still within d_i: the numpy step with the rows
                free = collisions.free_travel(q, t)
                self.near = free is None
                if free is None:
                    return reached
                slack[:] = free
                moved[:] = 0.0
            start = run.step
            taken = compiled.advance(q, reached, last)
            collisions.mark_free(start, run.step)
            self.proven = run.step
            if taken == reached:
                return reached  # the compiled step declined: the numpy step takes it
            reached = taken
            if reached < last:
                if not _compiled_run.travel_spent(weights, slack, moved):
                    return reached  # declined, not out of proof
                self.proven = -1
        return reached

    def write_targets(self, index: int, now: Any, following: Any) -> None:
        self.compiled.write_targets(index, now, following)


class _CompiledStage:
    """The compiled step of :mod:`feedback_ik._compiled` for a one-task stack (and the
    posture below it), with its tables. Built only when every stage declares it can."""

    def __init__(self, stepper: Stepper, kind: str, posture: JointTask | None, posture_gain: float) -> None:
        self.stepper = stepper
        self.kind = kind
        self.function = _compiled.STEPS.get(kind)
        self.pose = kind.startswith("pose")
        self.sliding = not kind.endswith("-dls")
        task = stepper.tasks[0]
        self.task = task
        self.task_dim = task.dim
        self.posture = posture
        self.posture_gain = posture_gain
        robot = stepper.robot
        model = robot.model
        self.frame_id = robot.frame_id(task.frame)
        self.owns_configuration = _compiled_kinematics.plain_vector(model)
        level = stepper.levels[0]
        c = _compiled
        scalars = {c.DT: stepper.dt}
        if posture is not None:
            scalars[c.POSTURE_GAIN] = posture_gain
            scalars[c.REGULARIZATION] = stepper.stack.regularization
        # The compiled PD+SMC step holds a joint that was held on its limit in the step before
        # (_compiled._held_resolve), rather than declining the step.
        scalars[c.HOLD_LIMITS] = 1.0 if self.sliding and kind != "pose-lm" and stepper.hold_limits else 0.0
        if kind == "pose-lm":
            self.step_gain = level.law.uniform_gain * stepper.dt
            self.lm = level.joint_map
            self.increment = np.empty(model.nv)
        elif not self.sliding:
            scalars[c.KP], scalars[c.KD], scalars[c.FEEDFORWARD] = level.law.uniform_gains
            scalars[c.MAX_DAMPING] = level.joint_map.max_damping
            scalars[c.THRESHOLD] = level.joint_map.threshold
            scalars[c.MIN_DAMPING] = level.joint_map.min_damping
        reference = None
        # The posture's q_ref: its configuration, or (None) the run's start, written by bind.
        self.run_posture_reference = None if posture is None else posture.configuration
        if posture is not None and self.owns_configuration:
            reference = posture.configuration if posture.configuration is not None else robot.home
        self.tables = c.StepTables(
            task.dim,
            stepper.limits_table,
            np.full(model.nv, np.inf) if stepper.velocity_limit is None else stepper.velocity_limit * stepper.dt,
            reference,
            self.owns_configuration,
            scalars,
        )
        self.law = level.law
        self.no_piece = np.zeros((_compiled.PIECE_ROWS, task.dim))
        self.empty = np.zeros(0)
        # The whole run in compiled code, kinematics included, where the chain allows it.
        self.chain = _compiled_kinematics.KinematicChain.build(model, self.frame_id)
        # How the compiled solve integrates q (vector and continuous joints), or None.
        self.integration = _compiled_kinematics.integration_table(model)
        self.advance_warmed = False
        self._seed_runner: Callable[..., tuple[int, bool]] | None = None
        if self.chain is not None:
            self.run_jacobian = np.zeros((6, model.nv))
            self.run_work = _compiled_run.work_table()
            # How far a run may move the joints: the free space that collision avoidance proves
            # (CollisionConstraint.free_travel), else no bound.
            constraint = stepper.collisions
            weights = None if constraint is None else constraint.travel_weights
            self.travel_weights = np.zeros((1, model.nv)) if weights is None else weights
            self.travel_slack = np.full(self.travel_weights.shape[0], np.inf)
            self.travel_moved = np.zeros(model.nv)
        #: The online tick's tables (:class:`~feedback_ik._compiled_run.TickTables`), where the
        #: tick can be one compiled call: a compiled run with no travel bound. The stage's own
        #: tables are views of them.
        self.tick_tables: _compiled_run.TickTables | None = None
        if self.chain is not None and self.owns_configuration and kind != "pose-lm" and weights is None:
            self._share_tick_tables(robot.nq)
        _compiled.warm_up(
            "solve" if kind == "pose-lm" else kind, model.nv, task.dim, self.owns_configuration, posture is not None
        )

    def _share_tick_tables(self, nq: int) -> None:
        """Make the tick's tables and point the stage's at their views."""
        tables, chain = self.tables, self.chain
        assert chain is not None
        shared = {
            "parameters": tables.parameters, "state": tables.state, "scratch": tables.scratch,
            "work": self.run_work, "jacobian": self.run_jacobian, "weights": self.travel_weights,
            "slack": self.travel_slack, "moved": self.travel_moved,
        }  # fmt: skip
        tick = _compiled_run.TickTables(
            chain.joints, chain.values, shared, nq, self.task_dim, self.pose, not self.sliding, LARGEST, RIGID_TOLERANCE
        )
        views = tick.views
        tables.parameters, tables.state, tables.scratch = views["parameters"], views["state"], views["scratch"]
        self.run_work, self.run_jacobian = views["work"], views["jacobian"]
        self.travel_weights, self.travel_slack, self.travel_moved = views["weights"], views["slack"], views["moved"]
        self.tick_tables = tick

    @classmethod
    def build(cls, stepper: Stepper) -> _CompiledStage | None:
        """The stage, if every part of the stack has a compiled twin; else ``None``."""
        levels = stepper.levels
        if len(levels) > 2 or len(levels[0].tasks) != 1:
            return None
        task, level = levels[0].tasks[0], levels[0]
        twin = task.compiled_twin()
        if twin is None or task.weight != 1.0:
            return None
        posture, gain = None, 0.0
        if len(levels) == 2:
            below = levels[1]
            candidate = below.tasks[0]
            law = below.law
            if not (
                len(below.tasks) == 1
                and isinstance(candidate, JointTask)
                and candidate.covers_every_joint
                and candidate.weight == 1.0
                and below.joint_map.compiled_kind == "jt"
                and isinstance(law, RateFreeProportional)
                and law.uniform_gain is not None
            ):
                return None
            posture, gain = candidate, law.uniform_gain
        law, map_kind = level.law, level.joint_map.compiled_kind
        if map_kind == "lm" and twin == "pose" and posture is None:
            if isinstance(law, RateFreeProportional) and law.uniform_gain is not None:
                return cls(stepper, "pose-lm", None, 0.0)
            return None
        if map_kind == "jt" and isinstance(law, SlidingModeResolver) and law.is_pure_sliding:
            kind = twin
        elif map_kind == "dls" and isinstance(law, LinearResolver) and law.uniform_gains is not None:
            kind = f"{twin}-dls"
        else:
            return None
        return cls(stepper, kind, posture, gain)

    def bind(
        self,
        targets: Sequence[Sequence[Any]],
        rates: Sequence[FloatArray | None],
        q_log: FloatArray,
        e_log: FloatArray,
    ) -> BoundStep:
        """The compiled step for one run's targets and logs (:class:`_CompiledTaskStep`, or
        :class:`_LevenbergMarquardtStep` for the pose solve's stage); the numpy step where
        this stage cannot take the run."""
        if self.posture is not None and 1 not in self.stepper._run.held_tasks:
            # the posture follows a trajectory: the table holds a constant one
            return BoundStep(self.stepper, targets, rates, q_log, e_log)
        if self.posture is not None and self.posture.configuration is None:  # it holds the run's start
            self.run_posture_reference = np.array(targets[1][0], dtype=float)
            if self.owns_configuration:
                self.tables.state[_compiled.POSTURE_REFERENCE] = self.run_posture_reference
        if self.kind == "pose-lm":
            return _LevenbergMarquardtStep(self.stepper, targets, rates, q_log, e_log, stage=self)
        return _CompiledTaskStep(self.stepper, targets, rates, q_log, e_log, stage=self)

    def warm_run(self, bound: _CompiledTaskStep) -> None:
        """Compile (or load from numba's cache) the compiled run before a run is timed."""
        if not self.advance_warmed:
            home = np.array(self.stepper.robot.home, dtype=float)
            bound.run_steps(home, 0, 0, self.law.piece if self.sliding else self.no_piece)
            self.advance_warmed = True

    def reset(self) -> None:
        """Start a run: no Newton iterations or piece change left over from a run that stopped
        on an error, and no midpoint memory."""
        self.tables.scratch[_compiled.NEWTON] = 0.0
        self.tables.previous_jacobian[:] = np.nan

    def adopt_newton(self) -> None:
        """After compiled steps in which the PD+SMC law moved to another piece (the Newton of
        :func:`~feedback_ik._compiled.sliding_newton`): the law takes that piece as its warm
        start and counts the iterations."""
        newton = self.tables.scratch[_compiled.NEWTON]
        self.law.total_iterations += int(newton[0])
        self.law.adopt_piece()
        newton[0] = newton[1] = 0.0

    def seed_runner(self) -> Callable[..., tuple[int, bool]] | None:
        """For the solve (the ``pose-lm`` stage on a chain with a compiled twin and a plain
        configuration vector): ``run_seed(target_homogeneous, q, iterations, tolerance_squared,
        stall_window, best_q, best)``, one seed's iterations toward the ``4 x 4`` target pose
        in one compiled call (:func:`~feedback_ik._compiled_run.solve_seed`); returns
        ``(iterations, converged)``. Made once per stage; ``None`` where the stage cannot."""
        if self._seed_runner is not None or self.kind != "pose-lm" or self.chain is None or self.integration is None:
            return self._seed_runner
        if self.step_gain != 1.0 or not self.stepper.hold_limits:
            return None
        stepper, chain = self.stepper, self.chain
        joints, values, lower, upper = chain.joints, chain.values, stepper.lower, stepper.upper
        limits, step_limit = stepper.limits_table, self.tables.state[_compiled.STEP_LIMIT]
        half_damping, floor_squared = 0.5 * self.lm.damping, self.lm.floor * self.lm.floor
        work, jacobian, increment, seed = self.run_work, self.run_jacobian, self.increment, _compiled_run.solve_seed
        integration = self.integration
        converged_code = _compiled_run.CONVERGED

        def run_seed(
            homogeneous: FloatArray,
            q: FloatArray,
            iterations: int,
            tolerance_squared: float,
            stall_window: int,
            best_q: FloatArray,
            best: FloatArray,
        ) -> tuple[int, bool]:
            taken, outcome = seed(
                joints, values, integration, homogeneous, q, lower, upper, limits, step_limit, half_damping,
                floor_squared, iterations, tolerance_squared, stall_window, best_q, best, work, jacobian, increment,
            )  # fmt: skip
            return taken, outcome == converged_code

        self._seed_runner = run_seed
        return run_seed

    def finish(self, q_log: FloatArray, e_log: FloatArray) -> None:
        """Write the posture's error rows of the logged steps, which the kernel leaves out of
        its hot loop: ``q_ref (-) q_k``, as the numpy step computes it."""
        if self.posture is None:
            return
        reference, rows = self.run_posture_reference, slice(self.task_dim, None)
        if self.owns_configuration:  # plain vectors: Pinocchio's difference is q_ref - q
            np.subtract(reference, q_log, out=e_log[:, rows])
            return
        model = self.stepper.robot.model
        for index, configuration in enumerate(q_log):
            e_log[index, rows] = pin.difference(model, configuration, reference)


class _FrameStageStep(BoundStep):
    """A bound step of :class:`_CompiledStage`, whose task drives one frame."""

    def _bind(self) -> None:
        stage = self.stage
        assert isinstance(stage, _CompiledStage)
        model = self.stepper.robot.model
        self.model, self.data, self.frame_id = model, self.stepper.context.data, stage.frame_id
        self.frame_jacobian = frame_jacobian_calls(model)[0]


class _CompiledTaskStep(_FrameStageStep):
    """:class:`_CompiledStage`'s step for one run: ``step(q_k, k)`` costs the Pinocchio calls,
    one compiled call and little else, and goes to the numpy step whenever the compiled call
    declines; ``advance`` runs many steps, kinematics included, in one compiled call
    (:mod:`feedback_ik._compiled_run`) where the chain allows it. (The pose and vector calls
    are written out in two branches: packing their arguments into one call costs more.)"""

    def _bind(self) -> None:
        super()._bind()
        stage, targets, rates, e_log = self.stage, self.targets, self.rates, self.e_log
        tables = stage.tables
        self.parameters, self.state, self.scratch, self.increment = (
            tables.parameters,
            tables.state,
            tables.scratch,
            tables.increment,
        )
        self.law, self.sliding, self.pose, self.task_dim = stage.law, stage.sliding, stage.pose, stage.task_dim
        self.function = stage.function
        self.newton = self.scratch[_compiled.NEWTON]
        # finish() writes the posture's rows; the compiled calls log the task's rows only
        self.log = e_log if stage.posture is None else e_log[:, : stage.task_dim]
        self.pull_gain, self.posture_reference = stage.posture_gain, None
        if stage.posture is not None and not stage.owns_configuration:
            self.posture_reference = stage.run_posture_reference
        self.pose_targets = targets[0]
        self.vector_targets, self.vector_rates = (None, None) if self.pose else (targets[0], rates[0])
        self.has_run = stage.chain is not None and stage.owns_configuration and self.posture_reference is None
        self.homogeneous = np.zeros((0, 4, 4))
        if self.has_run:
            chain = stage.chain
            assert chain is not None
            self.dls = not self.sliding
            if self.pose:
                self.homogeneous = pose_matrices(self.pose_targets)
                self.run_function = _compiled_run.pose_run
                self.run_targets: tuple[Any, ...] = (chain.joints, chain.values, self.homogeneous)
            else:
                self.run_function = _compiled_run.vector_run
                self.run_targets = (chain.joints, chain.values, self.vector_targets, self.vector_rates)
            self.run_tables = (self.parameters, self.state, self.scratch, stage.run_work, stage.run_jacobian)
            self.run_logs = (self.q_log, self.log, stage.travel_weights, stage.travel_slack, stage.travel_moved)
            stage.warm_run(self)
        self.held_joints = self.stepper._held_joints
        tick = stage.tick_tables
        self.can_tick = self.has_run and tick is not None
        if tick is not None:
            self.tick_floats, self.tick_integers = tick.floats, tick.integers
            self.tick_function = _compiled_run.pose_tick if self.pose else _compiled_run.vector_tick

    def warm_tick(self) -> None:
        """Compile (or load from numba's cache) the compiled tick before the first tick, on a
        copy of its tables: the targets' types are those the controller passes (Pinocchio's
        ``4 x 4`` poses, contiguous ``(m,)`` coordinates)."""
        if self.can_tick:
            target = pin.SE3.Identity().homogeneous if self.pose else np.zeros(self.task_dim)
            piece = self.law.piece if self.sliding else self.stage.no_piece
            self.tick_function(self.tick_floats.copy(), self.tick_integers, target, target, piece.copy())

    def tick(self, now: FloatArray, following: FloatArray) -> int:
        run = self.run
        last = run.step - 1
        if run.event_at == last or (run.held_at == last and self.held_joints.any()):
            return _compiled_run.TICK_DECLINED  # a joint on a limit, or just stopped on one: the generic tick
        stage = self.stage
        law, sliding = self.law, self.sliding
        outcome = self.tick_function(
            self.tick_floats, self.tick_integers, now, following, law.piece if sliding else stage.no_piece
        )
        if outcome > 0:
            run.step += 1
            if sliding:
                law.total_iterations += 1
                if outcome == _compiled_run.TICK_MOVED:
                    stage.adopt_newton()
        return outcome

    def write_targets(self, index: int, now: Any, following: Any) -> None:
        super().write_targets(index, now, following)
        if index == 0 and self.has_run and self.pose:
            homogeneous = self.homogeneous
            homogeneous[0] = now.homogeneous
            homogeneous[1] = following.homogeneous

    def declined(self, q: FloatArray, k: int) -> FloatArray:
        """A step this stage does not take (a joint newly stopped on a limit, or just stopped
        on one; a law's Newton that did not converge): the numpy step, which shares the
        stage's midpoint memory."""
        q_next = super().step(q, k)
        self.state[_compiled.HELD] = self.held_joints  # the joints that step held, for the compiled step's next
        return q_next

    def _held_to_stage(self) -> None:
        """Before compiled steps: the joints held in the step before, as the stepper records them."""
        run = self.run
        self.state[_compiled.HELD] = self.held_joints if run.held_at == run.step - 1 else False

    def _held_from_stage(self) -> None:
        """After compiled steps: the joints held in the last of them, for the numpy step's rule."""
        self.held_joints[:] = self.state[_compiled.HELD] != 0.0
        self.run.held_at = self.run.step - 1

    def step(self, q: FloatArray, k: int) -> FloatArray:
        run = self.run
        if run.event_at == run.step - 1:
            return self.declined(q, k)  # just after a joint stopped on a limit: the numpy midpoint rule
        self._held_to_stage()
        model, data = self.model, self.data
        jacobian_frame = self.frame_jacobian(model, data, q, self.frame_id, FRAME_JACOBIAN_REFERENCE)
        placement = pin.updateFramePlacement(model, data, self.frame_id)
        empty = self.stage.empty
        pull = (
            empty
            if self.posture_reference is None
            else self.pull_gain * pin.difference(model, q, self.posture_reference)
        )
        law, sliding = self.law, self.sliding
        current = law.piece if sliding else self.stage.no_piece  # the law may have moved to another piece
        if self.pose:
            target_to_frame = self.pose_targets[k].actInv(placement)  # T_d^-1 T
            taken = self.function(
                jacobian_frame, placement.rotation, pin.Jlog6(target_to_frame), pin.log6(target_to_frame).vector,
                pin.log6(placement.actInv(self.pose_targets[k + 1])).vector,
                k, current, self.parameters, pull, self.state, self.scratch, q, self.q_log, self.log,
            )  # fmt: skip
        else:
            taken = self.function(
                self.task_dim, jacobian_frame, placement.homogeneous, self.vector_targets, self.vector_rates,
                k, current, self.parameters, pull, self.state, self.scratch, q, self.q_log, self.log,
            )  # fmt: skip
        if taken == _DECLINED:
            return self.declined(q, k)
        if sliding:
            law.total_iterations += 1
            if self.newton[1] != 0.0:
                self.stage.adopt_newton()
        if taken == _TAKEN:
            run.step += 1
            q_next = q
        else:
            q_next = run.integrate(q, self.increment)
        self._held_from_stage()
        return q_next

    def run_steps(self, q: FloatArray, first: int, last: int, piece: FloatArray) -> int:
        """Steps ``first .. last - 1`` in the compiled run, under the law's ``piece``."""
        return self.run_function(*self.run_targets, first, last, self.dls, piece, *self.run_tables, q, *self.run_logs)

    def advance(self, q: FloatArray, first: int, last: int) -> int:
        run = self.run
        if not self.has_run or run.event_at == run.step - 1:
            return first  # just after a joint stopped on a limit: step() hands the step on
        self._held_to_stage()
        law, sliding = self.law, self.sliding
        reached = self.run_steps(q, first, last, law.piece if sliding else self.stage.no_piece)
        if sliding:
            law.total_iterations += reached - first
            if self.newton[1] != 0.0:
                self.stage.adopt_newton()
        if reached > first:
            run.step += reached - first
            self._held_from_stage()
        return reached


class _LevenbergMarquardtStep(_FrameStageStep):
    """The damped Newton step toward a constant pose target (rate-free P law, LM map), as
    :func:`~feedback_ik._compiled.damped_pose_step_into` computes it, for one run."""

    def _bind(self) -> None:
        super()._bind()
        stepper, stage, model = self.stepper, self.stage, self.model
        self.target_poses = self.targets[0]
        self.increment, self.gain = stage.increment, stage.step_gain
        self.half_damping, self.floor_squared = 0.5 * stage.lm.damping, stage.lm.floor * stage.lm.floor
        self.hold, self.table = stepper.hold_limits, stepper.limits_table
        self.step_limit = None if stepper.velocity_limit is None else stepper.velocity_limit * stepper.dt
        nv = model.nv
        self.work = (np.empty((6, nv)), np.empty((6, nv)), np.empty((6, 6)), np.empty(6))

    def step(self, q: FloatArray, k: int) -> FloatArray:
        model, data = self.model, self.data
        jacobian_world = self.frame_jacobian(model, data, q, self.frame_id, FRAME_JACOBIAN_REFERENCE)
        placement = pin.updateFramePlacement(model, data, self.frame_id)
        target_to_frame = self.target_poses[k].actInv(placement)  # T_d^-1 T
        e = -pin.log6(target_to_frame).vector  # log6(T^-1 T_d) = -log6(T_d^-1 T)
        increment = self.increment
        _compiled.damped_pose_step_into(
            pin.Jlog6(target_to_frame), placement.rotation, jacobian_world, e, self.half_damping, self.floor_squared,
            increment, *self.work,
        )  # fmt: skip
        dq = increment if self.gain == 1.0 else self.gain * increment
        if self.hold and _compiled.pushes_a_joint_past_its_limit(q, self.table, dq):
            return super().step(q, k)  # the numpy step holds that joint
        if self.step_limit is not None:
            dq = within_velocity_limits(dq, self.step_limit)
        self.q_log[k] = q
        self.e_log[k] = e
        return self.run.integrate(q, dq)


class _CompiledStack:
    """The compiled twin of the numpy step for any stack whose levels use the Jacobian
    transpose map (:mod:`feedback_ik._compiled_stack`). The pose tasks' rows are computed in
    the compiled call from Pinocchio's values; every other task writes its own rows with its
    numpy code first. Built only when every level's law and map can be compiled."""

    def __init__(self, stepper: Stepper) -> None:
        cs = _compiled_stack
        self.stepper = stepper
        self.kind = "stack"
        model = stepper.robot.model
        nv, total = model.nv, stepper.dim
        tasks = stepper.tasks
        self.pose_slots = [index for index, task in enumerate(tasks) if task.compiled_twin() == "pose"]
        self.pose_rows = np.zeros((len(self.pose_slots), 2), dtype=np.int64)
        for slot, index in enumerate(self.pose_slots):
            self.pose_rows[slot, 0] = stepper.rows[index].start
        self.others = [index for index in range(len(tasks)) if index not in self.pose_slots]
        slots = max(len(self.pose_slots), 1)
        self.frame_jacobians = np.zeros((slots, 6, nv))
        self.rotations = np.zeros((slots, 3, 3))
        self.jlogs = np.zeros((slots, 6, 6))
        self.logs = np.zeros((slots, 6))
        self.logs_next = np.zeros((slots, 6))
        self.jacobian = np.zeros((total, nv))
        self.c = np.zeros(total)
        for index, task in enumerate(tasks):  # constant Jacobians (joint tasks) are written once
            if isinstance(task, JointTask):
                self.jacobian[stepper.rows[index]] = task.jacobian(stepper.context)
        rows, offsets, codes = [], [0], []
        self.laws = np.zeros((cs.LAW_ROWS, total))
        self.sliding: list[tuple[Any, NDArray[np.intp]]] = []
        self.sliding_levels: list[int] = []  # the level of each PD+SMC law in `sliding`
        for level, members in zip(stepper.levels, stepper._level_members, strict=True):
            level_rows = np.concatenate([np.arange(stepper.rows[i].start, stepper.rows[i].stop) for i in members])
            rows.append(level_rows)
            offsets.append(offsets[-1] + level_rows.size)
            law = level.law
            parameters = law.axis_parameters()
            self.laws[cs.GAIN, level_rows] = parameters["r_gain"]
            self.laws[cs.KD, level_rows] = parameters["kd"]
            self.laws[cs.FEEDFORWARD, level_rows] = parameters["feedforward"]
            self.laws[cs.BETA, level_rows] = parameters["beta"]
            if isinstance(law, RateFreeProportional):
                codes.append(cs.RATE_FREE)
            elif isinstance(law, LinearResolver):
                codes.append(cs.LINEAR)
            else:
                codes.append(cs.SLIDING)
                self.sliding.append((law, level_rows))
                self.sliding_levels.append(len(codes) - 1)
        self.level_rows = np.concatenate(rows).astype(np.int64)
        self.level_offsets = np.array(offsets, dtype=np.int64)
        self.level_codes = np.array(codes, dtype=np.int64)
        self.order = np.array(stepper.stack._order, dtype=np.int64)
        scales = np.empty(total)
        for level, members in zip(stepper.levels, stepper._level_members, strict=True):
            for task, index in zip(level.tasks, members, strict=True):
                scales[stepper.rows[index]] = np.sqrt(task.weight)
        self.scales = scales
        self.scalars = np.array([stepper.dt, stepper.stack.regularization, 1.0 if stepper.midpoint else 0.0])
        self.previous = np.full((total, nv), np.nan)
        for index in range(len(tasks)):  # the numpy step shares the midpoint rule's memory
            stepper._previous[index] = self.previous[stepper.rows[index]]
        self.step_limit = np.full(nv, np.inf) if stepper.velocity_limit is None else stepper.velocity_limit * stepper.dt
        self.increment = np.zeros(nv)
        self.function = cs.stack_step
        # The PD+SMC laws' piece tables at their rows, which the compiled Newton moves on, and
        # each level's law solves in a step, both handed to the laws when the step is taken.
        self.pieces = np.zeros((_compiled.PIECE_ROWS, total))
        self.counts = np.zeros(len(stepper.levels), dtype=np.int64)
        self._pieces: list[Any] = [None] * len(self.sliding)
        self._regions: list[float] = []
        self._warm_up()

    def _warm_up(self) -> None:
        """Compile (or load from numba's cache) the stack's step for this stack's array types,
        on copies of its tables, so that no compilation happens while a run is timed."""
        stepper = self.stepper
        self._refresh_pieces()
        copies = [
            np.array(table)
            for table in (
                self.jacobian,
                np.zeros(stepper.dim),
                self.c,
                self.pose_rows,
                self.frame_jacobians,
                self.rotations,
                self.jlogs,
                self.logs,
                self.logs_next,
                self.level_rows,
                self.level_offsets,
                self.level_codes,
                self.order,
                self.laws,
                self.scales,
                self.previous,
                self.scalars,
                stepper.robot.home,
                stepper.limits_table,
                self.step_limit,
                np.zeros(stepper.robot.nv, dtype=bool),
                np.zeros(stepper.robot.nv),
                self.pieces,
                self.counts,
            )
        ]
        self.function(*copies)

    @classmethod
    def build(cls, stepper: Stepper) -> _CompiledStack | None:
        """The stage, if every level's map is the Jacobian transpose and its law is one the
        compiled call solves (rate-free P, linear with ``kd > 0``, or PD+SMC); else ``None``."""
        for level in stepper.levels:
            law = level.law
            if level.joint_map.compiled_kind != "jt" or type(law) not in (
                RateFreeProportional,
                LinearResolver,
                SlidingModeResolver,
            ):
                return None
            if isinstance(law, LinearResolver) and not np.all(law.kd > 0.0):
                return None
        return cls(stepper)

    def _refresh_pieces(self) -> None:
        """Copy each PD+SMC level's current piece into the law table when it has changed."""
        cs = _compiled_stack
        for position, (law, rows) in enumerate(self.sliding):
            piece = law.piece
            if piece is not self._pieces[position]:
                self._pieces[position] = piece
                self.laws[cs.PIECE_P, rows] = piece[0]
                self.laws[cs.PIECE_O, rows] = piece[1]
                self.laws[cs.PIECE_REGION, rows] = piece[2]
                self.laws[cs.PIECE_INVERSE_EDGE, rows] = piece[3]
                self.pieces[:, rows] = piece
                self._regions = self.pieces[2].tolist()  # the regions the laws hold

    def settle(self, taken: bool) -> None:
        """After a compiled step: a step taken hands each PD+SMC law its solves' count and the
        piece its Newton moved to; a step declined leaves the laws as they were (the numpy
        step takes it from there), and the tables are copied from them again."""
        if not taken:
            self._pieces = [None] * len(self.sliding)
            return
        counts = self.counts.tolist()
        for (law, _), level in zip(self.sliding, self.sliding_levels, strict=True):
            law.total_iterations += counts[level]
        regions = self.pieces[2].tolist()
        if regions == self._regions:
            return
        for law, rows in self.sliding:  # a Newton moved a law to another piece
            piece = law.piece
            if [regions[row] for row in rows.tolist()] != piece[2].tolist():
                piece[:3] = self.pieces[:3, rows]
                law.adopt_piece()
        self._regions = regions

    def finish(self, q_log: FloatArray, e_log: FloatArray) -> None:
        """Nothing is left out of the compiled call's logs."""

    def bind(
        self,
        targets: Sequence[Sequence[Any]],
        rates: Sequence[FloatArray | None],
        q_log: FloatArray,
        e_log: FloatArray,
    ) -> BoundStep:
        """The compiled step for one run (:class:`_CompiledStackStep`)."""
        return _CompiledStackStep(self.stepper, targets, rates, q_log, e_log, stage=self)


class _CompiledStackStep(BoundStep):
    """:class:`_CompiledStack`'s step for one run: Pinocchio's values of the pose tasks and
    every other task's rows in numpy, then one compiled call for the whole stack."""

    def _bind(self) -> None:
        stage = self.stage
        assert isinstance(stage, _CompiledStack)
        stepper, targets, rates = self.stepper, self.targets, self.rates
        context, model = stepper.context, stepper.robot.model
        self.context, self.model = context, model
        held = stepper._run.held_tasks
        for slot, index in enumerate(stage.pose_slots):
            stage.pose_rows[slot, 1] = 1 if index in held else 0
        self.pose = [(slot, stepper.tasks[index].frame, targets[index]) for slot, index in enumerate(stage.pose_slots)]
        self.others = [
            (stepper.tasks[index], stepper.rows[index], targets[index], rates[index]) for index in stage.others
        ]
        self.arguments = (
            stage.pose_rows,
            stage.frame_jacobians,
            stage.rotations,
            stage.jlogs,
            stage.logs,
            stage.logs_next,
            stage.level_rows,
            stage.level_offsets,
            stage.level_codes,
            stage.order,
            stage.laws,
            stage.scales,
            stage.previous,
            stage.scalars,
        )
        self.held_poses = [stage.pose_rows[slot, 1] != 0 for slot in range(len(self.pose))]
        self.whole_model_pass = context.whole_model_pass
        self.frame_ids = {frame: context.frame_id(frame) for _, frame, _ in self.pose}
        self.get_frame_jacobian = frame_jacobian_calls(model)[1]

    def placement_and_jacobian(self, frame: str) -> tuple[pin.SE3, FloatArray]:
        """A pose task's frame placement and Jacobian after the kinematics pass."""
        if self.whole_model_pass:  # each update runs computeJointJacobians: read the frames directly
            frame_id = self.frame_ids[frame]
            placement = pin.updateFramePlacement(self.model, self.context.data, frame_id)
            return placement, self.get_frame_jacobian(self.model, self.context.data, frame_id, FRAME_JACOBIAN_REFERENCE)
        return self.context.transform_frame_to_world(frame), self.context.frame_jacobian(frame)

    def step(self, q: FloatArray, k: int) -> FloatArray:
        run, stage = self.run, self.stage
        now = run.step
        if run.event_at == now - 1:
            return super().step(q, k)  # just after a joint stopped on a limit: the numpy midpoint rule
        held_joints = self.stepper._held_joints
        if run.held_at != now - 1:
            held_joints[:] = False
        stage._refresh_pieces()
        context = self.context
        context.update(q)
        e = self.e_log[k]
        for slot, frame, sampled in self.pose:
            placement, stage.frame_jacobians[slot] = self.placement_and_jacobian(frame)
            stage.rotations[slot] = placement.rotation
            target_to_frame = sampled[k].actInv(placement)  # T_d^-1 T
            stage.jlogs[slot] = pin.Jlog6(target_to_frame)
            stage.logs[slot] = pin.log6(target_to_frame).vector
            if not self.held_poses[slot]:
                stage.logs_next[slot] = pin.log6(placement.actInv(sampled[k + 1])).vector
        jacobian, c, dt = stage.jacobian, stage.c, self.stepper.dt
        for task, rows, sampled, rate in self.others:
            target = sampled[k]
            if not isinstance(task, JointTask):
                jacobian[rows] = task.jacobian(context, target)
            e[rows] = task.error(context, target)
            c[rows] = task.reference_rate(context, target, sampled[k + 1], dt) if rate is None else rate[k]
        stepper = self.stepper
        stage.counts[:] = 0
        taken = stage.function(
            jacobian, e, c, *self.arguments, q, stepper.limits_table, stage.step_limit, held_joints, stage.increment,
            stage.pieces, stage.counts,
        )  # fmt: skip
        stage.settle(taken == _compiled_stack.TAKEN)
        if taken != _compiled_stack.TAKEN:
            return super().step(q, k)
        run.held_at = now
        self.q_log[k] = q
        return run.integrate(q, stage.increment)
