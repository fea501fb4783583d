"""The result of a tracking run, its metrics (the paper's IAE, eq. 23-26), and saving it."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .checks import check_output_path
from .constraints.base import bind_constraints
from .constraints.closure import robot_closures
from .exceptions import InvalidParameterError
from .files import write_atomically
from .workspace import Workspace, out_of_reach_intervals

if TYPE_CHECKING:
    from .collision import DistanceRecord
    from .robot import Robot
    from .scene import Scene

FloatArray = NDArray[np.float64]


def integral(t: FloatArray, values: FloatArray) -> FloatArray:
    """Trapezoidal integral over ``t`` of each column of ``values``."""
    values = np.asarray(values, dtype=float)
    widths = np.diff(t)
    if values.ndim == 1:
        return np.asarray(np.sum(0.5 * (values[1:] + values[:-1]) * widths))
    return np.sum(0.5 * (values[1:] + values[:-1]) * widths[:, None], axis=0)


@dataclass
class TrackingResult:
    """Everything a run produced, sampled at the loop's times ``t_k = k dt``.

    Attributes:
        t: Sample times [s], shape ``(N,)``.
        q: Joint configurations, ``(N, nq)``.
        x: Task coordinates of the frame, ``(N, coordinate_dim)``.
        x_d: Task coordinates of the reference, ``(N, coordinate_dim)``.
        e: Errors ``x_d - x`` (eq. 17), ``(N, m)``.
        axis_labels: Names and units of the error components.
        position: Frame origin in the world [m], ``(N, 3)``.
        position_d: Reference origin in the world [m], ``(N, 3)``.
        robot, task, law, joint_map, trajectory: What was run, by name.
        dt: Control period [s].
        loop_seconds: Wall time of the loop alone [s].
        call_seconds: Wall time of the whole ``track()`` call [s]: the loop, and the sampling,
            the checks, binding the step and building this result (``0`` where unknown).
        solver_iterations: Newton iterations of the law's loop solve, summed over the run.
        workspace: The proven reach model of the task's frame used for the out-of-reach
            analysis, or ``None`` where none is proven (then nothing is claimed).
        orientation_error: For pose runs, ``log3(R^T R_d)`` [rad], ``(N, 3)``: the rotation
            that takes the frame to the target, in the frame's axes.
        source_robot: The robot that ran, for playback.
        task_errors: Every task's errors by task name, ``(N, m_task)`` each; for a one-task
            run, the task's ``e`` (and the posture's, when it ran).
        loop_steps: The steps the loop took (``N - 1`` when every sample is kept; 0 for a
            result not made by a loop).
        log_every: Every ``log_every``-th sample was kept (and the last); the figures are over
            the samples kept.
        reach_note: Where ``workspace`` comes from, or why there is none.
        safety_distance: With collision avoidance, its ``d_s`` [m]; else ``None``.
        scene: With collision avoidance, its obstacles (the viewer draws them); else ``None``.
        distance_record: With collision avoidance, the
            :class:`~feedback_ik.collision.DistanceRecord` behind :attr:`min_distance` and
            :attr:`closest_points`; else ``None``.
    """

    t: FloatArray
    q: FloatArray
    x: FloatArray
    x_d: FloatArray
    e: FloatArray
    axis_labels: tuple[str, ...]
    position: FloatArray
    position_d: FloatArray
    robot: str
    task: str
    law: str
    joint_map: str
    trajectory: str
    dt: float
    loop_seconds: float = 0.0
    call_seconds: float = 0.0
    solver_iterations: int = 0
    workspace: Workspace | None = field(default=None, repr=False)
    orientation_error: FloatArray | None = field(default=None, repr=False)
    source_robot: Robot | None = field(default=None, repr=False)
    task_errors: dict[str, FloatArray] = field(default_factory=dict, repr=False)
    loop_steps: int = 0
    log_every: int = 1
    reach_note: str = ""
    safety_distance: float | None = None
    scene: Scene | None = field(default=None, repr=False)
    distance_record: DistanceRecord | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        worst = float(np.abs(self.e).max()) if self.e.size else 0.0
        return (
            f"TrackingResult(robot={self.robot!r}, task={self.task!r}, law={self.law!r}, joint_map={self.joint_map!r}, "
            f"trajectory={self.trajectory!r}, samples={self.steps}, dt={self.dt:g}, max_error={worst:.3g}, "
            f"us_per_step={self.us_per_step:.3g})"
        )

    @property
    def min_distance(self) -> FloatArray | None:
        """With collision avoidance, the smallest distance between the pairs it checks at each
        sample [m], ``(N,)`` (:mod:`feedback_ik.collision`), measured by coal when first read;
        else ``None``."""
        return None if self.distance_record is None else self.distance_record.min_distance

    @property
    def closest_points(self) -> FloatArray | None:
        """With collision avoidance, the witness points of the closest pair at each sample,
        ``(N, 2, 3)`` [m, world], measured when first read; else ``None``."""
        return None if self.distance_record is None else self.distance_record.closest_points

    @property
    def actuated_q(self) -> FloatArray:
        """The actuated joints' positions, ``(N, n_actuated)`` [rad or m], in the order of
        :attr:`~feedback_ik.robot.Robot.actuated_joints`: what a closed chain's motors are
        sent. For a robot that declares none, every coordinate (``q``)."""
        if self.source_robot is None:
            return self.q
        return self.q[:, self.source_robot.actuated_indices()]

    @cached_property
    def closure_error(self) -> FloatArray | None:
        """The largest error of the robot's loop closures at each sample [m, rad], ``(N,)``,
        by forward kinematics of both sides of each closure on the logged ``q`` (computed once,
        on first use); ``None`` for a robot without loops."""
        robot = self.source_robot
        if robot is None or not robot.loops:
            return None
        closures = bind_constraints(robot_closures(robot), robot, self.dt)
        return np.array([max(float(np.abs(bound.residual(q)).max()) for bound in closures) for q in self.q])

    @property
    def steps(self) -> int:
        """Number of samples ``N`` (the loop takes ``N - 1`` steps)."""
        return int(self.t.size)

    @property
    def us_per_step(self) -> float:
        """Mean wall time of one step of the loop alone [us] (a sub-figure of
        :attr:`wall_us_per_step`)."""
        return 1e6 * self.loop_seconds / self._loop_steps

    @property
    def wall_us_per_step(self) -> float:
        """The wall clock around the whole ``track()`` call, per step [us]: what a user waits
        for (``nan`` where the call's time is unknown)."""
        return 1e6 * self.call_seconds / self._loop_steps if self.call_seconds > 0.0 else math.nan

    @property
    def _loop_steps(self) -> int:
        return max(self.loop_steps or self.steps - 1, 1)

    @property
    def iae(self) -> FloatArray:
        """Integral of the absolute error per axis, eq. (23)-(26) [axis unit * s]."""
        return integral(self.t, np.abs(self.e))

    @property
    def rms(self) -> FloatArray:
        """Root-mean-square error per axis, over the samples."""
        return np.sqrt(np.mean(self.e**2, axis=0))

    @property
    def max_error(self) -> FloatArray:
        """Largest absolute error per axis."""
        return np.abs(self.e).max(axis=0)

    @property
    def position_iae(self) -> FloatArray:
        """``int |p_d - p| dt`` per world axis [m s]."""
        return integral(self.t, np.abs(self.position_d - self.position))

    @property
    def orientation_iae(self) -> FloatArray | None:
        """``int |log3(R^T R_d)| dt`` per frame axis [rad s], for pose runs."""
        return None if self.orientation_error is None else integral(self.t, np.abs(self.orientation_error))

    @property
    def reach_distance(self) -> FloatArray:
        """Distance of the reference position from the reachable workspace [m], ``(N,)``."""
        if self.workspace is None:
            return np.zeros(self.steps)
        return self.workspace.distance(self.position_d)

    @property
    def out_of_reach(self) -> list[tuple[float, float]] | None:
        """Time intervals ``[(start, end)]`` [s] where the reference was provably out of
        reach; ``None`` without a proven reach model (see ``reach_note``)."""
        if self.workspace is None:
            return None
        return out_of_reach_intervals(self.t, self.reach_distance > 1e-9)

    @property
    def reach_lower_bound(self) -> float | None:
        """``int ||p_d - proj_W(p_d)|| dt`` [m s]: no method can do better than this on
        ``int ||p_d - p|| dt``, and so on the sum of the position axes' IAE. ``None`` without a
        proven reach model (see ``reach_note``)."""
        if self.workspace is None:
            return None
        return float(integral(self.t, self.reach_distance))

    @property
    def projected_error(self) -> FloatArray:
        """``||p - proj_W(p_d)||`` [m], ``(N,)``: the error against the nearest reachable
        point of the reference (the reference itself while it is in reach)."""
        target = self.position_d if self.workspace is None else self.workspace.project(self.position_d)
        return np.linalg.norm(self.position - target, axis=1)

    def task_report(self, tolerance: float = 1e-3, settle: float = 0.0) -> dict[str, dict[str, float]]:
        """Each task's figures: ``residual`` (``|e|`` at the end), ``max`` (the largest ``|e|``
        after ``settle`` seconds) and ``out_of_reach_seconds``, the time after ``settle`` during
        which ``|e|`` stayed above ``tolerance``. In a converged loop with feed-forward the
        error exceeds a small tolerance only where the target cannot be met under the levels
        above it (out of reach, or in conflict with them): that time is what it counts.

        Args:
            tolerance: The error norm that counts as met [task units].
            settle: Seconds at the start left out (the loop's transient from ``q0``).
        """
        report = {}
        kept = self.t >= self.t[0] + settle
        for name, errors in self.task_errors.items():
            norms = np.linalg.norm(errors, axis=1)
            above = (norms > tolerance) & kept
            report[name] = {
                "residual": float(norms[-1]),
                "max": float(norms[kept].max()) if kept.any() else float("nan"),
                "out_of_reach_seconds": float(np.sum(np.diff(self.t)[above[1:]])),
            }
        return report

    def summary(self) -> dict[str, Any]:
        """The run's figures as plain JSON-ready values."""
        axes = [label.split(" ")[0] for label in self.axis_labels]
        return {
            "robot": self.robot,
            "trajectory": self.trajectory,
            "task": self.task,
            "law": self.law,
            "map": self.joint_map,
            "dt": self.dt,
            "steps": self._loop_steps + 1,
            "log_every": self.log_every,
            "axes": axes,
            "iae": dict(zip(axes, self.iae.tolist(), strict=True)),
            "rms": dict(zip(axes, self.rms.tolist(), strict=True)),
            "max": dict(zip(axes, self.max_error.tolist(), strict=True)),
            "out_of_reach": None if self.out_of_reach is None else [list(interval) for interval in self.out_of_reach],
            "reach_lower_bound": self.reach_lower_bound,
            "reach_model": self.reach_note,
            "max_projected_error": float(self.projected_error.max()),
            "position_iae": dict(zip("xyz", self.position_iae.tolist(), strict=True)),
            "orientation_iae": None
            if self.orientation_iae is None
            else dict(zip("xyz", self.orientation_iae.tolist(), strict=True)),
            "us_per_step": self.us_per_step,
            "wall_us_per_step": self.wall_us_per_step,
            "solver_iterations_per_step": self.solver_iterations / self._loop_steps,
            "tasks": self.task_report() if len(self.task_errors) > 1 else None,
            **self._closed_chain_summary(),
        }

    def _closed_chain_summary(self) -> dict[str, Any]:
        """A closed chain's figures: its actuated joints and its closures' worst error."""
        robot = self.source_robot
        if robot is None or not robot.loops:
            return {}
        closure = self.closure_error
        return {
            "actuated_joints": list(robot.actuated_joints) or list(robot.joint_names),
            "max_closure_error": None if closure is None else float(closure.max()),
        }

    def save(self, path: str | Path) -> Path:
        """Write the arrays ``t, q, x, x_d, e`` to ``.npz`` (with the summary as JSON in
        ``summary``) or to ``.csv`` (one row per sample, one column per component).

        The file is written next to its target and renamed over it only once complete, so a
        failed or interrupted write never leaves a broken file in place of a good one.
        """
        path = check_output_path(path, "save path")
        if path.suffix not in (".npz", ".csv"):
            raise InvalidParameterError(f"cannot save to {path}: expected a .npz or .csv file name")
        return write_atomically(path, lambda partial: self._write(partial, path.suffix), "run")

    def _write(self, path: Path, suffix: str) -> None:
        """Write the arrays to ``path`` in the format of ``suffix``."""
        if suffix == ".npz":
            with path.open("wb") as stream:
                np.savez(
                    stream,
                    t=self.t,
                    q=self.q,
                    x=self.x,
                    x_d=self.x_d,
                    e=self.e,
                    position=self.position,
                    position_d=self.position_d,
                    summary=np.array(json.dumps(self.summary())),
                )
        else:
            with path.open("w", newline="", encoding="utf-8") as stream:
                writer = csv.writer(stream)
                names = (
                    ["t"]
                    + [f"q{i}" for i in range(self.q.shape[1])]
                    + [f"x{i}" for i in range(self.x.shape[1])]
                    + [f"x_d{i}" for i in range(self.x_d.shape[1])]
                    + [f"e{i}" for i in range(self.e.shape[1])]
                )
                writer.writerow(names)
                writer.writerows(np.column_stack([self.t, self.q, self.x, self.x_d, self.e]).tolist())
