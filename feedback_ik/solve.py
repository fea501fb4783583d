"""A one-call pose solve: the feedback loop run against a constant target until it converges.

For a constant target the reference rate is zero, and the loop's one step
(:class:`~feedback_ik.stepper.Stepper`) with the rate-free proportional law and the
Levenberg-Marquardt map (:class:`~feedback_ik.maps.LevenbergMarquardt`), iterated with
``kp * dt = 1``, is the damped Newton iteration

    q <- q (+) J_x^T (J_x J_x^T + lambda^2 I)^-1 e,      e = log6(T(q)^-1 T_d),

with ``J_x = Jlog6(T_d^-1 T) J_local`` (see :class:`~feedback_ik.tasks.PoseTask`). The
damping follows Levenberg-Marquardt (Sugihara's choice, capped):
``lambda^2 = min(damping * E, tr(J_x J_x^T) / m) + floor^2`` with ``E = |e|^2 / 2``
(:class:`~feedback_ik.maps.LevenbergMarquardt`). It is large far from the target, where the linear model is poor,
and vanishes at the solution, where the iteration converges quadratically. The joint limits
are kept inside the step, as the tracking loop keeps them: a joint whose step would cross a
limit is moved exactly onto it and held, its column of ``J_x`` removed, and the step solved
again for the others (an active set), so that the iteration converges on a face of the
joint box as fast as inside it, where clamping the step would leave it crawling along the
face. (With collision rows, ``avoid_collisions``, the step is clamped to the limits instead.)
When a seed stalls (no progress, or too many iterations) the solve restarts from a random
configuration within the limits.
"""

from __future__ import annotations

import copy
import math
import threading
import time
import warnings
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ._compiled_kinematics import plain_vector
from .checks import (
    check_flag,
    check_generator,
    check_instance,
    check_integer,
    check_real,
)
from .collision import CollisionAvoidance, CollisionConstraint
from .constraints.base import Constraint
from .exceptions import FeedbackIKWarning, InvalidParameterError
from .laws import ProportionalLaw
from .limits import nominal_configuration
from .maps import LevenbergMarquardt
from .poses import target_pose
from .robot import Robot
from .stepper import Stepper
from .tasks.base import Task
from .tasks.pose import PoseTask

FloatArray = NDArray[np.float64]

#: A seed is abandoned when its error has not halved over this many iterations.
_STALL_WINDOW = 6


@dataclass(frozen=True)
class SolveResult:
    """The outcome of :func:`solve`.

    Attributes:
        q: The best configuration found (the solution when ``success``).
        error: ``|log6(T(q)^-1 T_d)|`` at ``q`` [m and rad, as one 6-vector norm].
        iterations: Loop iterations over all seeds.
        seeds: Seeds tried (1 means no restart).
        success: Whether ``error <= tolerance`` (and, with ``avoid_collisions``, whether coal
            finds every pair at least its margin apart at ``q``).
        seconds: Wall time of the solve [s].
        clearance: With ``avoid_collisions``, the smallest ``d - margin`` over the pairs at
            ``q`` [m] (``>= 0`` when ``success``); else ``None``.
        solutions: With ``all_solutions``, every distinct solution found, best first by the
            objective; else empty.
    """

    q: FloatArray
    error: float
    iterations: int
    seeds: int
    success: bool
    seconds: float
    clearance: float | None = None
    solutions: tuple[FloatArray, ...] = ()

    def __repr__(self) -> str:
        q = np.array2string(np.asarray(self.q), precision=4, max_line_width=10_000, threshold=12)
        return (
            f"SolveResult(success={self.success}, error={self.error:.3g}, iterations={self.iterations}, "
            f"seeds={self.seeds}, seconds={self.seconds:.3g}, q={q})"
        )


def solve(
    robot: Robot,
    target: pin.SE3 | ArrayLike,
    q0: ArrayLike | None = None,
    frame: str | None = None,
    tolerance: float = 1e-5,
    iterations_per_seed: int = 30,
    max_seeds: int = 50,
    timeout: float | None = None,
    damping: float = 0.1,
    rng: np.random.Generator | None = None,
    compiled: bool = True,
    task: Task | None = None,
    avoid_collisions: CollisionAvoidance | None = None,
    objective: str = "speed",
    all_solutions: bool = False,
    analytic: bool = False,
    constraints: Sequence[Constraint] = (),
) -> SolveResult:
    """Solve for a configuration whose ``frame`` reaches ``target`` (or that meets ``task``'s
    target).

    Args:
        robot: The robot.
        target: The desired pose of ``frame`` in the world (``transform_frame_to_world``),
            a ``pinocchio.SE3`` or a 4 x 4 matrix.
        q0: The first seed; the middle of the joint limits by default.
        frame: The frame to place; the robot's end effector by default.
        tolerance: Success threshold on ``|log6(T^-1 T_d)|``.
        iterations_per_seed: Iterations before a seed counts as stalled (at most
            :data:`MOST_ITERATIONS`; more is taken as that many).
        max_seeds: Seeds to try at most (the first is ``q0``, the rest random).
        timeout: Wall-time budget [s], checked between iterations (between seeds where a
            seed's iterations run in one compiled call, 30 at most); ``None`` for none.
        damping: The Levenberg-Marquardt factor on ``E = |e|^2 / 2`` [-].
        rng: Random generator for the restarts; a fixed-seed one by default.
        compiled: Whether to take the Newton step in compiled code (numba, the ``fast``
            extra) when it is installed; the iterates are the same to round-off.
        task: Any task to solve instead of the frame's pose (then ``target`` is that task's
            target, ``frame`` must be ``None`` and ``tolerance`` bounds ``|e|`` of the task).
        avoid_collisions: Return only a configuration that coal finds free of collision with
            the margins of this :class:`~feedback_ik.collision.CollisionAvoidance` (self pairs
            and its scene's obstacles). The iterations keep the margins as the tracking loop
            does, with the damper's approach allowed to reach a margin in one iteration
            (``approach_speed = d_i - d_s`` per iteration), the restarts are drawn free of
            collision, and a converged configuration is checked by coal before it is returned.
        objective: Which solution to return (TRAC-IK's solve types): ``"speed"``, the first
            found (with ``all_solutions`` or ``analytic``, where several are found at once, the
            nearest to ``q0``); ``"distance"``, of those found over every seed (``max_seeds`` or
            ``timeout``), the nearest to ``q0`` in joint space (``|q (-) q0|``);
            ``"manipulability"``, the one of largest ``sqrt(det(J J^T))`` (Yoshikawa), with
            ``J`` the frame's Jacobian.
        all_solutions: Search every seed and return every distinct solution found in
            ``solutions`` (two are distinct when some joint differs by more than
            :data:`DISTINCT_SOLUTIONS`).
        analytic: Solve 6R arms in closed form first, every branch at once
            (:class:`~feedback_ik.analytic.AnalyticIK`, the ``analytic`` extra); the
            numerical solve runs only when no branch fits the limits.
        constraints: Hard constraints every iteration keeps (:mod:`feedback_ik.constraints`);
            an iteration is one step of the loop with ``dt = 1`` (a constraint's rates are
            per iteration), and each holds its rows to first order in the iteration's step,
            which is long: a curved constraint may be passed by ``O(|dq|^2)`` (1e-4 m or less
            in the tests). With constraints the iterations run in numpy. Not with
            ``objective``, ``all_solutions`` or ``analytic`` yet.

    Returns:
        The best configuration and how it was found. ``success`` is false, with the best
        residual in ``error``, when no seed converged (or, with ``avoid_collisions``, none
        converged free of collision, which a :class:`~feedback_ik.exceptions.FeedbackIKWarning`
        then says): a failure is never reported as a success.
    """
    check_instance(robot, Robot, "solve's robot")
    constraints = tuple(constraints) if isinstance(constraints, Sequence) else (constraints,)
    guards = [constraint for constraint in constraints if isinstance(constraint, CollisionAvoidance)]
    if guards:  # collision avoidance in constraints is avoid_collisions
        if len(guards) > 1 or avoid_collisions is not None:
            raise InvalidParameterError(
                "collision avoidance was given more than once (in avoid_collisions= and constraints=); "
                "give one CollisionAvoidance, with every obstacle in its scene"
            )
        avoid_collisions = guards[0]
        constraints = tuple(constraint for constraint in constraints if constraint is not avoid_collisions)
    if constraints and (objective != "speed" or all_solutions or analytic):
        raise InvalidParameterError(
            "solve's constraints work with objective='speed' and neither all_solutions nor analytic, for now; got "
            f"objective={objective!r}, all_solutions={all_solutions!r}, analytic={analytic!r}"
        )
    if objective != "speed" or all_solutions or analytic:
        return _solve_for_objective(
            robot, target, q0, frame, tolerance, iterations_per_seed, max_seeds, timeout, damping, rng, compiled,
            task, avoid_collisions, objective, all_solutions, analytic,
        )  # fmt: skip
    if frame is not None:
        robot.frame_id(frame)  # a string naming a frame of the robot
    tolerance = check_real(tolerance, "solve tolerance", positive=True)
    damping = check_real(damping, "solve damping", positive=True)
    iterations_per_seed = check_integer(iterations_per_seed, "solve iterations_per_seed", minimum=1)
    iterations_per_seed = min(iterations_per_seed, MOST_ITERATIONS)  # the compiled seed counts in int64
    max_seeds = check_integer(max_seeds, "solve max_seeds", minimum=1)
    if timeout is not None:
        timeout = check_real(timeout, "solve timeout", positive=True)
    rng = check_generator(rng, "solve rng")
    compiled = check_flag(compiled, "solve compiled")
    custom = task is not None
    if task is None:
        task = robot.end_effector if frame is None else frame  # the frame's pose task, made with its stepper
        target = target_pose(target)
    elif frame is not None:
        raise InvalidParameterError(f"solve takes a frame or a task, not both (frame={frame!r}, task={task!r})")
    elif not isinstance(task, Task):
        raise InvalidParameterError(f"solve's task must be a feedback_ik Task, got {type(task).__name__}")
    else:
        task = copy.copy(task)  # the solve's own law and map: one Levenberg-Marquardt step per iteration
        task.law = task.joint_map = None
        task.bind(robot)  # a task's size may be the robot's (a joint task): known before its target is checked
        target = task.check_target(target_pose(target) if isinstance(task, PoseTask) else target, "solve target")
    constraint = None
    if avoid_collisions is not None:
        _check_static_collisions(avoid_collisions)
        # One iteration is one "second" of the loop: the damper may close to the margin in one.
        per_iteration = replace(
            avoid_collisions,
            approach_speed=avoid_collisions.influence_distance - avoid_collisions.safety_distance,
        )
        stepper = _solve_stepper(robot, task, damping, False, custom=custom, collisions=per_iteration)
        constraint = stepper.collisions
    else:
        stepper = _solve_stepper(robot, task, damping, compiled, custom=custom, constraints=constraints)
    task = stepper.tasks[0]
    q = nominal_configuration(robot) if q0 is None else robot.check_configuration(q0, what="seed q0")
    if q0 is None and stepper.constraints and not _keeps(stepper.constraints, q):
        q = robot.home if _keeps(stepper.constraints, robot.home) else q  # a first seed inside, where there is one
    deadline = None if timeout is None else time.perf_counter() + timeout
    tolerance_squared = tolerance * tolerance
    start = time.perf_counter()
    iterations = 0
    seed = 0
    # A seed's iterations in one compiled call, where the stage can (any other way: below).
    run_seed = getattr(stepper.compiled_stage, "seed_runner", lambda: None)() if constraint is None else None
    if run_seed is not None:
        homogeneous, best_q, best = target.homogeneous, q.copy(), np.array([math.inf])
        for seed in range(1, max_seeds + 1):
            taken, converged = run_seed(
                homogeneous, q, iterations_per_seed, tolerance_squared, _STALL_WINDOW, best_q, best
            )
            iterations += taken
            if converged:
                return SolveResult(q, math.sqrt(best[0]), iterations, seed, True, time.perf_counter() - start)
            if seed == max_seeds or (deadline is not None and time.perf_counter() > deadline):
                break
            rng = np.random.default_rng(0) if rng is None else rng  # made only for a restart
            q = robot.random_configuration(rng)
        seconds = time.perf_counter() - start
        if not custom:
            _warn_if_out_of_reach(robot, task.frame, target)
        return SolveResult(best_q, math.sqrt(best[0]), iterations, seed, False, seconds)
    targets, rates = [[target, target]], [np.zeros((1, task.dim))]
    q_log, e_log = np.empty((1, robot.nq)), np.empty((1, task.dim))
    stepper.reset(held=frozenset((0,)))
    bound = stepper.bind(targets, rates, q_log, e_log)
    dot = np.dot
    best_q, best_error_squared = q, math.inf
    kept_q, kept_error_squared = q, math.inf
    for seed in range(1, max_seeds + 1):
        history = [math.inf] * _STALL_WINDOW
        for iteration in range(iterations_per_seed):
            q_next = bound.step(q, 0)
            e = e_log[0]
            error_squared = float(dot(e, e))
            iterations += 1
            if error_squared < best_error_squared:
                best_q, best_error_squared = q, error_squared
            if error_squared < kept_error_squared and stepper.constraints and _keeps(stepper.constraints, q):
                kept_q, kept_error_squared = q, error_squared  # the best attempt that keeps them
            if error_squared <= tolerance_squared:
                if constraint is None and _keeps(stepper.constraints, q):
                    return SolveResult(q, math.sqrt(error_squared), iterations, seed, True, time.perf_counter() - start)
                if constraint is None and _closing(stepper.constraints, q):
                    q = q_next  # on target with a loop still open: the next iterations close it
                    continue
                if constraint is None:
                    break  # converged where a constraint's row is broken (a seed from outside): restart
                clearance = constraint.clearance(q)[1]
                if clearance >= -CLEARANCE_ROUND_OFF:
                    seconds = time.perf_counter() - start
                    return SolveResult(q, math.sqrt(error_squared), iterations, seed, True, seconds, clearance)
                break  # converged into a collision: restart
            # Stalled: the error did not halve over the last few iterations (squared: quarter).
            if error_squared > 0.25 * history[iteration % _STALL_WINDOW]:
                break
            history[iteration % _STALL_WINDOW] = error_squared
            q = q_next
            if deadline is not None and time.perf_counter() > deadline:
                break
        if deadline is not None and time.perf_counter() > deadline:
            break
        rng = np.random.default_rng(0) if rng is None else rng  # made only for a restart
        if constraint is not None:
            q = _free_configuration(robot, constraint, rng)
        elif stepper.constraints:
            q = _kept_configuration(robot, stepper.constraints, rng)
        else:
            q = robot.random_configuration(rng)
    seconds = time.perf_counter() - start
    if not custom:  # say why, when the reason is that no configuration reaches the target
        _warn_if_out_of_reach(robot, task.frame, target)
    if constraint is None:
        if stepper.constraints:
            named = [repr(item) for item in constraints]
            if robot.loops:
                named.insert(0, f"the robot's {len(robot.loops)} loop closures")
            kept = kept_error_squared < math.inf  # then the closest attempt that keeps them, not one that breaks them
            warnings.warn(
                FeedbackIKWarning(
                    f"no configuration that keeps the constraints ({', '.join(named)}) was found for the target in "
                    f"{seed} seeds and {iterations} iterations; the best attempt, "
                    + (
                        f"which keeps them (error {math.sqrt(kept_error_squared):.3g}), "
                        if kept
                        else "which breaks one, "
                    )
                    + "is returned with success=False"
                ),
                stacklevel=2,
            )
            if kept:
                return SolveResult(kept_q, math.sqrt(kept_error_squared), iterations, seed, False, seconds)
        return SolveResult(best_q, math.sqrt(best_error_squared), iterations, seed, False, seconds)
    warnings.warn(
        FeedbackIKWarning(
            f"no configuration free of collision (margin {avoid_collisions.safety_distance:g} m) was found for the "
            f"target in {seed} seeds and {iterations} iterations; the best attempt is returned with success=False"
        ),
        stacklevel=2,
    )
    return SolveResult(
        best_q, math.sqrt(best_error_squared), iterations, seed, False, seconds, constraint.clearance(best_q)[1]
    )


#: A configuration keeps a constraint when no row of it asks for more than this of a step.
CONSTRAINT_ROUND_OFF = 1e-6


#: A configuration keeps an equality constraint (a loop closure) when it holds to this [m, rad].
EQUALITY_ROUND_OFF = 1e-10


def _keeps(constraints: Sequence[Any], q: FloatArray) -> bool:
    """Whether ``q`` keeps every bound constraint: at ``q``, no row ``A dq >= b`` needs a step
    (``b <= 0``, to :data:`CONSTRAINT_ROUND_OFF`), and every equality holds to
    :data:`EQUALITY_ROUND_OFF`."""
    for bound in constraints:
        if bound.is_equality:
            if float(np.abs(bound.equality(q)[1]).max()) > EQUALITY_ROUND_OFF:
                return False
            continue
        rows = bound.rows(q, 0.0) if bound.has_rows and bound.bounds_configurations else None
        if rows is not None and rows[1].size and float(np.max(rows[1])) > CONSTRAINT_ROUND_OFF:
            return False
    return True


def _closing(constraints: Sequence[Any], q: FloatArray) -> bool:
    """Whether the constraints that ``q`` breaks are all equalities (loop closures): each
    iteration's rows carry their error, so more iterations close them, where a restart would
    start open again."""
    return all(bound.is_equality or _keeps([bound], q) for bound in constraints)


#: ``iterations_per_seed`` beyond this is this: a seed then runs until it converges or stalls
#: (the compiled seed loop counts its iterations in 64-bit integers).
MOST_ITERATIONS = 2**62
#: A converged configuration counts as free when no pair is more than this inside its margin [m].
CLEARANCE_ROUND_OFF = 1e-9
#: :func:`solve`'s objectives.
OBJECTIVES = ("speed", "distance", "manipulability")
#: Two solutions are one when every joint differs by at most this [rad or m] (solves converge
#: to the tolerance, not to the bit).
DISTINCT_SOLUTIONS = 1e-4


def _check_static_collisions(avoid_collisions: Any) -> None:
    """Refuse collision settings that are not a CollisionAvoidance, or that hold moving obstacles."""
    check_instance(avoid_collisions, CollisionAvoidance, "solve's avoid_collisions")
    if avoid_collisions.scene is not None and avoid_collisions.scene.moving:
        moving = ", ".join(o.name for o in avoid_collisions.scene if o.moving)
        raise InvalidParameterError(
            f"solve's avoid_collisions has moving obstacles ({moving}); a pose solve has no time: give it the "
            "obstacles where they are (a Scene of static ones)"
        )


def _solve_for_objective(
    robot: Robot,
    target: pin.SE3 | ArrayLike,
    q0: ArrayLike | None,
    frame: str | None,
    tolerance: float,
    iterations_per_seed: int,
    max_seeds: int,
    timeout: float | None,
    damping: float,
    rng: np.random.Generator | None,
    compiled: bool,
    task: Task | None,
    avoid_collisions: CollisionAvoidance | None,
    objective: str,
    all_solutions: bool,
    analytic: bool,
) -> SolveResult:
    """:func:`solve` with an objective, every solution, or the analytic stage: the analytic
    branches (when asked), else one seed at a time by :func:`solve` itself, the solutions
    gathered and ranked."""
    if objective not in OBJECTIVES:
        raise InvalidParameterError(f"solve objective must be one of {', '.join(OBJECTIVES)}; got {objective!r}")
    all_solutions, analytic = check_flag(all_solutions, "solve all_solutions"), check_flag(analytic, "solve analytic")
    if task is not None and (analytic or objective == "manipulability"):
        raise InvalidParameterError(
            "solve's analytic stage and the manipulability objective place a frame: give a frame, not a task"
        )
    max_seeds = check_integer(max_seeds, "solve max_seeds", minimum=1)
    iterations_per_seed = check_integer(iterations_per_seed, "solve iterations_per_seed", minimum=1)
    iterations_per_seed = min(iterations_per_seed, MOST_ITERATIONS)  # the compiled seed counts in int64
    tolerance = check_real(tolerance, "solve tolerance", positive=True)
    damping = check_real(damping, "solve damping", positive=True)
    if timeout is not None:
        timeout = check_real(timeout, "solve timeout", positive=True)
    rng = check_generator(rng, "solve rng")
    compiled = check_flag(compiled, "solve compiled")
    if avoid_collisions is not None:
        _check_static_collisions(avoid_collisions)
    frame_name = robot.end_effector if frame is None else frame
    robot.frame_id(frame_name)
    start = time.perf_counter()
    seed_q = nominal_configuration(robot) if q0 is None else robot.check_configuration(q0, what="seed q0")
    found: list[FloatArray] = []
    found_errors: list[float] = []
    iterations = seeds = 0
    if analytic:
        pose = target_pose(target)
        solver = _analytic_solver(robot, frame_name)
        rows, errors = solver.checked_solutions(pose, seed_q, tolerance, compiled)
        constraint = None
        if avoid_collisions is not None:  # the solve's cached constraint for these settings and obstacles
            constraint = _solve_stepper(robot, frame_name, damping, False, False, avoid_collisions).collisions
            assert constraint is not None
            free = np.array([constraint.clearance(row)[1] >= -CLEARANCE_ROUND_OFF for row in rows], dtype=bool)
            rows, errors = rows[free], errors[free]
        if len(rows):
            order = _order(robot, frame_name, rows, seed_q, objective, solver.plain)
            best = rows[order[0]].copy()
            clearance = None if constraint is None else constraint.clearance(best)[1]
            solutions = tuple(rows[order]) if all_solutions else ()
            seconds = time.perf_counter() - start
            return SolveResult(best, float(errors[order[0]]), 0, 1, True, seconds, clearance, solutions)
    last: SolveResult | None = None
    if not found:
        deadline = None if timeout is None else start + timeout
        generator = np.random.default_rng(0) if rng is None else rng
        current = seed_q
        for tried in range(1, max_seeds + 1):
            left = None if deadline is None else deadline - time.perf_counter()
            if left is not None and left <= 0.0:
                break
            seeds = tried
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", FeedbackIKWarning)  # one seed's failure says nothing yet
                last = solve(
                    robot, target, current, frame, tolerance, iterations_per_seed, 1, left, damping,
                    compiled=compiled, task=task, avoid_collisions=avoid_collisions,
                )  # fmt: skip
            iterations += last.iterations
            if last.success and all(np.abs(last.q - other).max() > DISTINCT_SOLUTIONS for other in found):
                found.append(np.array(last.q))
                found_errors.append(last.error)
                if objective == "speed" and not all_solutions:
                    break
            current = robot.random_configuration(generator)
    seconds = time.perf_counter() - start
    if not found:
        if last is None:
            return SolveResult(seed_q, math.inf, iterations, seeds, False, seconds)
        if task is None:
            _warn_if_out_of_reach(robot, frame_name, target_pose(target))
        return SolveResult(last.q, last.error, iterations, seeds, False, seconds, last.clearance)
    rows = np.array(found)
    order = _order(robot, frame_name, rows, seed_q, objective)
    best = rows[order[0]]
    error = found_errors[int(order[0])]
    clearance = None
    if avoid_collisions is not None:
        cached = _solve_stepper(robot, frame_name, damping, False, False, avoid_collisions).collisions
        assert cached is not None
        clearance = cached.clearance(best)[1]
    solutions = tuple(rows[order]) if all_solutions else ()
    return SolveResult(best, error, iterations, seeds, True, seconds, clearance, solutions)


def _order(
    robot: Robot, frame: str, rows: FloatArray, seed_q: FloatArray, objective: str, plain: bool | None = None
) -> NDArray[np.intp]:
    """The order of the solutions ``rows``, best first by the objective (for ``"speed"``
    and ``"distance"``, nearest the seed first: ``|q (-) q0|``, which is ``|q - q0|`` where
    ``plain``, every joint revolute or prismatic; found from the model when ``None``)."""
    model = robot.model
    if objective == "manipulability":
        frame_id = robot.frame_id(frame)
        data = model.createData()
        scores = []
        for q in rows:
            jacobian = pin.computeFrameJacobian(model, data, q, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            scores.append(-math.sqrt(max(float(np.linalg.det(jacobian @ jacobian.T)), 0.0)))
        return np.argsort(np.array(scores), kind="stable")
    if plain is None:
        plain = robot._cached_for_limits("plain vector", lambda: plain_vector(model))
    if plain:
        away = rows - seed_q
        return np.argsort((away * away).sum(axis=1), kind="stable")
    distances = [float(np.linalg.norm(pin.difference(model, seed_q, q))) for q in rows]
    return np.argsort(np.array(distances), kind="stable")


def _analytic_solver(robot: Robot, frame: str) -> Any:
    """The robot's :class:`~feedback_ik.analytic.AnalyticIK` for ``frame``, made once for its
    current joint limits (EAIK's set-up costs milliseconds; a solve, microseconds)."""
    from .analytic import AnalyticIK

    return robot._cached_for_limits(f"analytic stage of {frame}", lambda: AnalyticIK(robot, frame))


#: Random configurations drawn at most for a restart free of collision.
FREE_SEED_DRAWS = 50


def _free_configuration(robot: Robot, constraint: CollisionConstraint, rng: np.random.Generator) -> FloatArray:
    """A random configuration within the limits and free of collision, or the last one drawn
    after :data:`FREE_SEED_DRAWS` tries (the iterations may still move it clear)."""
    q = robot.random_configuration(rng)
    for _ in range(FREE_SEED_DRAWS - 1):
        if constraint.clearance(q)[1] >= 0.0:
            return q
        q = robot.random_configuration(rng)
    return q


def _kept_configuration(robot: Robot, constraints: Sequence[Any], rng: np.random.Generator) -> FloatArray:
    """A random configuration within the limits that keeps the constraints (:func:`_keeps`),
    or the last one drawn after :data:`FREE_SEED_DRAWS` tries (the iterations may still bring it in).

    A closed chain's draw moves only its actuated joints, from home: a configuration drawn
    whole is almost never closed, nor near enough for the iterations to close it."""
    draw = robot.random_configuration
    if robot.loops and robot.actuated_joints:
        actuated = robot.actuated_indices()

        def draw(rng: np.random.Generator) -> FloatArray:
            q = robot.home.copy()
            q[actuated] = robot.random_configuration(rng)[actuated]
            return q

    q = draw(rng)
    for _ in range(FREE_SEED_DRAWS - 1):
        if _keeps(constraints, q) or _closing(constraints, q):
            return q
        q = draw(rng)
    return q


def _warn_if_out_of_reach(robot: Robot, frame: str, target: pin.SE3) -> None:
    """After a failed solve, warn when the target's position is provably out of reach: outside
    the frame's proven reach model (:meth:`~feedback_ik.robot.Robot.reach_model`), so that no
    configuration reaches it. Without a proven model nothing is said."""
    workspace, reason = robot.reach_model(frame)
    if workspace is None:
        return
    distance = float(workspace.distance(target.translation[None, :])[0])
    if distance > 1e-9:
        warnings.warn(
            FeedbackIKWarning(
                f"the target is {distance:.4g} m beyond the reach of {frame!r} ({reason}): no configuration "
                "reaches it; the solve returns its best attempt with success=False"
            ),
            stacklevel=3,
        )


#: The pose solve's steppers by (robot, thread, frame, damping, compiled), reused from call to
#: call: a stepper is built once and run many times (its construction costs more than a solve).
_STEPPERS: dict[tuple[Any, ...], tuple[weakref.ref[Robot], Stepper]] = {}
_MAX_STEPPERS = 64


def _collision_key(settings: CollisionAvoidance) -> tuple[Any, ...]:
    """What a cached solve stepper's collision rows depend on: the settings and the obstacles
    themselves (immutable; the cached model holds them, so their ids stay theirs)."""
    obstacles = () if settings.scene is None else tuple(id(obstacle) for obstacle in settings.scene)
    return (
        obstacles,
        settings.safety_distance,
        settings.influence_distance,
        settings.approach_speed,
        settings.self_collisions,
        None if settings.srdf is None else str(settings.srdf),
        settings.joint_speed,
    )


def _solve_stepper(
    robot: Robot,
    task: Task | str,
    damping: float,
    compiled: bool,
    custom: bool,
    collisions: CollisionAvoidance | None = None,
    constraints: Sequence[Constraint] = (),
) -> Stepper:
    """The solve's stepper: the rate-free P law at ``kp dt = 1`` with the Levenberg-Marquardt map,
    the midpoint rule off, and the joint limits held inside the step; with collision rows, the
    limits are clamped after the step instead (docs/results.md, the collision-free solve).
    Cached for the frame tasks of :func:`solve` (with collision rows, by their settings and
    the very obstacles: building the collision model costs more than a solve); a caller's own
    task gets a stepper of its own."""
    # One stepper per thread: a stepper holds one run's state.
    key = (
        id(robot),
        threading.get_ident(),
        task if isinstance(task, str) else task.frames[0] if task.frames else task.name,
        float(damping),
        bool(compiled),
        None if collisions is None else _collision_key(collisions),
    )
    custom = custom or bool(constraints)  # a stepper of its own: constraints are bound per stepper
    cached = None if custom else _STEPPERS.get(key)
    if cached is not None and cached[0]() is robot:
        return cached[1]
    if isinstance(task, str):
        task = PoseTask(task)
    stepper = Stepper(
        robot,
        [task],
        ProportionalLaw(kp=1.0, feedforward=False, midpoint=False),
        LevenbergMarquardt(damping=damping),
        dt=1.0,
        compiled=compiled,
        midpoint=False,
        hold_limits=collisions is None,
        collisions=collisions,
        constraints=constraints,
    )
    if not custom:
        if len(_STEPPERS) >= _MAX_STEPPERS:
            _STEPPERS.pop(next(iter(_STEPPERS)))
        _STEPPERS[key] = (weakref.ref(robot), stepper)
        # The proven reach model that a failed solve is checked against (_warn_if_out_of_reach),
        # made with the stepper (set-up, once per robot and frame), never inside a later call's
        # timeout.
        robot.reach_model(task.frames[0])
    return stepper
