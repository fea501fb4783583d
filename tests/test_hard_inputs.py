"""Hard inputs, round 2: flags that were silently reinterpreted, outputs that could destroy
output, interrupted runs, numeric types, complex values and nearly coincident waypoints."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik.cli import main
from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.plots import plot_result


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--save", "{tmp}/run.npz", "--html", "{tmp}/run.npz"], r"--save and --html both write"),
        (["--save", "{tmp}"], r"--save .* is a directory"),
        (["--save", "{tmp}/missing/run.npz"], r"the folder .*missing does not exist"),
        (["--duration", "0"], r"--duration must be a positive number of seconds, got 0\.0"),
        (["--dt=-1e-3"], r"--dt must be a positive number"),
        (["--loop"], r"--loop replays a --view run"),
        (["--log-every", "0"], r"--log-every must be a positive number of steps, got 0"),
    ],
)
def test_track_refuses_bad_flags_before_running(flags, message, tmp_path, capsys) -> None:
    arguments = [flag.replace("{tmp}", str(tmp_path)) for flag in flags]
    start = time.perf_counter()
    assert main(["track", *arguments]) == 2
    assert time.perf_counter() - start < 2.0  # refused up front, not after a 10 s run
    error = capsys.readouterr().err
    assert error.startswith("feedback-ik: error: ")
    import re

    assert re.search(message, error), error


def test_ctrl_c_ends_a_run_with_one_line_and_exit_130(tmp_path) -> None:
    # The run starts as from a terminal, with Ctrl-C's default disposition: a child inherits an
    # ignored SIGINT, and in full runs of the suite the worker running this test had come to
    # ignore it (the run then ignored every Ctrl-C; alone, the test always passed).
    process = subprocess.Popen(
        [sys.executable, "-m", "feedback_ik.cli", "track", "--robot", "talos", "--duration", "600"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    # Ctrl-C once the run is under way, and again every 5 s while it is not over, as a user would.
    time.sleep(4.0)
    for _ in range(12):
        process.send_signal(signal.SIGINT)
        try:
            _, error = process.communicate(timeout=5)
            break
        except subprocess.TimeoutExpired:
            continue
    else:
        process.kill()
        pytest.fail("the run did not stop on Ctrl-C within 60 s")
    assert process.returncode == 130
    assert error.strip().splitlines() == ["feedback-ik: interrupted"]


def test_a_failed_save_raises_a_project_error_and_leaves_no_partial_file(tmp_path) -> None:
    robot = fik.load_robot("scara")
    result = fik.FeedbackIK(robot, fik.PositionYawTask("tool")).track(
        fik.PaperTrajectory(reachable=True, duration=0.05), progress=False
    )
    good = tmp_path / "run.npz"
    result.save(good)
    before = good.read_bytes()
    with pytest.raises(InvalidParameterError, match=r"cannot write the run to /proc/self/run\.npz"):
        result.save("/proc/self/run.npz")
    result.save(good)  # rewriting goes through a temporary file, renamed over the old one
    assert good.read_bytes() == before
    assert [path.name for path in tmp_path.iterdir()] == ["run.npz"]


def test_dt_takes_any_real_number_but_not_a_boolean(ur5: fik.Robot) -> None:
    solver = fik.FeedbackIK(ur5, fik.PoseTask("tool0"), dt=np.float32(1e-3))
    assert solver.dt == pytest.approx(1e-3)
    with pytest.raises(InvalidParameterError, match=r"dt must be a positive number of seconds, got True"):
        fik.FeedbackIK(ur5, fik.PoseTask("tool0"), dt=True)


def test_complex_targets_are_refused(ur5: fik.Robot) -> None:
    controller = fik.FeedbackController(fik.FeedbackIK(ur5, fik.PositionTask("tool0")))
    with pytest.raises(InvalidParameterError, match="complex values"):
        controller.step(np.array([0.1 + 1j, 0.2, 0.3]))
    pose = ur5.transform_frame_to_world(ur5.home).homogeneous.astype(complex)
    with pytest.raises(InvalidParameterError, match="complex values"):
        fik.solve(ur5, pose)


def test_waypoints_nearly_on_top_of_each_other_are_refused() -> None:
    with pytest.raises(InvalidParameterError, match=r"waypoints 1 and 2 are [\d.e-]+ s apart"):
        fik.WaypointTrajectory([0.0, 0.5, 0.5 + 1e-15, 1.0], np.zeros((4, 3)))
    spline = fik.WaypointTrajectory([0.0, 0.5, 0.5 + 1e-6, 1.0], np.array([[0.0], [1.0], [1.0], [0.0]]))
    assert np.abs(spline.positions(np.linspace(0.0, 1.0, 101))).max() < 10.0


def test_module_entry_point_runs(tmp_path) -> None:
    """``python -m feedback_ik.cli`` is the same command (used above for the interrupt)."""
    done = subprocess.run(
        [sys.executable, "-m", "feedback_ik.cli", "robots", "--json"], capture_output=True, text=True, env=os.environ
    )
    assert done.returncode == 0 and '"talos"' in done.stdout


@pytest.mark.parametrize("dt", [1e-7, 1e-300])
def test_a_run_too_large_for_memory_is_refused_up_front(dt: float) -> None:
    solver = fik.FeedbackIK(fik.load_robot("scara"), fik.PositionYawTask("tool"), dt=dt)
    start = time.perf_counter()
    with pytest.raises(InvalidParameterError, match=r"logs need about .* GiB, more than 50% of this machine"):
        solver.track(fik.PaperTrajectory(), progress=False)
    assert time.perf_counter() - start < 1.0


def test_an_interrupted_write_leaves_the_old_file_and_no_partial_one(tmp_path) -> None:
    from feedback_ik.files import write_atomically

    good = tmp_path / "page.html"
    good.write_text("<html>good</html>", encoding="utf-8")

    def interrupted(partial):
        partial.write_text("<html>half", encoding="utf-8")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomically(good, interrupted, "HTML page")
    assert good.read_text(encoding="utf-8") == "<html>good</html>"
    assert [path.name for path in tmp_path.iterdir()] == ["page.html"]


def test_plots_and_pages_are_written_whole_and_a_bad_image_suffix_is_refused(tmp_path) -> None:
    pytest.importorskip("matplotlib", reason="the plot extra (matplotlib) draws the figures")
    robot = fik.load_robot("scara")
    result = fik.FeedbackIK(robot, fik.PositionYawTask("tool")).track(
        fik.PaperTrajectory(reachable=True, duration=0.05), progress=False
    )
    figure = tmp_path / "run.png"
    plot_result(result, figure)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    before = figure.read_bytes()
    with pytest.raises(fik.FeedbackIKError, match=r"the suffix '\.txt' is not an image format; expected one of"):
        plot_result(result, tmp_path / "run.txt")
    assert figure.read_bytes() == before
    assert sorted(path.name for path in tmp_path.iterdir()) == ["run.png"]
    code = main(["track", "--duration", "0.05", "--plot", str(tmp_path / "run.txt")])
    assert code == 2
