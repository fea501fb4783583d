"""The feedback integrator: inverse kinematics as a discretised closed loop.

The continuous-time loop of the paper (Fig. 4) is

    e = x_d(t) - x(q),     u = law(e, de/dt),     dq/dt = M(q) u,     de/dt = dx_d/dt - J_x(q) dq/dt,

with the algebraic loop in ``de/dt`` resolved exactly by the law (:mod:`feedback_ik.laws`).
It is discretised at the control period ``dt`` as follows. At step ``k``, from ``q_k``:

1. ``e_k = x_d(t_k) - x(q_k)``, with ``x`` from Pinocchio's forward kinematics;
2. the reference rate is the secant ``c_k = (x_d(t_{k+1}) - x_d(t_k)) / dt`` (for SE3, the
   secant of the error at fixed ``q_k``), so the feed-forward moves the set point exactly
   to where the reference will be at the end of the step;
3. ``J_x`` is extrapolated to the midpoint of the step from the last two steps,
   ``J_x(t_{k+1/2}) = (3 J_x(q_k) - J_x(q_{k-1})) / 2 + O(dt^2)``, so that
   ``x(q_{k+1}) - x(q_k) = J_x (q_{k+1} - q_k) + O(dt^3)``: the chord, not the tangent. This
   costs no second kinematics call: one ``computeFrameJacobian`` at ``q_k`` per step gives
   both the frame Jacobian and the frame's pose for the error;
4. ``M, A = map(J_x)``, ``u_k = law.resolve(e_k, c_k, A)``;
5. ``q_{k+1} = integrate(q_k, M u_k dt)`` on the configuration manifold, then clamped to
   the joint position limits, which are therefore never violated. (Where the configuration
   is a plain vector, ``integrate`` is ``q_k + M u_k dt``, which the compiled steps compute
   themselves.)

As ``dt -> 0`` the scheme converges to the continuous loop; the tests compare it with an
RK4 integration at ``dt = 1e-5`` s.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from . import _compiled
from ._compiled import midpoint_jacobian
from .exceptions import (
    FeedbackIKError,
    InvalidParameterError,
    NonFiniteStateError,
    ShapeMismatchError,
)
from .laws import BoundLaw, FeedbackLaw, LinearResolver, PDSMCLaw, SlidingModeResolver
from .maps import DampedLeastSquares, JacobianTranspose, JointMap
from .posture import Posture
from .progress import ProgressBar
from .results import TrackingResult
from .robot import Robot
from .tasks import FRAME_JACOBIAN_REFERENCE, PoseTask, PositionTask, PositionYawTask, Task
from .trajectories import PoseTrajectory, Trajectory, VectorTrajectory

FloatArray = NDArray[np.float64]

_FINITE_CHECK_EVERY = 512  # steps between checks that the state is still finite
_DECLINED, _TAKEN = _compiled.DECLINED, _compiled.TAKEN
# Joints whose configuration is a plain vector that Pinocchio integrates as q + v.
_VECTOR_JOINTS = frozenset(
    f"JointModel{kind}" for kind in ("RX", "RY", "RZ", "RevoluteUnaligned", "PX", "PY", "PZ", "PrismaticUnaligned")
)


def within_velocity_limits(step: FloatArray, limit: FloatArray) -> FloatArray:
    """Scale a joint step down as a whole so that no joint exceeds its limit, ``|step_i| <= limit_i``."""
    ratio = float(np.max(np.abs(step) / limit))
    return step / ratio if ratio > 1.0 else step


def limits_by_velocity(model: pin.Model) -> FloatArray:
    """``(3, nv)``: per velocity index, the configuration index of its joint (-1 for joints
    that are not plain vectors), and its lower and upper position limits (``-inf, inf``
    where there are none). It tells which joints sit on a limit."""
    table = np.empty((3, model.nv))
    table[0], table[1], table[2] = -1.0, -np.inf, np.inf
    lower, upper = clamp_bounds(model)
    for joint in model.joints[1:]:
        if joint.nq == joint.nv:
            for offset in range(joint.nv):
                index_q = joint.idx_q + offset
                table[:, joint.idx_v + offset] = (index_q, lower[index_q], upper[index_q])
    return table


@dataclass(frozen=True)
class _LimitedJoints:
    """The velocity indices of the joints with position limits, their configuration indices
    and their limits, gathered once from :func:`limits_by_velocity`."""

    velocity_index: NDArray[np.intp]
    configuration_index: NDArray[np.intp]
    lower: FloatArray
    upper: FloatArray
    nv: int

    @classmethod
    def of(cls, limits: FloatArray) -> _LimitedJoints:
        limited = np.flatnonzero(limits[0] >= 0)
        return cls(limited, limits[0, limited].astype(np.intp), limits[1, limited], limits[2, limited], limits.shape[1])

    def held(self, q: FloatArray) -> tuple[NDArray[np.bool_], NDArray[np.bool_]] | None:
        """Which joints sit on their lower and upper limits, as two boolean ``(nv,)`` arrays,
        or ``None`` when none does (the common case, checked first)."""
        values = q[self.configuration_index]
        on_lower, on_upper = values <= self.lower, values >= self.upper
        if True not in on_lower.tolist() and True not in on_upper.tolist():  # cheaper than .any()
            return None
        at_lower, at_upper = np.zeros(self.nv, dtype=bool), np.zeros(self.nv, dtype=bool)
        at_lower[self.velocity_index], at_upper[self.velocity_index] = on_lower, on_upper
        return at_lower, at_upper


def clamp_bounds(model: pin.Model) -> tuple[FloatArray, FloatArray]:
    """Position bounds to clamp each configuration entry to.

    Joints whose configuration is a plain vector (revolute, prismatic, ...) get their URDF
    limits; entries of other joints (continuous joints stored as cos/sin, free flyers,
    spherical joints) are left free (``-inf, inf``).
    """
    lower = np.full(model.nq, -np.inf)
    upper = np.full(model.nq, np.inf)
    for joint in model.joints[1:]:
        if joint.nq == joint.nv:
            span = slice(joint.idx_q, joint.idx_q + joint.nq)
            lower[span] = model.lowerPositionLimit[span]
            upper[span] = model.upperPositionLimit[span]
    return lower, upper


@dataclass
class FeedbackIK:
    """A robot, a task, a law and a map, composed into one feedback IK solver.

    Attributes:
        robot: The robot; its ``data`` buffer is used by the loop.
        task: The task-space error extractor.
        law: The feedback law; the paper's PD+SMC by default.
        joint_map: The joint-space map; the Jacobian transpose by default.
        dt: Control period [s].
        compiled: Whether to use the compiled step (numba, the ``fast`` extra) where it
            applies; the results are the same to round-off either way.
        posture: The null-space posture objective (:class:`~feedback_ik.posture.Posture`);
            ``"auto"`` turns it on, toward the robot's home, when the arm has more DOF than
            the task has dimensions, and ``None`` turns it off.
        velocity_limits: Whether to honour the URDF's joint velocity limits: a step whose
            joint velocity exceeds one is scaled down as a whole, keeping its direction.
    """

    robot: Robot
    task: Task
    law: FeedbackLaw = field(default_factory=PDSMCLaw)
    joint_map: JointMap = field(default_factory=JacobianTranspose)
    dt: float = 1e-3
    compiled: bool = True
    posture: Posture | str | None = "auto"
    velocity_limits: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.dt, int | float) or not math.isfinite(self.dt) or self.dt <= 0.0:
            raise InvalidParameterError(f"dt must be a positive number of seconds, got {self.dt!r}")
        self.dt = float(self.dt)
        self.frame_id = self.robot.frame_id(self.task.frame)
        self.bound_law: BoundLaw = self.law.bind(self.task.dim, self.dt)
        self._lower, self._upper = clamp_bounds(self.robot.model)
        self._limits_by_velocity = limits_by_velocity(self.robot.model)
        self._limited_joints = _LimitedJoints.of(self._limits_by_velocity)
        if self.posture == "auto":
            self.posture = Posture() if self.robot.nv > self.task.dim else None
        elif self.posture is not None and not isinstance(self.posture, Posture):
            raise InvalidParameterError(f"posture must be a Posture, 'auto' or None, got {self.posture!r}")
        self._posture_reference = (
            None
            if self.posture is None
            else self.robot.check_configuration(
                self.robot.home if self.posture.configuration is None else self.posture.configuration,
                what="posture configuration",
            )
        )
        self._velocity_limit = None
        if self.velocity_limits:
            limit = np.array(self.robot.model.velocityLimit, dtype=float)
            if not np.all(np.isfinite(limit) & (limit > 0.0)):
                raise InvalidParameterError(
                    f"velocity_limits=True needs a positive, finite velocity limit on every joint of "
                    f"{self.robot.name!r}; the URDF gives {limit}"
                )
            self._velocity_limit = limit

    @property
    def uses_compiled_step(self) -> bool:
        """Whether :meth:`track` runs the compiled step (see :mod:`feedback_ik._compiled`)."""
        return self._compiled_kind() is not None

    def _compiled_kind(self) -> str | None:
        """Which compiled step applies: ``"vector"``, ``"vector-dls"``, ``"pose"``,
        ``"pose-dls"`` or ``None``.

        The compiled steps cover the paper's configuration, the Jacobian transpose map with
        the PD+SMC law at ``beta = kp / kd`` and no feed-forward, and a P or PD law of uniform
        gains with the damped least-squares map, each for the position, position + yaw and
        pose tasks, with or without the posture. They need numba and :attr:`compiled` true.
        """
        if not (self.compiled and _compiled.AVAILABLE):
            return None
        resolver, task_type, map_type = self.bound_law, type(self.task), type(self.joint_map)
        if task_type in (PositionTask, PositionYawTask):
            task_kind = "vector"
        elif task_type is PoseTask:
            task_kind = "pose"
        else:
            return None
        if map_type is JacobianTranspose and isinstance(resolver, SlidingModeResolver) and resolver.is_pure_sliding:
            return task_kind
        if (
            map_type is DampedLeastSquares
            and isinstance(resolver, LinearResolver)
            and resolver.uniform_gains is not None
        ):
            return f"{task_kind}-dls"
        return None

    def _step_tables(self, kind: str) -> _compiled.StepTables:
        """The compiled step's tables for this solver (see :mod:`feedback_ik._compiled`)."""
        model, c = self.robot.model, _compiled
        owns_configuration = model.nq == model.nv and all(
            joint.shortname() in _VECTOR_JOINTS for joint in model.joints[1:]
        )
        scalars = {c.DT: self.dt}
        if self.posture is not None:
            scalars[c.POSTURE_GAIN] = self.posture.gain
            scalars[c.REGULARIZATION] = self.posture.regularization
        if kind.endswith("-dls"):
            scalars[c.KP], scalars[c.KD], scalars[c.FEEDFORWARD] = self.bound_law.uniform_gains
            scalars[c.MAX_DAMPING] = self.joint_map.max_damping
            scalars[c.THRESHOLD] = self.joint_map.threshold
            scalars[c.MIN_DAMPING] = self.joint_map.min_damping
        return c.StepTables(
            self.task.dim,
            self._limits_by_velocity,
            np.full(model.nv, np.inf) if self._velocity_limit is None else self._velocity_limit * self.dt,
            self._posture_reference if owns_configuration and self.posture is not None else None,
            owns_configuration,
            scalars,
        )

    def _targets(self, trajectory: Trajectory, t: FloatArray) -> tuple[Any, FloatArray | None]:
        """Sample a trajectory that matches the task: its targets and, for vector tasks,
        the secant rates."""
        if isinstance(self.task, PoseTask):
            if not isinstance(trajectory, PoseTrajectory):
                raise ShapeMismatchError(
                    f"a pose task needs a PoseTrajectory (SE3 targets), got {type(trajectory).__name__}"
                )
            return trajectory.poses(t), None
        if not isinstance(trajectory, VectorTrajectory):
            raise ShapeMismatchError(
                f"a {self.task.kind} task needs a VectorTrajectory of dimension "
                f"{self.task.coordinate_dim}, got {type(trajectory).__name__}"
            )
        if trajectory.dim != self.task.coordinate_dim:
            raise ShapeMismatchError(
                f"trajectory {trajectory.name!r} has {trajectory.dim} coordinates, but the "
                f"{self.task.kind} task needs {self.task.coordinate_dim} ({', '.join(self.task.axis_labels)})"
            )
        targets = np.asarray(trajectory.positions(t), dtype=float)
        finite = np.isfinite(targets)
        if not np.all(finite):
            index = int(np.argwhere(~finite)[0][0])
            raise InvalidParameterError(
                f"reference {trajectory.name!r} is not finite at t = {t[index]:.6g} s "
                f"(sample {index}): {targets[index]}"
            )
        return targets, self.task.target_rates(targets, self.dt)

    def track(
        self, trajectory: Trajectory, q0: ArrayLike | None = None, progress: ProgressBar | bool | None = None
    ) -> TrackingResult:
        """Run the loop along a trajectory.

        Args:
            trajectory: The reference, matching the task (vector or pose).
            q0: The start configuration; the robot's home by default.
            progress: A progress bar; by default one on standard error, which draws only on
                a terminal and only for runs longer than about a second; ``False`` for none.

        Returns:
            The sampled run and its metrics.

        Raises:
            ShapeMismatchError: if the trajectory does not match the task.
            InvalidParameterError: if the reference is not finite.
            JointLimitError: if ``q0`` is outside the joint limits.
            NonFiniteStateError: if the state stops being finite (names the step and time).
        """
        robot = self.robot
        q = robot.check_configuration(robot.home if q0 is None else q0, what="start configuration q0")
        t = trajectory.sample_times(self.dt)
        self.bound_law.reset()  # a run does not depend on the runs before it
        targets, rates = self._targets(trajectory, t)
        count = t.size
        model, data, frame_id = robot.model, robot.data, self.frame_id
        task, dt = self.task, self.dt
        q_log = np.empty((count, robot.nq))
        e_log = np.empty((count, task.dim))
        frame_jacobian, frame_placement = pin.computeFrameJacobian, pin.updateFramePlacement
        forward, integrate = pin.forwardKinematics, pin.integrate
        task_error = task.error
        reference_frame, lower, upper = FRAME_JACOBIAN_REFERENCE, self._lower, self._upper
        minimum, maximum = np.minimum, np.maximum
        iterations_before = getattr(self.bound_law, "total_iterations", 0)
        fast_resolver, generic_step = self.bound_law, self._generic_step
        if progress is None or progress is True:
            progress = ProgressBar(count - 1)
        bar = progress if isinstance(progress, ProgressBar) else None
        posture, posture_reference = self.posture, self._posture_reference

        compiled = self._compiled_kind()
        empty = np.zeros(0)
        log6, jlog6, difference = pin.log6, pin.Jlog6, pin.difference
        # J_x of the previous step, for the midpoint extrapolation; NaN until there is one.
        previous_jacobian = np.full((task.dim, robot.nv), np.nan)
        compiled_step = None
        if compiled is not None:
            # The compiled steps keep their state in preallocated tables, log q_k and e_k,
            # and integrate q themselves where the configuration is a plain vector.
            tables = self._step_tables(compiled)
            compiled_step = _compiled.STEPS[compiled]
            pose_kind = compiled.startswith("pose")
            sliding = not compiled.endswith("-dls")  # PD+SMC, on the law's current piece
            no_piece = np.zeros((5, task.dim))  # for the DLS steps, which have none
            parameters, state, scratch = tables.parameters, tables.state, tables.scratch
            previous_jacobian = tables.previous_jacobian  # shared with the generic step
            owns_configuration = bool(parameters[_compiled.OWNS_CONFIGURATION])
            _compiled.warm_up(compiled, robot.nv, task.dim)  # before the clock starts
        start = time.perf_counter()
        k = 0
        try:
            for k in range(count - 1):
                step = None
                # One kinematics call per step: the frame Jacobian at q_k, which also places the
                # frame. The compiled steps work on the law's current piece (see _compiled);
                # they decline when the piece changes, and the generic step below takes over.
                jacobian_frame = frame_jacobian(model, data, q, frame_id, reference_frame)
                placement = frame_placement(model, data, frame_id)
                if compiled_step is not None:
                    if posture is not None and not owns_configuration:
                        pull = posture.gain * difference(model, q, posture_reference)
                    else:
                        pull = empty
                    piece = fast_resolver.piece if sliding else no_piece
                    if pose_kind:
                        target_to_frame = targets[k].actInv(placement)  # T_d^-1 T
                        taken = compiled_step(
                            jacobian_frame,
                            placement.rotation,
                            jlog6(target_to_frame),
                            log6(target_to_frame).vector,
                            log6(placement.actInv(targets[k + 1])).vector,
                            k,
                            piece,
                            parameters,
                            pull,
                            state,
                            scratch,
                            q,
                            q_log,
                            e_log,
                        )
                    else:
                        taken = compiled_step(
                            jacobian_frame,
                            placement.homogeneous,
                            targets,
                            rates,
                            k,
                            piece,
                            parameters,
                            pull,
                            state,
                            scratch,
                            q,
                            q_log,
                            e_log,
                        )
                    if sliding and taken != _DECLINED:
                        fast_resolver.total_iterations += 1
                    if taken == _TAKEN:  # q holds q_{k+1}, and the logs are written
                        if k % _FINITE_CHECK_EVERY == 0:
                            if not np.isfinite(q).all():
                                break
                            if bar is not None:
                                bar.update(k)
                        continue
                    if taken != _DECLINED:  # the increment, already within the velocity limits
                        step = state[_compiled.INCREMENT].copy()
                if step is None:
                    step, e_log[k] = generic_step(
                        q,
                        placement,
                        jacobian_frame,
                        targets[k],
                        targets[k + 1],
                        None if rates is None else rates[k],
                        previous_jacobian,
                    )
                q_next = minimum(maximum(integrate(model, q, step), lower), upper)
                q_log[k] = q
                q = q_next
                # Checked at every generic step: a non-finite state would make the next
                # step's linear algebra fail (its cost is small beside the step's).
                if not np.isfinite(q_next).all():
                    break
                if bar is not None and k % _FINITE_CHECK_EVERY == 0:
                    bar.update(k)
        except FeedbackIKError as error:
            raise type(error)(f"at step {k} (t = {t[k]:.6g} s): {error}") from error
        finally:
            if bar is not None:
                bar.close()
        loop_seconds = time.perf_counter() - start
        self._check_finite(q_log, e_log, q, t, k)

        forward(model, data, q)
        placement = frame_placement(model, data, frame_id)
        q_log[-1] = q
        e_log[-1] = task_error(placement, targets[-1])
        if rates is None:
            # The frame's poses, from the logged configurations (kept out of the loop).
            x = np.empty((count, 7))
            for index, configuration in enumerate(q_log):
                forward(model, data, configuration)
                x[index] = pin.SE3ToXYZQUAT(frame_placement(model, data, frame_id))
            x_d = np.array([pin.SE3ToXYZQUAT(target) for target in targets])
            position, position_d = x[:, :3], x_d[:, :3]
            orientation_error = np.array(
                [
                    pin.log3(pin.XYZQUATToSE3(row).rotation.T @ target.rotation)
                    for row, target in zip(x, targets, strict=True)
                ]
            )
        else:
            x_d = targets
            x = task.coordinates_from_errors(targets, e_log)
            position, position_d = x[:, :3], x_d[:, :3]
            orientation_error = None
        return TrackingResult(
            t=t,
            q=q_log,
            x=x,
            x_d=x_d,
            e=e_log,
            axis_labels=task.axis_labels,
            position=np.array(position),
            position_d=np.array(position_d),
            robot=robot.name,
            task=task.kind,
            law=self.law.name,
            joint_map=self.joint_map.name,
            trajectory=trajectory.name,
            dt=dt,
            loop_seconds=loop_seconds,
            solver_iterations=getattr(self.bound_law, "total_iterations", 0) - iterations_before,
            workspace=robot.workspace,
            orientation_error=orientation_error,
            source_robot=robot,
        )

    def _generic_step(
        self,
        q: FloatArray,
        placement: pin.SE3,
        jacobian_frame: FloatArray,
        target: Any,
        target_next: Any,
        rate: FloatArray | None,
        previous_jacobian: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """One step of the loop in numpy, for any task, law and map (see the module docstring).

        Args:
            q: The configuration ``q_k``.
            placement: The frame's pose at ``q_k``.
            jacobian_frame: The world-aligned frame Jacobian at ``q_k``.
            target, target_next: The reference at ``t_k`` and ``t_{k+1}``.
            rate: The reference's secant rate for vector tasks, or ``None`` to take it from
                the task at ``q_k`` (the pose task's).
            previous_jacobian: ``J_x`` at the previous step (NaN before the first); receives
                ``J_x`` at ``q_k``.

        Returns:
            The joint increment ``(M u + N w) dt``, within the velocity limits, and ``e_k``.
        """
        task, dt, posture = self.task, self.dt, self.posture
        jacobian_now = task.jacobian(placement, jacobian_frame, target)
        jacobian = midpoint_jacobian(np.ascontiguousarray(jacobian_now), previous_jacobian)
        previous_jacobian[:] = jacobian_now
        e = task.error(placement, target)
        c = task.reference_rate(placement, target, target_next, dt) if rate is None else rate
        held_joints = self._limited_joints.held(q)
        free = None if held_joints is None else np.ones(self.robot.nv)
        while True:
            # A joint on a limit that the step would push further is held, and the loop is
            # solved without it, so that the law sees the motion it gets.
            held = jacobian if free is None else jacobian * free
            M, A = self.joint_map.compute(held)
            if posture is not None:
                null_velocity, task_leak = posture.null_space_velocity(
                    self.robot.model, q, self._posture_reference, held, free
                )
                step = (np.dot(M, self.bound_law.resolve(e, c - task_leak, A)) + null_velocity) * dt
            else:
                step = np.dot(M, self.bound_law.resolve(e, c, A)) * dt
            if free is None:
                break
            at_lower, at_upper = held_joints
            pushed = ((at_lower & (step < 0.0)) | (at_upper & (step > 0.0))) & (free > 0.0)
            if not pushed.any():
                break
            free[pushed] = 0.0
        if self._velocity_limit is not None:
            step = within_velocity_limits(step, self._velocity_limit * dt)
        return step, e

    @staticmethod
    def _check_finite(q_log: FloatArray, e_log: FloatArray, q_last: FloatArray, t: FloatArray, k: int) -> None:
        """Stop with the first non-finite step, rather than return NaN."""
        finite = np.isfinite(q_log[: k + 1]).all(axis=1) & np.isfinite(e_log[: k + 1]).all(axis=1)
        if not finite.all() or not np.isfinite(q_last).all():
            bad = int(np.argmin(finite)) if not finite.all() else k + 1
            raise NonFiniteStateError(
                f"the loop produced a non-finite state at step {bad} (t = {t[min(bad, t.size - 1)]:.6g} s); "
                "the run was stopped. Check the gains, dt and the reference."
            )


def track(
    robot: Robot,
    task: Task,
    trajectory: Trajectory,
    law: FeedbackLaw | None = None,
    joint_map: JointMap | None = None,
    dt: float = 1e-3,
    q0: ArrayLike | None = None,
) -> TrackingResult:
    """Track a trajectory with feedback IK: :class:`FeedbackIK` in one call.

    Args:
        robot: The robot.
        task: The task (position, position + yaw or pose).
        trajectory: The reference.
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
