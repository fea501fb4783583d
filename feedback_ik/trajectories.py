"""Reference trajectories: the set point of the feedback loop.

Two families, matching the two kinds of task:

* :class:`VectorTrajectory` gives task coordinates ``x_d(t)`` and their rate, for the
  position (3) and position + yaw (4) tasks: the paper's eq. (20)-(22), any callable of
  ``t``, or time-stamped waypoints joined by a cubic spline.
* :class:`PoseTrajectory` gives SE3 poses ``T_d(t)`` (``transform_target_to_world``) and
  their body twists, for the full pose task.

Times are in seconds, positions in metres, angles in radians. Every trajectory is defined
on ``[0, duration]``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .checks import check_flag, check_pose, check_pose_array, check_real, check_text, check_translation, real_array
from .exceptions import InvalidParameterError, ShapeMismatchError
from .poses import compose, exp3, pose_matrices

FloatArray = NDArray[np.float64]


def _check_duration(duration: float) -> float:
    return check_real(duration, "trajectory duration", positive=True, expected="a positive number of seconds")


def _check_step(step: float, name: str) -> float:
    """A finite-difference step [s]: positive and at least 1e-12 s."""
    value = check_real(step, name, positive=True)
    if value < 1e-12:
        raise InvalidParameterError(f"{name} must be at least 1e-12 s, got {value!r}")
    return value


def _check_name(name: Any) -> str:
    return check_text(name, "trajectory name")


def _angle_columns(columns: Any, dim: int) -> list[int]:
    """Column indices within ``[0, dim)``, from a sequence of integers."""
    if isinstance(columns, str) or not isinstance(columns, Sequence | np.ndarray) or np.ndim(columns) != 1:
        raise InvalidParameterError(f"angle_columns must be a sequence of column indices, got {columns!r:.80}")
    chosen = []
    for column in columns:
        if isinstance(column, bool) or not isinstance(column, int | np.integer) or not 0 <= column < dim:
            raise InvalidParameterError(f"angle_columns must hold column indices in [0, {dim}), got {column!r:.80}")
        chosen.append(int(column))
    return chosen


def _check_finite(name: str, values: FloatArray, t: FloatArray | None = None) -> FloatArray:
    """Reject NaN and inf, naming the first bad sample (and its time, if known)."""
    finite = np.isfinite(values)
    if not np.all(finite):
        index = int(np.argwhere(~finite)[0][0])
        when = f" at t = {t[index]:.6g} s" if t is not None and t.ndim == 1 else ""
        raise InvalidParameterError(f"{name} has a non-finite value (sample {index}{when}): {values[index]}")
    return values


class SampleGrid:
    """The loop's sample times on ``[0, duration]``: ``t_k = k dt`` for ``k = 0 .. N - 1``,
    then ``t_N = duration``, with ``N = ceil(duration / dt)`` steps.

    A run always ends on its trajectory's end: when the duration is a multiple of ``dt``
    every interval is ``dt``; otherwise the last is the remainder, ``duration - (N - 1) dt <
    dt``, and the loop still takes it as one step, so that its last target is
    ``x_d(duration)`` and not the sample before it.

    Attributes:
        duration: The run's length [s].
        dt: The control period [s].
        steps: ``N``, the number of steps (the run has ``N + 1`` samples).
    """

    __slots__ = ("dt", "duration", "steps")

    def __init__(self, duration: float, dt: float, steps: int) -> None:
        self.duration, self.dt, self.steps = float(duration), float(dt), int(steps)

    @classmethod
    def of(cls, duration: float, dt: float) -> SampleGrid:
        """The grid of a trajectory of ``duration`` [s] sampled every ``dt`` [s].

        Raises:
            InvalidParameterError: for a ``dt`` that is not a positive number, or is longer
                than the trajectory.
        """
        dt = float(dt)
        if not math.isfinite(dt) or dt <= 0.0:
            raise InvalidParameterError(f"dt must be a positive number of seconds, got {dt}")
        duration = float(duration)
        if dt > duration * (1.0 + 1e-9):
            raise InvalidParameterError(f"dt = {dt} s is longer than the trajectory ({duration} s)")
        return cls(duration, dt, max(math.ceil(duration / dt - 1e-9), 1))

    def times(self, indices: ArrayLike) -> FloatArray:
        """``t_k`` [s] for each sample index ``k`` in ``0 .. steps``."""
        k = np.asarray(indices, dtype=np.int64)
        return np.where(k == self.steps, self.duration, k * self.dt)

    def window(self, first: int, last: int) -> FloatArray:
        """``t_first .. t_last`` [s], both included."""
        return self.times(np.arange(first, last + 1))

    def time(self, k: int) -> float:
        """``t_k`` [s] of one sample."""
        return self.duration if k >= self.steps else k * self.dt

    def matches(self, other: SampleGrid) -> bool:
        """Whether two grids have the same samples (the same steps and end, to 1e-9)."""
        return self.steps == other.steps and math.isclose(self.duration, other.duration, rel_tol=1e-9)

    def __repr__(self) -> str:
        return f"SampleGrid(duration={self.duration!r}, dt={self.dt!r}, steps={self.steps})"


class Trajectory(ABC):
    """A reference defined on ``[0, duration]`` [s].

    Attributes:
        duration: Length of the trajectory [s].
        name: A short name for tables and files.
    """

    duration: float
    name: str = "trajectory"

    def sample_grid(self, dt: float) -> SampleGrid:
        """The loop's sample times at ``dt`` [s], as a :class:`SampleGrid` that gives any
        window of them without making the whole run's array."""
        return SampleGrid.of(self.duration, dt)

    def sample_times(self, dt: float) -> FloatArray:
        """Every sample time of a run at ``dt`` [s]: ``t_k = k dt`` for ``k = 0 .. N - 1``, then
        ``t_N = duration`` (see :class:`SampleGrid`).

        Raises:
            InvalidParameterError: for a ``dt`` that is not a positive number, or is longer than
                the trajectory.
        """
        grid = self.sample_grid(dt)
        return grid.window(0, grid.steps)


class VectorTrajectory(Trajectory):
    """Task coordinates ``x_d(t)`` in R^dim and their rate ``dx_d/dt``.

    Attributes:
        dim: Number of coordinates (3 for position, 4 for position + yaw).
    """

    dim: int

    @abstractmethod
    def positions(self, t: FloatArray) -> FloatArray:
        """``x_d`` at each time, shape ``(N, dim)``."""

    @abstractmethod
    def velocities(self, t: FloatArray) -> FloatArray:
        """``dx_d/dt`` at each time, shape ``(N, dim)``."""


class PoseTrajectory(Trajectory):
    """SE3 poses ``T_d(t)`` (target frame to world) and their body twists."""

    dim = 6

    @abstractmethod
    def poses(self, t: FloatArray) -> list[pin.SE3]:
        """``T_d`` at each time."""

    def matrices(self, t: FloatArray) -> FloatArray:
        """``T_d`` at each time as ``(N, 4, 4)`` homogeneous matrices: :meth:`poses`, stacked.
        A trajectory that computes its poses in batches gives them here without making an
        SE3 of each (a run samples its references through this)."""
        return pose_matrices(self.poses(t))

    @abstractmethod
    def twists(self, t: FloatArray) -> FloatArray:
        """Body twist ``(v, omega)`` of ``T_d`` in the target frame at each time, ``(N, 6)``."""


class PaperTrajectory(VectorTrajectory):
    """The paper's SCARA reference, eq. (20)-(22):

        x_d = cos(pi/3 + 0.1 sin 7t) + cos(pi/2 + 0.1 sin 7t) + a cos t,
        y_d = sin(pi/3 + 0.1 sin 7t) + sin(pi/2 + 0.1 sin 7t) + a cos t,
        z_d = 1 + 0.1 t,          0 <= t <= 10 s,

    with ``a = 0.1`` as printed. As printed it leaves the SCARA's reach (``|p_xy|`` up to
    2.059 > L11 + L2 = 2) for about 29 % of the run. ``reachable=True`` drops the offset
    (``a = 0``): the path is then the forward kinematics of
    ``theta1 = pi/3 + 0.1 sin 7t, theta2 = pi/6``, inside the workspace at all times.

    The paper gives no yaw reference. Here the yaw is held constant, ``yaw_d = yaw``
    (default 0: the tool x axis along world x), as a pick-and-place SCARA would hold its
    tool; ``theta4`` then follows ``theta1 + theta2``.

    Args:
        reachable: Drop the ``0.1 cos t`` offset.
        yaw: The constant yaw reference [rad]; ``None`` gives a 3-D position trajectory.
        duration: Length [s]; the paper's is 10 s.
    """

    def __init__(self, reachable: bool = False, yaw: float | None = 0.0, duration: float = 10.0) -> None:
        self.duration = _check_duration(duration)
        self.reachable = check_flag(reachable, "PaperTrajectory reachable")
        self.offset = 0.0 if self.reachable else 0.1
        self.yaw = None if yaw is None else check_real(yaw, "yaw reference")
        self.dim = 3 if yaw is None else 4
        self.name = "paper-reachable" if reachable else "paper"

    def positions(self, t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)
        wobble = 0.1 * np.sin(7.0 * t)
        a1, a2 = np.pi / 3.0 + wobble, np.pi / 2.0 + wobble
        columns = [
            np.cos(a1) + np.cos(a2) + self.offset * np.cos(t),
            np.sin(a1) + np.sin(a2) + self.offset * np.cos(t),
            1.0 + 0.1 * t,
        ]
        if self.yaw is not None:
            columns.append(np.full_like(t, self.yaw))
        return np.stack(columns, axis=1)

    def velocities(self, t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)
        wobble = 0.1 * np.sin(7.0 * t)
        wobble_rate = 0.7 * np.cos(7.0 * t)
        a1, a2 = np.pi / 3.0 + wobble, np.pi / 2.0 + wobble
        columns = [
            -(np.sin(a1) + np.sin(a2)) * wobble_rate - self.offset * np.sin(t),
            (np.cos(a1) + np.cos(a2)) * wobble_rate - self.offset * np.sin(t),
            np.full_like(t, 0.1),
        ]
        if self.yaw is not None:
            columns.append(np.zeros_like(t))
        return np.stack(columns, axis=1)


class FunctionTrajectory(VectorTrajectory):
    """Any callable of time, ``position(t) -> (dim,)``.

    Args:
        position: ``x_d(t)`` for a scalar ``t`` [s].
        duration: Length [s].
        velocity: ``dx_d/dt(t)``; by default a central finite difference of ``position``
            with step ``step``.
        step: Finite-difference step [s].
        name: A short name.
    """

    def __init__(
        self,
        position: Callable[[float], ArrayLike],
        duration: float,
        velocity: Callable[[float], ArrayLike] | None = None,
        step: float = 1e-6,
        name: str = "function",
    ) -> None:
        if not callable(position) or (velocity is not None and not callable(velocity)):
            raise InvalidParameterError("FunctionTrajectory needs callables of t for position (and velocity)")
        self.duration = _check_duration(duration)
        self._position, self._velocity = position, velocity
        self._step = _check_step(step, "FunctionTrajectory step [s]")
        first = real_array(position(0.0), "position(t) at t = 0", finite=False)
        if first.ndim != 1 or first.size == 0:
            raise ShapeMismatchError(f"position(t) must return a 1-D array, got shape {first.shape} at t = 0")
        self.dim = first.size
        self.name = _check_name(name)

    def _evaluate(self, function: Callable[[float], ArrayLike], t: FloatArray, what: str) -> FloatArray:
        rows = [
            real_array(function(float(time)), f"{what}(t) at t = {time:.6g} s", finite=False)
            for time in np.atleast_1d(t)
        ]
        for time, row in zip(np.atleast_1d(t), rows, strict=True):
            if row.shape != (self.dim,):
                raise ShapeMismatchError(
                    f"{what}(t) returned shape {row.shape} at t = {time:.6g} s, expected ({self.dim},)"
                )
        return _check_finite(what, np.array(rows), np.atleast_1d(t))

    def positions(self, t: FloatArray) -> FloatArray:
        return self._evaluate(self._position, t, "position")

    def velocities(self, t: FloatArray) -> FloatArray:
        if self._velocity is not None:
            return self._evaluate(self._velocity, t, "velocity")
        t = np.atleast_1d(np.asarray(t, dtype=float))
        h = self._step
        return (self.positions(t + h) - self.positions(t - h)) / (2.0 * h)


class PoseCoordinatesTrajectory(VectorTrajectory):
    """What a position or a position + yaw task tracks of a pose trajectory.

    The coordinates are the position of ``T_d`` [m] and, with ``yaw=True``, the heading of its
    x axis ``a = R e_x`` about world z, ``psi = atan2(a_y, a_x)`` [rad], unwrapped along each
    sampling so that it never jumps by 2 pi. The rates come from the body twist ``(v, omega)``:
    ``dp/dt = R v`` and, with ``omega_world = R omega`` and ``da/dt = omega_world x a``,
    ``dpsi/dt = (a_x da_y - a_y da_x) / (a_x^2 + a_y^2)``.

    Args:
        trajectory: The pose trajectory.
        yaw: Whether to add the yaw coordinate (for :class:`~feedback_ik.tasks.PositionYawTask`).
        name: A short name; the pose trajectory's by default.

    Raises:
        InvalidParameterError: if ``trajectory`` is not a pose trajectory.
    """

    def __init__(self, trajectory: PoseTrajectory, yaw: bool = False, name: str | None = None) -> None:
        if not isinstance(trajectory, PoseTrajectory):
            raise InvalidParameterError(
                f"PoseCoordinatesTrajectory needs a PoseTrajectory, got {type(trajectory).__name__}"
            )
        self._trajectory, self._yaw = trajectory, check_flag(yaw, "PoseCoordinatesTrajectory yaw")
        self.dim = 4 if self._yaw else 3
        self.duration = trajectory.duration
        self.name = trajectory.name if name is None else _check_name(name)

    def positions(self, t: FloatArray) -> FloatArray:
        poses = self._trajectory.poses(np.atleast_1d(t))
        rows = np.array([pose.translation for pose in poses])
        if not self._yaw:
            return rows
        yaw = np.unwrap([math.atan2(pose.rotation[1, 0], pose.rotation[0, 0]) for pose in poses])
        return np.column_stack((rows, yaw))

    def velocities(self, t: FloatArray) -> FloatArray:
        t = np.atleast_1d(t)
        poses, twists = self._trajectory.poses(t), self._trajectory.twists(t)
        rows = np.empty((len(poses), self.dim))
        for row, pose, twist in zip(rows, poses, twists, strict=True):
            rotation = pose.rotation
            row[:3] = rotation @ twist[:3]
            if self._yaw:
                axis = rotation[:, 0]
                axis_rate = np.cross(rotation @ twist[3:], axis)
                row[3] = (axis[0] * axis_rate[1] - axis[1] * axis_rate[0]) / max(axis[0] ** 2 + axis[1] ** 2, 1e-12)
        return rows


#: The closest two waypoints may be, relative to the spline's span (and at least this in
#: seconds): closer ones make the spline's second derivatives blow up as 1 / spacing^2.
MIN_WAYPOINT_SPACING = 1e-9


class CubicSpline:
    """A C2 cubic spline through ``(times[i], values[i])``, per column.

    Args:
        times: Knot times, strictly increasing, shape ``(n,)``, ``n >= 2``.
        values: Knot values, shape ``(n, d)``.
        boundary: ``"natural"`` (zero second derivative at the ends) or ``"clamped"``
            (zero first derivative at the ends: starts and stops at rest).
    """

    def __init__(self, times: ArrayLike, values: ArrayLike, boundary: str = "natural") -> None:
        t = real_array(times, "waypoint times", finite=False)
        y = real_array(values, "waypoints", finite=False)
        if y.ndim == 1:
            y = y[:, None]
        if t.ndim != 1 or t.size < 2:
            raise ShapeMismatchError(f"waypoint times must be a 1-D array of at least 2 times, got shape {t.shape}")
        if y.ndim != 2 or y.shape[0] != t.size:
            raise ShapeMismatchError(
                f"waypoints have shape {y.shape}; expected ({t.size}, dim) to match {t.size} times"
            )
        _check_finite("waypoint times", t)
        _check_finite("waypoints", y, t)
        steps = np.diff(t)
        if np.any(steps <= 0.0):
            index = int(np.argmax(steps <= 0.0))
            raise InvalidParameterError(
                f"waypoint times must be strictly increasing; times[{index}] = {t[index]} and "
                f"times[{index + 1}] = {t[index + 1]}"
            )
        shortest = MIN_WAYPOINT_SPACING * max(1.0, float(t[-1] - t[0]))
        if np.any(steps < shortest):
            index = int(np.argmin(steps))
            raise InvalidParameterError(
                f"waypoints {index} and {index + 1} are {steps[index]:.3g} s apart (times {t[index]} and "
                f"{t[index + 1]}); a spline through waypoints closer than {shortest:.3g} s overshoots by the "
                "inverse of their spacing: merge them or space them out"
            )
        if not isinstance(boundary, str) or boundary not in ("natural", "clamped"):
            raise InvalidParameterError(f"spline boundary must be 'natural' or 'clamped', got {boundary!r}")
        self.times, self.values = t, y
        self._second = self._second_derivatives(t, y, steps, boundary)

    @staticmethod
    def _second_derivatives(t: FloatArray, y: FloatArray, h: FloatArray, boundary: str) -> FloatArray:
        """Solve the tridiagonal system for the knots' second derivatives (Thomas algorithm)."""
        n = t.size
        slopes = np.diff(y, axis=0) / h[:, None]
        lower = np.zeros(n)
        diagonal = np.ones(n)
        upper = np.zeros(n)
        rhs = np.zeros_like(y)
        lower[1:-1], diagonal[1:-1], upper[1:-1] = h[:-1], 2.0 * (h[:-1] + h[1:]), h[1:]
        rhs[1:-1] = 6.0 * (slopes[1:] - slopes[:-1])
        if boundary == "clamped":
            diagonal[0], upper[0], rhs[0] = 2.0 * h[0], h[0], 6.0 * slopes[0]
            lower[-1], diagonal[-1], rhs[-1] = h[-1], 2.0 * h[-1], -6.0 * slopes[-1]
        for i in range(1, n):
            w = lower[i] / diagonal[i - 1]
            diagonal[i] -= w * upper[i - 1]
            rhs[i] -= w * rhs[i - 1]
        second = np.zeros_like(y)
        second[-1] = rhs[-1] / diagonal[-1]
        for i in range(n - 2, -1, -1):
            second[i] = (rhs[i] - upper[i] * second[i + 1]) / diagonal[i]
        return second

    def __call__(self, t: ArrayLike, derivative: int = 0) -> FloatArray:
        """Value (``derivative=0``) or rate (``1``) at each time; clamped to the knot range."""
        time = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), self.times[0], self.times[-1])
        i = np.clip(np.searchsorted(self.times, time, side="right") - 1, 0, self.times.size - 2)
        h = (self.times[i + 1] - self.times[i])[:, None]
        a = (self.times[i + 1][:, None] - time[:, None]) / h
        b = 1.0 - a
        y0, y1 = self.values[i], self.values[i + 1]
        m0, m1 = self._second[i], self._second[i + 1]
        if derivative == 0:
            return a * y0 + b * y1 + ((a**3 - a) * m0 + (b**3 - b) * m1) * h * h / 6.0
        if derivative == 1:
            return (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0
        raise InvalidParameterError(f"spline derivative must be 0 or 1, got {derivative}")


class WaypointTrajectory(VectorTrajectory):
    """Time-stamped waypoints joined by a C2 cubic spline, whose rate is its exact derivative.

    Args:
        times: Waypoint times [s], strictly increasing; the trajectory runs from
            ``times[0]`` (shifted to 0) to ``times[-1]``.
        points: Waypoints, shape ``(n, dim)``.
        boundary: Spline end condition, ``"natural"`` or ``"clamped"`` (start and stop at rest).
        angle_columns: Columns that hold angles (such as the yaw); they are unwrapped
            before interpolation so the path never jumps by 2 pi.
    """

    def __init__(
        self,
        times: ArrayLike,
        points: ArrayLike,
        boundary: str = "natural",
        angle_columns: Sequence[int] = (),
        name: str = "waypoints",
    ) -> None:
        t = real_array(times, "waypoint times", finite=False)
        values = real_array(points, "waypoints", finite=False)
        if t.ndim != 1:
            raise ShapeMismatchError(f"waypoint times must be a 1-D array of at least 2 times, got shape {t.shape}")
        columns = _angle_columns(angle_columns, values.shape[1] if values.ndim == 2 else 1)
        if values.ndim == 2 and columns:
            values[:, columns] = np.unwrap(values[:, columns], axis=0)
        self._spline = CubicSpline(t - (t[0] if t.size else 0.0), values, boundary)
        self.dim = self._spline.values.shape[1]
        self.duration = _check_duration(self._spline.times[-1])
        self.name = _check_name(name)

    def positions(self, t: FloatArray) -> FloatArray:
        return self._spline(t)

    def velocities(self, t: FloatArray) -> FloatArray:
        return self._spline(t, derivative=1)


class CirclePoseTrajectory(PoseTrajectory):
    """A circle in a plane of the start pose's frame, with a small orientation wobble.

    ``T_d(t) = T_0 * SE3(exp3(w(t)), p(t))`` with, in the start frame,
    ``p(t) = radius (cos(wt) - 1, sin(wt), 0)`` in the plane spanned by ``plane_axes``
    (so the circle passes through the start pose at ``t = 0``) and
    ``w(t) = wobble * (sin(wt), sin(2wt), 0)`` [rad].

    Args:
        start: The pose at ``t = 0`` (``transform_start_to_world``).
        radius: Circle radius [m].
        period: Time for one turn [s].
        wobble: Amplitude of the orientation wobble [rad].
        duration: Length [s].
        plane_axes: The two axes of the start frame that span the circle's plane; by default
            x and y, the plane facing the tool's approach axis z (the path of
            :func:`~feedback_ik.standard_paths.se3_test_path` and of ``feedback-ik track``).
    """

    def __init__(
        self,
        start: pin.SE3,
        radius: float = 0.05,
        period: float = 5.0,
        wobble: float = 0.1,
        duration: float = 10.0,
        plane_axes: tuple[int, int] = (0, 1),
        name: str = "circle",
    ) -> None:
        if not isinstance(start, pin.SE3):
            raise InvalidParameterError(f"start must be a pinocchio.SE3, got {type(start).__name__}")
        check_pose(start, "the circle's start pose")
        radius = check_real(radius, "circle radius [m]", nonnegative=True)
        period = check_real(period, "circle period [s]", positive=True)
        wobble = check_real(wobble, "circle wobble [rad]", nonnegative=True, largest=math.pi)
        if (
            not isinstance(plane_axes, tuple | list)
            or len(plane_axes) != 2
            or not all(isinstance(a, int | np.integer) and not isinstance(a, bool) for a in plane_axes)
            or len(set(plane_axes)) != 2
            or not set(plane_axes) <= {0, 1, 2}
        ):
            raise InvalidParameterError(
                f"plane_axes must be two different axes among 0, 1, 2, such as (1, 2); got {plane_axes!r:.80}"
            )
        plane_axes = (int(plane_axes[0]), int(plane_axes[1]))
        self.start, self.radius, self.wobble = start.copy(), float(radius), float(wobble)
        self.omega = 2.0 * math.pi / float(period)
        self.duration = _check_duration(duration)
        self.plane_axes = plane_axes
        self.name = name

    def _local(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        w = self.omega
        u, v = self.plane_axes
        p = np.zeros(3)
        dp = np.zeros(3)
        p[u], p[v] = self.radius * (math.cos(w * t) - 1.0), self.radius * math.sin(w * t)
        dp[u], dp[v] = -self.radius * w * math.sin(w * t), self.radius * w * math.cos(w * t)
        rot = self.wobble * np.array([math.sin(w * t), math.sin(2.0 * w * t), 0.0])
        drot = self.wobble * np.array([w * math.cos(w * t), 2.0 * w * math.cos(2.0 * w * t), 0.0])
        return p, dp, rot, drot

    def matrices(self, t: FloatArray) -> FloatArray:
        # All samples at once: the local offsets, their rotations by Rodrigues' formula
        # (exp3), then T_0 * (R, p) = (R_0 R, p_0 + R_0 p) (compose).
        times = np.atleast_1d(np.asarray(t, dtype=float))
        w, (u, v) = self.omega, self.plane_axes
        p = np.zeros((times.size, 3))
        p[:, u], p[:, v] = self.radius * (np.cos(w * times) - 1.0), self.radius * np.sin(w * times)
        rot = np.zeros((times.size, 3))
        rot[:, 0], rot[:, 1] = self.wobble * np.sin(w * times), self.wobble * np.sin(2.0 * w * times)
        return compose(self.start.homogeneous, exp3(rot), p)

    def poses(self, t: FloatArray) -> list[pin.SE3]:
        return [pin.SE3(matrix) for matrix in self.matrices(t)]

    def twists(self, t: FloatArray) -> FloatArray:
        rows = []
        for time in np.atleast_1d(t):
            _p, dp, rot, drot = self._local(float(time))
            rotation = pin.exp3(rot)
            # Body twist of T_0 * (R(t), p(t)): v = R^T dp, omega = Jexp3(rot) drot.
            rows.append(np.concatenate([rotation.T @ dp, pin.Jexp3(rot) @ drot]))
        return np.array(rows)


class PoseFunctionTrajectory(PoseTrajectory):
    """Any callable of time returning an SE3 pose; twists by a central difference on SE3.

    Args:
        pose: ``T_d(t)`` for a scalar ``t`` [s], a ``pinocchio.SE3``.
        duration: Length [s].
        step: Finite-difference step [s].
    """

    def __init__(
        self, pose: Callable[[float], pin.SE3], duration: float, step: float = 1e-6, name: str = "pose-function"
    ) -> None:
        if not callable(pose):
            raise InvalidParameterError("PoseFunctionTrajectory needs a callable of t returning pinocchio.SE3")
        self._pose, self._step = pose, _check_step(step, "PoseFunctionTrajectory step [s]")
        self.duration = _check_duration(duration)
        self.name = _check_name(name)
        self._checked(0.0)

    def _checked(self, t: float) -> pin.SE3:
        pose = self._pose(t)
        if not isinstance(pose, pin.SE3):
            raise InvalidParameterError(
                f"pose(t) must return pinocchio.SE3, got {type(pose).__name__} at t = {t:.6g} s"
            )
        if not (np.all(np.isfinite(pose.translation)) and np.all(np.isfinite(pose.rotation))):
            raise InvalidParameterError(f"pose(t) is not finite at t = {t:.6g} s")
        check_translation(pose.translation, f"pose(t) at t = {t:.6g} s")
        return pose

    def poses(self, t: FloatArray) -> list[pin.SE3]:
        return [self._checked(float(time)) for time in np.atleast_1d(t)]

    def twists(self, t: FloatArray) -> FloatArray:
        h = self._step
        return np.array(
            [
                pin.log6(self._checked(float(time) - h).actInv(self._checked(float(time) + h))).vector / (2.0 * h)
                for time in np.atleast_1d(t)
            ]
        )


class SampledPoseTrajectory(PoseTrajectory):
    """SE3 poses at time stamps, joined by geodesics (constant body twist between samples).

    Args:
        times: Sample times [s], strictly increasing, starting anywhere (shifted to 0).
        poses: One ``pinocchio.SE3`` per time.
    """

    def __init__(self, times: ArrayLike, poses: Sequence[pin.SE3], name: str = "sampled-poses") -> None:
        t = real_array(times, "pose sample times")
        if isinstance(poses, pin.SE3) or not isinstance(poses, Sequence):
            raise InvalidParameterError(f"poses must be a list of pinocchio.SE3, one per time, got {poses!r:.80}")
        if t.ndim != 1 or t.size < 2 or len(poses) != t.size:
            raise ShapeMismatchError(
                f"need at least 2 times and one pose per time, got {t.size} times and {len(poses)} poses"
            )
        if np.any(np.diff(t) <= 0.0):
            raise InvalidParameterError("pose sample times must be strictly increasing")
        if not all(isinstance(pose, pin.SE3) for pose in poses):
            raise InvalidParameterError("poses must be pinocchio.SE3 objects")
        try:  # every pose finite and rigid, all at once
            check_pose_array(np.array([pose.homogeneous for pose in poses]), "poses")
        except InvalidParameterError:  # the first bad one, named by its index and time
            for index, (time, pose) in enumerate(zip(t.tolist(), poses, strict=True)):
                check_pose(pose, f"pose {index} (t = {time:g} s) of SampledPoseTrajectory {name!r}")
            raise
        self._times = t - t[0]
        self._poses = [pose.copy() for pose in poses]
        self._twists = np.array(
            [
                pin.log6(a.actInv(b)).vector / (t1 - t0)
                for a, b, t0, t1 in zip(
                    self._poses[:-1], self._poses[1:], self._times[:-1], self._times[1:], strict=True
                )
            ]
        )
        self.duration = _check_duration(self._times[-1])
        self.name = name

    def _segment(self, time: float) -> tuple[int, float]:
        i = int(np.clip(np.searchsorted(self._times, time, side="right") - 1, 0, self._times.size - 2))
        return i, float(np.clip(time, self._times[0], self._times[-1]) - self._times[i])

    def poses(self, t: FloatArray) -> list[pin.SE3]:
        poses = []
        for time in np.atleast_1d(t):
            i, offset = self._segment(float(time))
            poses.append(self._poses[i] * pin.exp6(self._twists[i] * offset))
        return poses

    def twists(self, t: FloatArray) -> FloatArray:
        return np.array([self._twists[self._segment(float(time))[0]] for time in np.atleast_1d(t)])
