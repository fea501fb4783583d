"""Tracking results (saving, metrics, reach analysis) and the ``feedback-ik`` command line."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess

import numpy as np
import pytest

from feedback_ik import FeedbackIK, PaperTrajectory, PositionYawTask
from feedback_ik.cli import main
from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.results import TrackingResult

ARRAYS = ("t", "q", "x", "x_d", "e")
SUMMARY_KEYS = {"robot", "trajectory", "law", "map", "dt", "steps", "iae", "rms", "max", "out_of_reach", "us_per_step"}


@pytest.fixture(scope="module")
def short_run(scara) -> TrackingResult:
    solver = FeedbackIK(scara, PositionYawTask("tool"), dt=1e-3)
    return solver.track(PaperTrajectory(reachable=True, duration=0.5))


@pytest.fixture(scope="module")
def literal_run(scara) -> TrackingResult:
    solver = FeedbackIK(scara, PositionYawTask("tool"), dt=1e-3)
    return solver.track(PaperTrajectory(duration=10.0))


# -- the result --------------------------------------------------------------------------------


def test_result_shapes(short_run, scara):
    assert short_run.steps == 501
    assert short_run.t.shape == (501,)
    assert short_run.q.shape == (501, scara.nq)
    assert short_run.x.shape == short_run.x_d.shape == (501, 4)
    assert short_run.e.shape == (501, 4)
    assert short_run.position.shape == short_run.position_d.shape == (501, 3)
    np.testing.assert_allclose(short_run.t, np.arange(501) * 1e-3)


def test_result_error_is_target_minus_coordinates(short_run):
    np.testing.assert_allclose(short_run.e[:, :3], short_run.x_d[:, :3] - short_run.x[:, :3], atol=1e-12)


def test_result_records_what_was_run(short_run):
    assert (short_run.robot, short_run.task, short_run.law, short_run.joint_map) == (
        "scara",
        "position_yaw",
        "pd-smc",
        "jt",
    )
    assert short_run.trajectory == "paper-reachable"
    assert short_run.dt == 1e-3


def test_result_joint_trajectory_stays_within_limits(short_run, scara):
    assert np.all(short_run.q >= scara.lower_limits)
    assert np.all(short_run.q <= scara.upper_limits)


def test_result_metrics_match_their_definitions(short_run):
    np.testing.assert_allclose(short_run.rms, np.sqrt(np.mean(short_run.e**2, axis=0)), rtol=1e-12)
    np.testing.assert_array_equal(short_run.max_error, np.abs(short_run.e).max(axis=0))
    np.testing.assert_allclose(short_run.iae, np.trapezoid(np.abs(short_run.e), short_run.t, axis=0), rtol=1e-12)


def test_npz_round_trip(short_run, tmp_path):
    path = short_run.save(tmp_path / "run.npz")
    assert path.is_file()
    with np.load(path) as saved:
        for name in ARRAYS:
            np.testing.assert_array_equal(saved[name], getattr(short_run, name))
        summary = json.loads(str(saved["summary"]))
        iae = np.trapezoid(np.abs(saved["e"]), saved["t"], axis=0)
    np.testing.assert_allclose(short_run.iae, iae, rtol=1e-12, atol=0.0)
    assert summary["robot"] == "scara"
    assert summary["steps"] == 501
    assert list(summary["iae"].values()) == pytest.approx(iae.tolist(), rel=1e-12)


def test_csv_round_trip(short_run, tmp_path):
    path = short_run.save(tmp_path / "run.csv")
    with path.open(encoding="utf-8") as stream:
        header = next(csv.reader(stream))
    assert header == ["t", "q0", "q1", "q2", "q3", "x0", "x1", "x2", "x3", "x_d0", "x_d1", "x_d2", "x_d3"] + [
        f"e{i}" for i in range(4)
    ]
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert table.shape == (501, len(header))
    columns = {name: [i for i, label in enumerate(header) if label.rstrip("0123456789") == name] for name in ARRAYS}
    for name in ARRAYS:
        saved = table[:, columns[name]]
        np.testing.assert_array_equal(saved.reshape(getattr(short_run, name).shape), getattr(short_run, name))
    e, t = table[:, columns["e"]], table[:, 0]
    np.testing.assert_allclose(short_run.iae, np.trapezoid(np.abs(e), t, axis=0), rtol=1e-12, atol=0.0)


def test_save_rejects_unknown_suffix(short_run, tmp_path):
    with pytest.raises(InvalidParameterError, match=r"expected a \.npz or \.csv file name"):
        short_run.save(tmp_path / "run.txt")


def test_summary_is_json_ready(short_run):
    summary = short_run.summary()
    assert set(summary) >= SUMMARY_KEYS
    assert summary["axes"] == ["x", "y", "z", "yaw"]
    json.dumps(summary)


def test_reachable_run_is_never_out_of_reach(short_run):
    assert short_run.out_of_reach == []
    # The reachable path touches |p_xy| = 2 exactly: distances are zero up to rounding.
    assert short_run.reach_lower_bound <= 1e-12
    assert short_run.reach_distance.max() <= 1e-12


def test_literal_run_out_of_reach_intervals(literal_run):
    intervals = literal_run.out_of_reach
    assert len(intervals) == 2
    np.testing.assert_allclose(intervals, [[0.0, 0.966], [5.276, 7.249]], atol=2e-3)


def test_literal_run_reach_lower_bound(literal_run):
    """No method can beat ``int ||p_d - proj(p_d)|| dt``; the run's position IAE respects it."""
    bound = literal_run.reach_lower_bound
    assert bound > 0.0
    position_error = np.trapezoid(np.linalg.norm(literal_run.e[:, :3], axis=1), literal_run.t)
    assert position_error >= bound - 1e-9
    assert float(literal_run.iae[:3].sum()) >= bound - 1e-9
    assert literal_run.reach_distance.max() == pytest.approx(0.059, abs=1e-3)


# -- the command line --------------------------------------------------------------------------


def test_cli_track_json(capsys):
    assert main(["track", "--json", "--duration", "1"]) == 0
    captured = capsys.readouterr()
    lines = captured.out.strip().splitlines()
    assert len(lines) == 1
    summary = json.loads(lines[0])
    assert isinstance(summary, dict)
    assert set(summary) >= SUMMARY_KEYS
    assert summary["robot"] == "scara"
    assert summary["trajectory"] == "paper"
    assert summary["law"] == "pd-smc"
    assert summary["map"] == "jt"
    assert summary["dt"] == 1e-3
    assert summary["steps"] == 1001
    assert set(summary["iae"]) == {"x", "y", "z", "yaw"}
    assert summary["out_of_reach"] == [pytest.approx([0.0, 0.966], abs=2e-3)]
    assert summary["us_per_step"] > 0.0
    assert summary["reachable_variant"]["trajectory"] == "paper-reachable"
    assert summary["reachable_variant"]["out_of_reach"] == []


def test_cli_track_text_report(capsys):
    assert main(["track", "--duration", "1"]) == 0
    out = capsys.readouterr().out
    assert "Table 2" in out
    assert "Err_x" in out
    assert "[0.000, 0.966]" in out


def test_cli_track_pose_task_on_ur5(capsys):
    assert main(["track", "--robot", "ur5", "--json", "--duration", "0.1"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert (summary["robot"], summary["task"], summary["trajectory"]) == ("ur5", "pose", "circle")
    assert len(summary["iae"]) == 6


@pytest.mark.parametrize(("task", "axes"), [("position", 3), ("position_yaw", 4)])
def test_cli_track_position_tasks_on_ur5_default_to_its_circle(task, axes, capsys):
    """The paper's path is the SCARA's (and out of the UR5's reach); other robots track the
    position (and yaw) of their own test circle."""
    assert main(["track", "--robot", "ur5", "--task", task, "--json", "--duration", "0.5"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert (summary["robot"], summary["task"], summary["trajectory"]) == ("ur5", task, "circle")
    assert len(summary["iae"]) == axes
    assert max(summary["iae"].values()) < 1e-5


def test_cli_track_save(tmp_path, capsys):
    path = tmp_path / "cli.npz"
    assert main(["track", "--json", "--duration", "0.2", "--save", str(path)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["saved"] == str(path)
    with np.load(path) as saved:
        assert saved["t"].shape == (201,)


def test_cli_unknown_robot(capsys):
    assert main(["track", "--robot", "nope"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "unknown robot 'nope'" in captured.err
    for name in ("scara", "ur5", "panda"):
        assert name in captured.err


def test_cli_negative_dt(capsys):
    assert main(["track", "--dt", "-1"]) == 2
    assert "dt must be a positive number of seconds" in capsys.readouterr().err


def test_cli_pose_task_with_paper_trajectory(capsys):
    assert main(["track", "--task", "pose", "--trajectory", "paper"]) == 2
    assert "use --task position or position_yaw" in capsys.readouterr().err


def test_cli_rejects_unknown_law(capsys):
    with pytest.raises(SystemExit) as excinfo:
        main(["track", "--law", "lqr"])
    assert excinfo.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_cli_robots_json(capsys):
    assert main(["robots", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    dof = {row["name"]: row["dof"] for row in rows}
    assert {"scara": 4, "ur5": 6, "panda": 7}.items() <= dof.items()


def test_cli_robots_text(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in ("scara", "ur5", "panda"):
        assert name in out


def test_console_script_help():
    executable = shutil.which("feedback-ik")
    assert executable is not None, "the feedback-ik console script is not installed"
    completed = subprocess.run([executable, "track", "--help"], capture_output=True, text=True, timeout=60, check=False)
    assert completed.returncode == 0, completed.stderr
    assert "--robot" in completed.stdout
    assert "--duration" in completed.stdout
