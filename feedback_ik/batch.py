"""Many pose solves at once, on every core: :func:`solve_many`.

Each target is solved by :func:`~feedback_ik.solve.solve` in a worker process, with a random
generator of its own, ``np.random.default_rng([seed, index])``, so that its result depends on
the robot, the target, its index, ``seed`` and the options alone: the same whatever the number
of workers, the chunks or the order they finish in. For the same reason there is no time
budget (a wall-clock timeout would make the result depend on the machine's load); bound the
work with ``max_seeds`` and ``iterations_per_seed``.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ._processes import die_with_parent
from .checks import check_instance, check_integer, check_pose_array
from .exceptions import InvalidParameterError
from .robot import Robot
from .solve import solve

FloatArray = NDArray[np.float64]

#: The chunks a worker gets by default: enough that the last to finish leaves the others idle
#: for a small share of the run.
CHUNKS_PER_WORKER = 16
#: The most worker processes a pool is asked for (the operating system's own limits on
#: processes and pipes come long before larger counts).
MAX_WORKERS = 1024

#: Options of :func:`~feedback_ik.solve.solve` that :func:`solve_many` passes on.
PASSED_ON = frozenset({"q0", "frame", "tolerance", "iterations_per_seed", "max_seeds", "damping", "compiled"})


@dataclass(frozen=True)
class BatchSolveResult:
    """The outcome of :func:`solve_many`, one row per target.

    Attributes:
        q: ``(N, nq)`` the best configuration found for each target.
        success: ``(N,)`` whether each met the tolerance.
        error: ``(N,)`` ``|log6(T(q)^-1 T_d)|`` at each ``q``.
        iterations: ``(N,)`` loop iterations over all seeds.
        seeds: ``(N,)`` seeds tried.
        seconds: Wall time of the whole call, the workers' start included [s].
        workers: Worker processes used (0: solved in this process).
    """

    q: FloatArray
    success: NDArray[np.bool_]
    error: FloatArray
    iterations: NDArray[np.int64]
    seeds: NDArray[np.int64]
    seconds: float
    workers: int

    @property
    def solves_per_second(self) -> float:
        """Targets solved (successfully or not) per second of wall time."""
        return self.q.shape[0] / self.seconds if self.seconds > 0.0 else math.inf

    @property
    def success_rate(self) -> float:
        """The share of targets solved, in [0, 1]."""
        return float(self.success.mean()) if self.success.size else 1.0


_WORKER: dict[str, Any] = {}


def _start_worker(robot: Robot, options: dict[str, Any], seed: int, parent: int | None = None) -> None:
    """A worker's (or this process's) robot, options and seed; a pool's worker also ends
    with the process that made the pool (``parent``)."""
    if parent is not None:
        die_with_parent(parent)
    _WORKER.update(robot=robot, options=options, seed=seed)


def _solve_chunk(first: int, matrices: FloatArray) -> tuple[int, tuple[FloatArray, ...]]:
    """Solve ``matrices`` (targets ``first ..``) with the worker's robot and options."""
    robot, options, seed = _WORKER["robot"], _WORKER["options"], _WORKER["seed"]
    count = matrices.shape[0]
    q = np.empty((count, robot.nq))
    success, error = np.empty(count, dtype=bool), np.empty(count)
    iterations, seeds = np.empty(count, dtype=np.int64), np.empty(count, dtype=np.int64)
    for row in range(count):
        result = solve(robot, pin.SE3(matrices[row]), rng=np.random.default_rng([seed, first + row]), **options)
        q[row], success[row], error[row] = result.q, result.success, result.error
        iterations[row], seeds[row] = result.iterations, result.seeds
    return first, (q, success, error, iterations, seeds)


def solve_many(
    robot: Robot,
    targets: Sequence[pin.SE3] | FloatArray,
    workers: int | None = None,
    seed: int = 0,
    chunk_size: int | None = None,
    **options: Any,
) -> BatchSolveResult:
    """Solve every target pose, on ``workers`` processes.

    Args:
        robot: The robot.
        targets: The poses of the frame in the world: ``pinocchio.SE3`` objects or an
            ``(N, 4, 4)`` array of homogeneous matrices.
        workers: Worker processes, at most :data:`MAX_WORKERS`; every core by default
            (``os.cpu_count()``); 0 solves in this process.
        seed: The seed of every target's generator, ``np.random.default_rng([seed, index])``.
        chunk_size: Targets per task sent to a worker; by default the targets split in
            :data:`CHUNKS_PER_WORKER` chunks per worker (at least 16 targets each).
        **options: Passed to :func:`~feedback_ik.solve.solve`: ``q0``, ``frame``,
            ``tolerance``, ``iterations_per_seed``, ``max_seeds``, ``damping``, ``compiled``.

    Returns:
        One row per target, in the order given; identical for any ``workers`` and ``chunk_size``.

    Raises:
        InvalidParameterError: for an option :func:`~feedback_ik.solve.solve` does not take
            here (``timeout``: see the module docstring), a bad worker count or chunk size.
        ShapeMismatchError: for targets that are not poses.
    """
    check_instance(robot, Robot, "solve_many's robot")
    unknown = sorted(set(options) - PASSED_ON)
    if unknown:
        hint = " (a time budget would make the results depend on the machine's load)" if "timeout" in unknown else ""
        raise InvalidParameterError(
            f"solve_many does not take {', '.join(unknown)}{hint}; it passes on {', '.join(sorted(PASSED_ON))}"
        )
    workers = (
        (os.cpu_count() or 1)
        if workers is None
        else check_integer(workers, "solve_many workers", minimum=0, maximum=MAX_WORKERS)
    )
    seed = check_integer(seed, "solve_many seed", minimum=0)
    matrices = check_pose_array(targets, "solve_many's targets")
    count = matrices.shape[0]
    if chunk_size is None:
        chunk_size = max(16, math.ceil(count / max(CHUNKS_PER_WORKER * workers, 1)))
    chunk_size = check_integer(chunk_size, "solve_many chunk_size", minimum=1)
    if count:  # the options are checked here, by one short solve, before any worker starts
        solve(robot, pin.SE3(matrices[0]), **{**options, "max_seeds": 1, "iterations_per_seed": 1})
    start = time.perf_counter()
    chunks = [(first, matrices[first : first + chunk_size]) for first in range(0, count, chunk_size)]
    if workers == 0 or len(chunks) <= 1:
        _start_worker(robot, options, seed)
        parts = [_solve_chunk(first, part) for first, part in chunks]
        workers = 0
    else:
        context = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn")
        with ProcessPoolExecutor(
            max_workers=workers,
            mp_context=context,
            initializer=_start_worker,
            initargs=(robot, options, seed, os.getpid()),
        ) as pool:
            parts = list(pool.map(_solve_chunk, *zip(*chunks, strict=True)))
    q = np.empty((count, robot.nq))
    success, error = np.empty(count, dtype=bool), np.empty(count)
    iterations, seeds = np.empty(count, dtype=np.int64), np.empty(count, dtype=np.int64)
    for first, (part_q, part_success, part_error, part_iterations, part_seeds) in parts:
        rows = slice(first, first + part_q.shape[0])
        q[rows], success[rows], error[rows] = part_q, part_success, part_error
        iterations[rows], seeds[rows] = part_iterations, part_seeds
    return BatchSolveResult(q, success, error, iterations, seeds, time.perf_counter() - start, workers)
