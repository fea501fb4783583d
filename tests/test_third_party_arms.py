"""Third-party arms by URDF path, as a user with their own robot would run them: pybullet's
KUKA iiwa, xArm6, xArm6 with its gripper and Franka Panda (the ``sim`` extra ships them), and
example-robot-data's UR3 and PR2 by their file paths (no descriptor of ours). Each loads with a
well-conditioned default home, tracks a 5 cm SE3 circle around it from the command line with
no warning, and solves; the suggested end effector is the arm's tip, never a finger; a
singular start warns."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik.cli import main
from feedback_ik.conditioning import SINGULAR, conditioning
from feedback_ik.robots import robot_descriptor

pybullet_data = pytest.importorskip("pybullet_data", reason="the sim extra (pybullet) ships these URDFs")
DATA = Path(pybullet_data.getDataPath())
ERD = Path(robot_descriptor("ur5").urdf_path).parents[2]  # example-robot-data's robots/
ARMS = {
    str(DATA / "kuka_iiwa/model.urdf"): "lbr_iiwa_link_7",
    str(DATA / "xarm/xarm6_robot.urdf"): "link6",
    str(DATA / "xarm/xarm6_with_gripper.urdf"): "xarm_gripper_base_link",
    str(DATA / "franka_panda/panda.urdf"): "panda_grasptarget",
    str(ERD / "ur_description/urdf/ur3_robot.urdf"): "tool0",
    str(ERD / "pr2_description/urdf/pr2.urdf"): "l_gripper_tool_frame",
}


@pytest.mark.parametrize(("urdf", "frame"), ARMS.items(), ids=[Path(name).stem for name in ARMS])
def test_a_third_party_arm_tracks_a_circle_from_its_default_home(urdf: str, frame: str, capsys) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", fik.FeedbackIKWarning)
        assert main(["track", "--robot", urdf, "--json"]) == 0  # the suggested frame, the default home
    summary = json.loads(capsys.readouterr().out)
    assert summary["frame"] == frame
    assert summary["task"] == "pose" and summary["steps"] == 10001
    assert max(summary["position_iae"].values()) <= 1e-4
    robot = fik.load_urdf(urdf, end_effector=frame)
    assert conditioning(robot, robot.home, frame) > 10 * SINGULAR
    rng = np.random.default_rng(2)
    target = robot.transform_frame_to_world(robot.random_configuration(rng), frame)
    assert fik.solve(robot, target, frame=frame).success


def test_the_suggested_end_effector_is_the_arms_tip_not_a_finger(capsys) -> None:
    for urdf, frame in ARMS.items():
        assert main(["inspect", urdf, "--json"]) == 0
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
