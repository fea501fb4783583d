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
from ._compiled_kinematics import frame_kinematics, integrate_into, jlog6, log6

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
