"""The compiled twin of :class:`feedback_ik.stack.StackSolver`, with numba (the ``fast`` extra).

One compiled call per step does what :meth:`feedback_ik.stepper.Stepper.increment` does in
numpy for a stack whose levels use the Jacobian transpose map: the pose tasks' rows from
Pinocchio's ``log6`` and ``Jlog6`` (see :class:`~feedback_ik.tasks.pose.PoseTask`), the
midpoint rule, the weights, the projectors (S1)-(S3) of :mod:`feedback_ik.stack`, each
level's law and the Gauss-Seidel sweeps over (S5), and the velocity limits. The other tasks'
rows are written by their own numpy code before the call.

It declines a step (the numpy step, its oracle, then takes it) whenever it cannot take it
exactly as numpy would: a joint that newly stops on a position limit (numpy then re-takes the
Jacobians at the step's midpoint; a joint that stays held is handled here), sweeps that do not
settle, or a PD+SMC level's Newton that does not converge. A PD+SMC level whose solution leaves
its current linear piece moves to the new piece by the law's own globalised Newton, compiled.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ._compiled import (
    PIECE_ROWS,
    cholesky_factor_into,
    cholesky_solve,
    hold_crossing_joints,
    numba,
    pose_jacobian_into,
    sliding_newton,
)


def _jit(function: Callable[..., Any]) -> Callable[..., Any]:
    """numba's njit with numpy's error model: a zero pivot gives inf or NaN, which the loop
    reports as a non-finite state, rather than raising from inside the compiled code."""
    if numba is None:
        return function
    return numba.njit(cache=True, nogil=True, error_model="numpy")(function)


# Law codes per level, and the rows of the per-row law table.
RATE_FREE, LINEAR, SLIDING = 0, 1, 2
(
    GAIN,  # kp of a linear or rate-free law; r_gain = kp - kd beta of a sliding one
    KD,
    FEEDFORWARD,
    BETA,
    PIECE_P,  # the sliding law's current piece: diagonal of P, offset o, region, 1 / edge
    PIECE_O,
    PIECE_REGION,
    PIECE_INVERSE_EDGE,
) = range(8)
LAW_ROWS = 8
# A step is TAKEN, or declined for one of three reasons (each < TAKEN).
TAKEN, DECLINED, DECLINED_SWEEPS, DECLINED_LIMIT = 1, 0, -1, -2
#: As :data:`feedback_ik.stack.SWEEP_TOLERANCE`, :data:`~feedback_ik.stack.ROUND_OFF` and
#: :data:`~feedback_ik.stack.MAX_SWEEPS`.
SWEEP_TOLERANCE, ROUND_OFF, MAX_SWEEPS = 1e-12, 1e-10, 50


@_jit
def _pose_rows(
    jacobian: np.ndarray,
    e: np.ndarray,
    c: np.ndarray,
    pose_rows: np.ndarray,
    frame_jacobians: np.ndarray,
    rotations: np.ndarray,
    jlogs: np.ndarray,
    logs: np.ndarray,
    logs_next: np.ndarray,
    dt: float,
) -> None:
    """Each pose task's ``J_x = Jlog6(T_d^-1 T) diag(R^T, R^T) J_world``, ``e = -log6(T_d^-1 T)``
    and ``c = (log6(T^-1 T_d_next) - e) / dt``, from its slot of the staged Pinocchio values
    (``pose_rows[slot] = (first row, held)``: a held target's rate is exactly 0)."""
    nv = jacobian.shape[1]
    local = np.empty((6, nv))
    for slot in range(pose_rows.shape[0]):
        row, held = pose_rows[slot, 0], pose_rows[slot, 1] != 0
        pose_jacobian_into(frame_jacobians[slot], rotations[slot], jlogs[slot], local, jacobian[row : row + 6])
        for i in range(6):
            e[row + i] = -logs[slot, i]
            c[row + i] = 0.0 if held else (logs_next[slot, i] - e[row + i]) / dt


@_jit
def _cholesky_factor(matrix: np.ndarray) -> np.ndarray:
    """The lower Cholesky factor ``L`` of a symmetric positive-definite matrix, in a new array
    (its upper triangle is not used)."""
    factor = matrix.copy()
    cholesky_factor_into(factor)
    return factor


@_jit
def _forward_substitution(factor: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``L^-1 B`` for a lower-triangular ``L``, every column of ``B`` at once."""
    m, columns = rhs.shape
    out = np.empty((m, columns))
    for i in range(m):
        for n in range(columns):
            total = rhs[i, n]
            for j in range(i):
                total -= factor[i, j] * out[j, n]
            out[i, n] = total / factor[i, i]
    return out


@_jit
def _solve_level(
    code: int,
    rows: np.ndarray,
    e: np.ndarray,
    c: np.ndarray,
    loop: np.ndarray,
    laws: np.ndarray,
    pieces: np.ndarray,
    u: np.ndarray,
) -> int:
    """One level's law on its loop ``de/dt = c - A u`` (:meth:`~feedback_ik.laws.BoundLaw.resolve`):
    writes ``u``; returns the iterations as the law counts them (1 for a solve on the current
    piece), or 0 when a sliding law's Newton did not converge.

    A sliding law whose solution leaves its piece moves to another by its globalised Newton
    (:func:`feedback_ik._compiled.sliding_newton`, step for step the numpy law's), and the new
    piece is written to ``pieces`` (the law's ``(PIECE_ROWS, M)`` table, rows 0-2) and to the
    piece rows of ``laws``, where the next solve of the step starts from it as the numpy law does."""
    m = rows.shape[0]
    if code == RATE_FREE:
        for i in range(m):
            u[i] = laws[GAIN, rows[i]] * e[i] + laws[FEEDFORWARD, rows[i]] * c[i]
        return 1
    system = np.empty((m, m))
    if code == LINEAR:
        # (K_d^-1 + A) u = (kp e + kd c + ff c) / kd, as LinearResolver.
        for i in range(m):
            for j in range(m):
                system[i, j] = loop[i, j]
            r = rows[i]
            system[i, i] += 1.0 / laws[KD, r]
            u[i] = (laws[GAIN, r] * e[i] + laws[KD, r] * c[i] + laws[FEEDFORWARD, r] * c[i]) / laws[KD, r]
        cholesky_solve(system, u)
        return 1
    # Sliding: u = r + y, r = r_gain e + ff c, (P + A) y = beta e + c - A r + o on the piece.
    offset = np.empty(m)
    b = np.empty(m)
    for i in range(m):
        offset[i] = laws[GAIN, rows[i]] * e[i] + laws[FEEDFORWARD, rows[i]] * c[i]
    for i in range(m):
        r = rows[i]
        total = laws[BETA, r] * e[i] + c[i]
        for j in range(m):
            total -= loop[i, j] * offset[j]
            system[i, j] = loop[i, j]
        system[i, i] += laws[PIECE_P, r]
        b[i] = total
        u[i] = total + laws[PIECE_O, r]
    cholesky_solve(system, u)
    iterations = 1
    for i in range(m):
        r = rows[i]
        scaled, region = u[i] * laws[PIECE_INVERSE_EDGE, r], laws[PIECE_REGION, r]
        if (region == 0.0 and abs(scaled) > 1.0) or (region > 0.0 and scaled < 1.0) or (region < 0.0 and scaled > -1.0):
            iterations = 0
    if iterations == 0:
        table = np.empty((PIECE_ROWS, m))
        for i in range(m):
            for row in range(PIECE_ROWS):
                table[row, i] = pieces[row, rows[i]]
        iterations = sliding_newton(loop.copy(), b, u, table, system, np.empty((3, m)))
        if iterations == 0:
            return 0
        for i in range(m):
            r = rows[i]
            for row in range(3):
                pieces[row, r] = table[row, i]
            laws[PIECE_P, r], laws[PIECE_O, r], laws[PIECE_REGION, r] = table[0, i], table[1, i], table[2, i]
    for i in range(m):
        u[i] += offset[i]
    return iterations


@_jit
def _stack_velocity(
    work: np.ndarray,
    error: np.ndarray,
    rate: np.ndarray,
    free: np.ndarray,
    masked: bool,
    level_rows: np.ndarray,
    level_offsets: np.ndarray,
    level_codes: np.ndarray,
    order: np.ndarray,
    laws: np.ndarray,
    pieces: np.ndarray,
    counts: np.ndarray,
    eps: float,
    total_move: np.ndarray,
) -> int:
    """:meth:`feedback_ik.stack.StackSolver.velocity`: ``dq`` into ``total_move`` for the levels'
    scaled ``J``, ``e`` and ``c`` (rows in task order), with the joints where ``free`` is 0 held
    (when ``masked``), each level's law solves counted in ``counts`` (see :func:`_solve_level`
    for ``pieces``). The matrix products go to BLAS; the small solves are plain loops."""
    nv = work.shape[1]
    levels = level_codes.shape[0]
    jacobian = work[level_rows]  # rows in level order: each level is one block
    errors = error[level_rows]
    rates = rate[level_rows]
    projected = np.empty_like(jacobian)
    projector = np.eye(nv)
    if masked:
        for n in range(nv):
            projector[n, n] = free[n]
    # (S1)-(S3), with the Jacobian transpose map: M_i = Jh_i^T and A_i = Jh_i Jh_i^T.
    for level in range(levels):
        start, stop = level_offsets[level], level_offsets[level + 1]
        block = jacobian[start:stop]
        if level == 0:
            projected[start:stop] = block * free if masked else block
        else:
            projected[start:stop] = np.dot(block, projector)
        if level + 1 < levels:
            jh = projected[start:stop]
            gram = np.dot(jh, jh.T)
            for a in range(stop - start):
                gram[a, a] += eps
            # (S3) as P - Z^T Z with Z = L^-1 Jh, L the Cholesky factor of Jh Jh^T + eps I.
            reduced = _forward_substitution(_cholesky_factor(gram), jh)
            projector = projector - np.dot(reduced.T, reduced)
    # Each level's loop matrix A_i = Jh_i Jh_i^T (a diagonal block) and its own leak J_i - Jh_i.
    loops = np.zeros((jacobian.shape[0], jacobian.shape[0]))
    for level in range(levels):
        start, stop = level_offsets[level], level_offsets[level + 1]
        if level_codes[level] != RATE_FREE:
            jh = projected[start:stop]
            loops[start:stop, start:stop] = np.dot(jh, jh.T)
    leaks = jacobian - projected
    # (S5): the sweeps.
    moves = np.zeros((levels, nv))
    total_move[:] = 0.0
    solved = np.zeros(levels, dtype=np.bool_)
    change = math.inf
    one_sweep = True
    for level in range(1, levels):
        if level_codes[level] != RATE_FREE:
            one_sweep = False
    for sweep in range(1, MAX_SWEEPS + 1):
        previous_total = total_move.copy()
        for position in range(levels):
            level = order[position]
            start, stop = level_offsets[level], level_offsets[level + 1]
            code = level_codes[level]
            if code == RATE_FREE and solved[level]:
                continue
            jh = projected[start:stop]
            level_rate = rates[start:stop].copy()
            if code != RATE_FREE:
                level_rate -= np.dot(jacobian[start:stop], total_move - moves[level])
                if level > 0 and solved[level]:  # the level's own leak through a regularised projector
                    level_rate -= np.dot(leaks[start:stop], moves[level])
            u = np.empty(stop - start)
            loop = loops[start:stop, start:stop]
            iterations = _solve_level(
                code, level_rows[start:stop], errors[start:stop], level_rate, loop, laws, pieces, u
            )
            if iterations == 0:
                return DECLINED
            counts[level] += iterations
            solved[level] = True
            move = np.dot(jh.T, u)
            total_move += move - moves[level]
            moves[level] = move
        if one_sweep:
            break
        if sweep > 1:
            last_change = change
            change = np.abs(total_move - previous_total).max()
            scale = 1.0 + np.abs(total_move).max()
            if change <= SWEEP_TOLERANCE * scale or (change >= last_change and change <= ROUND_OFF * scale):
                break
        if sweep == MAX_SWEEPS:
            return DECLINED_SWEEPS
    return TAKEN


@_jit
def stack_step(
    jacobian: np.ndarray,
    e: np.ndarray,
    c: np.ndarray,
    pose_rows: np.ndarray,
    frame_jacobians: np.ndarray,
    rotations: np.ndarray,
    jlogs: np.ndarray,
    logs: np.ndarray,
    logs_next: np.ndarray,
    level_rows: np.ndarray,
    level_offsets: np.ndarray,
    level_codes: np.ndarray,
    order: np.ndarray,
    laws: np.ndarray,
    scales: np.ndarray,
    previous: np.ndarray,
    scalars: np.ndarray,
    q: np.ndarray,
    limits: np.ndarray,
    step_limit: np.ndarray,
    held: np.ndarray,
    increment: np.ndarray,
    pieces: np.ndarray,
    counts: np.ndarray,
) -> int:
    """One step of the stack (see the module docstring).

    Args:
        jacobian, e, c: ``(M, nv)``, ``(M,)``, ``(M,)``: every task's rows in the stepper's
            task order, the non-pose tasks' already written; the pose tasks' are written here.
            ``e`` is the errors log's row of the step.
        pose_rows: ``(P, 2)``: per pose task (its slot in the staged arrays), its first row and
            whether its target is held.
        frame_jacobians, rotations, jlogs, logs, logs_next: Per pose task, its world-aligned
            frame Jacobian, ``R``, ``Jlog6(T_d^-1 T)``, ``log6(T_d^-1 T)`` and
            ``log6(T^-1 T_d_next)``.
        level_rows, level_offsets: The rows of level ``i`` are
            ``level_rows[level_offsets[i]:level_offsets[i + 1]]``, highest level first.
        level_codes: Each level's law, ``RATE_FREE``, ``LINEAR`` or ``SLIDING``.
        order: The levels in the order they are solved (rate-free ones first).
        laws: ``(LAW_ROWS, M)``, each row's law parameters and, for sliding levels, piece.
        scales: ``sqrt(weight)`` per row.
        previous: ``(M, nv)``, the task Jacobians of the step before (NaN before the first);
            receives this step's when the step is taken.
        scalars: ``dt``, the regularization ``eps``, and whether the midpoint rule is on.
        q: ``q_k``.
        limits: :func:`~feedback_ik.limits.limits_by_velocity`'s table.
        step_limit: ``(nv,)`` velocity limit times ``dt`` (inf for none).
        held: ``(nv,)`` booleans: the joints held on a limit in the step before; receives this
            step's. A joint that newly stops on a limit declines the step (the numpy step then
            takes the Jacobians at the step's true midpoint).
        increment: ``(nv,)`` output: the step ``dq dt``.
        pieces: ``(PIECE_ROWS, M)``: each sliding level's law's piece table at its rows
            (:attr:`~feedback_ik.laws.SlidingModeResolver.piece`); rows 0-2 receive the pieces
            that the levels' Newton moved to, for the caller to hand the laws when the step is taken.
        counts: ``(levels,)`` integers; each level's law solves are added, counted as the law counts them.

    Returns:
        ``TAKEN``, or why it declined: ``DECLINED`` (a PD+SMC level's Newton did not converge),
        ``DECLINED_SWEEPS`` or ``DECLINED_LIMIT``.
    """
    dt, eps, midpoint = scalars[0], scalars[1], scalars[2] != 0.0
    total_rows, nv = jacobian.shape
    _pose_rows(jacobian, e, c, pose_rows, frame_jacobians, rotations, jlogs, logs, logs_next, dt)
    # Midpoint rule and weights: J, e and c of the levels.
    first = math.isnan(previous[0, 0])
    work = np.empty((total_rows, nv))
    error = np.empty(total_rows)
    rate = np.empty(total_rows)
    for i in range(total_rows):
        s = scales[i]
        for n in range(nv):
            now = jacobian[i, n]
            work[i, n] = s * (now if (first or not midpoint) else 1.5 * now - 0.5 * previous[i, n])
        error[i] = s * e[i]
        rate[i] = s * c[i]
    # A joint whose step would cross a position limit is moved exactly onto it and held, and
    # the stack solved again without it, as the numpy step does.
    free = np.ones(nv)
    fixed = np.zeros(nv)
    any_fixed = False
    total_move = np.zeros(nv)
    rate_now = rate.copy()
    while True:
        if any_fixed:
            for i in range(total_rows):
                total = rate[i]
                for n in range(nv):
                    total -= work[i, n] * (fixed[n] / dt)
                rate_now[i] = total
        status = _stack_velocity(
            work, error, rate_now, free, any_fixed, level_rows, level_offsets, level_codes, order, laws, pieces, counts,
            eps, total_move,
        )  # fmt: skip
        if status != TAKEN:
            return status
        for n in range(nv):
            increment[n] = total_move[n] * dt
            if any_fixed:
                increment[n] = increment[n] * free[n] + fixed[n]
        crossed = hold_crossing_joints(q, limits, increment, free, fixed, held)
        if crossed < 0:
            return DECLINED_LIMIT
        if crossed == 0:
            break
        any_fixed = True
    ratio = 0.0
    for n in range(nv):
        ratio = max(ratio, abs(increment[n]) / step_limit[n])
    if ratio > 1.0:
        for n in range(nv):
            increment[n] = increment[n] / ratio
    # Only a step taken moves the midpoint rule on: a declined one is redone by numpy from the
    # same memory.
    previous[:, :] = jacobian
    for n in range(nv):
        held[n] = free[n] == 0.0
    return TAKEN
