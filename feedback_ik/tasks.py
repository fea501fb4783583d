"""Task-space error extractors: position, position + yaw, and full SE3 pose.

A task turns the pose of one frame, ``transform_frame_to_world``, and a target into

* the error ``e = x_d - x`` of the paper's eq. (17), in the task's own coordinates, and
* the Jacobian ``J_x`` (``m x nv``) of the measured task coordinates, such that along any
  motion ``de/dt = (rate of the target) - J_x dq/dt``.

The feedback loop needs nothing else from a robot: this is what makes the method
independent of the number of DOF and of the geometry. Tasks hold no robot-specific code.

Every task takes the frame Jacobian from Pinocchio in :data:`FRAME_JACOBIAN_REFERENCE`,
``LOCAL_WORLD_ALIGNED``: the 6 x nv Jacobian of the frame's velocity (linear part first)
at the frame's origin, in world axes. (``computeFrameJacobian`` in that frame also updates
the frame's placement, which the ``LOCAL`` variant does not.)
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .exceptions import InvalidParameterError

FloatArray = NDArray[np.float64]

_TWO_PI = 2.0 * math.pi

#: The Pinocchio frame in which every task wants the frame Jacobian.
FRAME_JACOBIAN_REFERENCE = pin.LOCAL_WORLD_ALIGNED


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


class Task(ABC):
    """Error extractor for one frame.

    Attributes:
        frame: The name of the driven frame.
        dim: Size ``m`` of the error ``e`` (and number of rows of ``J_x``).
        coordinate_dim: Size of the task coordinates ``x`` stored in results.
        axis_labels: Names of the error components, with units.
        rate_depends_on_state: Whether the reference rate term depends on ``q`` (true for
            SE3, whose error lives in the tool frame).
    """

    dim: ClassVar[int]
    coordinate_dim: ClassVar[int]
    axis_labels: ClassVar[tuple[str, ...]]
    kind: ClassVar[str]
    rate_depends_on_state: ClassVar[bool] = False

    def __init__(self, frame: str) -> None:
        self.frame = frame

    def __repr__(self) -> str:
        return f"{type(self).__name__}(frame={self.frame!r})"

    @abstractmethod
    def coordinates(self, transform_frame_to_world: pin.SE3) -> FloatArray:
        """Task coordinates ``x`` of a frame pose (eq. 12 for the SCARA)."""

    @abstractmethod
    def error(self, transform_frame_to_world: pin.SE3, target: Any) -> FloatArray:
        """Error ``e = x_d - x`` (eq. 17) between the target and the frame pose."""

    @abstractmethod
    def jacobian(self, transform_frame_to_world: pin.SE3, frame_jacobian: FloatArray, target: Any) -> FloatArray:
        """Jacobian ``J_x`` (``dim x nv``) with ``de/dt = rate - J_x dq/dt``.

        Args:
            transform_frame_to_world: The frame's pose at the configuration.
            frame_jacobian: The 6 x nv frame Jacobian in :data:`FRAME_JACOBIAN_REFERENCE`.
            target: The target (used by the SE3 task only).
        """

    def reference_rate(self, transform_frame_to_world: pin.SE3, target: Any, target_next: Any, dt: float) -> FloatArray:
        """Secant rate of the error due to the target alone over one step ``dt`` [s].

        ``(e(x, target_next) - e(x, target)) / dt``: the feed-forward ``dx_d`` of eq. (18)
        as the discrete loop sees it. Vector tasks override it with a state-free version.
        """
        return (self.error(transform_frame_to_world, target_next) - self.error(transform_frame_to_world, target)) / dt

    def coordinates_from_errors(self, targets: FloatArray, errors: FloatArray) -> FloatArray:
        """Task coordinates ``x = x_d - e`` of a run, from its targets and errors.

        Only for vector tasks, whose error is a plain (or angle-wrapped) difference.
        """
        raise NotImplementedError(f"{type(self).__name__} errors do not invert to coordinates")

    def target_rates(self, targets: FloatArray, dt: float) -> FloatArray:
        """Secant rates ``(x_d[k+1] - x_d[k]) / dt`` of a sampled vector target, ``(N-1, dim)``.

        Only for tasks whose rate does not depend on the state.
        """
        raise NotImplementedError(f"{type(self).__name__} has a state-dependent reference rate")


class PositionTask(Task):
    """Position of a frame's origin in the world frame [m]: ``x = p``, ``e = p_d - p``.

    ``J_x`` is the linear part of the world-aligned frame Jacobian.
    """

    dim = 3
    coordinate_dim = 3
    axis_labels = ("x [m]", "y [m]", "z [m]")
    kind = "position"

    def coordinates(self, transform_frame_to_world: pin.SE3) -> FloatArray:
        return np.array(transform_frame_to_world.translation)

    def error(self, transform_frame_to_world: pin.SE3, target: FloatArray) -> FloatArray:
        return target - transform_frame_to_world.translation

    def jacobian(self, transform_frame_to_world: pin.SE3, frame_jacobian: FloatArray, target: Any = None) -> FloatArray:
        return frame_jacobian[:3]

    def coordinates_from_errors(self, targets: FloatArray, errors: FloatArray) -> FloatArray:
        return targets - errors

    def target_rates(self, targets: FloatArray, dt: float) -> FloatArray:
        return np.diff(targets, axis=0) / dt


class PositionYawTask(Task):
    """Position [m] and yaw [rad]: the paper's ``x = [X, Y, Z, phi_z]`` (eq. 12).

    The yaw is the heading of the frame's x axis ``a = R e_x`` about world z,
    ``psi = atan2(a_y, a_x)``, and its error is wrapped to ``(-pi, pi]``. Its Jacobian row
    follows from ``da/dt = omega x a``:

        dpsi/dt = omega_z - a_z (a_x omega_x + a_y omega_y) / (a_x^2 + a_y^2),

    which is ``omega_z`` whenever the x axis is horizontal (always, on a SCARA). The yaw is
    undefined when the x axis is vertical; ``a_x^2 + a_y^2`` is floored at
    :attr:`min_horizontal_norm_squared` there, so the row stays finite.
    """

    dim = 4
    coordinate_dim = 4
    axis_labels = ("x [m]", "y [m]", "z [m]", "yaw [rad]")
    kind = "position_yaw"
    min_horizontal_norm_squared = 1e-12

    def __init__(self, frame: str) -> None:
        super().__init__(frame)
        self._selection_horizontal = np.zeros((4, 6))
        self._selection_horizontal[:3, :3] = np.eye(3)
        self._selection_horizontal[3, 5] = 1.0

    def coordinates(self, transform_frame_to_world: pin.SE3) -> FloatArray:
        p = transform_frame_to_world.translation
        return np.array([p[0], p[1], p[2], yaw_of(transform_frame_to_world.rotation)])

    def error(self, transform_frame_to_world: pin.SE3, target: FloatArray) -> FloatArray:
        px, py, pz = transform_frame_to_world.translation.tolist()
        rotation = transform_frame_to_world.rotation
        x_d, y_d, z_d, yaw_d = target.tolist()
        yaw = math.atan2(rotation[1, 0], rotation[0, 0])
        return np.array([x_d - px, y_d - py, z_d - pz, wrap_angle(yaw_d - yaw)])

    def jacobian(self, transform_frame_to_world: pin.SE3, frame_jacobian: FloatArray, target: Any = None) -> FloatArray:
        ax, ay, az = transform_frame_to_world.rotation[:, 0].tolist()
        if az == 0.0:  # horizontal x axis (a SCARA): the yaw rate is omega_z
            return np.dot(self._selection_horizontal, frame_jacobian)
        scale = -az / max(ax * ax + ay * ay, self.min_horizontal_norm_squared)
        selection = self._selection_horizontal.copy()
        selection[3, 3], selection[3, 4] = scale * ax, scale * ay
        return np.dot(selection, frame_jacobian)

    def coordinates_from_errors(self, targets: FloatArray, errors: FloatArray) -> FloatArray:
        coordinates = targets - errors
        coordinates[:, 3] = wrap_angles(coordinates[:, 3])
        return coordinates

    def target_rates(self, targets: FloatArray, dt: float) -> FloatArray:
        rates = np.diff(targets, axis=0)
        rates[:, 3] = wrap_angles(rates[:, 3])
        return rates / dt


class PoseTask(Task):
    """Full SE3 pose: ``e = log6(T^-1 T_d)``, the twist in the frame (tool) that takes the
    current pose ``T`` to the target ``T_d`` in unit time, linear part first [m, rad].

    With ``X = T^-1 T_d``, a joint motion moves ``T`` by ``T exp(J_local dq)``, and
    ``log6(X^-1 exp(xi)) = log6(X^-1) + Jlog6(X^-1) xi + O(xi^2)`` gives
    ``J_x = Jlog6(X^-1) J_local``, with ``J_local = diag(R^T, R^T) J_world_aligned``. Both
    ``log6`` and ``Jlog6`` are Pinocchio's.
    Task coordinates are ``[p, quaternion (x, y, z, w)]``.
    """

    dim = 6
    coordinate_dim = 7
    axis_labels = ("vx [m]", "vy [m]", "vz [m]", "wx [rad]", "wy [rad]", "wz [rad]")
    kind = "pose"
    rate_depends_on_state = True

    def __init__(self, frame: str) -> None:
        super().__init__(frame)
        self._world_to_local = np.zeros((6, 6))

    def coordinates(self, transform_frame_to_world: pin.SE3) -> FloatArray:
        return pin.SE3ToXYZQUAT(transform_frame_to_world)

    def error(self, transform_frame_to_world: pin.SE3, target: pin.SE3) -> FloatArray:
        return pin.log6(transform_frame_to_world.actInv(target)).vector

    def jacobian(self, transform_frame_to_world: pin.SE3, frame_jacobian: FloatArray, target: pin.SE3) -> FloatArray:
        rotation_world_to_frame = transform_frame_to_world.rotation.T
        self._world_to_local[:3, :3] = rotation_world_to_frame
        self._world_to_local[3:, 3:] = rotation_world_to_frame
        jlog = pin.Jlog6(target.actInv(transform_frame_to_world))
        return np.dot(np.dot(jlog, self._world_to_local), frame_jacobian)


TASKS: dict[str, type[Task]] = {cls.kind: cls for cls in (PositionTask, PositionYawTask, PoseTask)}


def make_task(kind: str, frame: str) -> Task:
    """Build a task by its kind name (``"position"``, ``"position_yaw"`` or ``"pose"``)."""
    if kind not in TASKS:
        raise InvalidParameterError(f"unknown task kind {kind!r}; expected one of {', '.join(TASKS)}")
    return TASKS[kind](frame)
