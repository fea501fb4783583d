"""The baselines of `feedback-ik-bench`: Pinocchio's CLIK, pink and the paper's NN."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik_bench.baselines.clik import run_clik
from feedback_ik_bench.baselines.neural import SCARA_TRAINING_BOX, run_neural, train_neural_ik
from feedback_ik_bench.cli import main as bench_main


def test_clik_tracks_the_reachable_scara_path(scara: fik.Robot) -> None:
    result = run_clik(scara, fik.PositionYawTask("tool"), fik.PaperTrajectory(reachable=True, duration=1.0))
    assert result.law == "clik (pinocchio)"
    assert result.iae[:3].max() < 1e-4
    assert np.all(result.q >= scara.lower_limits - 1e-12) and np.all(result.q <= scara.upper_limits + 1e-12)


def test_clik_tracks_a_pose_path(ur5: fik.Robot) -> None:
    result = run_clik(ur5, fik.PoseTask("tool0"), fik.se3_test_path(ur5, duration=1.0))
    assert result.position_iae.max() < 1e-5 and result.orientation_iae.max() < 1e-5


def test_pink_tracks_a_pose_path(ur5: fik.Robot) -> None:
    pytest.importorskip("pink", reason="pink is the optional 'pink' extra")
    from feedback_ik_bench.baselines.pink_peer import run_pink

    result = run_pink(ur5, fik.PoseTask("tool0"), fik.se3_test_path(ur5, duration=1.0))
    assert result.position_iae.max() < 1e-5
    assert np.all(result.q >= ur5.lower_limits - 1e-9) and np.all(result.q <= ur5.upper_limits + 1e-9)


def test_nn_baseline_trains_and_tracks_roughly(scara: fik.Robot) -> None:
    """A small budget still learns the map near the trajectory, open loop, within cm."""
    pytest.importorskip("sklearn", reason="the NN baseline is the optional 'nn' extra")
    task = fik.PositionYawTask("tool")
    network = train_neural_ik(scara, task, SCARA_TRAINING_BOX, samples=3_000, epochs=60)
    result = run_neural(scara, task, fik.PaperTrajectory(reachable=True, duration=1.0), network)
    assert np.all(np.isfinite(result.e))
    assert result.max_error[:3].max() < 0.1


def test_pd_smc_beats_the_nn_baseline_on_every_axis(scara: fik.Robot) -> None:
    """The paper's claim (Table 2), measured: PD+SMC's IAE is below the NN's on x, y and z."""
    pytest.importorskip("sklearn", reason="the NN baseline is the optional 'nn' extra")
    task = fik.PositionYawTask("tool")
    network = train_neural_ik(scara, task, SCARA_TRAINING_BOX, samples=3_000, epochs=60)
    for reachable in (True, False):
        trajectory = fik.PaperTrajectory(reachable=reachable, duration=3.0)
        ours = fik.FeedbackIK(scara, task).track(trajectory)
        theirs = run_neural(scara, task, trajectory, network)
        assert np.all(ours.iae[:3] < theirs.iae[:3]), (reachable, ours.iae, theirs.iae)


def test_bench_quick_prints_one_table(capsys: pytest.CaptureFixture[str]) -> None:
    """`feedback-ik-bench --quick --json`: every method on every default case."""
    assert bench_main(["--quick", "--json"]) == 0
    table = json.loads(capsys.readouterr().out)
    cases = {(row["robot"], row["trajectory"]) for row in table["rows"]}
    assert cases == {("scara", "paper"), ("scara", "paper-reachable"), ("ur5", "circle"), ("panda", "circle")}
    methods = {row["method"] for row in table["rows"]}
    assert {"feedback-ik pd-smc + jt (paper)", "clik (pinocchio)"} <= methods
    for row in table["rows"]:
        assert row["us_per_step"] > 0.0
        assert all(np.isfinite(v) for v in row["iae_position"].values())
    assert bench_main(["--quick", "--markdown", "--no-nn", "--no-pink"]) == 0
    assert capsys.readouterr().out.startswith("| robot |")


def test_the_closed_chain_peer_runs_on_the_same_targets_and_is_judged_by_our_fk(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """`feedback-ik-bench --closed-chains`: toolbox-parallel-robots (the 'peers' extra) and our
    solve on the same Delta targets; both judged by our FK (position and loops). Ours solves
    every target to 1e-8 m with its loops within 1e-10 m; the toolbox's SLSQP defaults stop
    short of that (its answers reach about 1e-3 m)."""
    if importlib.util.find_spec("toolbox_parallel_robots") is None:  # its package __init__ needs pinocchio.casadi
        pytest.skip("toolbox-parallel-robots is the optional 'peers' extra")
    assert bench_main(["--closed-chains", "--samples", "6", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    ours = figures["rows"]["feedback-ik (tolerance 1e-9)"]
    peer = figures["rows"]["toolbox-parallel-robots (SciPy SLSQP)"]
    assert ours["success_strict"] == 100.0 and ours["max_error"] <= 1e-8 and ours["max_loop_residual"] <= 1e-10
    assert np.isfinite(peer["max_error"]) and peer["max_error"] > ours["max_error"]
    assert peer["success_strict"] <= ours["success_strict"]
