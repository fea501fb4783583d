"""MuJoCo MJCF models through Pinocchio's MJCF parser: a UR5 written the MuJoCo Menagerie's way
(default classes, degrees, euler frames, a tool site, a home keyframe) against the URDF UR5 as
the oracle, a third-party MJCF arm (the gym pusher that PyBullet ships), and what the parser
leaves out said in a warning."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pybullet_data
import pytest

import feedback_ik as fik
from feedback_ik.cli import main
from feedback_ik.exceptions import FeedbackIKWarning, URDFError
from feedback_ik.standard_paths import se3_test_path

UR5_MJCF = Path(__file__).resolve().parent / "data" / "ur5_mjcf.xml"
PUSHER = Path(pybullet_data.getDataPath()) / "mjcf" / "pusher.xml"


@pytest.fixture(scope="module")
def ur5_mjcf() -> fik.Robot:
    return fik.load_urdf(UR5_MJCF)


def test_an_mjcf_arm_has_the_kinematics_of_its_urdf(ur5_mjcf: fik.Robot) -> None:
    """Degrees, euler angles, default classes and a site: every tool pose equals the URDF UR5's
    (whose pi/2 is written to 11 digits) at 50 random configurations."""
    urdf = fik.load_robot("ur5")
    assert ur5_mjcf.joint_names == urdf.joint_names
    np.testing.assert_allclose(ur5_mjcf.model.upperPositionLimit, [2 * np.pi] * 2 + [np.pi] + [2 * np.pi] * 3)
    rng = np.random.default_rng(6)
    for _ in range(50):
        q = ur5_mjcf.random_configuration(rng)
        for frame in ("tool0", "wrist_3_link", "forearm_link"):
            np.testing.assert_allclose(
                ur5_mjcf.transform_frame_to_world(q, frame).homogeneous,
                urdf.transform_frame_to_world(q, frame).homogeneous,
                atol=1e-9,
            )


def test_an_mjcf_arms_defaults_are_its_site_and_its_home_keyframe(ur5_mjcf: fik.Robot) -> None:
    assert ur5_mjcf.name == "ur5_mjcf" and ur5_mjcf.end_effector == "tool0"  # a site, not the last body
    np.testing.assert_array_equal(ur5_mjcf.home, [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
    assert ur5_mjcf.default_task == "pose"
    assert ur5_mjcf.visual_model().ngeoms == 4 and ur5_mjcf.collision_model().ngeoms == 3


def test_an_mjcf_arm_tracks_the_test_circle(ur5_mjcf: fik.Robot) -> None:
    run = fik.FeedbackIK(ur5_mjcf, fik.PoseTask("tool0")).track(se3_test_path(ur5_mjcf, duration=2.0), progress=False)
    assert run.position_iae.max() <= 1e-5 and run.iae.max() <= 1e-5
    # The answer checked by forward kinematics of the URDF UR5, not the MJCF's own.
    urdf = fik.load_robot("ur5")
    path = se3_test_path(ur5_mjcf, duration=2.0)
    for k in range(0, len(run.t), 250):
        reached = urdf.transform_frame_to_world(run.q[k], "tool0")
        assert np.linalg.norm(reached.translation - path.poses(run.t[k : k + 1])[0].translation) <= 1e-5


def test_an_mjcf_path_runs_from_the_command_line(capsys) -> None:
    code = main(["track", "--robot", str(UR5_MJCF), "--duration", "1", "--json"])
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert code == 0 and "Warning" not in captured.err, captured.err
    assert summary["frame"] == "tool0" and summary["task"] == "pose"
    assert max(summary["position_iae"].values()) <= 1e-5


def test_a_third_party_mjcf_arm_loads_with_every_body_of_its_file_and_tracks() -> None:
    """The gym pusher's 7-DOF arm, and the object and target its file places beside it:
    Pinocchio's parser builds the first body under <worldbody> only, so every top-level body
    is put under one fixed body and the whole file is in the model (their slide joints as
    Pinocchio's composite joints)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", FeedbackIKWarning)  # nothing left out to warn about
        pusher = fik.load_urdf(PUSHER)
    assert pusher.nq == 11 and {"object", "target", "shoulder_pan_link"} <= set(pusher.frame_names)
    run = fik.FeedbackIK(pusher, fik.PoseTask(pusher.end_effector)).track(
        se3_test_path(pusher, duration=2.0), progress=False
    )
    assert run.position_iae.max() <= 1e-5


def test_an_mjcf_closed_chain_keeps_its_connect_as_a_loop_closure() -> None:
    """A four-bar written as MJCF, its two branches top-level bodies and its loop an equality
    <connect>: the model holds both branches, the connect is a loop closure of the robot, and
    with the crank turned 60 degrees the rocker is where the linkage's closed form puts it."""
    import math

    from test_loop_closure import closed_configuration

    from feedback_ik.assembly import loop_residual
    from feedback_ik.trajectories import WaypointTrajectory

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackIKWarning)
        robot = fik.load_urdf(
            Path(__file__).resolve().parent / "data" / "four_bar_mjcf.xml", end_effector="coupler_tip"
        )
    assert robot.loops == (("feedback_ik_connect0_a", "feedback_ik_connect0_b", "ball"),)
    assert loop_residual(robot, robot.home) <= 1e-12
    crank = fik.JointTask(joints=["crank_joint"])
    times = np.linspace(0.0, 1.0, 11)
    path = WaypointTrajectory(times, np.array([[math.radians(60) * t, 0.0, 0.0] for t in times]))
    run = fik.FeedbackIK(robot, [crank], posture=None).track({crank: path}, progress=False)
    zero = closed_configuration(math.pi / 2)
    rocker = np.array([closed_configuration(math.pi / 2 + q[0])[2] - zero[2] for q in run.q])
    assert np.abs(run.q[:, 2] - rocker).max() <= 1e-6 and max(loop_residual(robot, q) for q in run.q) <= 1e-7


def test_mjcf_text_loads_as_a_file_does() -> None:
    from_text = fik.load_urdf(UR5_MJCF.read_text(encoding="utf-8"))
    assert from_text.joint_names == fik.load_urdf(UR5_MJCF).joint_names and from_text.end_effector == "tool0"


def test_mjcf_equality_constraints_that_are_not_closures_are_named_as_not_enforced() -> None:
    coupling = '<joint name="couple" joint1="elbow_joint" joint2="wrist_1_joint"/>'
    text = UR5_MJCF.read_text(encoding="utf-8").replace("<actuator>", f"<equality>{coupling}</equality><actuator>")
    with pytest.warns(FeedbackIKWarning, match=r"<equality> constraints \(joint couple\) are not enforced"):
        fik.load_urdf(text)


def test_a_floating_base_is_added_under_an_mjcf_arm() -> None:
    robot = fik.load_urdf(UR5_MJCF, floating_base=True)
    assert (robot.nq, robot.nv) == (13, 12) and robot.model.names[1] == "root_joint"
    fixed = fik.load_urdf(UR5_MJCF)
    q = np.concatenate([[0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0], fixed.home])
    expected = fixed.transform_frame_to_world(fixed.home, "tool0").homogeneous
    expected[:3, 3] += [0.1, 0.2, 0.3]
    np.testing.assert_allclose(robot.transform_frame_to_world(q, "tool0").homogeneous, expected, atol=1e-12)
    free = re.sub(
        "<keyframe>.*</keyframe>",
        "",
        UR5_MJCF.read_text(encoding="utf-8").replace(
            'childclass="ur5">', 'childclass="ur5"><freejoint name="base_free"/>'
        ),
        flags=re.S,
    )
    with pytest.raises(URDFError, match=r"free joint \('base_free'\) already.*load it without floating_base"):
        fik.load_urdf(free, floating_base=True)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda text: text.replace("<worldbody>", "<nothing>").replace("</worldbody>", "</nothing>"), "no <worldbody>"),
        (lambda text: text.replace("</mujoco>", ""), "not valid XML"),
        (lambda text: text.replace('qpos="0 -1.5708', 'qpos="-1.5708'), "Keyframe size does not match.*per joint"),
        (
            lambda text: re.sub(r"<body name=\"shoulder_link\".*</keyframe>", "</body></worldbody>", text, flags=re.S),
            "moves no joint",
        ),
    ],
    ids=["no-worldbody", "malformed", "short-keyframe", "no-joint"],
)
def test_a_bad_mjcf_is_refused_by_name(edit, message: str) -> None:
    text = edit(UR5_MJCF.read_text(encoding="utf-8"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackIKWarning)
        with pytest.raises(URDFError, match=message):
            fik.load_urdf(text)
