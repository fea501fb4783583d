"""Third-party arms by URDF path, as a user with their own robot would run them: pybullet's
KUKA iiwa, xArm6 and Franka Panda (the ``sim`` extra ships them). Each loads with a
well-conditioned default home, tracks a 5 cm SE3 circle around it from the command line with
no warning, and solves; a singular start warns."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik.cli import main
from feedback_ik.conditioning import SINGULAR, conditioning

pybullet_data = pytest.importorskip("pybullet_data", reason="the sim extra (pybullet) ships these URDFs")
DATA = Path(pybullet_data.getDataPath())
ARMS = {
    "kuka_iiwa/model.urdf": "lbr_iiwa_link_7",
    "xarm/xarm6_robot.urdf": "link6",
    "franka_panda/panda.urdf": "panda_grasptarget",
}


@pytest.mark.parametrize(("path", "frame"), ARMS.items(), ids=[name.split("/")[0] for name in ARMS])
def test_a_third_party_arm_tracks_a_circle_from_its_default_home(path: str, frame: str, capsys) -> None:
    urdf = str(DATA / path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", fik.FeedbackIKWarning)
        assert main(["track", "--robot", urdf, "--frame", frame, "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["task"] == "pose" and summary["steps"] == 10001
    assert max(summary["position_iae"].values()) <= 1e-4
    robot = fik.load_urdf(urdf, end_effector=frame)
    assert conditioning(robot, robot.home, frame) > 10 * SINGULAR
    rng = np.random.default_rng(2)
    target = robot.transform_frame_to_world(robot.random_configuration(rng), frame)
    assert fik.solve(robot, target, frame=frame).success


def test_the_suggested_end_effector_is_the_arms_tip_not_a_finger(capsys) -> None:
    for path, frame in ARMS.items():
        assert main(["inspect", str(DATA / path), "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["end_effector"] == frame


def test_a_run_from_a_singular_start_warns() -> None:
    robot = fik.load_urdf(DATA / "kuka_iiwa/model.urdf", home=np.zeros(7))  # straight up: singular
    assert conditioning(robot, robot.home) < 1e-12
    path = fik.se3_test_path(robot, duration=0.2)
    with pytest.warns(fik.FeedbackIKWarning, match=r"the run starts at a singular configuration of 'lbr_iiwa_link_7'"):
        fik.FeedbackIK(robot, fik.PoseTask("lbr_iiwa_link_7")).track(path, progress=False)


def test_a_run_through_a_singularity_warns() -> None:
    """The SCARA's literal paper trajectory stretches the elbow straight (theta2 = 0) twice."""
    robot = fik.load_robot("scara")
    with pytest.warns(fik.FeedbackIKWarning, match=r"passes close to a singular configuration of 'tool' at t = "):
        fik.FeedbackIK(robot, fik.PositionYawTask("tool")).track(fik.PaperTrajectory(), progress=False)
