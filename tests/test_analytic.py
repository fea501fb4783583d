"""The analytic stage (EAIK) and the solve's objectives: every branch reaches the target by
our own forward kinematics, the compiled wrapping and check equal the numpy reference, and
the objectives pick what they say."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.exceptions import InvalidParameterError, ShapeMismatchError, SolverError
from feedback_ik.solve import DISTINCT_SOLUTIONS

eaik = pytest.importorskip("eaik", reason="the analytic stage needs EAIK (the analytic extra)")
from feedback_ik.analytic import AnalyticIK  # noqa: E402


def pose_error(robot: fik.Robot, q: np.ndarray, target: pin.SE3) -> float:
    return float(np.linalg.norm(pin.log6(robot.transform_frame_to_world(q).actInv(target)).vector))


@pytest.mark.parametrize("name", ["ur5", "ur10", "kinova", "z1", "talos_arm"])
def test_every_branch_reaches_the_target_and_compiled_equals_numpy(name: str) -> None:
    """200 random targets: every branch is within the limits and reaches the target to 1e-9 by
    our FK, the configuration the target came from is among them (modulo whole turns), and the
    compiled rows are the numpy reference's to the bit (the Kinova's continuous joints too)."""
    robot = fik.load_robot(name)
    analytic = AnalyticIK(robot)
    rng = np.random.default_rng(11)
    counts = []
    for _ in range(200):
        q = robot.random_configuration(rng)
        target = robot.transform_frame_to_world(q)
        rows = analytic.solutions(target, tolerance=1e-9)
        reference = analytic.solutions(target, tolerance=1e-9, compiled=False)
        np.testing.assert_array_equal(rows, reference)
        assert rows.shape[0] >= 1
        counts.append(rows.shape[0])
        for row in rows:
            assert pose_error(robot, row, target) <= 1e-9
            assert (row >= robot.lower_limits - 1e-12).all() and (row <= robot.upper_limits + 1e-12).all()
        turns = np.abs(np.remainder(rows - q + math.pi, 2 * math.pi) - math.pi).max(axis=1)
        assert turns.min() < 1e-6  # the source configuration is one of the branches
    if name in ("ur5", "ur10"):
        assert max(counts) == 8  # the UR family's eight branches


def test_solve_analytic_returns_every_branch_best_first() -> None:
    robot = fik.load_robot("ur5")
    rng = np.random.default_rng(12)
    q = robot.random_configuration(rng)
    target = robot.transform_frame_to_world(q)
    result = fik.solve(robot, target, q0=q, analytic=True, all_solutions=True)
    assert result.success and len(result.solutions) >= 2
    np.testing.assert_allclose(result.q, q, atol=1e-8)  # nearest the seed first: the seed itself
    assert result.error <= 1e-9
    distances = [float(np.linalg.norm(row - q)) for row in result.solutions]
    assert distances == sorted(distances)


def test_the_analytic_stage_refuses_a_chain_that_is_not_6r() -> None:
    panda = fik.load_robot("panda")
    with pytest.raises(SolverError, match=r"6 revolute joints.*has 7"):
        fik.solve(panda, panda.transform_frame_to_world(panda.home), analytic=True)


def test_numerical_all_solutions_are_distinct_solutions_and_distance_picks_the_nearest() -> None:
    robot = fik.load_robot("panda")
    rng = np.random.default_rng(13)
    q = robot.random_configuration(rng)
    target = robot.transform_frame_to_world(q)
    result = fik.solve(robot, target, all_solutions=True, max_seeds=25, rng=np.random.default_rng(0))
    assert result.success and len(result.solutions) >= 2
    for i, row in enumerate(result.solutions):
        assert pose_error(robot, row, target) <= 1e-5
        for other in result.solutions[:i]:
            assert np.abs(row - other).max() > DISTINCT_SOLUTIONS
    seed = q + 0.05
    nearest = fik.solve(robot, target, q0=seed, objective="distance", max_seeds=25, rng=np.random.default_rng(0))
    fastest = fik.solve(robot, target, q0=seed, max_seeds=25, rng=np.random.default_rng(0))
    assert nearest.success
    assert np.linalg.norm(nearest.q - seed) <= np.linalg.norm(fastest.q - seed) + 1e-12
    assert np.linalg.norm(nearest.q - seed) < 0.2  # the branch the seed sits in


def test_manipulability_picks_the_best_conditioned_solution() -> None:
    robot = fik.load_robot("ur5")
    rng = np.random.default_rng(14)
    target = robot.transform_frame_to_world(robot.random_configuration(rng))
    every = fik.solve(robot, target, analytic=True, all_solutions=True, objective="manipulability")
    frame_id = robot.frame_id(robot.end_effector)
    data = robot.model.createData()

    def manipulability(q: np.ndarray) -> float:
        jacobian = pin.computeFrameJacobian(robot.model, data, q, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return math.sqrt(max(float(np.linalg.det(jacobian @ jacobian.T)), 0.0))

    scores = [manipulability(row) for row in every.solutions]
    assert scores == sorted(scores, reverse=True) and manipulability(every.q) == max(scores)


def test_a_bad_objective_is_refused_by_name() -> None:
    robot = fik.load_robot("ur5")
    with pytest.raises(InvalidParameterError, match="objective must be one of speed, distance, manipulability"):
        fik.solve(robot, robot.transform_frame_to_world(robot.home), objective="fastest")


@pytest.mark.parametrize("name", ["ur5", "kinova"])
def test_solutions_many_is_solutions_row_for_row(name: str) -> None:
    """The batch call returns, target by target, the rows of the single call, compiled and
    numpy alike; an unreachable target gets no row, on any thread count."""
    robot = fik.load_robot(name)
    analytic = AnalyticIK(robot)
    rng = np.random.default_rng(21)
    targets = [robot.transform_frame_to_world(robot.random_configuration(rng)) for _ in range(60)]
    targets.append(pin.SE3(np.eye(3), np.array([5.0, 0.0, 0.0])))  # out of reach
    batch = analytic.solutions_many(targets, tolerance=1e-9)
    assert len(batch) == len(targets) and batch[-1].shape == (0, robot.nq)
    for threads in (1, 2):
        again = analytic.solutions_many(np.array([t.homogeneous for t in targets]), tolerance=1e-9, threads=threads)
        reference = analytic.solutions_many(targets, tolerance=1e-9, compiled=False, threads=threads)
        for rows, other, numpy_rows, target in zip(batch, again, reference, targets, strict=True):
            np.testing.assert_array_equal(rows, analytic.solutions(target, tolerance=1e-9))
            np.testing.assert_array_equal(rows, other)
            np.testing.assert_array_equal(rows, numpy_rows)
    assert sum(rows.shape[0] for rows in batch[:-1]) >= 60


def test_a_singular_pose_keeps_its_exact_branches() -> None:
    """At the UR5's zero configuration EAIK flags every branch least-squares; the exact ones
    (the zero configuration among them) are kept by our FK's verdict."""
    robot = fik.load_robot("ur5")
    zero = np.zeros(robot.nq)
    target = robot.transform_frame_to_world(zero)
    rows = AnalyticIK(robot).solutions(target, q0=zero, tolerance=1e-9)
    assert rows.shape[0] >= 1
    np.testing.assert_allclose(rows[0], zero, atol=1e-9)
    for row in rows:
        assert pose_error(robot, row, target) <= 1e-9


def test_solutions_many_refuses_bad_input_by_name() -> None:
    robot = fik.load_robot("ur5")
    analytic = AnalyticIK(robot)
    with pytest.raises(ShapeMismatchError, match=r"AnalyticIK targets must be an \(N, 4, 4\)"):
        analytic.solutions_many(np.zeros((3, 3, 3)))
    bad = np.tile(np.eye(4), (2, 1, 1))
    bad[1, 0, 3] = np.inf
    with pytest.raises(InvalidParameterError, match=r"AnalyticIK targets\[1\] is not a finite"):
        analytic.solutions_many(bad)
    with pytest.raises(InvalidParameterError, match="AnalyticIK threads"):
        analytic.solutions_many(bad[:1], threads=0)
    assert analytic.solutions_many([]) == []
