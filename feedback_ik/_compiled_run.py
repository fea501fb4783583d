"""Compiled runs: many tracking steps in one call, kinematics included.

:mod:`feedback_ik._compiled` computes one step from the Pinocchio values the caller hands it
(the frame Jacobian, the placement, ``log6`` and ``Jlog6``). Where the frame's chain has a
compiled twin (:class:`~feedback_ik._compiled_kinematics.KinematicChain`) and the
configuration is a plain vector, these functions compute those values too, and step from
``first`` to ``last`` without returning to Python. They stop at the first step the compiled
step declines (a joint sits on a limit) and return its index; the caller takes that step
with the numpy code and calls again.

Each step is the same as :func:`~feedback_ik._compiled.pose_task_step` and the others fed by
Pinocchio: the same maths in the same order, to round-off (the tests compare the runs).
"""

from __future__ import annotations

import math

import numpy as np

from ._compiled import (
    DT,
    NEWTON,
    PARAMETERS,
    SCRATCH_ROWS,
    STATE_ROWS,
    TAKEN,
    _jit,
    _jit_inline,
    held_damped_step_into,
    pose_jacobian_into,
    pose_linear_dls_step,
    pose_task_step,
    vector_linear_dls_step,
    vector_task_step,
)
from ._compiled_checks import pose_is_valid
from ._compiled_kinematics import FLOAT_COLUMNS, frame_kinematics, integrate_into, jlog6, log6

#: Rows of the ``(WORK_ROWS, 6)`` work table of a run.
ROTATION, TRANSLATION, ERROR_ROTATION, ERROR_TRANSLATION, NORMED, AXIS = 0, 3, 4, 7, 8, 11
LOG_NOW, LOG_NEXT, JLOG, HOMOGENEOUS = 12, 13, 14, 20
WORK_ROWS = 24


def work_table() -> np.ndarray:
    """A run's work table (:data:`WORK_ROWS` x 6), with the homogeneous matrix's last row set."""
    work = np.zeros((WORK_ROWS, 6))
    work[HOMOGENEOUS + 3, 3] = 1.0
    return work


@_jit
def pose_run(
    joints: np.ndarray,
    values: np.ndarray,
    targets: np.ndarray,
    first: int,
    last: int,
    dls: bool,
    piece: np.ndarray,
    parameters: np.ndarray,
    state: np.ndarray,
    scratch: np.ndarray,
    work: np.ndarray,
    jacobian: np.ndarray,
    q: np.ndarray,
    q_log: np.ndarray,
    e_log: np.ndarray,
    travel_weights: np.ndarray,
    slack: np.ndarray,
    moved: np.ndarray,
) -> int:
    """Steps ``first .. last - 1`` of a pose task (PD+SMC with J^T, or a linear law with DLS).

    Args:
        joints, values: The frame's :class:`~feedback_ik._compiled_kinematics.KinematicChain` tables.
        targets: ``(N, 4, 4)`` target poses ``T_d`` in the world.
        first, last: The steps to take.
        dls: Whether the step is :func:`~feedback_ik._compiled.pose_linear_dls_step`
            (else :func:`~feedback_ik._compiled.pose_task_step`).
        piece, parameters, state, scratch, q, q_log, e_log: As for the step.
        work: :func:`work_table`.
        jacobian: ``(6, nv)``, zero outside the chain's columns.
        travel_weights, slack, moved: Each step adds ``|q_{k+1,i} - q_k,i|`` to ``moved[i]``,
            and no step starts once ``travel_weights[p] @ moved >= slack[p]`` for some row
            ``p >= 1`` (the free space that
            :meth:`~feedback_ik.collision.CollisionConstraint.free_travel` proves); row 0
            bounds every other row, so that they are read only when it is reached. Without
            collision avoidance: one row of zeros and an infinite slack.

    Returns:
        The first step not taken (``last`` when all were).
    """
    rotation, translation = work[ROTATION : ROTATION + 3, :3], work[TRANSLATION, :3]
    error_rotation, error_translation = work[ERROR_ROTATION : ERROR_ROTATION + 3, :3], work[ERROR_TRANSLATION, :3]
    normed, axis = work[NORMED : NORMED + 3, :3], work[AXIS, :3]
    log_now, log_next, jlog = work[LOG_NOW], work[LOG_NEXT], work[JLOG : JLOG + 6]
    pull = np.zeros(0)
    bounded = slack[0] < math.inf  # collision avoidance bounds the run's travel
    for k in range(first, last):
        if bounded and travel_spent(travel_weights, slack, moved):
            return k
        frame_kinematics(joints, values, q, rotation, translation, jacobian)
        _relative(targets[k], rotation, translation, error_rotation, error_translation)  # T_d^-1 T
        jlog6(error_rotation, error_translation, jlog, normed, axis)
        log6(error_rotation, error_translation, log_now, normed)
        _relative_to_frame(rotation, translation, targets[k + 1], error_rotation, error_translation)  # T^-1 T_d'
        log6(error_rotation, error_translation, log_next, normed)
        if dls:
            taken = pose_linear_dls_step(
                jacobian, rotation, jlog, log_now, log_next, k, piece, parameters, pull, state, scratch, q, q_log, e_log
            )
        else:
            taken = pose_task_step(
                jacobian, rotation, jlog, log_now, log_next, k, piece, parameters, pull, state, scratch, q, q_log, e_log
            )
        if taken != TAKEN:
            return k
        if bounded:
            _add_travel(q, q_log[k], moved)
    return last


@_jit
def vector_run(
    joints: np.ndarray,
    values: np.ndarray,
    targets: np.ndarray,
    rates: np.ndarray,
    first: int,
    last: int,
    dls: bool,
    piece: np.ndarray,
    parameters: np.ndarray,
    state: np.ndarray,
    scratch: np.ndarray,
    work: np.ndarray,
    jacobian: np.ndarray,
    q: np.ndarray,
    q_log: np.ndarray,
    e_log: np.ndarray,
    travel_weights: np.ndarray,
    slack: np.ndarray,
    moved: np.ndarray,
) -> int:
    """Steps ``first .. last - 1`` of a position or position + yaw task; arguments as for
    :func:`pose_run`, with ``targets (N, m)`` and their secant ``rates (N - 1, m)``."""
    m = targets.shape[1]
    homogeneous = work[HOMOGENEOUS : HOMOGENEOUS + 4, :4]
    rotation, translation = homogeneous[:3, :3], homogeneous[:3, 3]
    pull = np.zeros(0)
    bounded = slack[0] < math.inf  # collision avoidance bounds the run's travel
    for k in range(first, last):
        if bounded and travel_spent(travel_weights, slack, moved):
            return k
        frame_kinematics(joints, values, q, rotation, translation, jacobian)
        if dls:
            taken = vector_linear_dls_step(
                m, jacobian, homogeneous, targets, rates, k, piece, parameters, pull, state, scratch, q, q_log, e_log
            )
        else:
            taken = vector_task_step(
                m, jacobian, homogeneous, targets, rates, k, piece, parameters, pull, state, scratch, q, q_log, e_log
            )
        if taken != TAKEN:
            return k
        if bounded:
            _add_travel(q, q_log[k], moved)
    return last


#: The outcomes of :func:`pose_tick` and :func:`vector_tick`: the step taken (and the law's
#: piece moved: the caller adopts it), declined (a joint pushed on a limit: the generic step
#: takes it), a target the check does not pass (the numpy check names what is wrong), or a
#: non-finite state (``q_log[0]`` holds ``q_k``).
TICK_TAKEN, TICK_MOVED, TICK_DECLINED, TICK_BAD_TARGET, TICK_NON_FINITE = 1, 2, 0, -1, -2

#: Entries of a tick's integer table (:class:`TickTables`): sizes, then where each table
#: starts in the float table, then the chain's joints table.
(
    T_DLS, T_NQ, T_NV, T_TASK_DIM, T_CHAIN, T_VALUES, T_TARGETS, T_RATES, T_PARAMETERS, T_STATE, T_SCRATCH,
    T_WORK, T_JACOBIAN, T_Q, T_Q_LOG, T_E_LOG, T_ERRORS, T_ERRORS_Q, T_WEIGHTS, T_SLACK, T_MOVED, T_LARGEST,
    T_TOLERANCE,
) = range(23)  # fmt: skip
T_HEADER = 23


class TickTables:
    """Every table of one online tick in two arrays, a float table and an integer table, so
    that the compiled tick is one call of few arguments (numba's dispatch costs about 0.2 us
    an array). Each named table is a numpy view of the float table, made here once: the
    stage's tables are these views, so the tick and the other steps share them.

    Args:
        joints, values: The frame's :class:`~feedback_ik._compiled_kinematics.KinematicChain` tables.
        arrays: The tables by name (``parameters``, ``state``, ``scratch``, ``work``,
            ``jacobian``, ``weights``, ``slack``, ``moved``), copied in.
        nq, task_dim: The configuration's size and the task's dimension.
        pose: Whether the task is a pose (``targets`` ``(2, 4, 4)``) or a vector task
            (``targets`` ``(2, m)`` and ``rates`` ``(1, m)``).
        dls: Whether the step is the linear law's DLS step (else PD+SMC with J^T).
        largest, tolerance: The pose check's bounds (:func:`~feedback_ik._compiled_checks.pose_is_valid`).

    Attributes:
        floats, integers: The two tables.
        views: Each table by name, a view of ``floats``: the above, and ``targets``,
            ``rates``, ``q``, ``q_log`` ``(1, nq)``, ``e_log`` ``(1, task_dim)``, ``errors``
            (the task's error of the last step taken) and ``errors_q`` (its ``q_k``).
    """

    def __init__(
        self,
        joints: np.ndarray,
        values: np.ndarray,
        arrays: dict[str, np.ndarray],
        nq: int,
        task_dim: int,
        pose: bool,
        dls: bool,
        largest: float,
        tolerance: float,
    ) -> None:
        shapes: dict[str, tuple[int, ...]] = {
            "values": values.shape,
            "targets": (2, 4, 4) if pose else (2, task_dim),
            "rates": (1, task_dim),
            "q": (nq,),
            "q_log": (1, nq),
            "e_log": (1, task_dim),
            "errors": (task_dim,),
            "errors_q": (nq,),
        }
        shapes.update({name: array.shape for name, array in arrays.items()})
        slots = {
            "values": T_VALUES, "targets": T_TARGETS, "rates": T_RATES, "parameters": T_PARAMETERS,
            "state": T_STATE, "scratch": T_SCRATCH, "work": T_WORK, "jacobian": T_JACOBIAN, "q": T_Q,
            "q_log": T_Q_LOG, "e_log": T_E_LOG, "errors": T_ERRORS, "errors_q": T_ERRORS_Q,
            "weights": T_WEIGHTS, "slack": T_SLACK, "moved": T_MOVED,
        }  # fmt: skip
        sizes = {name: int(np.prod(shape)) for name, shape in shapes.items()}
        self.floats = np.zeros(sum(sizes.values()) + 2)
        self.integers = np.zeros(T_HEADER + joints.size, dtype=np.int64)
        integers = self.integers
        integers[T_DLS], integers[T_NQ], integers[T_NV] = int(dls), nq, arrays["state"].shape[1]
        integers[T_TASK_DIM], integers[T_CHAIN] = task_dim, joints.shape[0]
        integers[T_HEADER:] = joints.reshape(-1)
        self.views: dict[str, np.ndarray] = {}
        start = 0
        for name, slot in slots.items():
            integers[slot] = start
            view = self.floats[start : start + sizes[name]].reshape(shapes[name])
            if name in arrays:
                view[...] = arrays[name]
            self.views[name] = view
            start += sizes[name]
        integers[T_LARGEST], integers[T_TOLERANCE] = start, start + 1
        self.floats[start], self.floats[start + 1] = largest, tolerance
        self.views["values"][...] = values


@_jit
def pose_tick(
    floats: np.ndarray, integers: np.ndarray, now: np.ndarray, following: np.ndarray, piece: np.ndarray
) -> int:
    """One online tick of a pose task in one call: the targets ``T_d(k)`` and ``T_d(k + 1)``
    (``4 x 4``) checked as :func:`~feedback_ik._compiled_checks.pose_is_valid` checks them
    and written to the tables, the step :func:`pose_run` takes from ``q``, and the new state
    checked finite (a sum, as the controller's numpy check): on a step taken, ``errors`` and
    ``errors_q`` receive ``e_k`` and ``q_k``.

    Args:
        floats, integers: :class:`TickTables`' tables.
        now, following: The two targets.
        piece: The law's piece (as for the step).

    Returns:
        A ``TICK_*`` outcome.
    """
    largest, tolerance = floats[integers[T_LARGEST]], floats[integers[T_TOLERANCE]]
    if not (pose_is_valid(now, largest, tolerance) and pose_is_valid(following, largest, tolerance)):
        return TICK_BAD_TARGET
    targets = _view3(floats, integers[T_TARGETS], 2, 4, 4)
    for i in range(3):
        for j in range(4):
            targets[0, i, j] = now[i, j]
            targets[1, i, j] = following[i, j]
    joints, values, parameters, state, scratch, work, jacobian, q, q_log, e_log, weights, slack, moved = _tables(
        floats, integers
    )
    reached = pose_run(
        joints, values, targets, 0, 1, integers[T_DLS] == 1, piece, parameters, state, scratch, work, jacobian,
        q, q_log, e_log, weights, slack, moved,
    )  # fmt: skip
    return _tick_outcome(reached, floats, integers, q, q_log, e_log, scratch)


@_jit
def vector_tick(
    floats: np.ndarray, integers: np.ndarray, now: np.ndarray, following: np.ndarray, piece: np.ndarray
) -> int:
    """:func:`pose_tick` for a position or position + yaw task: the targets are the task's
    ``(m,)`` coordinates, checked finite and at most ``largest`` in size, and the feed-forward
    is their secant rate ``(x_d(k + 1) - x_d(k)) / dt``, the yaw's wrapped to ``(-pi, pi]``."""
    m = integers[T_TASK_DIM]
    largest = floats[integers[T_LARGEST]]
    for i in range(m):
        if not (abs(now[i]) <= largest and abs(following[i]) <= largest):  # NaN fails <=
            return TICK_BAD_TARGET
    targets = _view2(floats, integers[T_TARGETS], 2, m)
    rates = _view2(floats, integers[T_RATES], 1, m)
    joints, values, parameters, state, scratch, work, jacobian, q, q_log, e_log, weights, slack, moved = _tables(
        floats, integers
    )
    dt = parameters[DT]
    for i in range(m):
        targets[0, i] = now[i]
        targets[1, i] = following[i]
        rates[0, i] = (following[i] - now[i]) / dt
    if m == 4:  # the yaw's rate, wrapped as PositionYawTask.target_rates wraps it
        wrapped = (following[3] - now[3] + math.pi) % (2.0 * math.pi) - math.pi
        rates[0, 3] = (math.pi if wrapped <= -math.pi else wrapped) / dt
    reached = vector_run(
        joints, values, targets, rates, 0, 1, integers[T_DLS] == 1, piece, parameters, state, scratch, work,
        jacobian, q, q_log, e_log, weights, slack, moved,
    )  # fmt: skip
    return _tick_outcome(reached, floats, integers, q, q_log, e_log, scratch)


@_jit_inline
def _view2(floats: np.ndarray, start: int, rows: int, columns: int) -> np.ndarray:
    return floats[start : start + rows * columns].reshape((rows, columns))


@_jit_inline
def _view3(floats: np.ndarray, start: int, a: int, b: int, c: int) -> np.ndarray:
    return floats[start : start + a * b * c].reshape((a, b, c))


@_jit_inline
def _tables(floats: np.ndarray, integers: np.ndarray) -> tuple:
    """The views of :class:`TickTables`' tables that a run reads."""
    nq, nv, m, chain = integers[T_NQ], integers[T_NV], integers[T_TASK_DIM], integers[T_CHAIN]
    joints = integers[T_HEADER : T_HEADER + 4 * chain].reshape((chain, 4))
    values = _view2(floats, integers[T_VALUES], chain + 1, FLOAT_COLUMNS)
    parameters = floats[integers[T_PARAMETERS] : integers[T_PARAMETERS] + PARAMETERS]
    state = _view2(floats, integers[T_STATE], STATE_ROWS, nv)
    scratch = _view2(floats, integers[T_SCRATCH], SCRATCH_ROWS, 6)
    work = _view2(floats, integers[T_WORK], WORK_ROWS, 6)
    jacobian = _view2(floats, integers[T_JACOBIAN], 6, nv)
    q = floats[integers[T_Q] : integers[T_Q] + nq]
    q_log = _view2(floats, integers[T_Q_LOG], 1, nq)
    e_log = _view2(floats, integers[T_E_LOG], 1, m)
    weights = _view2(floats, integers[T_WEIGHTS], 1, nv)
    slack = floats[integers[T_SLACK] : integers[T_SLACK] + 1]
    moved = floats[integers[T_MOVED] : integers[T_MOVED] + nv]
    return joints, values, parameters, state, scratch, work, jacobian, q, q_log, e_log, weights, slack, moved


@_jit_inline
def _tick_outcome(
    reached: int,
    floats: np.ndarray,
    integers: np.ndarray,
    q: np.ndarray,
    q_log: np.ndarray,
    e_log: np.ndarray,
    scratch: np.ndarray,
) -> int:
    """A tick's outcome after its run reached step ``reached``; unless the state is not
    finite, ``e_k`` and ``q_k`` are kept as the last step's (``q_log`` keeps ``q_k`` either way)."""
    if reached == 0:
        return TICK_DECLINED
    nq, m = q.shape[0], e_log.shape[1]
    total = 0.0
    for n in range(nq):
        total += q[n]
    for i in range(m):
        total += e_log[0, i]
    if not math.isfinite(total):  # NaN or infinite if any entry is (and for a state beyond 1e308)
        return TICK_NON_FINITE
    errors, errors_q = integers[T_ERRORS], integers[T_ERRORS_Q]
    for i in range(m):
        floats[errors + i] = e_log[0, i]
    for n in range(nq):
        floats[errors_q + n] = q_log[0, n]
    return TICK_MOVED if scratch[NEWTON, 1] != 0.0 else TICK_TAKEN


@_jit_inline
def _add_travel(q: np.ndarray, before: np.ndarray, moved: np.ndarray) -> None:
    """``moved += |q - before|``."""
    for i in range(q.shape[0]):
        moved[i] += abs(q[i] - before[i])


@_jit_inline
def travel_spent(weights: np.ndarray, slack: np.ndarray, moved: np.ndarray) -> bool:
    """Whether ``weights[p] @ moved >= slack[p]`` for a row ``p >= 1``, read only once row 0
    (which bounds them all) is reached."""
    if _row_travel(weights, 0, moved) < slack[0]:
        return False
    for row in range(1, weights.shape[0]):  # noqa: SIM110 (a loop numba compiles, not a generator)
        if _row_travel(weights, row, moved) >= slack[row]:
            return True
    return False


@_jit_inline
def _row_travel(weights: np.ndarray, row: int, moved: np.ndarray) -> float:
    total = 0.0
    for i in range(moved.shape[0]):
        total += weights[row, i] * moved[i]
    return total


@_jit_inline
def _relative(
    target: np.ndarray,
    rotation: np.ndarray,
    translation: np.ndarray,
    out_rotation: np.ndarray,
    out_translation: np.ndarray,
) -> None:
    """``T_d^-1 T = (R_d^T R, R_d^T (p - p_d))`` for a homogeneous ``T_d``."""
    for i in range(3):
        out_translation[i] = (
            target[0, i] * (translation[0] - target[0, 3])
            + target[1, i] * (translation[1] - target[1, 3])
            + target[2, i] * (translation[2] - target[2, 3])
        )
        for j in range(3):
            out_rotation[i, j] = (
                target[0, i] * rotation[0, j] + target[1, i] * rotation[1, j] + target[2, i] * rotation[2, j]
            )


@_jit_inline
def _relative_to_frame(
    rotation: np.ndarray,
    translation: np.ndarray,
    target: np.ndarray,
    out_rotation: np.ndarray,
    out_translation: np.ndarray,
) -> None:
    """``T^-1 T_d = (R^T R_d, R^T (p_d - p))`` for a homogeneous ``T_d``."""
    for i in range(3):
        out_translation[i] = (
            rotation[0, i] * (target[0, 3] - translation[0])
            + rotation[1, i] * (target[1, 3] - translation[1])
            + rotation[2, i] * (target[2, 3] - translation[2])
        )
        for j in range(3):
            out_rotation[i, j] = (
                rotation[0, i] * target[0, j] + rotation[1, i] * target[1, j] + rotation[2, i] * target[2, j]
            )


#: :func:`solve_seed`'s outcomes.
CONVERGED, STALLED = 1, 0


@_jit
def solve_seed(
    joints: np.ndarray,
    values: np.ndarray,
    integration: np.ndarray,
    target: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    limits: np.ndarray,
    step_limit: np.ndarray,
    half_damping: float,
    floor_squared: float,
    iterations: int,
    tolerance_squared: float,
    stall_window: int,
    best_q: np.ndarray,
    best: np.ndarray,
    work: np.ndarray,
    jacobian: np.ndarray,
    increment: np.ndarray,
) -> tuple[int, int]:
    """One seed of :func:`feedback_ik.solve.solve`, every iteration in compiled code.

    The damped Newton iteration of the solve (its module docstring) from ``q``: at each
    iteration the error ``e = log6(T(q)^-1 T_d)``; the solve stops when ``|e|^2`` is within
    ``tolerance_squared`` (``q`` is the solution), or when it has not fallen to a quarter of
    its value ``stall_window`` iterations before (the seed stalled), or after ``iterations``;
    otherwise ``q <- clamp(integrate(q, dq))`` (:func:`~feedback_ik._compiled_kinematics.integrate_into`,
    by the ``integration`` table) with the damped Newton step ``dq`` with the joints that
    would cross a limit held on it (:func:`~feedback_ik._compiled.held_damped_step_into`, by
    ``limits``, :func:`~feedback_ik.limits.limits_by_velocity`'s table), scaled to
    ``step_limit``. ``best_q`` and ``best[0]`` keep the best iterate over the calls, and its
    squared error.

    Returns:
        ``(iterations taken, CONVERGED or STALLED)``; on ``CONVERGED``, ``q`` is the solution.
    """
    rotation, translation = work[ROTATION : ROTATION + 3, :3], work[TRANSLATION, :3]
    error_rotation, error_translation = work[ERROR_ROTATION : ERROR_ROTATION + 3, :3], work[ERROR_TRANSLATION, :3]
    normed, axis = work[NORMED : NORMED + 3, :3], work[AXIS, :3]
    log_error, jlog = work[LOG_NOW], work[JLOG : JLOG + 6]
    e = work[LOG_NEXT]
    history = np.full(stall_window, np.inf)
    nv = increment.shape[0]
    local, task_jacobian, system, y = np.empty((6, nv)), np.empty((6, nv)), np.empty((6, 6)), np.empty(6)
    free, fixed = np.empty(nv), np.empty(nv)
    for iteration in range(iterations):
        frame_kinematics(joints, values, q, rotation, translation, jacobian)
        _relative(target, rotation, translation, error_rotation, error_translation)  # T_d^-1 T
        log6(error_rotation, error_translation, log_error, normed)
        error_squared = 0.0
        for i in range(6):
            e[i] = -log_error[i]  # log6(T^-1 T_d) = -log6(T_d^-1 T)
            error_squared += e[i] * e[i]
        if error_squared < best[0]:
            best[0] = error_squared
            best_q[:] = q
        if error_squared <= tolerance_squared:
            return iteration + 1, CONVERGED
        slot = iteration % stall_window
        if error_squared > 0.25 * history[slot]:
            return iteration + 1, STALLED
        history[slot] = error_squared
        jlog6(error_rotation, error_translation, jlog, normed, axis)
        pose_jacobian_into(jacobian, rotation, jlog, local, task_jacobian)
        held_damped_step_into(
            q, limits, task_jacobian, e, half_damping, floor_squared, increment, free, fixed, system, y
        )
        ratio = 0.0
        for n in range(nv):
            ratio = max(ratio, abs(increment[n]) / step_limit[n])
        if ratio > 1.0:  # as within_velocity_limits
            for n in range(nv):
                increment[n] = increment[n] / ratio
        integrate_into(integration, q, increment, lower, upper)
    return iterations, STALLED


@_jit
def analytic_branches(
    branches: np.ndarray,
    offsets: np.ndarray,
    first: int,
    last: int,
    lower: np.ndarray,
    upper: np.ndarray,
    idx_q: np.ndarray,
    continuous: np.ndarray,
    q0: np.ndarray,
    joints: np.ndarray,
    values: np.ndarray,
    targets: np.ndarray,
    tolerance_squared: float,
    work: np.ndarray,
    jacobian: np.ndarray,
    out: np.ndarray,
    errors: np.ndarray,
    counts: np.ndarray,
) -> None:
    """:class:`~feedback_ik.analytic.AnalyticIK`'s branches wrapped into the limits, checked
    and made distinct, for targets ``first .. last`` in one call (its ``_solutions_numpy`` is
    the reference). Calls on disjoint ranges of targets, each with its own ``work`` and
    ``jacobian``, may run at once on several threads (the function holds no GIL).

    Args:
        branches: ``(K, 6)`` every target's branches' angles [rad], in the chain's order:
            target ``n``'s are rows ``offsets[n] .. offsets[n + 1]``.
        offsets: ``(N + 1,)`` where each target's branches start.
        first, last: The targets to check.
        lower, upper: The six joints' limits (infinite for a continuous joint).
        idx_q: Each joint's index in ``q``; continuous: whether it is a (cos, sin) joint.
        q0: The seed: each angle is moved by whole turns to the value nearest the seed's, and
            every row keeps its other joints.
        joints, values: The frame's :class:`~feedback_ik._compiled_kinematics.KinematicChain` tables.
        targets: ``(N, 4, 4)`` the frame's poses in the world.
        tolerance_squared: The largest ``|log6(T(q)^-1 T_d)|^2`` kept.
        work, jacobian: :func:`work_table` and ``(6, nv)`` scratch.
        out: ``(K, nq)``, receives target ``n``'s rows kept in its own rows, first.
        errors: ``(K,)``, receives their ``|log6(T(q)^-1 T_d)|`` there.
        counts: ``(N,)``, receives the number of rows kept for each target.
    """
    rotation, translation = work[ROTATION : ROTATION + 3, :3], work[TRANSLATION, :3]
    error_rotation, error_translation = work[ERROR_ROTATION : ERROR_ROTATION + 3, :3], work[ERROR_TRANSLATION, :3]
    normed, log_error = work[NORMED : NORMED + 3, :3], work[LOG_NOW]
    turn = 2.0 * np.pi
    reference = np.empty(6)
    for j in range(6):
        index = idx_q[j]
        reference[j] = np.arctan2(q0[index + 1], q0[index]) if continuous[j] else q0[index]
    for n in range(first, last):
        target, start = targets[n], offsets[n]
        kept = 0
        for row in range(offsets[n], offsets[n + 1]):
            q = out[start + kept]
            q[:] = q0
            fits = True
            for j in range(6):
                value = reference[j] + ((branches[row, j] - reference[j] + np.pi) % turn) - np.pi
                if value > upper[j]:
                    value -= turn
                elif value < lower[j]:
                    value += turn
                if not lower[j] <= value <= upper[j]:
                    fits = False
                    break
                if continuous[j]:
                    q[idx_q[j]], q[idx_q[j] + 1] = np.cos(value), np.sin(value)
                else:
                    q[idx_q[j]] = value
            if not fits:
                continue
            frame_kinematics(joints, values, q, rotation, translation, jacobian)
            _relative(target, rotation, translation, error_rotation, error_translation)  # T_d^-1 T
            log6(error_rotation, error_translation, log_error, normed)
            error_squared = 0.0
            for i in range(6):
                error_squared += log_error[i] * log_error[i]
            if error_squared > tolerance_squared:
                continue
            repeated = False  # EAIK may list a branch twice at a singular configuration
            for other in range(kept):
                largest = 0.0
                for i in range(q.shape[0]):
                    largest = max(largest, abs(q[i] - out[start + other, i]))
                if largest <= DISTINCT:
                    repeated = True
                    break
            if not repeated:
                errors[start + kept] = np.sqrt(error_squared)
                kept += 1
        counts[n] = kept


#: Two analytic solutions closer than this in every coordinate are one [rad or m].
DISTINCT = 1e-9
