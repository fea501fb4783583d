"""Reach models claim only what they prove: a ball from the chain's link lengths holds every
configuration, and a moving base or an unbounded joint gives no model and no bound."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.robot import reach_ball

ARMS = ("ur5", "panda", "baxter", "allegro", "scara")


def random_configurations(robot: fik.Robot, count: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Configurations within the limits, with every revolute joint anywhere in [-pi, pi]
    beyond them too (the ball ignores rotation limits, so it must hold there as well)."""
    model = robot.model
    out = []
    for _ in range(count):
        q = robot.random_configuration(rng)
        for joint in model.joints[1:]:
            if joint.shortname() in ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"):
                q[joint.idx_q] = rng.uniform(-np.pi, np.pi)
        out.append(q)
    return out


@pytest.mark.parametrize("name", ARMS)
def test_every_frame_of_a_fixed_base_robot_stays_in_its_ball(name: str) -> None:
    robot = fik.load_robot(name)
    model, data = robot.model, robot.model.createData()
    frames = [frame.name for frame in model.frames if frame.parentJoint > 0]
    balls = {frame: reach_ball(robot, frame) for frame in frames}
    worst = -np.inf
    for q in random_configurations(robot, 300, np.random.default_rng(3)):
        pin.framesForwardKinematics(model, data, q)
        for frame, ball in balls.items():
            position = data.oMf[model.getFrameId(frame)].translation
            worst = max(worst, float(np.linalg.norm(position - ball.center)) - ball.radius)
    assert worst <= 1e-12


def test_a_planar_two_link_arm_has_its_exact_reach() -> None:
    """Links of 0.4 and 0.3 m about parallel axes: the ball is the true reach, 0.7 m."""
    xml = """<robot name="two">
      <link name="base"/><link name="l1"/><link name="l2"/><link name="tip"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.2"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="t" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
    </robot>"""
    robot = fik.load_urdf(xml, end_effector="tip")
    ball = reach_ball(robot, "tip")
    assert ball.center == (0.0, 0.0, 0.2)
    assert ball.radius == pytest.approx(0.7, abs=1e-15)
    position = robot.transform_frame_to_world(np.zeros(2), "tip").translation
    assert np.linalg.norm(position - ball.center) == pytest.approx(ball.radius, abs=1e-15)


def test_a_prismatic_joint_adds_its_travel_and_an_unbounded_one_gives_no_model() -> None:
    xml = """<robot name="slide">
      <link name="base"/><link name="carriage"/><link name="tip"/>
      <joint name="rail" type="prismatic"><parent link="base"/><child link="carriage"/>
        <axis xyz="1 0 0"/><limit lower="-0.2" upper="0.5" effort="1" velocity="1"/></joint>
      <joint name="t" type="fixed"><parent link="carriage"/><child link="tip"/><origin xyz="0 0.1 0"/></joint>
    </robot>"""
    robot = fik.load_urdf(xml, end_effector="tip")
    assert reach_ball(robot, "tip").radius == pytest.approx(0.6, abs=1e-15)
    gantry = xml.replace('lower="-0.2" upper="0.5"', 'lower="-1e400" upper="1e400"')
    with pytest.raises(fik.FeedbackIKError):
        fik.load_urdf(gantry)  # an infinite limit is refused at load


def test_a_floating_base_run_claims_no_reach_bound() -> None:
    """A free-flyer robot tracked to 1e-15 was reported out of reach with a lower bound of
    1.48 m s, from a ball sampled over random base positions."""
    robot = fik.load_urdf(fik.robots.robot_descriptor("ur5").urdf_path, end_effector="tool0", floating_base=True)
    workspace, reason = robot.reach_model()
    assert workspace is None and "root_joint" in reason and "moving base" in reason
    start = robot.transform_frame_to_world(robot.home).translation
    path = fik.WaypointTrajectory([0.0, 0.5], [start, start + np.array([2.0, 0.0, 0.0])], boundary="clamped")
    result = fik.FeedbackIK(robot, fik.PositionTask("tool0"), posture=None).track(path, progress=False)
    assert np.abs(result.e).max() < 1e-4
    summary = result.summary()
    assert summary["out_of_reach"] is None and summary["reach_lower_bound"] is None
    assert "no proven reach model" in summary["reach_model"]


def test_a_frame_other_than_the_end_effector_gets_its_own_chain() -> None:
    robot = fik.load_robot("ur5")
    elbow = reach_ball(robot, "forearm_link")
    tool = reach_ball(robot, robot.end_effector)
    assert elbow.radius < tool.radius
    result = fik.FeedbackIK(robot, fik.PositionTask("forearm_link")).track(
        fik.WaypointTrajectory(
            [0.0, 0.2],
            [robot.transform_frame_to_world(robot.home, "forearm_link").translation + np.array([5.0, 0.0, 0.0])] * 2,
        ),
        progress=False,
    )
    assert result.workspace == elbow
    assert result.out_of_reach == [(0.0, 0.2)] and result.reach_lower_bound > 0.0


def test_a_stack_claims_no_reach_bound() -> None:
    robot = fik.load_robot("talos")
    tasks, paths = fik.standard_paths.default_stack(robot, duration=0.05)
    result = fik.FeedbackIK(robot, tasks).track(paths, progress=False)
    assert result.reach_lower_bound is None and "several tasks" in result.reach_note


@pytest.mark.parametrize("name", ["ur5", "panda", "baxter", "kinova"])
def test_the_ball_of_an_all_revolute_arm_is_tight(name: str) -> None:
    """Sliding each joint's point along its axis makes the bound nearly the true reach: the
    farthest of 3,000 random configurations is within 1 % of the radius, and never beyond."""
    robot = fik.load_robot(name)
    ball = reach_ball(robot, robot.end_effector)
    rng = np.random.default_rng(0)
    farthest = max(
        float(np.linalg.norm(robot.transform_frame_to_world(robot.random_configuration(rng)).translation - ball.center))
        for _ in range(3000)
    )
    assert farthest <= ball.radius + 1e-12
    assert farthest >= 0.99 * ball.radius


def test_a_pose_target_twenty_centimetres_out_of_reach_is_flagged() -> None:
    robot = fik.load_robot("ur5")
    ball = reach_ball(robot, robot.end_effector)
    home = robot.transform_frame_to_world(robot.home)
    direction = (home.translation - np.array(ball.center)) / np.linalg.norm(home.translation - np.array(ball.center))
    far = pin.SE3(home.rotation, np.array(ball.center) + (ball.radius + 0.2) * direction)
    with pytest.warns(fik.FeedbackIKWarning, match=r"the target is 0\.2 m beyond the reach of 'tool0'"):
        result = fik.solve(robot, far, max_seeds=3)
    assert not result.success
    path = fik.SampledPoseTrajectory([0.0, 0.5, 1.0], [home, far, far])
    with pytest.warns(fik.FeedbackIKWarning, match=r"the reference of pose:tool0 is out of reach for t in \["):
        run = fik.FeedbackIK(robot, fik.PoseTask("tool0")).track(path, progress=False)
    start, end = run.out_of_reach[0]
    assert 0.0 < start < 0.5 and end == 1.0
    assert run.reach_lower_bound > 0.1
