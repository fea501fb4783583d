"""Compile the numba stages ahead of the first run (``feedback-ik precompile``).

The compiled stages (:mod:`feedback_ik._compiled`, :mod:`feedback_ik._compiled_run`,
:mod:`feedback_ik._compiled_stack`, :mod:`feedback_ik._compiled_kinematics`) are compiled by
numba the first time each is called with a new type signature, and written to numba's cache
beside the sources; every later process loads them from there. The first run in a fresh
install therefore pays the compilation, about 1 to 25 s per stage.

:func:`precompile` pays it once, up front, by running short real workloads that reach every
compiled stage with the argument types a run hands it: the pose and vector steps under each
compiled law and map, with and without the posture and the velocity limits, the online tick,
the task stack, the pose solve (continuous joints included), the analytic stage (with the
``analytic`` extra) and the collision-guarded run.
The workloads are shared by ``jobs`` processes, each taking the next one, since numba compiles
on one core.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Callable

import numpy as np

from .robot import Robot
from .trajectories import FunctionTrajectory

#: The workloads, by name, longest first: each reaches a group of compiled stages.
WORKLOADS: tuple[str, ...] = (
    "vector-tasks",
    "pose-p-dls",
    "pose-pd-smc",
    "stack",
    "whole-body",
    "solve",
    "analytic",
    "pose-posture",
    "collisions",
)


def _pose_pd_smc() -> None:
    from . import FeedbackController, FeedbackIK, PoseTask, load_robot, se3_test_path

    robot = load_robot("ur5")
    solver = FeedbackIK(robot, PoseTask(robot.end_effector), posture=None)
    path = se3_test_path(robot, duration=0.02)
    solver.track(path, progress=False)
    FeedbackIK(robot, PoseTask(robot.end_effector), posture=None, velocity_limits=True).track(path, progress=False)
    controller = FeedbackController(solver, robot.home)
    for target in path.poses(np.array([0.0, 1e-3, 2e-3])):
        controller.step(target)


def _pose_p_dls() -> None:
    from . import DampedLeastSquares, FeedbackIK, PDLaw, PoseTask, ProportionalLaw, load_robot, se3_test_path

    robot = load_robot("panda")
    path = se3_test_path(robot, duration=0.02)
    for law in (ProportionalLaw(), PDLaw()):
        FeedbackIK(robot, PoseTask(robot.end_effector), law, DampedLeastSquares(), posture=None).track(
            path, progress=False
        )


def _pose_posture() -> None:
    from . import DampedLeastSquares, FeedbackIK, PoseTask, ProportionalLaw, load_robot, se3_test_path

    for name in ("ur5", "kinova"):
        robot = load_robot(name)
        path = se3_test_path(robot, duration=0.02)
        FeedbackIK(robot, PoseTask(robot.end_effector)).track(path, progress=False)
        FeedbackIK(robot, PoseTask(robot.end_effector), ProportionalLaw(), DampedLeastSquares()).track(
            path, progress=False
        )


def _small_circle(robot: Robot, frame: str, yaw: bool) -> FunctionTrajectory:
    """A 1 cm circle about the frame's home position (and its home yaw, for a yaw task)."""
    home = robot.transform_frame_to_world(robot.home, frame)
    centre = np.asarray(home.translation, dtype=float)
    heading = float(np.arctan2(home.rotation[1, 0], home.rotation[0, 0]))

    def position(t: float) -> np.ndarray:
        point = centre + 0.01 * np.array([np.cos(2 * np.pi * t), np.sin(2 * np.pi * t), 0.0])
        return np.append(point, heading) if yaw else point

    return FunctionTrajectory(position, 0.02)


def _vector_tasks() -> None:
    from . import (
        DampedLeastSquares,
        FeedbackController,
        FeedbackIK,
        PositionTask,
        PositionYawTask,
        ProportionalLaw,
        load_robot,
    )

    for name, task_type in (("scara", PositionYawTask), ("ur5", PositionTask), ("kinova", PositionTask)):
        robot = load_robot(name)
        path = _small_circle(robot, robot.end_effector, task_type is PositionYawTask)
        for posture in (None, "auto"):
            FeedbackIK(robot, task_type(robot.end_effector), posture=posture).track(path, progress=False)
            FeedbackIK(
                robot, task_type(robot.end_effector), ProportionalLaw(), DampedLeastSquares(), posture=posture
            ).track(path, progress=False)
    ur5 = load_robot("ur5")  # the online tick of a vector task, in one compiled call
    controller = FeedbackController(FeedbackIK(ur5, PositionTask(ur5.end_effector)))
    controller.step(ur5.transform_frame_to_world(ur5.home).translation.copy())


def _solve() -> None:
    from . import load_robot, solve

    for name in ("ur5", "kinova"):
        robot = load_robot(name)
        rng = np.random.default_rng(0)
        solve(robot, robot.transform_frame_to_world(robot.random_configuration(rng)), rng=rng)


def _analytic() -> None:
    import importlib.util

    from . import load_robot, solve

    if importlib.util.find_spec("eaik") is None:
        return  # the analytic extra is not installed: its stage is never called
    from .analytic import AnalyticIK

    robot = load_robot("ur5")
    target = robot.transform_frame_to_world(robot.home)
    solve(robot, target, analytic=True, all_solutions=True)
    AnalyticIK(robot).solutions_many([target])


def _stack() -> None:
    from . import FeedbackIK, PositionTask, load_robot

    robot = load_robot("baxter")
    tasks = [PositionTask("left_gripper"), PositionTask("right_gripper")]
    paths = [_small_circle(robot, task.frame, False) for task in tasks]
    FeedbackIK(robot, tasks).track(paths, progress=False)


def _whole_body() -> None:
    from . import FeedbackIK, load_robot
    from .standard_paths import default_stack

    robot = load_robot("talos")  # its stock stack, as `feedback-ik track --robot talos` runs it
    tasks, paths = default_stack(robot, duration=0.01)
    result = FeedbackIK(robot, tasks, dt=1e-3).track(paths, progress=False)
    result.summary()
    result.task_report()


def _collisions() -> None:
    from . import CollisionAvoidance, FeedbackIK, PoseTask, Scene, load_robot, se3_test_path

    robot = load_robot("ur5")
    scene = Scene()
    scene.add_box("far", (0.1, 0.1, 0.1), (3.0, 3.0, 3.0))
    solver = FeedbackIK(robot, PoseTask(robot.end_effector), collisions=CollisionAvoidance(scene))
    solver.track(se3_test_path(robot, duration=0.02), progress=False)


_RUNS: dict[str, Callable[[], None]] = {
    "pose-pd-smc": _pose_pd_smc,
    "pose-p-dls": _pose_p_dls,
    "pose-posture": _pose_posture,
    "vector-tasks": _vector_tasks,
    "solve": _solve,
    "analytic": _analytic,
    "stack": _stack,
    "whole-body": _whole_body,
    "collisions": _collisions,
}


def _run(name: str) -> tuple[str, float]:
    """Run one workload; its name and seconds."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the short workloads' own warnings (a reference out of reach) say nothing here
        start = time.perf_counter()
        _RUNS[name]()
        return name, time.perf_counter() - start


def precompile(jobs: int = 2) -> dict[str, float]:
    """Compile every compiled stage into numba's cache, in ``jobs`` processes.

    Args:
        jobs: Processes to compile in; each takes the next workload, longest first.

    Returns:
        The seconds each workload took, by name (near zero once the cache holds it).

    Raises:
        InvalidParameterError: if ``jobs`` is not a positive integer.
    """
    from . import _compiled
    from .checks import check_integer

    jobs = check_integer(jobs, "jobs", minimum=1)
    if not _compiled.AVAILABLE:
        return {}
    if jobs == 1:
        return dict(_run(name) for name in WORKLOADS)
    context = multiprocessing.get_context("spawn")  # a fresh interpreter: nothing compiled is inherited
    with context.Pool(min(jobs, len(WORKLOADS))) as pool:
        return dict(pool.imap_unordered(_run, WORKLOADS, chunksize=1))
