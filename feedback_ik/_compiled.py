"""A compiled step for the paper's configuration, with numba (the optional ``fast`` extra).

The generic loop in :mod:`feedback_ik.integrator` calls a task, a map and a law per step,
about twenty small numpy operations that cost about 0.5 us each in Python. For the
configuration the paper uses, a position or position + yaw task with the Jacobian
transpose map and the PD+SMC law, this module computes the same step in one compiled call:
the error (eq. 17), the task Jacobian rows, ``A = J J^T``, the loop solve on the law's
current linear piece (see :class:`~feedback_ik.laws.SlidingModeResolver`) and the joint
increment ``J^T u dt``.

It is a fast path, not a second method. It declines whenever the solution leaves the
current piece (it enters or leaves the boundary layer on some axis), and the integrator
then redoes that step with the generic code, whose globalised Newton is the reference and
moves the law to its new piece. The tests check that both paths give the same
run to round-off.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

try:  # numba is optional: without it the generic loop runs.
    import numba
except ImportError:  # pragma: no cover - exercised only where numba is absent
    numba = None

AVAILABLE = numba is not None


def _jit(function: Callable[..., Any]) -> Callable[..., Any]:
    return numba.njit(cache=True, nogil=True)(function) if numba is not None else function


@_jit
def cholesky_solve(system: np.ndarray, rhs: np.ndarray) -> None:
    """Solve ``system x = rhs`` in place for a small symmetric positive-definite matrix.

    Only the lower triangle of ``system`` is read; it is overwritten by the Cholesky factor
    ``L`` (``system = L L^T``), and ``rhs`` by the solution. Plain loops: at ``m <= 6`` a
    LAPACK call costs more than the arithmetic.
    """
    m = rhs.shape[0]
    for i in range(m):
        for j in range(i + 1):
            total = system[i, j]
            for n in range(j):
                total -= system[i, n] * system[j, n]
            system[i, j] = math.sqrt(total) if i == j else total / system[j, j]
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


@_jit
def gram(jacobian: np.ndarray) -> np.ndarray:
    """``J J^T``, both triangles, by plain loops (a BLAS call costs more at this size)."""
    m, nv = jacobian.shape
    product = np.empty((m, m))
    for i in range(m):
        for j in range(i + 1):
            total = 0.0
            for n in range(nv):
                total += jacobian[i, n] * jacobian[j, n]
            product[i, j] = total
            product[j, i] = total
    return product


@_jit
def damped_pose_step(
    jlog: np.ndarray,
    rotation_frame_to_world: np.ndarray,
    jacobian_world: np.ndarray,
    e: np.ndarray,
    damping_squared: float,
    step: np.ndarray,
) -> None:
    """The damped Newton step of :func:`feedback_ik.solve.solve`, in one compiled call.

    ``J_x = Jlog6 diag(R^T, R^T) J_world``, then ``step = J_x^T (J_x J_x^T + lambda^2 I)^-1 e``.

    Args:
        jlog: ``Jlog6(T_d^-1 T)``, 6 x 6.
        rotation_frame_to_world: ``R`` of the frame pose ``T``.
        jacobian_world: 6 x nv world-aligned frame Jacobian.
        e: The pose error ``log6(T^-1 T_d)``.
        damping_squared: ``lambda^2``.
        step: ``(nv,)`` output, the joint increment.
    """
    jacobian = pose_jacobian(jacobian_world, rotation_frame_to_world, jlog)
    nv = jacobian.shape[1]
    system = gram(jacobian)
    y = e.copy()
    for i in range(6):
        system[i, i] += damping_squared
    cholesky_solve(system, y)
    for n in range(nv):
        total = 0.0
        for i in range(6):
            total += jacobian[i, n] * y[i]
        step[n] = total


@_jit
def pushes_a_joint_past_its_limit(q: np.ndarray, limits: np.ndarray, increment: np.ndarray) -> bool:
    """Whether ``increment`` pushes a joint that sits on a limit further out.

    ``limits`` is :func:`~feedback_ik.integrator.limits_by_velocity`'s table. Such a step is
    left to the generic code, which holds the joint and solves the loop without it.
    """
    for i in range(increment.shape[0]):
        index = int(limits[0, i])
        if index >= 0 and (
            (q[index] <= limits[1, i] and increment[i] < 0.0) or (q[index] >= limits[2, i] and increment[i] > 0.0)
        ):
            return True
    return False


@_jit
def solve_piece(
    jacobian: np.ndarray,
    e: np.ndarray,
    c: np.ndarray,
    piece: np.ndarray,
    extra: np.ndarray,
    dt: float,
    increment: np.ndarray,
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

    Returns:
        Whether the solution lies on the piece on every axis (inside the layer where the
        region is 0, beyond its edge on the region's side otherwise). When it does not, the
        increment must not be used and the piece must change. (Outputs go to arrays:
        returning a new array from compiled code costs more than the whole step.)
    """
    m, nv = jacobian.shape
    system = gram(jacobian)
    y = np.empty(m)
    for i in range(m):
        system[i, i] += piece[0, i]
        y[i] = piece[4, i] * e[i] + c[i] + piece[1, i]
    cholesky_solve(system, y)
    for i in range(m):
        scaled = y[i] * piece[3, i]  # y over the layer's edge
        region = piece[2, i]
        if (region == 0.0 and abs(scaled) > 1.0) or (region > 0.0 and scaled < 1.0) or (region < 0.0 and scaled > -1.0):
            return False
    for j in range(nv):
        total = extra[j]
        for i in range(m):
            total += jacobian[i, j] * y[i]
        increment[j] = total * dt
    return True


@_jit
def vector_task_step(
    jacobian_frame: np.ndarray,
    homogeneous: np.ndarray,
    targets: np.ndarray,
    rates: np.ndarray,
    k: int,
    piece: np.ndarray,
    dt: float,
    e_log: np.ndarray,
    previous_jacobian: np.ndarray,
    q: np.ndarray,
    limits: np.ndarray,
    increment: np.ndarray,
) -> bool:
    """One step for a position (m = 3) or position + yaw (m = 4) task: the error (eq. 17),
    the task Jacobian rows (see :class:`~feedback_ik.tasks.PositionYawTask`) extrapolated to
    the step's midpoint (:func:`midpoint_jacobian`), then :func:`solve_piece`.

    Args:
        jacobian_frame: 6 x nv world-aligned frame Jacobian at ``q_k``.
        homogeneous: 4 x 4 frame pose at ``q_k``.
        targets: ``(N, m)`` reference.
        rates: ``(N - 1, m)`` secant rates of the reference.
        k: The step.
        piece: The law's current piece, as for :func:`solve_piece`.
        dt: Control period [s].
        e_log: ``(N, m)`` error log; row ``k`` receives ``e_k``.
        previous_jacobian: ``(m, nv)`` state, as for :func:`midpoint_jacobian`.
        q: The configuration ``q_k``.
        limits: The joint-limit table, as for :func:`pushes_a_joint_past_its_limit`.
        increment: ``(nv,)`` output, the joint increment ``J^T u dt``.

    Returns:
        As :func:`solve_piece`, and false too when the step would push a joint that sits on
        a limit (:func:`pushes_a_joint_past_its_limit`).
    """
    m = targets.shape[1]
    nv = jacobian_frame.shape[1]
    jacobian = np.empty((m, nv))
    for j in range(nv):
        jacobian[0, j] = jacobian_frame[0, j]
        jacobian[1, j] = jacobian_frame[1, j]
        jacobian[2, j] = jacobian_frame[2, j]
    for i in range(3):
        e_log[k, i] = targets[k, i] - homogeneous[i, 3]
    if m == 4:
        ax, ay, az = homogeneous[0, 0], homogeneous[1, 0], homogeneous[2, 0]
        scale = 0.0 if az == 0.0 else -az / max(ax * ax + ay * ay, 1e-12)
        for j in range(nv):
            jacobian[3, j] = jacobian_frame[5, j] + scale * (ax * jacobian_frame[3, j] + ay * jacobian_frame[4, j])
        difference = targets[k, 3] - math.atan2(homogeneous[1, 0], homogeneous[0, 0])
        wrapped = difference - 2.0 * math.pi * math.floor((difference + math.pi) / (2.0 * math.pi))
        e_log[k, 3] = math.pi if wrapped == -math.pi else wrapped
    chord = midpoint_jacobian(jacobian, previous_jacobian)
    if not solve_piece(chord, e_log[k], rates[k], piece, np.zeros(nv), dt, increment):
        return False
    if pushes_a_joint_past_its_limit(q, limits, increment):
        return False
    previous_jacobian[:, :] = jacobian
    return True


@_jit
def midpoint_jacobian(jacobian: np.ndarray, previous_jacobian: np.ndarray) -> np.ndarray:
    """``(3 J_k - J_{k-1}) / 2``, the task Jacobian extrapolated to the step's midpoint.

    ``previous_jacobian`` holds ``J_{k-1}``, or NaN before the first step (then ``J_k`` is
    used). The caller stores ``J_k`` there once the step is taken.
    """
    if math.isnan(previous_jacobian[0, 0]):
        return jacobian.copy()
    return 1.5 * jacobian - 0.5 * previous_jacobian


@_jit
def pose_jacobian(jacobian_frame: np.ndarray, rotation: np.ndarray, jlog: np.ndarray) -> np.ndarray:
    """``J_x = Jlog6 diag(R^T, R^T) J_world`` of :class:`~feedback_ik.tasks.PoseTask`."""
    nv = jacobian_frame.shape[1]
    local = np.empty((6, nv))
    for n in range(nv):
        for a in range(3):
            linear = 0.0
            angular = 0.0
            for b in range(3):
                linear += rotation[b, a] * jacobian_frame[b, n]
                angular += rotation[b, a] * jacobian_frame[b + 3, n]
            local[a, n] = linear
            local[a + 3, n] = angular
    jacobian = np.empty((6, nv))
    for i in range(6):
        for n in range(nv):
            total = 0.0
            for j in range(6):
                total += jlog[i, j] * local[j, n]
            jacobian[i, n] = total
    return jacobian


@_jit
def posture_velocity(
    jacobian: np.ndarray, pull: np.ndarray, regularization: float, c: np.ndarray, extra: np.ndarray
) -> None:
    """The null-space posture of :class:`~feedback_ik.posture.Posture`, in place.

    ``extra <- N w = w - J^T (J J^T + eps I)^-1 J w`` and ``c <- c - J N w``, where
    ``J N w = eps (J J^T + eps I)^-1 J w``. Nothing happens when ``pull`` is empty.
    """
    m, nv = jacobian.shape
    if pull.shape[0] != nv:
        return
    system = gram(jacobian)
    weights = np.empty(m)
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


@_jit
def pose_task_step(
    jacobian_frame: np.ndarray,
    rotation_mid: np.ndarray,
    jlog_mid: np.ndarray,
    e: np.ndarray,
    e_next: np.ndarray,
    piece: np.ndarray,
    posture_pull: np.ndarray,
    regularization: float,
    dt: float,
    previous_jacobian: np.ndarray,
    q: np.ndarray,
    limits: np.ndarray,
    increment: np.ndarray,
) -> bool:
    """One PD+SMC / J^T step for the SE3 pose task (see :class:`~feedback_ik.tasks.PoseTask`).

    ``J_x`` (:func:`pose_jacobian`) extrapolated to the step's midpoint
    (:func:`midpoint_jacobian`), the secant rate ``c = (e_next - e) / dt``, the posture
    (:func:`posture_velocity`), then :func:`solve_piece`.

    Args:
        jacobian_frame: 6 x nv world-aligned frame Jacobian at ``q_k``.
        rotation_mid: The frame's rotation at ``q_k``.
        jlog_mid: ``Jlog6(T_d^-1 T)`` at ``q_k``.
        e: ``log6(T^-1 T_d)`` at ``q_k`` and the step's target.
        e_next: The same error against the next target.
        piece: The law's current piece, as for :func:`solve_piece`.
        posture_pull: ``gain * (q_ref (-) q)``, ``(nv,)``, or an empty array for none.
        regularization: ``eps`` of the posture's projector.
        dt: Control period [s].
        previous_jacobian: ``(6, nv)`` state, as for :func:`midpoint_jacobian`.
        q, limits: As for :func:`vector_task_step`.
        increment: ``(nv,)`` output.

    Returns:
        As :func:`vector_task_step`.
    """
    now = pose_jacobian(jacobian_frame, rotation_mid, jlog_mid)
    jacobian = midpoint_jacobian(now, previous_jacobian)
    c = (e_next - e) / dt
    extra = np.zeros(jacobian.shape[1])
    posture_velocity(jacobian, posture_pull, regularization, c, extra)
    if not solve_piece(jacobian, e, c, piece, extra, dt, increment):
        return False
    if pushes_a_joint_past_its_limit(q, limits, increment):
        return False
    previous_jacobian[:, :] = now
    return True


@_jit
def pose_linear_dls_step(
    jacobian_frame: np.ndarray,
    rotation_mid: np.ndarray,
    jlog_mid: np.ndarray,
    e: np.ndarray,
    e_next: np.ndarray,
    parameters: np.ndarray,
    posture_pull: np.ndarray,
    previous_jacobian: np.ndarray,
    q: np.ndarray,
    limits: np.ndarray,
    increment: np.ndarray,
) -> bool:
    """One step of a linear law (P or PD, uniform gains) with the damped least-squares map,
    for the SE3 pose task.

    The map of :class:`~feedback_ik.maps.DampedLeastSquares` is ``M = J^T (G + lambda^2 I)^-1``
    with ``G = J J^T``, and ``A = G (G + lambda^2 I)^-1``; the law's loop is
    ``(I + kd A) u = kp e + kd c (+ c)``.

    Args:
        jacobian_frame, rotation_mid, jlog_mid, e, e_next: As for :func:`pose_task_step`.
        parameters: ``[kp, kd, feedforward, max_damping, threshold, min_damping,
            regularization, dt]``: the discretised law (``feedforward`` 1 or 0), the map,
            the posture's ``eps`` and the control period, in one array (each argument of a
            compiled call costs about 0.1 us).
        posture_pull, previous_jacobian, q, limits: As for :func:`pose_task_step`.
        increment: ``(nv,)`` output, ``(M u + N w) dt``.

    Returns:
        False when the step would push a joint that sits on a limit, as for
        :func:`vector_task_step`; true otherwise.
    """
    kp, kd, feedforward = parameters[0], parameters[1], parameters[2]
    max_damping, threshold, min_damping = parameters[3], parameters[4], parameters[5]
    regularization, dt = parameters[6], parameters[7]
    now = pose_jacobian(jacobian_frame, rotation_mid, jlog_mid)
    jacobian = midpoint_jacobian(now, previous_jacobian)
    m, nv = jacobian.shape
    c = (e_next - e) / dt
    extra = np.zeros(nv)
    posture_velocity(jacobian, posture_pull, regularization, c, extra)
    rhs = kp * e + (kd + feedforward) * c
    gram_matrix = gram(jacobian)
    # With G = J J^T and u = (G + lambda^2 I) z, the loop (I + kd A) u = rhs is
    # ((1 + kd) G + lambda^2 I) z = rhs and M u = J^T z: one Cholesky solve, once lambda is
    # known. lambda needs sigma_min only below the threshold, and the Cholesky factor L of G
    # bounds it from below, lambda_min(G) >= 1 / ||L^-1||_F^2: when that bound clears the
    # threshold, lambda = min_damping exactly, as the eigenvalue rule gives; otherwise the
    # eigenvalues decide.
    bound = _smallest_eigenvalue_bound(gram_matrix)
    if bound >= threshold * threshold:
        system = (1.0 + kd) * gram_matrix
        for i in range(m):
            system[i, i] += min_damping * min_damping
        cholesky_solve(system, rhs)
        weights = rhs
    else:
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
        weights = eigenvectors @ projected
    for n in range(nv):
        total = extra[n]
        for i in range(m):
            total += jacobian[i, n] * weights[i]
        increment[n] = total * dt
    if pushes_a_joint_past_its_limit(q, limits, increment):
        return False
    previous_jacobian[:, :] = now
    return True


@_jit
def _smallest_eigenvalue_bound(symmetric: np.ndarray) -> float:
    """A lower bound on the smallest eigenvalue of a symmetric matrix, ``1 / ||L^-1||_F^2``
    from its Cholesky factor ``L``; 0 when the factorisation fails (not positive definite)."""
    m = symmetric.shape[0]
    factor = np.zeros((m, m))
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
    inverse = np.zeros((m, m))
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
    return 1.0 / norm_squared


def warm_up(kind: str, nv: int, m: int) -> None:
    """Compile (or load from numba's cache) the step of ``kind`` for ``nv`` joints and a task
    of dimension ``m``, with arrays of the layouts Pinocchio hands the loop (rotations are
    column-major), so that no compilation happens while a run is timed."""
    if not AVAILABLE:
        return
    rotation = np.asfortranarray(np.eye(3))
    jacobian_frame = np.eye(6, nv)
    increment = np.empty(nv)
    previous = np.full((m, nv), np.nan)
    q = np.zeros(nv)
    limits = np.zeros((3, nv))
    limits[0] = -1.0
    if kind == "vector":
        piece = np.ones((5, m))
        vector_task_step(
            jacobian_frame,
            np.eye(4),
            np.zeros((2, m)),
            np.zeros((1, m)),
            0,
            piece,
            1e-3,
            np.zeros((2, m)),
            previous,
            q,
            limits,
            increment,
        )
    elif kind == "pose":
        pose_task_step(
            jacobian_frame,
            rotation,
            np.eye(6),
            np.zeros(6),
            np.zeros(6),
            np.ones((5, 6)),
            np.zeros(0),
            0.0,
            1e-3,
            previous,
            q,
            limits,
            increment,
        )
    elif kind == "pose-dls":
        parameters = np.array([1.0, 1.0, 0.0, 0.05, 0.05, 0.0, 0.0, 1e-3])
        pose_linear_dls_step(
            jacobian_frame,
            rotation,
            np.eye(6),
            np.zeros(6),
            np.zeros(6),
            parameters,
            np.zeros(0),
            previous,
            q,
            limits,
            increment,
        )
    elif kind == "solve":
        damped_pose_step(np.eye(6), rotation, jacobian_frame, np.zeros(6), 1e-3, increment)
