"""The task interface: an error, its Jacobian, and the targets it follows.

A task turns the robot's kinematics at one configuration (a
:class:`~feedback_ik.kinematics.KinematicsContext`) and a target into

* the error ``e = x_d - x`` of the paper's eq. (17), in the task's own coordinates, and
* the Jacobian ``J_x`` (``m x nv``) of the measured task coordinates, such that along any
  motion ``de/dt = (rate of the target) - J_x dq/dt``.

The feedback loop needs nothing else from a robot: this is what makes the method
independent of the number of DOF and of the geometry. A task also owns its target type:
how a trajectory of its targets is sampled and checked, what target holds the robot where
it is, and how its coordinates appear in results.

Besides its maths, a task carries where it sits in the stack (:mod:`feedback_ik.stack`):

* ``priority``: its level, 0 the highest; a level never disturbs the levels above it;
* ``weight``: within a level, ``e``, ``J_x`` and the rate are scaled by ``sqrt(weight)``,
  so that where tasks of one level conflict the step minimises the weighted sum of squares;
* ``law``: its feedback law; the solver's (the paper's PD+SMC by default) when ``None``;
* ``joint_map``: the map of its level; the solver's when ``None``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .. import _compiled
from .._compiled_checks import pose_is_valid, poses_are_valid
from ..checks import (
    LARGEST,
    RIGID_TOLERANCE,
    check_instance,
    check_pose,
    check_real,
    check_rotation,
    check_text,
    check_translation,
    float_array,
    rigid_motion_error,
)
from ..exceptions import InvalidParameterError, ShapeMismatchError
from ..laws import FeedbackLaw
from ..maps import JointMap
from ..poses import PoseSamples, pose_matrices, xyzquat
from ..trajectories import PoseTrajectory, Trajectory, VectorTrajectory

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext
    from ..robot import Robot

FloatArray = NDArray[np.float64]

_TWO_PI = 2.0 * math.pi


def wrap_angle(angle: float) -> float:
    """Wrap an angle to ``(-pi, pi]`` [rad]."""
    wrapped = math.remainder(angle, _TWO_PI)
    return math.pi if wrapped == -math.pi else wrapped


def wrap_angles(angles: FloatArray) -> FloatArray:
    """Wrap an array of angles to ``(-pi, pi]`` [rad]."""
    wrapped = np.remainder(np.asarray(angles, dtype=float) + math.pi, _TWO_PI) - math.pi
    return np.where(wrapped <= -math.pi, math.pi, wrapped)


def yaw_of(rotation_frame_to_world: FloatArray) -> float:
    """Heading of the frame's x axis about world z, ``atan2(R[1, 0], R[0, 0])`` [rad].

    For the SCARA this is the paper's ``phi_z = theta1 + theta2 - theta4`` (eq. 11).
    """
    return math.atan2(rotation_frame_to_world[1, 0], rotation_frame_to_world[0, 0])


def world_to_local(rotation_frame_to_world: FloatArray, jacobian_world_aligned: FloatArray) -> FloatArray:
    """``diag(R^T, R^T) J``: a world-aligned frame Jacobian in the frame's own axes (``LOCAL``)."""
    rotation_world_to_frame = rotation_frame_to_world.T
    return np.vstack(
        (
            np.dot(rotation_world_to_frame, jacobian_world_aligned[:3]),
            np.dot(rotation_world_to_frame, jacobian_world_aligned[3:]),
        )
    )


class Task(ABC):
    """An error extractor, with its place in the stack.

    Args:
        weight: Weight within the task's level, > 0 (see the module docstring).
        priority: The task's level, an integer >= 0; 0 is the highest.
        law: The task's own feedback law; the solver's when ``None``.
        joint_map: The map of the task's level; the solver's when ``None``.
        name: A name for results; ``"<kind>:<frame>"`` by default.

    Attributes:
        dim: Size ``m`` of the error ``e`` (and number of rows of ``J_x``).
        coordinate_dim: Size of the task coordinates ``x`` stored in results.
        axis_labels: Names of the error components, with units.
        frames: The frames the task reads from the kinematics context.
        needs_center_of_mass: Whether it reads the centre of mass.
        rate_depends_on_state: Whether the reference rate depends on ``q`` (true when the
            error lives in a moving frame, as the SE3 error does).
        position_in_coordinates: Whether the first three coordinates are a position in the
            world [m] (results then report position errors).
    """

    dim: int
    coordinate_dim: int
    axis_labels: tuple[str, ...]
    kind: ClassVar[str]
    needs_center_of_mass: ClassVar[bool] = False
    rate_depends_on_state: ClassVar[bool] = False
    position_in_coordinates: ClassVar[bool] = False

    def __init__(
        self,
        *,
        weight: float = 1.0,
        priority: int = 0,
        law: FeedbackLaw | None = None,
        joint_map: JointMap | None = None,
        name: str | None = None,
    ) -> None:
        weight = check_real(weight, f"{type(self).__name__} weight", positive=True, expected="a finite number > 0")
        if weight < 1.0 / LARGEST:
            raise InvalidParameterError(
                f"{type(self).__name__} weight must be at least {1.0 / LARGEST:g}, got {weight!r}"
            )
        if not isinstance(priority, int | np.integer) or isinstance(priority, bool) or priority < 0:
            raise InvalidParameterError(f"{type(self).__name__} priority must be an integer >= 0, got {priority!r}")
        if law is not None:
            check_instance(law, FeedbackLaw, f"{type(self).__name__} law")
        if joint_map is not None:
            check_instance(joint_map, JointMap, f"{type(self).__name__} joint_map")
        if name is not None:
            check_text(name, f"{type(self).__name__} name")
        self.weight = float(weight)
        self.priority = int(priority)
        self.law = law
        self.joint_map = joint_map
        self._name = name

    @property
    def frames(self) -> tuple[str, ...]:
        return ()

    @property
    def name(self) -> str:
        """The task's name in results."""
        if self._name is not None:
            return self._name
        return ":".join((self.kind, *self.frames))

    def __repr__(self) -> str:
        frames = ", ".join(repr(frame) for frame in self.frames)
        return f"{type(self).__name__}({frames}{', ' if frames else ''}priority={self.priority}, weight={self.weight})"

    def bind(self, robot: Robot) -> None:
        """Check the task against a robot (its frames exist) before a run; tasks whose size
        depends on the robot set it here."""
        for frame in self.frames:
            robot.frame_id(frame)

    @abstractmethod
    def error(self, context: KinematicsContext, target: Any) -> FloatArray:
        """Error ``e = x_d - x`` (eq. 17) between the target and the robot at ``context.q``."""

    @abstractmethod
    def jacobian(self, context: KinematicsContext, target: Any) -> FloatArray:
        """Jacobian ``J_x`` (``dim x nv``) with ``de/dt = rate - J_x dq/dt``."""

    @abstractmethod
    def coordinates(self, context: KinematicsContext) -> FloatArray:
        """Task coordinates ``x`` at ``context.q``, for results."""

    @abstractmethod
    def current_target(self, context: KinematicsContext) -> Any:
        """The target that the robot meets at ``context.q``: holding it keeps it there."""

    @abstractmethod
    def check_target(self, target: Any, what: str = "target") -> Any:
        """Validate one target; return it in the type the task computes with."""

    @abstractmethod
    def sample(self, trajectory: Trajectory, t: FloatArray) -> Sequence[Any]:
        """The targets of a trajectory at the times ``t``, checked.

        Raises:
            ShapeMismatchError: if the trajectory does not give this task's targets.
            InvalidParameterError: if a sample is not finite.
        """

    def coordinates_from_errors(self, targets: Any, errors: FloatArray) -> FloatArray:
        """Task coordinates ``x = x_d - e`` of a run, from its targets and errors; only for
        tasks whose error is a plain (or angle-wrapped) difference."""
        raise NotImplementedError(f"{type(self).__name__} errors do not invert to coordinates")

    def target_coordinates(self, target: Any) -> FloatArray:
        """The task coordinates of a target, for results (``x_d``)."""
        return np.asarray(target, dtype=float)

    def targets_coordinates(self, targets: Sequence[Any]) -> FloatArray:
        """The task coordinates of a run's sampled targets, one row each (``x_d``)."""
        return np.array([self.target_coordinates(target) for target in targets])

    def reference_rate(self, context: KinematicsContext, target: Any, target_next: Any, dt: float) -> FloatArray:
        """Secant rate of the error due to the target alone over one step ``dt`` [s].

        ``(e(q, target_next) - e(q, target)) / dt``: the feed-forward ``dx_d`` of eq. (18)
        as the discrete loop sees it.
        """
        return (self.error(context, target_next) - self.error(context, target)) / dt

    def target_rates(self, targets: Any, dt: float) -> FloatArray | None:
        """Secant rates of sampled targets, ``(N-1, dim)``, when they do not depend on the
        state; ``None`` otherwise (the loop then calls :meth:`reference_rate`)."""
        return None

    #: The compiled prologue (see :mod:`feedback_ik._compiled`) that computes the error and
    #: Jacobian of the class that declares it: ``"vector"``, ``"pose"`` or ``None``.
    compiled_prologue: ClassVar[str | None] = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "compiled_prologue" in cls.__dict__:
            cls._prologue_owner = cls

    def compiled_twin(self) -> str | None:
        """The compiled prologue that computes this task's error and Jacobian, or ``None``:
        the declaring class's, as long as ``error`` and ``jacobian`` are still its own (a
        subclass that overrides the maths falls back to numpy; one that does not keeps it)."""
        owner = getattr(type(self), "_prologue_owner", None)
        if owner is None or type(self).error is not owner.error or type(self).jacobian is not owner.jacobian:
            return None
        return owner.compiled_prologue


class FrameTask(Task):
    """A task that drives one frame.

    Args:
        frame: The frame's name.
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name`` (see :class:`Task`).
    """

    def __init__(self, frame: str, **options: Any) -> None:
        super().__init__(**options)
        self.frame = check_text(frame, f"{type(self).__name__} frame")

    @property
    def frames(self) -> tuple[str, ...]:
        return (self.frame,)


class VectorTask(Task):
    """A task whose targets are plain coordinate vectors, ``e = x_d - x``."""

    def check_target(self, target: Any, what: str = "target") -> FloatArray:
        labels = ", ".join(self.axis_labels)
        values = float_array(target, f"{what} of a {self.kind} task", f"{self.coordinate_dim} numbers ({labels})")
        if values.shape != (self.coordinate_dim,):
            raise ShapeMismatchError(
                f"{what} of a {self.kind} task must have shape ({self.coordinate_dim},) "
                f"({', '.join(self.axis_labels)}), got {values.shape}"
            )
        if not np.isfinite(values).all():
            raise InvalidParameterError(f"{what} is not finite: {values}")
        if values.size and float(np.abs(values).max()) > LARGEST:
            raise InvalidParameterError(f"{what} has a value of {np.abs(values).max():.3g}; at most {LARGEST:g}")
        return values

    def sample(self, trajectory: Trajectory, t: FloatArray) -> FloatArray:
        if not isinstance(trajectory, VectorTrajectory):
            raise ShapeMismatchError(
                f"a {self.kind} task needs a VectorTrajectory of dimension "
                f"{self.coordinate_dim}, got {type(trajectory).__name__}"
            )
        if trajectory.dim != self.coordinate_dim:
            raise ShapeMismatchError(
                f"trajectory {trajectory.name!r} has {trajectory.dim} coordinates, but the "
                f"{self.kind} task needs {self.coordinate_dim} ({', '.join(self.axis_labels)})"
            )
        targets = float_array(
            trajectory.positions(t), f"reference {trajectory.name!r}", "an array of numbers at the sample times"
        )
        if targets.shape != (t.size, self.coordinate_dim):
            raise ShapeMismatchError(
                f"reference {trajectory.name!r} gave shape {targets.shape} at {t.size} sample times, expected "
                f"({t.size}, {self.coordinate_dim})"
            )
        valid = np.abs(targets) <= LARGEST  # False for NaN too
        if not np.all(valid):
            index = int(np.argwhere(~valid)[0][0])
            raise InvalidParameterError(
                f"reference {trajectory.name!r} is not finite or larger than {LARGEST:g} at t = {t[index]:.6g} s "
                f"(sample {index}): {targets[index]}"
            )
        return targets

    def current_target(self, context: KinematicsContext) -> FloatArray:
        return self.coordinates(context)

    def coordinates_from_errors(self, targets: FloatArray, errors: FloatArray) -> FloatArray:
        """Task coordinates ``x = x_d - e`` of a run, from its targets and errors."""
        return targets - errors

    def target_rates(self, targets: FloatArray, dt: float) -> FloatArray | None:
        return np.diff(targets, axis=0) / dt


class PoseTargetTask(Task):
    """A task whose targets are poses (``pinocchio.SE3``), sampled from a pose trajectory."""

    coordinate_dim = 7

    def target_coordinates(self, target: pin.SE3) -> FloatArray:
        return pin.SE3ToXYZQUAT(target)

    def check_target(self, target: Any, what: str = "target") -> pin.SE3:
        compiled = isinstance(target, pin.SE3) and _compiled.AVAILABLE
        if compiled and pose_is_valid(target.homogeneous, LARGEST, RIGID_TOLERANCE):
            return target  # what check_pose passes (the same sums, compiled)
        return check_pose(target, what, self.kind)

    def sample(self, trajectory: Trajectory, t: FloatArray) -> PoseSamples:
        if not isinstance(trajectory, PoseTrajectory):
            raise ShapeMismatchError(
                f"a {self.kind} task needs a PoseTrajectory (SE3 targets), got {type(trajectory).__name__}"
            )
        matrices = trajectory.matrices(t)
        if matrices.shape != (t.size, 4, 4):
            raise ShapeMismatchError(
                f"reference {trajectory.name!r} gave {matrices.shape[0]} poses at {t.size} sample times"
            )
        plain = matrices.dtype == np.float64 and matrices.flags.c_contiguous  # the one signature compiled
        if _compiled.AVAILABLE and plain and poses_are_valid(matrices, LARGEST, RIGID_TOLERANCE):
            return PoseSamples(matrices)  # what the checks below pass (the same sums, compiled)
        rotations, translations = matrices[:, :3, :3], matrices[:, :3, 3]
        if not np.isfinite(rotations).all():
            index = int(np.argmax(~np.isfinite(rotations).reshape(len(matrices), -1).all(axis=1)))
            raise InvalidParameterError(f"reference {trajectory.name!r} is not finite at t = {t[index]:.6g} s")
        if not np.isfinite(translations).all() or float(np.abs(translations).max()) > LARGEST:
            index = int(np.argmax(~(np.abs(translations) <= LARGEST).all(axis=1)))
            check_translation(translations[index], f"reference {trajectory.name!r} at t = {t[index]:.6g} s")
            raise InvalidParameterError(f"reference {trajectory.name!r} is not finite at t = {t[index]:.6g} s")
        orthonormal, determinant = rigid_motion_error(rotations)
        if not (orthonormal <= RIGID_TOLERANCE and determinant <= RIGID_TOLERANCE):
            errors = [max(rigid_motion_error(rotation)) for rotation in rotations]
            index = int(np.argmax(errors))
            check_rotation(rotations[index], f"reference {trajectory.name!r} at t = {t[index]:.6g} s")
        return PoseSamples(matrices)

    def targets_coordinates(self, targets: Sequence[Any]) -> FloatArray:
        return xyzquat(pose_matrices(targets))
