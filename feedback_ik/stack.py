"""The task stack: priority levels, weights within a level, and the loop solved exactly.

Tasks sit on priority levels ``1 .. p`` (a task's ``priority``, 0 the highest). Level ``i``
stacks its tasks' errors, rates and Jacobians, each scaled by ``sqrt(weight)``:
``e_i``, ``c_i`` and ``J_i`` (``m_i x nv``). Its law is its tasks' laws side by side, axis by
axis (:func:`~feedback_ik.laws.concatenate`).

**Strict priority** is the recursive null-space projection of Siciliano and Slotine. With
``P_0 = F`` (the identity, less the joints held on a limit, see :mod:`feedback_ik.limits`),

    Jh_i = J_i P_{i-1},                                   (S1)
    dq_i = M_i u_i,        M_i, A_i = map(Jh_i),  A_i = Jh_i M_i,    (S2)
    P_i = P_{i-1} - Jh_i^T (Jh_i Jh_i^T + eps I)^-1 Jh_i,            (S3)
    dq = sum_i dq_i.                                       (S4)

``M_i`` is the level's map (the Jacobian transpose or damped least squares) applied to its
projected Jacobian, so ``dq_i`` lies in the range of ``P_{i-1}``, which (S3) keeps orthogonal
to the rows of every level above: a level moves only in what the levels above leave free.
``eps`` (the stack's ``regularization``, 1e-9 by default) damps (S3) where a projected
Jacobian is singular; the projector stays bounded, with eigenvalues in ``[0, 1]``.

**The loop.** Level ``i``'s error rate is ``de_i/dt = c_i - J_i dq``, so with (S4)

    de_i/dt = (c_i - J_i sum_{j != i} dq_j - (J_i - Jh_i) M_i u_i) - A_i u_i.        (S5)

The term in brackets is level ``i``'s effective reference rate. With exact projectors the
rows of level ``i`` annihilate every ``dq_j`` below it and ``(J_i - Jh_i) M_i = 0``, so (S5)
involves only the levels above: the loop is block-triangular, and it is solved exactly
level by level, each level's law resolving its own algebraic loop ``u_i = law(e_i, de_i/dt)``
with ``A_i`` symmetric positive semi-definite, as for a single task. The top level is always
exact (``P_0`` is a 0/1 diagonal). Below it, ``eps`` leaves each level a leak of relative size
``eps / sigma^2`` into the levels above; the solve then sweeps the levels again with the
latest ``dq_j`` in (S5) (Gauss-Seidel) until ``dq`` changes by less than
:data:`SWEEP_TOLERANCE`, so the loop is solved to round-off in every case. Levels whose law
is rate-free (a P law without the midpoint rule, such as the null-space posture) are
computed first: their ``u`` does not depend on the loop, and the levels above see them
exactly in one sweep.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from .exceptions import InvalidParameterError, SolverError
from .laws import BoundLaw, FeedbackLaw, concatenate
from .maps import JointMap
from .tasks.base import Task

FloatArray = NDArray[np.float64]

#: Sweeps stop once the largest change of ``dq`` is below this, relative to ``1 + |dq|``, or
#: once it stops shrinking below :data:`ROUND_OFF` (the sweeps have reached round-off).
SWEEP_TOLERANCE = 1e-12
ROUND_OFF = 1e-10
#: Singular values of a projected Jacobian below this share of the unprojected one's largest are not
#: projected out when collision rows are active (see :meth:`StackSolver.velocity`).
TRUNCATION = 1e-6
#: Sweeps at most; a stack that needs more raises :class:`~feedback_ik.exceptions.SolverError`.
MAX_SWEEPS = 50
#: Tasks in one stack at most, checked before any is bound.
MAX_TASKS = 1000
#: Rows of one priority level at most: each step of a level solves dense ``m x m`` systems,
#: ``O(m^3)``. A posture over every joint fits, since a model's ``nv`` is capped lower
#: (:func:`feedback_ik.memory.largest_nv`).
MAX_LEVEL_ROWS = 1024


@dataclass(frozen=True)
class Level:
    """One priority level: its tasks, rows, scales, law and map.

    Attributes:
        priority: The tasks' ``priority``.
        tasks: The tasks, in the order given.
        slices: Each task's rows in the level's stacked error.
        scales: ``sqrt(weight)`` per row.
        law: The level's law, bound to its dimension and ``dt``.
        joint_map: The level's map.
    """

    priority: int
    tasks: tuple[Task, ...]
    slices: tuple[slice, ...]
    scales: FloatArray
    law: BoundLaw
    joint_map: JointMap

    @property
    def dim(self) -> int:
        return int(self.scales.size)

    @cached_property
    def weighted(self) -> bool:
        """Whether any task of the level has a weight other than 1 (its rows are scaled)."""
        return bool(np.any(self.scales != 1.0))


def build_levels(tasks: Sequence[Task], law: FeedbackLaw, joint_map: JointMap, dt: float) -> tuple[Level, ...]:
    """Group tasks into levels by priority, each with its law and map.

    Args:
        tasks: The bound tasks (their ``dim`` known).
        law: The law of the tasks that have none of their own.
        joint_map: The map of the tasks that have none of their own.
        dt: Control period [s], for binding the laws.

    Raises:
        InvalidParameterError: if tasks of one level ask for different maps, mix
            rate-free and rate-dependent laws, or have more than :data:`MAX_LEVEL_ROWS` rows.
    """
    levels = []
    for priority in sorted({task.priority for task in tasks}):
        members = tuple(task for task in tasks if task.priority == priority)
        rows = sum(task.dim for task in members)
        if rows > MAX_LEVEL_ROWS:
            raise InvalidParameterError(
                f"the {len(members)} tasks of priority {priority} have {rows} rows: each step would solve dense "
                f"{rows} x {rows} systems (about {2 * rows**3 / 3e9:.3g} GFLOP a step); a level has at most "
                f"{MAX_LEVEL_ROWS} rows. Put the targets of one frame into one task, or spread the tasks over "
                "several priorities"
            )
        maps = {task.joint_map if task.joint_map is not None else joint_map for task in members}
        if len(maps) > 1:
            raise InvalidParameterError(
                f"the tasks of priority {priority} ask for different joint maps "
                f"({', '.join(sorted(map(repr, maps)))}); one level has one map"
            )
        bound, slices, scales = [], [], []
        row = 0
        for task in members:
            scale = float(np.sqrt(task.weight))
            bound.append((task.law if task.law is not None else law).bind(task.dim, dt).scaled(scale))
            slices.append(slice(row, row + task.dim))
            scales.append(np.full(task.dim, scale))
            row += task.dim
        levels.append(Level(priority, members, tuple(slices), np.concatenate(scales), concatenate(bound), maps.pop()))
    return tuple(levels)


class StackSolver:
    """The joint velocity of a stack from its levels' errors, rates and Jacobians (see the
    module docstring).

    Args:
        levels: The levels, highest first.
        regularization: ``eps`` of the projectors (S3), > 0.
    """

    def __init__(self, levels: Sequence[Level], regularization: float) -> None:
        if not np.isfinite(regularization) or regularization <= 0.0:
            raise InvalidParameterError(
                f"the stack's regularization must be a finite number > 0, got {regularization!r}"
            )
        self.levels = tuple(levels)
        self.regularization = float(regularization)
        rate_free = [i for i, level in enumerate(self.levels) if level.law.rate_free]
        self._order = rate_free + [i for i in range(len(self.levels)) if i not in rate_free]
        dependent = [i for i in range(len(self.levels)) if not self.levels[i].law.rate_free]
        # One sweep is exact when the only rate-dependent level is the top one.
        self._one_sweep = dependent in ([], [0])
        self.sweeps = 0

    def velocity(
        self,
        jacobians: Sequence[FloatArray],
        errors: Sequence[FloatArray],
        rates: Sequence[FloatArray],
        free: FloatArray | None,
        top: FloatArray | None = None,
    ) -> FloatArray:
        """``dq`` (S4) for the levels' scaled ``J_i``, ``e_i`` and ``c_i``.

        Args:
            jacobians: ``J_i`` per level (midpoint, scaled).
            errors: ``e_i`` per level (scaled).
            rates: ``c_i`` per level (scaled).
            free: 1 for the joints that may move and 0 for those held, or ``None`` for all free.
            top: ``P_0`` itself, an orthogonal projector (symmetric, idempotent) inside
                ``diag(free)``, when more than joints is held: the null space of the active
                collision rows (:mod:`feedback_ik.collision`). The loop stays exact, since
                ``(J_0 - J_0 P_0) J_0h^T = J_0 (I - P_0) P_0 J_0^T = 0``. The levels' (S3)
                then remove each projected Jacobian's row space exactly, truncated below
                :data:`TRUNCATION` of its largest singular value, rather than regularised:
                active rows often leave a level nearly singular, where the regularised
                projector's leak, ``eps / sigma^2``, is of order one and the sweeps crawl;
                the truncated one leaks at most ``TRUNCATION`` of the level's gain.
        """
        count = len(self.levels)
        nv = jacobians[0].shape[1]
        eps = self.regularization
        projector = top if top is not None else None if free is None else np.diag(free)
        maps, loops, projected = [], [], []
        for i, (level, jacobian) in enumerate(zip(self.levels, jacobians, strict=True)):
            if projector is None:
                jacobian_projected = jacobian
            elif i == 0 and top is None:
                jacobian_projected = jacobian * free
            else:
                jacobian_projected = np.dot(jacobian, projector)
            M, A = level.joint_map.compute(jacobian_projected, errors[i])
            maps.append(M)
            loops.append(A)
            projected.append(jacobian_projected)
            if i + 1 < count:
                if top is None:
                    gram = np.dot(jacobian_projected, jacobian_projected.T)
                    gram[np.diag_indices_from(gram)] += eps
                    weights = np.linalg.solve(gram, jacobian_projected)
                    reduction = np.dot(jacobian_projected.T, weights)
                else:
                    reduction = _row_space(jacobian_projected, float(np.linalg.norm(jacobian, 2)))
                projector = (np.eye(nv) if projector is None else projector) - reduction
        change = np.inf
        commands: list[FloatArray | None] = [None] * count
        moves = [np.zeros(nv) for _ in range(count)]
        total = np.zeros(nv)
        for sweep in range(1, MAX_SWEEPS + 1):
            previous_total = total.copy()
            for i in self._order:
                level = self.levels[i]
                if level.law.rate_free:
                    if commands[i] is None:
                        commands[i] = level.law.resolve(errors[i], rates[i], None)
                else:
                    others = total - moves[i]
                    c = rates[i] - np.dot(jacobians[i], others)
                    if i > 0 and commands[i] is not None:
                        # (J_i - Jh_i) M_i u_i: the level's own leak through a regularised projector.
                        c = c - np.dot(jacobians[i] - projected[i], moves[i])
                    commands[i] = level.law.resolve(errors[i], c, loops[i])
                move = np.dot(maps[i], commands[i])
                total = total - moves[i] + move
                moves[i] = move
            self.sweeps = sweep
            if self._one_sweep:
                return total
            if sweep > 1:
                last_change, change = change, float(np.abs(total - previous_total).max())
                scale = 1.0 + float(np.abs(total).max())
                if change <= SWEEP_TOLERANCE * scale or (change >= last_change and change <= ROUND_OFF * scale):
                    return total
        raise SolverError(
            f"the stack's loop did not settle in {MAX_SWEEPS} sweeps (last change "
            f"{np.abs(total - previous_total).max():.3g}); the levels' projected Jacobians are nearly singular"
        )


def _row_space(jacobian: FloatArray, scale: float) -> FloatArray:
    """The orthogonal projector onto a projected Jacobian's row space, its singular values
    below :data:`TRUNCATION` of ``scale`` (the unprojected Jacobian's largest singular value)
    left out: a level whose every direction the levels and rows above have taken is round-off
    alone, and projects out nothing."""
    _, sigma, vt = np.linalg.svd(jacobian, full_matrices=False)
    kept = vt[sigma > TRUNCATION * max(scale, float(sigma[0]) if sigma.size else 0.0)]
    return np.dot(kept.T, kept)
