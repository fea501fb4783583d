"""``feedback-ik precompile``: every workload runs, and a bad job count is refused by name."""

from __future__ import annotations

from pathlib import Path

import pytest

from feedback_ik import _compiled
from feedback_ik.cli import main
from feedback_ik.precompile import WORKLOADS, precompile


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="numba (the fast extra) is not installed: nothing to compile")
def test_precompile_runs_every_workload() -> None:
    seconds = precompile(jobs=1)
    assert set(seconds) == set(WORKLOADS)
    assert all(value >= 0.0 for value in seconds.values())


def test_a_job_count_below_one_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["precompile", "--jobs", "0"]) == 2
    assert "jobs" in capsys.readouterr().err


_FIRST_RUNS = """
import contextlib, io, sys
from numba.core.registry import CPUDispatcher
from feedback_ik import _compiled, _compiled_checks, _compiled_kinematics, _compiled_run, _compiled_stack
from feedback_ik.cli import main

for robot in sys.argv[1:]:
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["track", "--robot", robot, "--duration", "0.1"]) == 0, robot
import feedback_ik as fik  # the online ticks: a pose task under both laws, and a position task

panda = fik.load_robot("panda")
path = fik.se3_test_path(panda, duration=0.01)
poses = path.poses(path.sample_times(1e-3))
for law, joint_map in ((fik.PDSMCLaw(), fik.JacobianTranspose()), (fik.ProportionalLaw(), fik.DampedLeastSquares())):
    controller = fik.FeedbackController(fik.FeedbackIK(panda, fik.PoseTask(panda.end_effector), law, joint_map))
    for now, following in zip(poses, poses[1:]):
        controller.step(now, following)
controller = fik.FeedbackController(fik.FeedbackIK(panda, fik.PositionTask(panda.end_effector)))
controller.step(panda.transform_frame_to_world(panda.home).translation.copy())
for module in (_compiled, _compiled_checks, _compiled_kinematics, _compiled_run, _compiled_stack):
    for name, value in vars(module).items():
        if isinstance(value, CPUDispatcher) and sum(value.stats.cache_misses.values()):
            print("compiled", module.__name__, name, [str(s) for s in value.stats.cache_misses])
"""


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="numba (the fast extra) is not installed: nothing to compile")
def test_a_first_run_after_precompile_compiles_nothing(tmp_path) -> None:
    """After ``feedback-ik precompile``, the first ``feedback-ik track`` in a new process on
    the Panda (posture on, nv = 7), Talos (its whole-body stack) and a 7-DOF URDF given by
    path, and the Panda's first online ticks (pose and position tasks, each law), find every
    signature they call in numba's cache: numba compiles nothing."""
    import subprocess
    import sys

    pybullet_data = pytest.importorskip("pybullet_data", reason="the sim extra (pybullet) ships the iiwa's URDF")
    iiwa = Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
    subprocess.run(
        [sys.executable, "-m", "feedback_ik.cli", "precompile", "--jobs", "1"], check=True, capture_output=True
    )
    script = tmp_path / "first_runs.py"
    script.write_text(_FIRST_RUNS)
    done = subprocess.run(
        [sys.executable, str(script), "panda", "talos", str(iiwa)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "compiled" not in done.stdout, done.stdout
