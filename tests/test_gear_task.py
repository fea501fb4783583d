"""``GearTask``: two joints coupled by a ratio, soft, below a task that needs the robot."""

from __future__ import annotations

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik.exceptions import FeedbackIKError, InvalidParameterError
from feedback_ik.standard_paths import se3_test_path
from feedback_ik.tasks import GearTask, make_task
from feedback_ik.trajectories import PoseCoordinatesTrajectory


@pytest.fixture(scope="module")
def panda() -> fik.Robot:
    return fik.load_robot("panda")


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_a_gear_couples_two_joints_below_the_hands_task(panda: fik.Robot, compiled: bool) -> None:
    """The Panda's hand on its circle (position, 3 of 7 joints' worth) and, below it,
    ``q3 = -q1 + 0.2``: free, the run leaves ``q1 + q3`` at 0.08; geared, at 0.2 to 1e-5 after
    0.2 s and to 1e-6 after 1 s, while the hand's error is what it was."""
    hand = fik.PositionTask(panda.end_effector)
    path = {hand: PoseCoordinatesTrajectory(se3_test_path(panda, duration=3.0))}
    gear = GearTask("panda_joint1", "panda_joint3", ratio=-1.0, offset=0.2, priority=1)
    free = fik.FeedbackIK(panda, [hand], compiled=compiled).track(path, progress=False)
    run = fik.FeedbackIK(panda, [hand, gear], compiled=compiled).track(path, progress=False)
    coupled = run.q[:, 2] + run.q[:, 0]
    assert abs((free.q[:, 2] + free.q[:, 0])[-1] - 0.2) > 0.05
    assert np.abs(coupled[run.t >= 0.2] - 0.2).max() <= 1e-5
    assert np.abs(coupled[run.t >= 1.0] - 0.2).max() <= 1e-6
    assert run.position_iae.max() <= 1e-5
    assert run.task_report()["gear:panda_joint3"]["residual"] <= 1e-6


def test_the_compiled_and_numpy_steps_agree_on_a_gear(panda: fik.Robot) -> None:
    hand = fik.PositionTask(panda.end_effector)
    path = {hand: PoseCoordinatesTrajectory(se3_test_path(panda, duration=0.5))}
    gear = GearTask("panda_joint1", "panda_joint3", ratio=-1.0, offset=0.2, priority=1)
    runs = [fik.FeedbackIK(panda, [hand, gear], compiled=c).track(path, progress=False) for c in (True, False)]
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=1e-10)


def test_a_gear_refuses_what_it_cannot_couple_by_name(panda: fik.Robot) -> None:
    with pytest.raises(InvalidParameterError, match="couples 'panda_joint1' to itself"):
        GearTask("panda_joint1", "panda_joint1")
    with pytest.raises(InvalidParameterError, match="GearTask ratio"):
        GearTask("panda_joint1", "panda_joint2", ratio=float("nan"))
    with pytest.raises(FeedbackIKError, match="knee"):
        fik.FeedbackIK(panda, [GearTask("panda_joint1", "knee")])
    assert isinstance(make_task("gear", primary="panda_joint1", follower="panda_joint2"), GearTask)


def test_a_gear_runs_from_a_stack_file(tmp_path, capsys) -> None:
    import json

    from feedback_ik.cli import main

    stack = tmp_path / "stack.toml"
    stack.write_text(
        '[[stack]]\nkind = "position"\nframe = "panda_hand_tcp"\npriority = 0\npath = "circle"\n\n'
        '[[stack]]\nkind = "gear"\nprimary = "panda_joint1"\nfollower = "panda_joint3"\nratio = -1.0\n'
        "offset = 0.2\npriority = 1\n",
        encoding="utf-8",
    )
    assert main(["track", "--robot", "panda", "--stack", str(stack), "--duration", "1", "--json"]) == 0
    tasks = json.loads(capsys.readouterr().out)["tasks"]
    assert tasks["gear:panda_joint3"]["residual"] <= 1e-6 and tasks["position:panda_hand_tcp"]["max"] <= 1e-4
    stack.write_text('[[stack]]\nkind = "gear"\npriority = 1\n', encoding="utf-8")
    assert main(["track", "--robot", "panda", "--stack", str(stack), "--duration", "1"]) == 2
    assert "a gear entry needs primary = and follower =" in capsys.readouterr().err
