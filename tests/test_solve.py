"""The one-call pose solve: success on reachable targets, honest failure on unreachable ones,
input checks, compiled and numpy paths, the benchmark command, continuous joints."""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.exceptions import InvalidParameterError, JointLimitError, ShapeMismatchError
from feedback_ik.limits import nominal_configuration
from feedback_ik.solve import SolveResult, solve
from feedback_ik_bench.cli import main as bench_main


def pose_error(robot: fik.Robot, q: np.ndarray, target: pin.SE3) -> float:
    """``|log6(T(q)^-1 T_d)|``, recomputed from forward kinematics."""
    return float(np.linalg.norm(pin.log6(robot.transform_frame_to_world(q).actInv(target)).vector))


def within_limits(robot: fik.Robot, q: np.ndarray) -> bool:
    return bool(np.all(q >= robot.lower_limits - 1e-12) and np.all(q <= robot.upper_limits + 1e-12))


def reachable_targets(robot: fik.Robot, count: int, seed: int) -> list[pin.SE3]:
    """Forward kinematics of random configurations within the limits."""
    rng = np.random.default_rng(seed)
    return [robot.transform_frame_to_world(robot.random_configuration(rng)) for _ in range(count)]


def far_target(robot: fik.Robot) -> pin.SE3:
    """The home pose translated 5 m along world x: out of reach of every stock arm."""
    home = robot.transform_frame_to_world(robot.home)
    return pin.SE3(home.rotation, home.translation + np.array([5.0, 0.0, 0.0]))


# --- reachable targets --------------------------------------------------------------------


@pytest.fixture(scope="module", params=["ur5", "panda"])
def reachable_solves(request: pytest.FixtureRequest) -> tuple[fik.Robot, list[pin.SE3], list[SolveResult]]:
    """50 FK targets of random configurations, each solved from the nominal seed."""
    robot: fik.Robot = request.getfixturevalue(request.param)
    targets = reachable_targets(robot, 50, seed=2024)
    seed = nominal_configuration(robot)
    return robot, targets, [solve(robot, target, q0=seed) for target in targets]


def test_nominal_configuration_is_within_limits(reachable_solves) -> None:
    robot, _, _ = reachable_solves
    assert within_limits(robot, nominal_configuration(robot))


def test_reachable_success_rate(reachable_solves) -> None:
    _, _, results = reachable_solves
    assert sum(result.success for result in results) >= 49


def test_reported_successes_meet_the_tolerance(reachable_solves) -> None:
    _, _, results = reachable_solves
    for result in results:
        if result.success:
            assert result.error <= 1e-5


def test_reported_successes_truly_reach_the_target(reachable_solves) -> None:
    robot, targets, results = reachable_solves
    for target, result in zip(targets, results, strict=True):
        if result.success:
            assert pose_error(robot, result.q, target) <= 1e-5
            assert result.error == pytest.approx(pose_error(robot, result.q, target), rel=1e-9, abs=1e-15)


def test_solutions_are_within_limits(reachable_solves) -> None:
    robot, _, results = reachable_solves
    for result in results:
        assert result.q.shape == (robot.nq,)
        assert within_limits(robot, result.q)


def test_solve_counts_are_consistent(reachable_solves) -> None:
    _, _, results = reachable_solves
    for result in results:
        assert 1 <= result.seeds <= 50
        assert result.iterations >= result.seeds
        assert result.seconds >= 0.0


# --- unreachable targets ------------------------------------------------------------------


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_unreachable_target_is_reported_as_failure(name: str, request: pytest.FixtureRequest) -> None:
    robot: fik.Robot = request.getfixturevalue(name)
    target = far_target(robot)
    result = solve(robot, target)
    assert result.success is False
    assert result.error > 1.0
    assert result.error == pytest.approx(pose_error(robot, result.q, target), rel=1e-12)
    assert within_limits(robot, result.q)
    assert result.seeds == 50


def test_unreachable_error_is_the_best_residual(ur5: fik.Robot) -> None:
    """No worse than where it started: the nominal seed's own residual."""
    target = far_target(ur5)
    result = solve(ur5, target)
    assert result.error <= pose_error(ur5, nominal_configuration(ur5), target)


def test_unreachable_target_respects_max_seeds(ur5: fik.Robot) -> None:
    target = far_target(ur5)
    result = solve(ur5, target, max_seeds=3)
    assert not result.success
    assert result.seeds <= 3
    assert result.error > 1.0
    assert result.error == pytest.approx(pose_error(ur5, result.q, target), rel=1e-12)


def test_never_claims_success_with_a_tiny_budget(ur5: fik.Robot) -> None:
    """One iteration, one seed: whatever it returns, success means the tolerance is met."""
    for target in reachable_targets(ur5, 10, seed=5):
        result = solve(ur5, target, iterations_per_seed=1, max_seeds=1)
        assert result.success == (pose_error(ur5, result.q, target) <= 1e-5)


# --- inputs ---------------------------------------------------------------------------------


def test_target_as_4x4_matrix(ur5: fik.Robot) -> None:
    target = reachable_targets(ur5, 1, seed=9)[0]
    from_matrix = solve(ur5, target.homogeneous)
    from_se3 = solve(ur5, target)
    assert from_matrix.success
    assert pose_error(ur5, from_matrix.q, target) <= 1e-5
    np.testing.assert_array_equal(from_matrix.q, from_se3.q)


def test_target_as_3x3_matrix_raises(ur5: fik.Robot) -> None:
    with pytest.raises(ShapeMismatchError, match="4x4"):
        solve(ur5, np.eye(3))


@pytest.mark.parametrize("entry", [(0, 3), (1, 1)], ids=["translation", "rotation"])
def test_nan_target_raises(ur5: fik.Robot, entry: tuple[int, int]) -> None:
    matrix = ur5.transform_frame_to_world(ur5.home).homogeneous.copy()
    matrix[entry] = np.nan
    with pytest.raises(InvalidParameterError, match="not finite"):
        solve(ur5, matrix)


def test_nan_se3_target_raises(ur5: fik.Robot) -> None:
    target = ur5.transform_frame_to_world(ur5.home)
    target.translation = np.array([np.nan, 0.0, 0.0])
    with pytest.raises(InvalidParameterError):
        solve(ur5, target)


@pytest.mark.parametrize("tolerance", [0.0, -1e-5, math.nan])
def test_non_positive_tolerance_raises(ur5: fik.Robot, tolerance: float) -> None:
    with pytest.raises(InvalidParameterError, match="tolerance"):
        solve(ur5, ur5.transform_frame_to_world(ur5.home), tolerance=tolerance)


def test_seed_outside_limits_raises(ur5: fik.Robot) -> None:
    q0 = ur5.home.copy()
    q0[2] = ur5.upper_limits[2] + 0.5
    with pytest.raises(JointLimitError, match=r"q\[2\]"):
        solve(ur5, ur5.transform_frame_to_world(ur5.home), q0=q0)


# --- compiled and numpy paths -------------------------------------------------------------


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_compiled_and_numpy_paths_agree(name: str, request: pytest.FixtureRequest) -> None:
    pytest.importorskip("numba", reason="the compiled Newton step needs numba (the 'fast' extra)")
    robot: fik.Robot = request.getfixturevalue(name)
    for target in reachable_targets(robot, 10, seed=31):
        compiled = solve(robot, target, compiled=True, rng=np.random.default_rng(8))
        plain = solve(robot, target, compiled=False, rng=np.random.default_rng(8))
        np.testing.assert_allclose(compiled.q, plain.q, rtol=0.0, atol=1e-9)
        assert compiled.iterations == plain.iterations
        assert compiled.seeds == plain.seeds
        assert compiled.success == plain.success


@pytest.mark.parametrize("name", ["ur5", "panda", "kinova"])
def test_solve_is_reproducible_with_the_same_generator(name: str, request: pytest.FixtureRequest) -> None:
    """Restarts draw from ``rng``: the same generator seed gives the same solve, also with
    continuous joints. The targets are picked to need restarts from the nominal seed."""
    robot: fik.Robot = request.getfixturevalue(name)
    targets = [t for t in reachable_targets(robot, 40, seed=17) if solve(robot, t).seeds > 1][:5]
    assert targets  # the premise: some targets need restarts
    for target in targets:
        first = solve(robot, target, rng=np.random.default_rng(4))
        second = solve(robot, target, rng=np.random.default_rng(4))
        np.testing.assert_array_equal(first.q, second.q)
        assert first.iterations == second.iterations


# --- the benchmark command ------------------------------------------------------------------


def test_cli_bench_solve_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert bench_main(["--solve", "--robot", "ur5", "--samples", "20", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 1
    row = rows[0]
    assert row["robot"] == "ur5"
    assert row["samples"] == 20
    for key in ("success_rate", "mean_ms", "median_ms", "mean_iterations"):
        assert isinstance(row[key], float) and math.isfinite(row[key]), key
    assert 0.0 <= row["success_rate"] <= 100.0
    assert row["median_ms"] > 0.0 and row["mean_ms"] > 0.0
    assert row["mean_iterations"] >= 1.0


# --- continuous joints --------------------------------------------------------------------


def test_kinova_solves_random_targets(kinova: fik.Robot) -> None:
    rng = np.random.default_rng(21)
    solved = 0
    for _ in range(20):
        # Drawn here from rng alone, so that the targets are the same on every run.
        angles = np.array(
            [
                rng.uniform(-math.pi, math.pi)
                if joint.nq == 2
                else rng.uniform(kinova.lower_limits[joint.idx_q], kinova.upper_limits[joint.idx_q])
                for joint in kinova.model.joints[1:]
            ]
        )
        q = np.array(pin.integrate(kinova.model, pin.neutral(kinova.model), angles))
        target = kinova.transform_frame_to_world(q)
        result = solve(kinova, target)
        if result.success:
            assert pose_error(kinova, result.q, target) <= 1e-5
            assert within_limits(kinova, result.q)
            solved += 1
    assert solved >= 18


def test_cli_bench_solve_runs_the_peers_on_the_same_targets(capsys: pytest.CaptureFixture[str]) -> None:
    """TRAC-IK, RTB's C++ LM and EAIK (the 'peers' extra) on the same 20 UR5 targets: each
    row's success is by our forward kinematics, with its claim, its settings and our mean
    time over its own."""
    for module in ("pytracik", "roboticstoolbox", "eaik"):
        pytest.importorskip(module, reason="the solve peers are the 'peers' extra")
    argv = ["--solve", "--robot", "ur5", "--samples", "20", "--json"]
    assert bench_main([*argv, "--peers", "trac-ik", "--peers", "rtb-lm", "--peers", "eaik"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    peers = {peer["peer"]: peer for peer in row["peers"]}
    assert set(peers) == {"trac-ik", "rtb-lm", "eaik"}
    for name, peer in peers.items():
        assert peer["samples"] == 20 and peer["settings"]
        # each answer re-checked by our FK at 1e-5; TRAC-IK stops at a wall-clock timeout, so
        # how many it solves depends on the machine's load: that it solves some, and that what
        # it claims holds, is what does not
        if name == "trac-ik":
            assert 0.0 < peer["success_rate"] <= peer["claimed_rate"]
        else:
            assert peer["success_rate"] >= 90.0
        assert peer["our_mean_over_theirs"] > 0.0 and math.isfinite(peer["our_mean_over_theirs"])
    assert peers["eaik"]["all_branches_us"] > 0.0
    batch = row["analytic"]["batch"]  # every branch of every target in one call, against EAIK's raw batch
    assert batch["success_rate"] == 100.0 and batch["verified_by_fk"] == 100.0
    assert batch["branches_mean"] >= 1.0 and batch["ours_over_eaik"] > 0.0


def test_cli_bench_many_reports_both_worker_counts(capsys: pytest.CaptureFixture[str]) -> None:
    assert bench_main(["--many", "--robot", "ur5", "--samples", "40", "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert row["identical"] is True
    assert row["solves_per_second_1"] > 0.0 and row["solves_per_second_2"] > 0.0
    assert row["success_rate"] >= 95.0


def test_the_limits_are_held_inside_the_step_compiled_as_numpy() -> None:
    """Targets reached with two of the Panda's joints on a limit: the solve's step holds a
    joint that would cross its limit on it and solves again for the others, compiled and
    numpy alike (the same iterates, counts and outcomes). Holding converges on the face of
    the joint box: 27 of these 40 converge from the nominal seed (clamping the step instead,
    22, with 69 % more iterations)."""
    pytest.importorskip("numba", reason="the compiled seed needs numba (the 'fast' extra)")
    robot = fik.load_robot("panda")
    lower, upper = robot.lower_limits, robot.upper_limits
    rng = np.random.default_rng(5)
    first_seed = 0
    for _ in range(40):
        q = robot.random_configuration(rng)
        joints = rng.choice(robot.nq, size=2, replace=False)
        q[joints] = np.where(rng.random(2) < 0.5, lower[joints], upper[joints])
        target = robot.transform_frame_to_world(q)
        compiled = solve(robot, target, rng=np.random.default_rng(8))
        plain = solve(robot, target, compiled=False, rng=np.random.default_rng(8))
        np.testing.assert_allclose(compiled.q, plain.q, rtol=0.0, atol=1e-9)
        assert (compiled.iterations, compiled.seeds, compiled.success) == (plain.iterations, plain.seeds, plain.success)
        assert compiled.success and pose_error(robot, compiled.q, target) <= 1e-5
        assert within_limits(robot, compiled.q)
        first_seed += compiled.seeds == 1
    assert first_seed >= 25


def test_an_iteration_budget_beyond_int64_is_taken_as_the_largest(ur5) -> None:
    """``iterations_per_seed = 2**70`` (the fuzz's draw) solves as ``2**62`` would: the
    compiled seed loop counts in 64-bit integers, and a seed stops on convergence or a stall."""
    target = ur5.transform_frame_to_world(ur5.random_configuration(np.random.default_rng(5)))
    huge, largest = (solve(ur5, target, iterations_per_seed=n) for n in (2**70, 2**62))
    assert huge.success and huge.iterations == largest.iterations
    np.testing.assert_array_equal(huge.q, largest.q)
