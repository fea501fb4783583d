"""Compiled tracking steps, with numba (the optional ``fast`` extra).

The generic loop in :mod:`feedback_ik.integrator` calls a task, a map and a law per step,
about twenty small numpy operations that cost about 0.5 us each in Python. For the common
configurations this module computes the same step in one compiled call. Those are the
paper's PD+SMC law (at ``beta = kp / kd``) with the Jacobian transpose map, and a P or PD law
of uniform gains with the damped least-squares map, each on the position, position + yaw
(``vector_*``) and pose (``pose_*``) tasks, with or without the null-space posture.

Pinocchio computes the frame Jacobian and the placement, and for the pose task the ``log6``
and ``Jlog6`` of the errors. Each compiled step then does the rest of the step in one call
that allocates nothing (away from singularities, where the DLS map takes eigenvalues):

* the error (eq. 17) and the task Jacobian, extrapolated to the step's midpoint;
* ``A = J J^T``, the posture, the map and the law: for PD+SMC the loop solve on the law's
  current linear piece (see :class:`~feedback_ik.laws.SlidingModeResolver`);
* the joint-limit and velocity-limit checks, and the logs.

Where the configuration is a plain vector (revolute and prismatic joints only), Pinocchio's
``integrate`` is ``q + v``, and the step also writes ``q_{k+1}``. Each argument of a
compiled call costs about 0.07 us, so the state travels in a few preallocated tables
(:class:`StepTables`).

It is a fast path, not a second method. Where the PD+SMC solution leaves the current piece
(it enters or leaves the boundary layer on some axis), the step runs the law's globalised
Newton in compiled code (:func:`sliding_newton`, step for step the numpy resolver's, its
oracle) and writes the new piece to the law's table. It declines when the step would push a
joint that sits on a limit (or that Newton does not converge): the integrator then redoes
that step with the generic code, which holds the joint. The tests check that both paths give
the same run to round-off, with the same Newton iterations.
"""

from __future__ import annotations

import itertools
import math
import os
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._numba_cache import PRECOMPILING, cache_is_empty, drop_stale_cache, first_compile_notice
from .exceptions import FeedbackIKWarning

try:  # numba is optional: without it the generic loop runs.
    import numba
except ImportError:  # pragma: no cover - exercised only where numba is absent
    numba = None

AVAILABLE = numba is not None


def compiled_sources() -> list[Path]:
    """The sources of numba's cached code: the compiled modules, and :mod:`feedback_ik.checks`,
    whose ``rotation_entries_error`` :mod:`feedback_ik._compiled_checks` compiles as is."""
    here = Path(__file__).parent
    return [*sorted(here.glob("_compiled*.py")), here / "checks.py"]


def _cache_probe() -> int:  # pragma: no cover - never called: its dispatcher names the cache
    return 0


def cache_directory() -> Path:
    """Where numba caches this package's compiled functions: ``__pycache__`` beside them, or
    ``NUMBA_CACHE_DIR``'s or the user's cache when that is not writable."""
    try:
        return Path(numba.njit(cache=True)(_cache_probe)._cache._cache_path)
    except AttributeError:  # numba's internals moved: its default
        return Path(__file__).parent / "__pycache__"


if AVAILABLE:  # before any function is compiled or loaded from the cache
    CACHE_DIRECTORY = cache_directory()
    drop_stale_cache(CACHE_DIRECTORY, compiled_sources())
    if cache_is_empty(CACHE_DIRECTORY, compiled_sources()) and not os.environ.get(PRECOMPILING):
        warnings.warn(first_compile_notice(CACHE_DIRECTORY), FeedbackIKWarning, stacklevel=2)


def _jit(function: Callable[..., Any]) -> Callable[..., Any]:
    return numba.njit(cache=True, nogil=True, error_model="numpy")(function) if numba is not None else function


def _jit_inline(function: Callable[..., Any]) -> Callable[..., Any]:
    """As :func:`_jit`, inlined into its callers (a call between compiled functions costs
    about 0.1 us at these sizes)."""
    return (
        numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(function)
        if numba is not None
        else function
    )


@_jit_inline
def cholesky_factor_into(matrix: np.ndarray) -> None:
    """Overwrite the lower triangle of a small symmetric positive-definite matrix with its
    Cholesky factor ``L`` (``matrix = L L^T``); only the lower triangle is read. Plain loops:
    at these sizes a LAPACK call costs more than the arithmetic."""
    m = matrix.shape[0]
    for i in range(m):
        for j in range(i + 1):
            total = matrix[i, j]
            for n in range(j):
                total -= matrix[i, n] * matrix[j, n]
            matrix[i, j] = math.sqrt(total) if i == j else total / matrix[j, j]


@_jit_inline
def cholesky_solve(system: np.ndarray, rhs: np.ndarray) -> None:
    """Solve ``system x = rhs`` in place for a small symmetric positive-definite matrix.

    Only the lower triangle of ``system`` is read; it is overwritten by the Cholesky factor
    ``L`` (:func:`cholesky_factor_into`), and ``rhs`` by the solution.
    """
    m = rhs.shape[0]
    cholesky_factor_into(system)
    for i in range(m):
        total = rhs[i]
        for j in range(i):
            total -= system[i, j] * rhs[j]
        rhs[i] = total / system[i, i]
    for i in range(m - 1, -1, -1):
        total = rhs[i]
        for j in range(i + 1, m):
            total -= system[j, i] * rhs[j]
        rhs[i] = total / system[i, i]


@_jit_inline
def gram_into(jacobian: np.ndarray, product: np.ndarray) -> None:
    """``product <- J J^T``, both triangles."""
    m, nv = jacobian.shape
    for i in range(m):
        for j in range(i + 1):
            total = 0.0
            for n in range(nv):
                total += jacobian[i, n] * jacobian[j, n]
            product[i, j] = total
            product[j, i] = total


@_jit
def gram(jacobian: np.ndarray) -> np.ndarray:
    """``J J^T``, both triangles, by plain loops (a BLAS call costs more at this size)."""
    product = np.empty((jacobian.shape[0], jacobian.shape[0]))
    gram_into(jacobian, product)
    return product


@_jit_inline
def damped_pose_step_into(
    jlog: np.ndarray,
    rotation_frame_to_world: np.ndarray,
    jacobian_world: np.ndarray,
    e: np.ndarray,
    half_damping: float,
    floor_squared: float,
    step: np.ndarray,
    local: np.ndarray,
    jacobian: np.ndarray,
    system: np.ndarray,
    y: np.ndarray,
) -> None:
    """The damped Newton step of :func:`feedback_ik.solve.solve`, in one compiled call.

    ``J_x = Jlog6 diag(R^T, R^T) J_world``, then ``step = J_x^T (J_x J_x^T + lambda^2 I)^-1 e``
    with ``lambda^2 = min(damping |e|^2 / 2, tr(J_x J_x^T) / 6) + floor^2``
    (:meth:`feedback_ik.maps.LevenbergMarquardt.damping_squared`).

    Args:
        jlog: ``Jlog6(T_d^-1 T)``, 6 x 6.
        rotation_frame_to_world: ``R`` of the frame pose ``T``.
        jacobian_world: 6 x nv world-aligned frame Jacobian.
        e: The pose error ``log6(T^-1 T_d)``.
        half_damping: ``damping / 2``.
        floor_squared: ``floor^2``.
        step: ``(nv,)`` output, the joint increment.
        local, jacobian: ``6 x nv`` work arrays; ``jacobian`` receives ``J_x``.
        system, y: ``6 x 6`` and ``(6,)`` work arrays (nothing is allocated).
    """
    pose_jacobian_into(jacobian_world, rotation_frame_to_world, jlog, local, jacobian)
    damped_step_into(jacobian, e, half_damping, floor_squared, step, system, y)


@_jit_inline
def damped_step_into(
    jacobian: np.ndarray,
    e: np.ndarray,
    half_damping: float,
    floor_squared: float,
    step: np.ndarray,
    system: np.ndarray,
    y: np.ndarray,
) -> None:
    """``step = J^T (J J^T + lambda^2 I)^-1 e`` for a ``6 x nv`` task Jacobian, with
    ``lambda^2 = min(damping |e|^2 / 2, tr(J J^T) / 6) + floor^2`` (the second half of
    :func:`damped_pose_step_into`)."""
    nv = jacobian.shape[1]
    gram_into(jacobian, system)
    y[:] = e
    scale = 0.0
    norm_squared = 0.0
    for i in range(6):
        scale += system[i, i]
        norm_squared += e[i] * e[i]
    damping_squared = min(half_damping * norm_squared, scale / 6.0) + floor_squared
    for i in range(6):
        system[i, i] += damping_squared
    cholesky_solve(system, y)
    for n in range(nv):
        total = 0.0
        for i in range(6):
            total += jacobian[i, n] * y[i]
        step[n] = total


@_jit_inline
def held_damped_step_into(
    q: np.ndarray,
    limits: np.ndarray,
    jacobian: np.ndarray,
    e: np.ndarray,
    half_damping: float,
    floor_squared: float,
    step: np.ndarray,
    free: np.ndarray,
    fixed: np.ndarray,
    system: np.ndarray,
    y: np.ndarray,
) -> None:
    """:func:`damped_step_into` with the joint limits held inside the step: a joint whose step
    would cross a limit is moved exactly onto it (``fixed``), its column of ``J`` is zeroed
    (``free = 0``) and the step is solved again for the others, until no free joint crosses
    one: ``step = diag(free) J_F^T (J_F J_F^T + lambda_F^2 I)^-1 e + fixed`` with
    ``J_F = J diag(free)`` (the active set of :meth:`feedback_ik.stepper.Stepper.increment`,
    whose numpy step is the reference). ``limits`` is
    :func:`~feedback_ik.limits.limits_by_velocity`'s table; ``jacobian`` is overwritten."""
    nv = jacobian.shape[1]
    for n in range(nv):
        free[n], fixed[n] = 1.0, 0.0
    for _ in range(nv + 1):
        damped_step_into(jacobian, e, half_damping, floor_squared, step, system, y)
        crossing = False
        for n in range(nv):
            step[n] = step[n] * free[n] + fixed[n]
            index = int(limits[0, n])
            if index < 0 or free[n] == 0.0:
                continue
            reached = q[index] + step[n]
            if reached < limits[1, n] or reached > limits[2, n]:
                bound = limits[1, n] if reached < limits[1, n] else limits[2, n]
                fixed[n], free[n], crossing = bound - q[index], 0.0, True
                for i in range(jacobian.shape[0]):
                    jacobian[i, n] = 0.0
        if not crossing:
            return


@_jit_inline
def pushes_a_joint_past_its_limit(q: np.ndarray, limits: np.ndarray, increment: np.ndarray) -> bool:
    """Whether ``increment`` pushes a joint past a position limit (from on it or short of it).

    ``limits`` is :func:`~feedback_ik.limits.limits_by_velocity`'s table. Such a step is
    left to the generic code, which moves the joint exactly onto its limit, holds it there
    and solves the loop without it (see :meth:`feedback_ik.stepper.Stepper.increment`).
    """
    for i in range(increment.shape[0]):
        index = int(limits[0, i])
        if index >= 0 and (q[index] + increment[i] < limits[1, i] or q[index] + increment[i] > limits[2, i]):
            return True
    return False


@_jit_inline
def hold_crossing_joints(
    q: np.ndarray,
    limits: np.ndarray,
    increment: np.ndarray,
    free: np.ndarray,
    fixed: np.ndarray,
    held_before: np.ndarray,
) -> int:
    """Hold each joint still free (``free[n] != 0``) whose increment would cross a position
    limit (``limits``: :func:`~feedback_ik.limits.limits_by_velocity`'s table): ``free[n] = 0``
    and ``fixed[n]``, the increment that moves it exactly onto the limit, where the joint was
    held in the step before (``held_before[n]``).

    Returns:
        1 if a joint was held, 0 if none would cross, -1 as soon as one that was not held in
        the step before would (it newly stops on its limit: the numpy step takes that step).
    """
    crossed = 0
    for n in range(increment.shape[0]):
        index = int(limits[0, n])
        if index < 0 or free[n] == 0.0:
            continue
        reached = q[index] + increment[n]
        if reached < limits[1, n] or reached > limits[2, n]:
            if not held_before[n]:
                return -1
            fixed[n] = (limits[1, n] if reached < limits[1, n] else limits[2, n]) - q[index]
            free[n] = 0.0
            crossed = 1
    return crossed


@_jit_inline
def solve_piece(
    jacobian: np.ndarray,
    e: np.ndarray,
    c: np.ndarray,
    piece: np.ndarray,
    extra: np.ndarray,
    dt: float,
    increment: np.ndarray,
    system: np.ndarray,
    y: np.ndarray,
) -> bool:
    """The PD+SMC loop with the J^T map on the law's current linear piece, for any task.

    Solves ``(P + J J^T) u = beta e + c + o`` by Cholesky and, if ``u`` lies on the piece,
    writes ``(J^T u + extra) dt`` to ``increment``.

    Args:
        jacobian: The task Jacobian ``J_x``, ``m x nv``.
        e: The error, ``(m,)``.
        c: The reference rate, ``(m,)``.
        piece: ``(5, m)``, the discretised law's current piece
            (:attr:`~feedback_ik.laws.SlidingModeResolver.piece`): the diagonal of ``P``,
            the offset ``o``, the region (-1, 0, +1), the inverse layer edge and ``beta``.
        extra: A joint velocity added to ``J^T u`` (the posture's), ``(nv,)``.
        dt: Control period [s].
        increment: ``(nv,)`` output.
        system: ``(m, m)``, ``J J^T`` on entry (the caller has it), scratch afterwards.
        y: ``(m,)`` scratch.

    Returns:
        Whether the solution lies on the piece on every axis (inside the layer where the
        region is 0, beyond its edge on the region's side otherwise). When it does not, the
        increment must not be used and the piece must change. (Outputs go to arrays:
        returning a new array from compiled code costs more than the whole step.)
    """
    m = jacobian.shape[0]
    for i in range(m):
        system[i, i] += piece[0, i]
        y[i] = piece[4, i] * e[i] + c[i] + piece[1, i]
    cholesky_solve(system, y)
    for i in range(m):
        scaled = y[i] * piece[3, i]  # y over the layer's edge
        region = piece[2, i]
        if (region == 0.0 and abs(scaled) > 1.0) or (region > 0.0 and scaled < 1.0) or (region < 0.0 and scaled > -1.0):
            return False
    joint_increment(jacobian, y, extra, dt, increment)
    return True


@_jit_inline
def joint_increment(jacobian: np.ndarray, y: np.ndarray, extra: np.ndarray, dt: float, increment: np.ndarray) -> None:
    """``increment <- (J^T y + extra) dt``."""
    m, nv = jacobian.shape
    for j in range(nv):
        total = extra[j]
        for i in range(m):
            total += jacobian[i, j] * y[i]
        increment[j] = total * dt


#: The bound on the compiled Newton's iterations (:func:`sliding_newton`); a solve that needs
#: more declines, and the numpy law, with its own bound, takes the step.
NEWTON_ITERATIONS = 100


@_jit_inline
def _classify(value: float, edge: float) -> float:
    """The region of ``y_i``: 0 inside the layer (``|y_i| <= f(phi)``), else its sign."""
    if -edge <= value <= edge:
        return 0.0
    return 1.0 if value > 0.0 else -1.0


@_jit_inline
def _set_region(piece: np.ndarray, i: int, region: float) -> None:
    """Axis ``i`` of the piece table on ``region``, as the resolver's ``_set_piece`` writes it:
    ``P_ii = 1 / (kd + H / phi)`` inside the layer, ``1 / kd`` outside, ``o_i = region H / kd``."""
    piece[0, i] = 1.0 / (piece[LAYER_SLOPE, i] if region == 0.0 else piece[KD_ROW, i])
    piece[1, i] = region * (piece[SWITCHING, i] / piece[KD_ROW, i])
    piece[2, i] = region


@_jit_inline
def _piece_merit(y: np.ndarray, gram_matrix: np.ndarray, b: np.ndarray, piece: np.ndarray) -> float:
    """``Phi(y) = sum_i F_i(y_i) + 1/2 y' A y - b' y`` (see
    :meth:`~feedback_ik.laws.SlidingModeResolver._merit`)."""
    m = y.shape[0]
    total = 0.0
    for i in range(m):
        slope, kd, switching, edge = piece[LAYER_SLOPE, i], piece[KD_ROW, i], piece[SWITCHING, i], piece[EDGE, i]
        magnitude = abs(y[i])
        if magnitude <= edge:
            total += y[i] * y[i] / (2.0 * slope)
        else:
            layer = kd * piece[PHI_ROW, i]
            total += edge * edge / (2.0 * slope) + ((magnitude - switching) ** 2 - layer * layer) / (2.0 * kd)
    quadratic = 0.0
    for i in range(m):
        row = 0.0
        for j in range(m):
            row += gram_matrix[i, j] * y[j]
        quadratic += y[i] * row
    linear = 0.0
    for i in range(m):
        linear += b[i] * y[i]
    return total + 0.5 * quadratic - linear


@_jit
def sliding_newton(
    gram_matrix: np.ndarray, b: np.ndarray, y: np.ndarray, piece: np.ndarray, system: np.ndarray, work: np.ndarray
) -> int:
    """The PD+SMC loop's globalised Newton, from ``y`` (the current piece's solution, which
    left the piece), in place: :meth:`~feedback_ik.laws.SlidingModeResolver._globalized`,
    step for step.

    It solves ``f^-1(y) + A y = b`` (the resolver's docstring): classify ``y``'s axes, solve
    that piece's system ``(P + A) y' = b + o``, and accept ``y'`` if its axes keep the
    classification; otherwise take an Armijo step on ``Phi`` toward ``y'`` and classify again.

    Args:
        gram_matrix: ``A = J J^T``, ``(m, m)``.
        b: ``beta e + c``, ``(m,)``.
        y: ``(m,)``; receives the solution.
        piece: The law's piece table (:attr:`~feedback_ik.laws.SlidingModeResolver.piece`);
            rows 0-2 receive the solution's piece, as the resolver's ``_set_piece`` writes them.
        system: ``(m, m)`` scratch.
        work: ``(3, m)`` scratch.

    Returns:
        The iterations, counted as the resolver counts them (2 for one extra solve), or 0
        when :data:`NEWTON_ITERATIONS` did not suffice (the caller declines).
    """
    m = y.shape[0]
    candidate, gradient, trial = work[0], work[1], work[2]
    sigma = 1e-4
    scale = 0.0
    for i in range(m):
        scale = max(scale, abs(b[i]))
    scale += 1.0
    for iteration in range(2, NEWTON_ITERATIONS + 2):
        worst = 0.0
        for i in range(m):
            region = _classify(y[i], piece[EDGE, i])
            _set_region(piece, i, region)
            if region == 0.0:
                inverse = y[i] / piece[LAYER_SLOPE, i]
            else:
                inverse = (y[i] - region * piece[SWITCHING, i]) / piece[KD_ROW, i]
            total = 0.0
            for j in range(m):
                total += gram_matrix[i, j] * y[j]
            gradient[i] = inverse + total - b[i]
            worst = max(worst, abs(gradient[i]))
        if worst <= 1e-13 * scale:
            return iteration
        for i in range(m):
            for j in range(m):
                system[i, j] = gram_matrix[i, j]
            system[i, i] += piece[0, i]
            candidate[i] = b[i] + piece[1, i]
        cholesky_solve(system, candidate)
        holds = True
        for i in range(m):
            holds = holds and _classify(candidate[i], piece[EDGE, i]) == piece[2, i]
        if holds:
            for i in range(m):
                y[i] = candidate[i]
            return iteration
        slope = 0.0
        for i in range(m):
            candidate[i] -= y[i]  # the direction
            slope += gradient[i] * candidate[i]
        merit = _piece_merit(y, gram_matrix, b, piece)
        step = 1.0
        while step > 1e-12:
            for i in range(m):
                trial[i] = y[i] + step * candidate[i]
            if _piece_merit(trial, gram_matrix, b, piece) <= merit + sigma * step * slope:
                break
            step *= 0.5
        for i in range(m):
            y[i] = trial[i]
    return 0


@_jit
def midpoint_jacobian(jacobian: np.ndarray, previous_jacobian: np.ndarray) -> np.ndarray:
    """``(3 J_k - J_{k-1}) / 2``, the task Jacobian extrapolated to the step's midpoint.

    ``previous_jacobian`` holds ``J_{k-1}``, or NaN before the first step (then ``J_k`` is
    used). The caller stores ``J_k`` there (a compiled step does it once the step is
    taken).
    """
    if math.isnan(previous_jacobian[0, 0]):
        return jacobian.copy()
    return 1.5 * jacobian - 0.5 * previous_jacobian


@_jit
def pose_jacobian(jacobian_frame: np.ndarray, rotation: np.ndarray, jlog: np.ndarray) -> np.ndarray:
    """``J_x = Jlog6 diag(R^T, R^T) J_world`` of :class:`~feedback_ik.tasks.PoseTask`."""
    nv = jacobian_frame.shape[1]
    jacobian = np.empty((6, nv))
    pose_jacobian_into(jacobian_frame, rotation, jlog, np.empty((6, nv)), jacobian)
    return jacobian


@_jit_inline
def pose_jacobian_into(
    jacobian_frame: np.ndarray, rotation: np.ndarray, jlog: np.ndarray, local: np.ndarray, jacobian: np.ndarray
) -> None:
    """``jacobian <- Jlog6 diag(R^T, R^T) J_world``, with ``local`` (6 x nv) as scratch."""
    nv = jacobian_frame.shape[1]
    for n in range(nv):
        for a in range(3):
            linear = 0.0
            angular = 0.0
            for b in range(3):
                linear += rotation[b, a] * jacobian_frame[b, n]
                angular += rotation[b, a] * jacobian_frame[b + 3, n]
            local[a, n] = linear
            local[a + 3, n] = angular
    for i in range(6):
        for n in range(nv):
            total = 0.0
            for j in range(6):
                total += jlog[i, j] * local[j, n]
            jacobian[i, n] = total


# --- the tracking steps --------------------------------------------------------------------
#
# Four compiled steps: the PD+SMC law with the J^T map (on the law's current piece) and a
# linear law with the DLS map, each for the vector tasks (position, position + yaw) and for
# the pose task. Each is a few lines composing the shared pieces below; they stay four
# entry points, rather than two with the law chosen by a run-time flag, because the flag
# cost 0.13 us per step (2 %), measured on the UR5 and Panda pose steps.
#
# A step keeps its state in preallocated tables, so that it allocates nothing and its call
# passes few arguments (each costs about 0.07 us). ``state`` is ``(STATE_ROWS, nv)``, one
# column per joint velocity; the task has ``m <= 6`` rows:
PREVIOUS = 0  # rows 0-5: J_x at q_{k-1}, NaN before the first step (see midpoint_jacobian)
NOW = 6  # rows 6-11: J_x at q_k
MID = 12  # rows 12-17: J_x extrapolated to the step's midpoint
LIMITS = 18  # rows 18-20: limits_by_velocity's table (configuration index, lower, upper)
STEP_LIMIT = 21  # velocity limit * dt per joint [rad or m], inf where there is none
INCREMENT = 22  # the joint increment (M u + N w) dt
EXTRA = 23  # the posture's null-space velocity N w [rad/s or m/s]
PULL = 24  # the posture's pull w = gain (q_ref - q), when the step owns q
POSTURE_REFERENCE = 25  # q_ref, when the step owns q
HELD = 26  # 1 where a joint was held on a limit in the last step taken, else 0 (see _held_resolve)
FIXED = 27  # the increment that moves a joint held in the step onto its limit, 0 elsewhere
FREE = 28  # 0 where a joint is held in the step, else 1
MASKED_PULL = 29  # the posture's pull with the held joints' entries zeroed
MASKED = 30  # rows 30-35: the midpoint J_x with the held joints' columns zeroed
STATE_ROWS = 36
# ``scratch`` is ``(SCRATCH_ROWS, 6)``, for the m x m systems and the m-vectors:
GRAM, SYSTEM, INVERSE = 0, 6, 12  # 6-row blocks
ERROR, RATE, RHS = 18, 19, 20  # e_k, its rate c_k, a right-hand side
NEWTON = 21  # [0]: Newton iterations beyond one per step taken, [1]: 1 once the law's piece moved,
# [2], [3]: the same for the step in progress, until it is taken or declined (_settle_piece)
RATE_GIVEN = 22  # c_k as the task gives it, before the posture's share is taken out of it
SAVED_REGIONS = 23  # the law's regions before a step's solves, for a held step that is declined
SCRATCH_ROWS = 24
# The PD+SMC law's piece table (:attr:`~feedback_ik.laws.SlidingModeResolver.piece`), ``(PIECE_ROWS, m)``:
# rows 0-4 the current piece (diagonal of P, offset o, region, 1 / f(phi), beta), then the
# law's constants that the Newton of :func:`sliding_newton` needs to change pieces.
LAYER_SLOPE, KD_ROW, SWITCHING, EDGE, PHI_ROW = 5, 6, 7, 8, 9  # kd + H / phi, kd, H, f(phi) = kd phi + H, phi
PIECE_ROWS = 10
# ``parameters`` holds the run's scalars:
(
    KP,
    KD,
    FEEDFORWARD,
    MAX_DAMPING,
    THRESHOLD,
    MIN_DAMPING,
    REGULARIZATION,
    DT,
    POSTURE_GAIN,
    OWNS_CONFIGURATION,
    HOLD_LIMITS,  # 1: a PD+SMC step holds a joint that was held in the step before (_held_resolve)
) = range(11)
PARAMETERS = 11
# A step returns DECLINED (the generic step must take it), TAKEN (q_{k+1} is written to q)
# or TAKEN_INCREMENT (the increment is in the state; the caller integrates it).
DECLINED, TAKEN, TAKEN_INCREMENT = 0, 1, 2


@_jit_inline
def _vector_prologue(
    m: int,
    jacobian_frame: np.ndarray,
    homogeneous: np.ndarray,
    targets: np.ndarray,
    rates: np.ndarray,
    k: int,
    state: np.ndarray,
    scratch: np.ndarray,
) -> None:
    """``e_k`` (eq. 17), ``c_k`` and the task Jacobian rows at ``q_k`` of a position (m = 3)
    or position + yaw (m = 4) task (see :class:`~feedback_ik.tasks.PositionYawTask`)."""
    nv = jacobian_frame.shape[1]
    now, e, c = state[NOW : NOW + m], scratch[ERROR], scratch[RATE]
    for j in range(nv):
        now[0, j] = jacobian_frame[0, j]
        now[1, j] = jacobian_frame[1, j]
        now[2, j] = jacobian_frame[2, j]
    for i in range(3):
        e[i] = targets[k, i] - homogeneous[i, 3]
    if m == 4:
        ax, ay, az = homogeneous[0, 0], homogeneous[1, 0], homogeneous[2, 0]
        scale = 0.0 if az == 0.0 else -az / max(ax * ax + ay * ay, 1e-12)
        for j in range(nv):
            now[3, j] = jacobian_frame[5, j] + scale * (ax * jacobian_frame[3, j] + ay * jacobian_frame[4, j])
        difference = targets[k, 3] - math.atan2(homogeneous[1, 0], homogeneous[0, 0])
        wrapped = difference - 2.0 * math.pi * math.floor((difference + math.pi) / (2.0 * math.pi))
        e[3] = math.pi if wrapped == -math.pi else wrapped
    for i in range(m):
        c[i] = rates[k, i]


@_jit_inline
def _pose_prologue(
    jacobian_frame: np.ndarray,
    rotation: np.ndarray,
    jlog: np.ndarray,
    log_error: np.ndarray,
    log_error_next: np.ndarray,
    dt: float,
    state: np.ndarray,
    scratch: np.ndarray,
) -> None:
    """``e_k``, its secant rate ``c_k`` and ``J_x = Jlog6(T_d^-1 T) diag(R^T, R^T) J_world``
    at ``q_k`` for the pose task (see :class:`~feedback_ik.tasks.PoseTask`)."""
    # MID is scratch here, until _shared_prologue computes the midpoint.
    pose_jacobian_into(jacobian_frame, rotation, jlog, state[MID : MID + 6], state[NOW : NOW + 6])
    e, c = scratch[ERROR], scratch[RATE]
    for i in range(6):
        e[i] = -log_error[i]  # log6(T^-1 T_d) = -log6(T_d^-1 T)
        c[i] = (log_error_next[i] - e[i]) / dt


@_jit_inline
def _shared_prologue(
    m: int, parameters: np.ndarray, posture_pull: np.ndarray, q: np.ndarray, state: np.ndarray, scratch: np.ndarray
) -> None:
    """What every step does after its task's prologue: ``J_x`` extrapolated to the midpoint
    (:func:`midpoint_jacobian`), ``G = J_x J_x^T`` (in ``scratch[GRAM]``) and the posture."""
    nv = state.shape[1]
    now, mid, previous = state[NOW : NOW + m], state[MID : MID + m], state[PREVIOUS : PREVIOUS + m]
    # midpoint_jacobian's rule, written out: as a call it cost 0.1 us more per step (measured).
    first = math.isnan(previous[0, 0])
    for i in range(m):
        for n in range(nv):
            mid[i, n] = now[i, n] if first else 1.5 * now[i, n] - 0.5 * previous[i, n]
    gram_matrix = scratch[GRAM : GRAM + m, :m]
    gram_into(mid, gram_matrix)
    for i in range(m):
        scratch[RATE_GIVEN, i] = scratch[RATE, i]
    pull = posture_pull
    if parameters[OWNS_CONFIGURATION] != 0.0 and parameters[POSTURE_GAIN] != 0.0:
        pull = state[PULL]
        reference = state[POSTURE_REFERENCE]
        for n in range(nv):
            pull[n] = parameters[POSTURE_GAIN] * (reference[n] - q[n])
    extra = state[EXTRA]
    extra[:] = 0.0
    if pull.shape[0] == nv:
        _posture_velocity(mid, gram_matrix, pull, parameters[REGULARIZATION], scratch[RATE, :m], extra, scratch)


@_jit_inline
def _posture_velocity(
    jacobian: np.ndarray,
    gram_matrix: np.ndarray,
    pull: np.ndarray,
    regularization: float,
    c: np.ndarray,
    extra: np.ndarray,
    scratch: np.ndarray,
) -> None:
    """The null-space posture of :class:`~feedback_ik.posture.Posture`, in place.

    ``extra <- N w = w - J^T (J J^T + eps I)^-1 J w`` and ``c <- c - J N w``, where
    ``J N w = eps (J J^T + eps I)^-1 J w``; ``gram_matrix`` is ``J J^T``.
    """
    m, nv = jacobian.shape
    system, weights = scratch[SYSTEM : SYSTEM + m, :m], scratch[RHS, :m]
    system[:, :] = gram_matrix
    for i in range(m):
        total = 0.0
        for n in range(nv):
            total += jacobian[i, n] * pull[n]
        weights[i] = total
        system[i, i] += regularization
    cholesky_solve(system, weights)
    for n in range(nv):
        total = pull[n]
        for i in range(m):
            total -= jacobian[i, n] * weights[i]
        extra[n] = total
    for i in range(m):
        c[i] -= regularization * weights[i]


@_jit_inline
def _sliding_body(m: int, piece: np.ndarray, parameters: np.ndarray, state: np.ndarray, scratch: np.ndarray) -> bool:
    """The PD+SMC law with the J^T map: the law's current piece (:func:`solve_piece`), and
    where its solution leaves the piece, the Newton that finds the solution's piece
    (:func:`sliding_newton`), which it writes to ``piece`` and counts in ``scratch[NEWTON]``.
    False only when that Newton does not converge."""
    jacobian, e, c, y = state[MID : MID + m], scratch[ERROR, :m], scratch[RATE, :m], scratch[RHS, :m]
    extra, dt, increment = state[EXTRA], parameters[DT], state[INCREMENT]
    # J J^T, from the prologue; the solve overwrites it (_change_piece makes it again).
    if solve_piece(jacobian, e, c, piece, extra, dt, increment, scratch[GRAM : GRAM + m, :m], y):
        return True
    return _change_piece(m, jacobian, piece, parameters, state, scratch)


@_jit
def _change_piece(
    m: int, jacobian: np.ndarray, piece: np.ndarray, parameters: np.ndarray, state: np.ndarray, scratch: np.ndarray
) -> bool:
    """:func:`_sliding_body` where the solution ``scratch[RHS]`` left the current piece: the
    Newton of :func:`sliding_newton` from there, the increment, and the counts (a call, not
    inlined: it runs at a few steps of a run). ``J J^T`` is made again here, since the piece's
    solve overwrote it, rather than kept by a copy at every step."""
    gram_matrix = scratch[GRAM : GRAM + m, :m]
    gram_into(jacobian, gram_matrix)
    e, c, y = scratch[ERROR, :m], scratch[RATE, :m], scratch[RHS, :m]
    b, regions = scratch[INVERSE + 3, :m], scratch[INVERSE + 4, :m]
    for i in range(m):
        b[i] = piece[4, i] * e[i] + c[i]
        regions[i] = piece[2, i]
    work, system = scratch[INVERSE : INVERSE + 3, :m], scratch[SYSTEM : SYSTEM + m, :m]
    iterations = sliding_newton(gram_matrix, b, y, piece, system, work)
    if iterations == 0:  # the numpy law takes the step, from the piece it knows
        _restore_piece(m, piece, scratch)
        return False
    joint_increment(jacobian, y, state[EXTRA], parameters[DT], state[INCREMENT])
    scratch[NEWTON, 2] = iterations - 1  # this step's, counted once the step is taken
    scratch[NEWTON, 3] = 1.0
    return True


@_jit_inline
def _restore_piece(m: int, piece: np.ndarray, scratch: np.ndarray) -> None:
    """The piece as it was before :func:`_change_piece` (its regions kept in ``scratch``)."""
    for i in range(m):
        _set_region(piece, i, scratch[INVERSE + 4, i])


@_jit_inline
def _settle_piece(m: int, taken: int, piece: np.ndarray, scratch: np.ndarray) -> int:
    """After a step whose law changed pieces (``scratch[NEWTON, 3]``): a step taken counts
    its Newton iterations and flags the change for the law (:data:`NEWTON`); a step declined
    (a joint on a limit) puts the piece back, for the numpy step that takes it instead.
    Returns ``taken``."""
    if scratch[NEWTON, 3] != 0.0:
        if taken == DECLINED:
            _restore_piece(m, piece, scratch)
        else:
            scratch[NEWTON, 0] += scratch[NEWTON, 2]
            scratch[NEWTON, 1] = 1.0
        scratch[NEWTON, 2] = scratch[NEWTON, 3] = 0.0
    return taken


@_jit_inline
def _sliding_epilogue(
    m: int,
    k: int,
    piece: np.ndarray,
    parameters: np.ndarray,
    posture_pull: np.ndarray,
    q: np.ndarray,
    state: np.ndarray,
    scratch: np.ndarray,
    q_log: np.ndarray,
    e_log: np.ndarray,
) -> int:
    """The end of a PD+SMC step: :func:`_epilogue`, or, where the step would push a joint
    past a limit and ``parameters[HOLD_LIMITS]`` is on, :func:`_held_resolve` and the end of
    the held step."""
    if parameters[HOLD_LIMITS] != 0.0 and pushes_a_joint_past_its_limit(
        q, state[LIMITS : LIMITS + 3], state[INCREMENT]
    ):
        if not _held_resolve(m, piece, parameters, posture_pull, q, state, scratch):
            return DECLINED
        return _finish(m, k, parameters, q, state, scratch, q_log, e_log, True)
    return _settle_piece(m, _epilogue(m, k, parameters, q, state, scratch, q_log, e_log), piece, scratch)


@_jit
def _held_resolve(
    m: int,
    piece: np.ndarray,
    parameters: np.ndarray,
    posture_pull: np.ndarray,
    q: np.ndarray,
    state: np.ndarray,
    scratch: np.ndarray,
) -> bool:
    """A PD+SMC step whose increment would push joints past their limits, each of them held
    on its limit in the step before: move each exactly onto its limit and hold it, and solve
    the loop again in what the held joints leave free, as the numpy step does
    (:meth:`feedback_ik.stepper.Stepper.increment`; a call, not inlined: it runs only while a
    joint is held).

    With ``F`` the free joints' mask and ``dq_f`` the held joints' increments onto their
    limits: the task's Jacobian is ``J F``, its rate ``c - J dq_f / dt``, the posture's pull
    ``F w`` (so its null-space velocity is ``F w - (J F)^T (J F F J^T + eps I)^-1 J F w``), and
    the increment ``F (J F)^T u dt + F N w dt + dq_f``. A joint that would cross a limit as well
    is held in turn, and the loop solved again, until none does.

    Returns:
        Whether the step is taken: its increment is in ``state[INCREMENT]``, the held joints
        in ``state[FREE]``, and the law's iterations beyond one in ``scratch[NEWTON]``, flagged
        for the caller to hand the law with its piece. False (the law as it was before the step) when a joint that
        was not held in the step before would cross a limit (it newly stops there: the numpy
        step takes it, with its midpoint rule), or the law's Newton does not converge.
    """
    nv = state.shape[1]
    limits = state[LIMITS : LIMITS + 3]
    held_before, fixed, free, masked_pull = state[HELD], state[FIXED], state[FREE], state[MASKED_PULL]
    increment, extra = state[INCREMENT], state[EXTRA]
    mid, masked = state[MID : MID + m], state[MASKED : MASKED + m]
    e, c, given = scratch[ERROR, :m], scratch[RATE, :m], scratch[RATE_GIVEN, :m]
    dt, eps = parameters[DT], parameters[REGULARIZATION]
    newton, saved = scratch[NEWTON], scratch[SAVED_REGIONS, :m]
    moved = newton[3] != 0.0  # the first solve moved the law to another piece: its regions before are kept
    for i in range(m):
        saved[i] = scratch[INVERSE + 4, i] if moved else piece[2, i]
    iterations = newton[2]  # beyond the one counted per step taken
    newton[2] = newton[3] = 0.0
    pull = posture_pull
    if parameters[OWNS_CONFIGURATION] != 0.0 and parameters[POSTURE_GAIN] != 0.0:
        pull = state[PULL]
    for n in range(nv):
        free[n] = 1.0
        fixed[n] = 0.0
    while True:
        crossed = hold_crossing_joints(q, limits, increment, free, fixed, held_before)
        if crossed < 0:  # a joint newly stops on its limit
            for i in range(m):
                _set_region(piece, i, saved[i])
            for n in range(nv):
                free[n] = 1.0
            return False
        if crossed == 0:
            break
        for i in range(m):
            total = given[i]
            for n in range(nv):
                masked[i, n] = mid[i, n] * free[n]
                total -= mid[i, n] * (fixed[n] / dt)
            c[i] = total
        gram_matrix = scratch[GRAM : GRAM + m, :m]
        gram_into(masked, gram_matrix)
        extra[:] = 0.0
        if pull.shape[0] == nv:
            for n in range(nv):
                masked_pull[n] = pull[n] * free[n]
            _posture_velocity(masked, gram_matrix, masked_pull, eps, c, extra, scratch)
        if solve_piece(masked, e, c, piece, extra, dt, increment, gram_matrix, scratch[RHS, :m]):
            iterations += 1.0  # one more solve, on the current piece
        else:
            if not _change_piece(m, masked, piece, parameters, state, scratch):
                for i in range(m):
                    _set_region(piece, i, saved[i])
                for n in range(nv):
                    free[n] = 1.0
                newton[2] = newton[3] = 0.0
                return False
            iterations += newton[2] + 1.0
            newton[2] = newton[3] = 0.0
        for n in range(nv):
            increment[n] = increment[n] * free[n] + fixed[n]
    newton[0] += iterations
    newton[1] = 1.0  # the caller hands the law its iterations (and the piece, if it moved)
    return True


@_jit_inline
def _linear_dls_body(m: int, parameters: np.ndarray, state: np.ndarray, scratch: np.ndarray) -> None:
    """A linear law (P or PD, uniform gains) with the damped least-squares map.

    The map of :class:`~feedback_ik.maps.DampedLeastSquares` is ``M = J^T (G + lambda^2 I)^-1``
    with ``G = J J^T``, and ``A = G (G + lambda^2 I)^-1``; the law's loop is
    ``(I + kd A) u = kp e + kd c (+ c)``.
    """
    kp, kd, feedforward = parameters[KP], parameters[KD], parameters[FEEDFORWARD]
    threshold, min_damping = parameters[THRESHOLD], parameters[MIN_DAMPING]
    jacobian, e, c, rhs = state[MID : MID + m], scratch[ERROR, :m], scratch[RATE, :m], scratch[RHS, :m]
    nv = jacobian.shape[1]
    for i in range(m):
        rhs[i] = kp * e[i] + (kd + feedforward) * c[i]
    gram_matrix = scratch[GRAM : GRAM + m, :m]  # G = J J^T, from the prologue
    # With u = (G + lambda^2 I) z, the loop (I + kd A) u = rhs is
    # ((1 + kd) G + lambda^2 I) z = rhs and M u = J^T z: one Cholesky solve, once lambda is
    # known. lambda needs sigma_min only below the threshold, and the Cholesky factor L of G
    # bounds it from below, lambda_min(G) >= 1 / ||L^-1||_F^2: when that bound clears the
    # threshold, lambda = min_damping exactly, as the eigenvalue rule gives; otherwise the
    # eigenvalues decide.
    system = scratch[SYSTEM : SYSTEM + m, :m]
    increment, extra, dt = state[INCREMENT], state[EXTRA], parameters[DT]
    bound = _smallest_eigenvalue_bound(gram_matrix, system, scratch[INVERSE : INVERSE + m, :m])
    if math.isnan(bound):  # a non-finite state: let it show, the caller stops the run
        increment[:] = math.nan
        return
    trace = 0.0
    for i in range(m):
        trace += gram_matrix[i, i]
    # The map treats eigenvalues below 1e-12 of the largest (<= the trace) as zero, so the
    # Cholesky route needs every eigenvalue above that, as well as above the threshold.
    if bound >= threshold * threshold and bound > 1e-12 * trace:
        for i in range(m):
            for j in range(m):
                system[i, j] = (1.0 + kd) * gram_matrix[i, j]
            system[i, i] += min_damping * min_damping
        cholesky_solve(system, rhs)
        weights = rhs
    else:
        weights = _damped_weights_near_singularity(
            np.ascontiguousarray(gram_matrix),
            np.ascontiguousarray(rhs),
            kd,
            parameters[MAX_DAMPING],
            threshold,
            min_damping,
        )
    for n in range(nv):
        total = extra[n]
        for i in range(m):
            total += jacobian[i, n] * weights[i]
        increment[n] = total * dt


@_jit_inline
def _epilogue(
    m: int,
    k: int,
    parameters: np.ndarray,
    q: np.ndarray,
    state: np.ndarray,
    scratch: np.ndarray,
    q_log: np.ndarray,
    e_log: np.ndarray,
) -> int:
    """Decline a step that pushes a joint sitting on a limit, scale it to the velocity
    limits, log ``q_k`` and ``e_k``, and, when the step owns the configuration, write
    ``q_{k+1}`` to ``q``."""
    if pushes_a_joint_past_its_limit(q, state[LIMITS : LIMITS + 3], state[INCREMENT]):
        return DECLINED
    return _finish(m, k, parameters, q, state, scratch, q_log, e_log, False)


@_jit_inline
def _finish(
    m: int,
    k: int,
    parameters: np.ndarray,
    q: np.ndarray,
    state: np.ndarray,
    scratch: np.ndarray,
    q_log: np.ndarray,
    e_log: np.ndarray,
    held: bool,
) -> int:
    """The end of a step taken: the increment scaled to the velocity limits, the logs, the
    joints held in it recorded (``held``: those :func:`_held_resolve` held, else none), and
    ``q_{k+1}`` written to ``q`` when the step owns the configuration."""
    nv = state.shape[1]
    increment = state[INCREMENT]
    for n in range(nv):
        state[HELD, n] = 1.0 - state[FREE, n] if held else 0.0
    step_limit = state[STEP_LIMIT]
    ratio = 0.0
    for n in range(nv):
        ratio = max(ratio, abs(increment[n]) / step_limit[n])
    if ratio > 1.0:  # as within_velocity_limits: the step scaled down as a whole
        for n in range(nv):
            increment[n] = increment[n] / ratio
    for i in range(m):  # element by element: numba's slice assignment costs more at these sizes
        for n in range(nv):
            state[PREVIOUS + i, n] = state[NOW + i, n]
        e_log[k, i] = scratch[ERROR, i]
    for n in range(q.shape[0]):  # nq entries
        q_log[k, n] = q[n]
    if parameters[OWNS_CONFIGURATION] == 0.0:
        return TAKEN_INCREMENT
    # The configuration is a plain vector (revolute and prismatic joints only): there,
    # Pinocchio's integrate is q + increment, and the clamp is to the limits table's bounds.
    for n in range(nv):
        q[n] = min(max(q[n] + increment[n], state[LIMITS + 1, n]), state[LIMITS + 2, n])
    return TAKEN


@_jit_inline
def vector_task_step(
    m: int,
    jacobian_frame: np.ndarray,
    homogeneous: np.ndarray,
    targets: np.ndarray,
    rates: np.ndarray,
    k: int,
    piece: np.ndarray,
    parameters: np.ndarray,
    posture_pull: np.ndarray,
    state: np.ndarray,
    scratch: np.ndarray,
    q: np.ndarray,
    q_log: np.ndarray,
    e_log: np.ndarray,
) -> int:
    """One PD+SMC / J^T step for a position (m = 3) or position + yaw (m = 4) task.

    The error (eq. 17) and the task Jacobian rows at ``q_k``, extrapolated to the step's
    midpoint, the posture, then :func:`solve_piece`.

    Args:
        m: The task's dimension, ``targets.shape[1]``.
        jacobian_frame: 6 x nv world-aligned frame Jacobian at ``q_k``.
        homogeneous: 4 x 4 frame pose at ``q_k``.
        targets: ``(N, m)`` reference.
        rates: ``(N - 1, m)`` secant rates of the reference.
        k: The step.
        piece: The law's current piece, as for :func:`solve_piece`.
        parameters: The run's scalars, indexed by ``KP`` ... ``OWNS_CONFIGURATION``.
        posture_pull: ``gain * (q_ref (-) q)``, ``(nv,)``, when there is a posture and the
            caller integrates; an empty array otherwise.
        state, scratch: The step's tables (see the layout above).
        q: The configuration ``q_k``; receives ``q_{k+1}`` when the step owns it.
        q_log, e_log: The run's logs; row ``k`` receives ``q_k`` and ``e_k``.

    Returns:
        ``DECLINED``, ``TAKEN`` or ``TAKEN_INCREMENT``. A step declines when it pushes a
        joint that sits on a limit, or when the law's Newton does not converge.
    """
    _vector_prologue(m, jacobian_frame, homogeneous, targets, rates, k, state, scratch)
    _shared_prologue(m, parameters, posture_pull, q, state, scratch)
    if not _sliding_body(m, piece, parameters, state, scratch):
        return DECLINED
    return _sliding_epilogue(m, k, piece, parameters, posture_pull, q, state, scratch, q_log, e_log)


@_jit_inline
def vector_linear_dls_step(
    m: int,
    jacobian_frame: np.ndarray,
    homogeneous: np.ndarray,
    targets: np.ndarray,
    rates: np.ndarray,
    k: int,
    piece: np.ndarray,
    parameters: np.ndarray,
    posture_pull: np.ndarray,
    state: np.ndarray,
    scratch: np.ndarray,
    q: np.ndarray,
    q_log: np.ndarray,
    e_log: np.ndarray,
) -> int:
    """One step of a linear law (P or PD, uniform gains) with the DLS map, for a position or
    position + yaw task. Arguments and returns as for :func:`vector_task_step`; ``piece``
    is unused (there so that the steps share one signature), and the step declines only at
    a joint limit. ``parameters[KP]``, ``[KD]`` and ``[FEEDFORWARD]`` (1 or 0) are the
    discretised law, ``[MAX_DAMPING]``, ``[THRESHOLD]`` and ``[MIN_DAMPING]`` the map."""
    _vector_prologue(m, jacobian_frame, homogeneous, targets, rates, k, state, scratch)
    _shared_prologue(m, parameters, posture_pull, q, state, scratch)
    _linear_dls_body(m, parameters, state, scratch)
    return _epilogue(m, k, parameters, q, state, scratch, q_log, e_log)


@_jit_inline
def pose_task_step(
    jacobian_frame: np.ndarray,
    rotation: np.ndarray,
    jlog: np.ndarray,
    log_error: np.ndarray,
    log_error_next: np.ndarray,
    k: int,
    piece: np.ndarray,
    parameters: np.ndarray,
    posture_pull: np.ndarray,
    state: np.ndarray,
    scratch: np.ndarray,
    q: np.ndarray,
    q_log: np.ndarray,
    e_log: np.ndarray,
) -> int:
    """One PD+SMC / J^T step for the SE3 pose task (see :class:`~feedback_ik.tasks.PoseTask`).

    ``J_x = Jlog6(T_d^-1 T) diag(R^T, R^T) J_world`` extrapolated to the step's midpoint,
    the secant rate ``c = (e_next - e) / dt``, the posture, then :func:`solve_piece`.

    Args:
        jacobian_frame: 6 x nv world-aligned frame Jacobian at ``q_k``.
        rotation: The frame's rotation ``R`` at ``q_k`` (frame to world).
        jlog: ``Jlog6(T_d^-1 T)`` at ``q_k``.
        log_error: ``log6(T_d^-1 T)`` at ``q_k`` and the step's target; ``e`` is its negative.
        log_error_next: ``log6(T^-1 T_d)`` against the next target.
        k, piece, parameters, posture_pull, state, scratch, q, q_log, e_log: As for
            :func:`vector_task_step`.

    Returns:
        As :func:`vector_task_step`.
    """
    _pose_prologue(jacobian_frame, rotation, jlog, log_error, log_error_next, parameters[DT], state, scratch)
    _shared_prologue(6, parameters, posture_pull, q, state, scratch)
    if not _sliding_body(6, piece, parameters, state, scratch):
        return DECLINED
    return _sliding_epilogue(6, k, piece, parameters, posture_pull, q, state, scratch, q_log, e_log)


@_jit_inline
def pose_linear_dls_step(
    jacobian_frame: np.ndarray,
    rotation: np.ndarray,
    jlog: np.ndarray,
    log_error: np.ndarray,
    log_error_next: np.ndarray,
    k: int,
    piece: np.ndarray,
    parameters: np.ndarray,
    posture_pull: np.ndarray,
    state: np.ndarray,
    scratch: np.ndarray,
    q: np.ndarray,
    q_log: np.ndarray,
    e_log: np.ndarray,
) -> int:
    """One step of a linear law (P or PD, uniform gains) with the DLS map, for the SE3 pose
    task. Arguments as for :func:`pose_task_step`, returns as for
    :func:`vector_linear_dls_step`."""
    _pose_prologue(jacobian_frame, rotation, jlog, log_error, log_error_next, parameters[DT], state, scratch)
    _shared_prologue(6, parameters, posture_pull, q, state, scratch)
    _linear_dls_body(6, parameters, state, scratch)
    return _epilogue(6, k, parameters, q, state, scratch, q_log, e_log)


@_jit
def _damped_weights_near_singularity(
    gram_matrix: np.ndarray, rhs: np.ndarray, kd: float, max_damping: float, threshold: float, min_damping: float
) -> np.ndarray:
    """``z`` of :func:`_linear_dls_body` from the eigenvalues of ``G``, where ``sigma_min``
    may be below the threshold and the damping grows."""
    m = rhs.shape[0]
    eigenvalues, eigenvectors = np.linalg.eigh(gram_matrix)
    largest = max(eigenvalues[m - 1], 1e-300)
    for i in range(m):
        if eigenvalues[i] <= 1e-12 * largest:
            eigenvalues[i] = 0.0
    sigma_min = math.sqrt(eigenvalues[0])
    damping_squared = min_damping * min_damping
    if sigma_min < threshold:
        ratio = sigma_min / threshold
        damping_squared = max(max_damping * max_damping * (1.0 - ratio * ratio), damping_squared)
    projected = eigenvectors.T @ rhs
    for i in range(m):
        denominator = eigenvalues[i] + damping_squared
        if denominator > 0.0:
            # u_i = rhs_i / (1 + kd a_i), then the map's 1 / (w_i + lambda^2).
            projected[i] = projected[i] / (1.0 + kd * eigenvalues[i] / denominator) / denominator
        else:
            projected[i] = 0.0
    return eigenvectors @ projected


@_jit
def _smallest_eigenvalue_bound(symmetric: np.ndarray, factor: np.ndarray, inverse: np.ndarray) -> float:
    """A lower bound on the smallest eigenvalue of a symmetric matrix, ``1 / ||L^-1||_F^2``
    from its Cholesky factor ``L``; 0 when the factorisation fails (not positive definite),
    NaN when the matrix is not finite.
    ``factor`` and ``inverse`` are scratch of the same shape."""
    m = symmetric.shape[0]
    for i in range(m):
        for j in range(i + 1):
            total = symmetric[i, j]
            for n in range(j):
                total -= factor[i, n] * factor[j, n]
            if i == j:
                if total <= 0.0:
                    return 0.0
                factor[i, i] = math.sqrt(total)
            else:
                factor[i, j] = total / factor[j, j]
    norm_squared = 0.0
    for j in range(m):
        inverse[j, j] = 1.0 / factor[j, j]
        norm_squared += inverse[j, j] * inverse[j, j]
        for i in range(j + 1, m):
            total = 0.0
            for n in range(j, i):
                total -= factor[i, n] * inverse[n, j]
            inverse[i, j] = total / factor[i, i]
            norm_squared += inverse[i, j] * inverse[i, j]
    if norm_squared == math.inf:  # a pivot so small that the bound is 0
        return 0.0
    if not norm_squared > 0.0:  # NaN or 0: the matrix was not finite
        return math.nan
    return 1.0 / norm_squared


class StepTables:
    """The preallocated ``parameters``, ``state`` and ``scratch`` of a compiled tracking step
    (the layout is above), built once per run.

    Args:
        task_dim: The task's dimension ``m`` (3, 4 or 6).
        limits: :func:`~feedback_ik.integrator.limits_by_velocity`'s ``(3, nv)`` table.
        step_limit: ``(nv,)`` largest increment per joint (velocity limit * dt), inf for none.
        posture_reference: ``q_ref`` of the posture when the step owns the configuration
            and there is a posture, ``None`` otherwise.
        owns_configuration: Whether the step integrates and clamps ``q`` itself, which it
            does when the configuration is a plain vector (revolute and prismatic joints).
        scalars: The entries of ``parameters`` by index (``KP=...`` and so on); the rest
            are 0.
    """

    def __init__(
        self,
        task_dim: int,
        limits: np.ndarray,
        step_limit: np.ndarray,
        posture_reference: np.ndarray | None,
        owns_configuration: bool,
        scalars: dict[int, float],
    ) -> None:
        nv = limits.shape[1]
        self.task_dim = task_dim
        self.parameters = np.zeros(PARAMETERS)
        for index, value in scalars.items():
            self.parameters[index] = value
        self.parameters[OWNS_CONFIGURATION] = 1.0 if owns_configuration else 0.0
        self.state = np.zeros((STATE_ROWS, nv))
        self.state[PREVIOUS : PREVIOUS + 6] = np.nan
        self.state[LIMITS : LIMITS + 3] = limits
        self.state[STEP_LIMIT] = step_limit
        if posture_reference is not None:
            self.state[POSTURE_REFERENCE] = posture_reference
        self.scratch = np.zeros((SCRATCH_ROWS, 6))

    @property
    def previous_jacobian(self) -> np.ndarray:
        """The ``(m, nv)`` view of ``J_x`` at the previous step, shared with the generic step."""
        return self.state[PREVIOUS : PREVIOUS + self.task_dim]

    @property
    def increment(self) -> np.ndarray:
        """The ``(nv,)`` view of the last increment, when the caller integrates it."""
        return self.state[INCREMENT]


#: The compiled tracking steps by kind (see FeedbackIK._compiled_kind).
STEPS = {
    "vector": vector_task_step,
    "vector-dls": vector_linear_dls_step,
    "pose": pose_task_step,
    "pose-dls": pose_linear_dls_step,
}


_WARMED: set[tuple[str, int, int]] = set()


def warm_up(kind: str, nv: int, m: int, owns: bool | None = None, posture: bool | None = None) -> None:
    """Compile (or load from numba's cache) the step of ``kind`` for ``nv`` joints and a task
    of dimension ``m``, with arrays of the layouts Pinocchio hands the loop (rotations are
    column-major), so that no compilation happens while a run is timed. Once per process for
    each ``(kind, nv, m)``."""
    if not AVAILABLE or (kind, nv, m, owns, posture) in _WARMED:
        return
    _WARMED.add((kind, nv, m, owns, posture))
    rotation = np.asfortranarray(np.eye(3))
    jacobian_frame = np.eye(6, nv)
    limits = np.zeros((3, nv))
    limits[0] = -1.0
    if kind in STEPS:
        if kind.startswith("vector"):
            task = (np.eye(4), np.zeros((2, m)), np.zeros((1, m)))
        else:
            task = (rotation, np.eye(6), np.zeros(6), np.zeros(6))
        for owning in (True, False) if owns is None else (owns,):
            tables = StepTables(
                m, limits, np.full(nv, np.inf), None, owning, {DT: 1e-3, THRESHOLD: 0.05, REGULARIZATION: 1e-3}
            )
            # The errors log is the run's own (C order), or the task's columns of a log that
            # also holds the posture's rows (any layout).
            logs = (np.zeros((1, m)), np.zeros((1, m + nv))[:, :m])
            pulls = (np.zeros(0), np.zeros(nv))
            if posture is not None:  # the stage's own: its log's layout, and a pull only when it integrates
                logs = logs[1:] if posture else logs[:1]
                pulls = pulls[1:] if posture and not owning else pulls[:1]
            for pull, e_log in itertools.product(pulls, logs):
                STEPS[kind](
                    *((m,) if kind.startswith("vector") else ()),
                    jacobian_frame,
                    *task,
                    0,
                    np.ones((PIECE_ROWS, m)),
                    tables.parameters,
                    pull,
                    tables.state,
                    tables.scratch,
                    np.zeros(nv),
                    np.zeros((1, nv)),
                    e_log,
                )
    elif kind == "solve":
        work = (np.empty((6, nv)), np.empty((6, nv)), np.empty((6, 6)), np.empty(6))
        damped_pose_step_into(np.eye(6), rotation, jacobian_frame, np.zeros(6), 0.05, 1e-12, np.empty(nv), *work)
