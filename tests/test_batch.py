"""solve_many: many pose solves on worker processes, with results that do not depend on them."""

from __future__ import annotations

import pickle

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.batch import solve_many
from feedback_ik.exceptions import InvalidParameterError, ShapeMismatchError
from feedback_ik.limits import nominal_configuration


def targets_of(robot: fik.Robot, count: int, seed: int = 0) -> list[pin.SE3]:
    rng = np.random.default_rng(seed)
    return [robot.transform_frame_to_world(robot.random_configuration(rng)) for _ in range(count)]


def test_a_robot_pickles_to_a_worker_and_back() -> None:
    robot = fik.load_robot("panda")
    copy = pickle.loads(pickle.dumps(robot))
    q = robot.random_configuration(np.random.default_rng(1))
    assert copy.name == robot.name and copy.end_effector == robot.end_effector
    np.testing.assert_array_equal(
        copy.transform_frame_to_world(q).homogeneous, robot.transform_frame_to_world(q).homogeneous
    )
    np.testing.assert_array_equal(copy.home, robot.home)


@pytest.mark.parametrize("name", ["ur5", "kinova"])
def test_the_results_do_not_depend_on_the_workers(name: str) -> None:
    """In this process, on one worker and on two, with other chunk sizes: the same rows,
    bit for bit, each the solve of its target with the generator ``default_rng([seed, i])``."""
    robot = fik.load_robot(name)
    targets = targets_of(robot, 48)
    runs = [
        solve_many(robot, targets, workers=0, seed=3),
        solve_many(robot, targets, workers=1, seed=3, chunk_size=7),
        solve_many(robot, targets, workers=2, seed=3, chunk_size=5),
    ]
    assert [run.workers for run in runs] == [0, 1, 2]
    for run in runs[1:]:
        for field in ("q", "success", "error", "iterations", "seeds"):
            np.testing.assert_array_equal(getattr(run, field), getattr(runs[0], field))
    for index in (0, 17, 47):
        alone = fik.solve(robot, targets[index], rng=np.random.default_rng([3, index]))
        np.testing.assert_array_equal(runs[0].q[index], alone.q)
    assert runs[0].success_rate >= 0.95
    for q, target, success in zip(runs[0].q, targets, runs[0].success, strict=True):
        if success:  # every solution checked by forward kinematics
            assert np.linalg.norm(pin.log6(robot.transform_frame_to_world(q).actInv(target)).vector) <= 1e-5


def test_an_array_of_matrices_is_accepted_and_options_pass_on() -> None:
    robot = fik.load_robot("ur5")
    targets = targets_of(robot, 20, seed=5)
    matrices = np.array([target.homogeneous for target in targets])
    nominal = nominal_configuration(robot)
    by_array = solve_many(robot, matrices, workers=0, q0=nominal, tolerance=1e-8)
    by_poses = solve_many(robot, targets, workers=0, q0=nominal, tolerance=1e-8)
    np.testing.assert_array_equal(by_array.q, by_poses.q)
    assert by_array.error[by_array.success].max() <= 1e-8
    assert by_array.solves_per_second > 0.0


def test_bad_inputs_are_refused_with_the_reason() -> None:
    robot = fik.load_robot("ur5")
    targets = targets_of(robot, 3)
    with pytest.raises(InvalidParameterError, match=r"timeout.*machine's load"):
        solve_many(robot, targets, timeout=1e-3)
    with pytest.raises(InvalidParameterError, match="workers"):
        solve_many(robot, targets, workers=-1)
    sheared = np.array([target.homogeneous for target in targets])
    sheared[2, 0, 1] += 0.1
    with pytest.raises(InvalidParameterError, match=r"targets\[2\] is not a rigid motion"):
        solve_many(robot, sheared)
    nan = np.array([target.homogeneous for target in targets])
    nan[1, 0, 3] = np.nan
    with pytest.raises(InvalidParameterError, match=r"targets\[1\] is not a finite"):
        solve_many(robot, nan)
    with pytest.raises(ShapeMismatchError, match=r"\(N, 4, 4\)"):
        solve_many(robot, np.zeros((3, 3, 3)))
    with pytest.raises(ShapeMismatchError, match=r"pinocchio\.SE3"):
        solve_many(robot, [1, 2])
    empty = solve_many(robot, np.zeros((0, 4, 4)))
    assert empty.q.shape == (0, robot.nq) and empty.success_rate == 1.0


@pytest.mark.parametrize("name", ["ur5", "kinova", "so101"])
def test_random_configurations_are_the_documented_draws(name: str) -> None:
    """random_configuration draws each continuous joint's angle in [-pi, pi] in joint order,
    then every vector joint uniformly within its limits, from ``rng`` alone: the fast path gives
    the numbers of those draws taken one by one."""
    robot = fik.load_robot(name)
    model = robot.model
    ours, reference = np.random.default_rng(9), np.random.default_rng(9)
    for _ in range(20):
        velocity, bounded = np.zeros(model.nv), np.zeros(model.nq, dtype=bool)
        for joint in model.joints[1:]:
            if joint.nq == joint.nv:
                bounded[joint.idx_q : joint.idx_q + joint.nq] = True
            else:
                velocity[joint.idx_v : joint.idx_v + joint.nv] = reference.uniform(-np.pi, np.pi, joint.nv)
        expected = np.array(pin.integrate(model, pin.neutral(model), velocity))
        expected[bounded] = reference.uniform(robot.lower_limits[bounded], robot.upper_limits[bounded])
        np.testing.assert_array_equal(robot.random_configuration(ours), expected)


def test_complex_or_text_targets_are_refused_not_cast(ur5: fik.Robot) -> None:
    """Complex targets lost their imaginary part with only numpy's warning."""
    target = ur5.transform_frame_to_world(ur5.home).homogeneous
    for bad, dtype in ((np.array([target]) + 1e-3j, "complex128"), (np.array([target]).astype(str), "<U")):
        with pytest.raises(
            InvalidParameterError, match=rf"targets must be an array of real numbers, got dtype {dtype}"
        ):
            fik.solve_many(ur5, bad, workers=0)
