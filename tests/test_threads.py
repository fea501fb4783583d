"""Threads: solvers sharing one Robot run in parallel threads with the results they give alone;
one solver used by two threads at once refuses rather than mix their runs."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import feedback_ik as fik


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
            except fik.SolverError as error:
                assert "already running" in str(error)
                outcomes.append("refused")

    threads = [threading.Thread(target=work) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert "different" not in outcomes
    assert outcomes.count("equal") >= 20  # every run either ran alone or was refused
