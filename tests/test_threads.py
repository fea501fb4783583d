"""Threads: solvers sharing one Robot run in parallel threads with the results they give alone;
one solver used by two threads at once refuses rather than mix their runs."""

from __future__ import annotations

import itertools
import threading

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik.exceptions import SolverError


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_two_solvers_on_one_robot_in_two_threads_give_the_sequential_results(
    name: str, request: pytest.FixtureRequest
) -> None:
    """Each thread tracks with its own solver and solves, 100 times, on one shared Robot: every
    run is bit for bit the one it gives alone."""
    robot: fik.Robot = request.getfixturevalue(name)
    path = fik.se3_test_path(robot, duration=0.05)
    laws = [(fik.PDSMCLaw(), fik.JacobianTranspose()), (fik.ProportionalLaw(), fik.DampedLeastSquares())]
    solvers = [fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector), law, mp) for law, mp in laws]
    targets = [robot.transform_frame_to_world(robot.random_configuration(np.random.default_rng(i))) for i in (1, 2)]
    expected_runs = [solver.track(path, progress=False).q for solver in solvers]
    expected_solves = [fik.solve(robot, target).q for target in targets]
    failures: list[str] = []

    def work(index: int) -> None:
        for _ in range(100):
            run = solvers[index].track(path, progress=False).q
            solution = fik.solve(robot, targets[index]).q
            if not (np.array_equal(run, expected_runs[index]) and np.array_equal(solution, expected_solves[index])):
                failures.append(f"thread {index} differs")
            frame = robot.transform_frame_to_world(run[-1])
            if not frame.isApprox(robot.transform_frame_to_world(expected_runs[index][-1]), 1e-14):
                failures.append(f"thread {index}: forward kinematics differs")

    threads = [threading.Thread(target=work, args=(index,)) for index in (0, 1)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not failures, failures[:3]


def test_one_solver_in_two_threads_refuses_the_second_run(ur5: fik.Robot) -> None:
    solver = fik.FeedbackIK(ur5, fik.PoseTask("tool0"))
    path = fik.se3_test_path(ur5, duration=0.3)
    expected = solver.track(path, progress=False).q
    outcomes: list[str] = []

    def work() -> None:
        for _ in range(20):
            try:
                q = solver.track(path, progress=False).q
                outcomes.append("equal" if np.array_equal(q, expected) else "different")
            except SolverError as error:
                assert "already running" in str(error)
                outcomes.append("refused")

    threads = [threading.Thread(target=work) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert "different" not in outcomes
    assert outcomes.count("equal") >= 20  # every run either ran alone or was refused


def controller_run(controller: fik.FeedbackController, targets: list) -> np.ndarray:
    return np.array([controller.step(now, following) for now, following in itertools.pairwise(targets)])


def test_controllers_of_one_solver_and_its_track_run_in_parallel_with_their_own_results(ur5: fik.Robot) -> None:
    """Each controller has its own stepper: two controllers of one solver, stepped in two
    threads while a third tracks with the solver itself, give bit for bit their results alone."""
    solver = fik.FeedbackIK(ur5, fik.PoseTask("tool0"))
    path = fik.se3_test_path(ur5, duration=0.2)
    targets = path.poses(path.sample_times(solver.dt))
    starts = [ur5.home, ur5.home + 0.01]
    expected = [controller_run(fik.FeedbackController(solver, q0), targets) for q0 in starts]
    expected_track = solver.track(path, progress=False).q
    failures: list[str] = []

    def step_along(index: int) -> None:
        for _ in range(10):
            if not np.array_equal(
                controller_run(fik.FeedbackController(solver, starts[index]), targets), expected[index]
            ):
                failures.append(f"controller {index} differs")

    def track_along() -> None:
        for _ in range(10):
            if not np.array_equal(solver.track(path, progress=False).q, expected_track):
                failures.append("track differs")

    threads = [threading.Thread(target=step_along, args=(i,)) for i in (0, 1)] + [threading.Thread(target=track_along)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not failures, failures[:3]


class _GatedPosition(fik.PositionTask):
    """A user's task whose error waits, once, until released: a step held inside a controller."""

    def __init__(self, frame: str, entered: threading.Event, release: threading.Event) -> None:
        super().__init__(frame)
        self.entered, self.release = entered, release

    def error(self, context, target):
        if not self.entered.is_set():
            self.entered.set()
            self.release.wait(10.0)
        return super().error(context, target)


def test_one_controller_stepped_from_two_threads_refuses_the_second_step(ur5: fik.Robot) -> None:
    entered, release = threading.Event(), threading.Event()
    solver = fik.FeedbackIK(ur5, _GatedPosition("tool0", entered, release), compiled=False)
    controller = fik.FeedbackController(solver)
    target = ur5.transform_frame_to_world(ur5.home).translation
    first = threading.Thread(target=controller.step, args=(target,))
    first.start()
    assert entered.wait(10.0)
    with pytest.raises(SolverError, match=r"this FeedbackController is taking a step in another thread"):
        controller.step(target)
    release.set()
    first.join()
    assert controller.steps == 1
    controller.step(target)  # once the first step is done, the controller steps again
    assert controller.steps == 2
