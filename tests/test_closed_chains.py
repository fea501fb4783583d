"""The stock closed chains (issue 27): a Delta robot, a planar five-bar and a four-bar gripper,
each a URDF spanning tree closed by its descriptor's ``[[loop]]`` tables.

Every closure is checked by our own forward kinematics of both sides on the logged ``q``
(:attr:`~feedback_ik.results.TrackingResult.closure_error`), and the mechanisms against their
closed forms: the Delta's platform position from its three actuated angles (the intersection
of three spheres), the gripper's parallel jaws."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik.assembly import loop_residual
from feedback_ik.cli import main
from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.robots import robot_descriptor
from feedback_ik.tasks import DistanceTask
from feedback_ik.trajectories import FunctionTrajectory

# The Delta's geometry, as urdf/delta.urdf builds it [m].
BASE_RADIUS, PLATFORM_RADIUS, UPPER_ARM, ROD, TOOL_BELOW = 0.2, 0.05, 0.2, 0.45, 0.02


def delta_tool_position(angles: np.ndarray) -> np.ndarray:
    """The Delta's forward kinematics in closed form: each parallelogram keeps the platform's
    edge centre at ``ROD`` from its elbow, so the platform's centre lies on three spheres of
    radius ``ROD`` about the elbows moved in by the platform's radius; of their two common
    points, the lower one."""
    centres = []
    for index, angle in enumerate(angles):
        phi = 2.0 * math.pi * index / 3.0
        outward = np.array([math.cos(phi), math.sin(phi), 0.0])
        reach = BASE_RADIUS + UPPER_ARM * math.cos(angle) - PLATFORM_RADIUS
        centres.append(reach * outward + np.array([0.0, 0.0, -UPPER_ARM * math.sin(angle)]))
    first, second, third = centres
    ex = (second - first) / np.linalg.norm(second - first)
    along = float(ex @ (third - first))
    ey = third - first - along * ex
    ey /= np.linalg.norm(ey)
    ez = np.cross(ex, ey)
    apart, across = float(np.linalg.norm(second - first)), float(ey @ (third - first))
    x = apart / 2.0
    y = (along**2 + across**2) / (2.0 * across) - along * x / across
    z = math.sqrt(ROD**2 - x**2 - y**2)
    centre = first + x * ex + y * ey
    below = min(centre + z * ez, centre - z * ez, key=lambda point: point[2])
    return below + np.array([0.0, 0.0, -TOOL_BELOW])


def horizontal_circle(robot: fik.Robot, frame: str, radius: float, period: float) -> FunctionTrajectory:
    """One turn of a circle of ``radius`` [m] in the world's x-y plane through the frame's home position."""
    start = robot.transform_frame_to_world(robot.home, frame).translation.copy()
    omega = 2.0 * math.pi / period

    def position(t: float) -> np.ndarray:
        return start + radius * np.array([math.cos(omega * t) - 1.0, math.sin(omega * t), 0.0])

    def velocity(t: float) -> np.ndarray:
        return radius * omega * np.array([-math.sin(omega * t), math.cos(omega * t), 0.0])

    return FunctionTrajectory(position, period, velocity=velocity, name="circle")


@pytest.fixture(scope="module")
def delta() -> fik.Robot:
    return fik.load_robot("delta")


def test_the_delta_loads_closed_with_three_motors_and_its_closed_form(delta: fik.Robot) -> None:
    """18 joints, 5 ball closures (15 equations), 3 actuated joints; the home is closed to
    round-off and its tool is where the closed form puts it, to 1e-12 m."""
    assert (delta.nq, len(delta.loops)) == (18, 5)
    assert delta.actuated_joints == ("arm0_joint", "arm1_joint", "arm2_joint")
    assert len(delta.passive_joints) == 15
    assert loop_residual(delta, delta.home) <= 1e-12
    angles = delta.home[delta.actuated_indices()]
    tool = delta.transform_frame_to_world(delta.home, "tool").translation
    assert np.abs(tool - delta_tool_position(angles)).max() <= 1e-12


def test_the_delta_tracks_a_5_cm_circle_with_its_loops_closed_to_round_off(delta: fik.Robot) -> None:
    """Issue 27's Done-when: position IAE <= 1e-5 m s per axis; every closure within 1e-10 m
    at every step; the platform level (parallelograms); the actuated joints reported, and
    they put the tool, by the closed form, where the run's FK does."""
    task = fik.PositionTask("tool")
    run = fik.FeedbackIK(delta, [task], posture=None).track({task: horizontal_circle(delta, "tool", 0.05, 4.0)})
    assert np.all(run.position_iae <= 1e-5), run.position_iae
    assert run.closure_error is not None and float(run.closure_error.max()) <= 1e-10
    level = [delta.transform_frame_to_world(q, "platform").rotation for q in run.q[::100]]
    assert max(float(np.abs(rotation - level[0]).max()) for rotation in level) <= 1e-9
    assert run.actuated_q.shape == (run.q.shape[0], 3)
    for k in range(0, run.q.shape[0], 500):
        assert np.abs(delta_tool_position(run.actuated_q[k]) - run.position[k]).max() <= 1e-9
    summary = run.summary()
    assert summary["actuated_joints"] == ["arm0_joint", "arm1_joint", "arm2_joint"]
    assert summary["max_closure_error"] <= 1e-10


def test_solve_closes_the_delta_on_1000_targets_from_its_closed_form(delta: fik.Robot) -> None:
    """Issue 27's closed-chain solve: 1,000 targets from the closed-form FK of random actuated
    angles; >= 99 % solved, each answer checked by our FK (1e-8 m) with its loops within
    1e-10 m, and one of the Delta's IK branches: the closed form of its actuated angles
    gives the target too."""
    rng = np.random.default_rng(27)
    solved = 0
    for _ in range(1000):
        target = delta_tool_position(rng.uniform(-0.3, 1.2, 3))
        result = fik.solve(delta, target, task=fik.PositionTask("tool"), tolerance=1e-9)
        reached = delta.transform_frame_to_world(result.q, "tool").translation
        solved += bool(
            result.success
            and np.linalg.norm(reached - target) <= 1e-8
            and loop_residual(delta, result.q) <= 1e-10
            and np.linalg.norm(delta_tool_position(result.q[delta.actuated_indices()]) - target) <= 1e-8
        )
    assert solved >= 990, solved


def test_the_five_bar_tracks_a_circle_in_its_plane_with_the_loop_closed() -> None:
    robot = fik.load_robot("five_bar")
    assert robot.actuated_joints == ("left_motor", "right_motor")
    task = fik.PositionTask("tip")
    run = fik.FeedbackIK(robot, [task], posture=None).track({task: horizontal_circle(robot, "tip", 0.05, 4.0)})
    assert np.all(run.position_iae <= 1e-5), run.position_iae
    assert run.closure_error is not None and float(run.closure_error.max()) <= 1e-10
    assert run.actuated_q.shape == (run.q.shape[0], 2)


def test_the_gripper_follows_a_commanded_opening_with_parallel_jaws() -> None:
    """One motor (the right crank is its mimic): the fingertips' distance follows a 2 cm swing
    to 5e-5 m, the fingers translate (their orientation unchanged to 1e-9) and stay
    mirror images, and both four-bars stay closed within 1e-10 m."""
    robot = fik.load_robot("four_bar_gripper")
    assert robot.actuated_joints == ("left_finger_crank_joint",)
    opening = DistanceTask("left_fingertip", "right_fingertip")
    start = float(
        np.linalg.norm(
            robot.transform_frame_to_world(robot.home, "left_fingertip").translation
            - robot.transform_frame_to_world(robot.home, "right_fingertip").translation
        )
    )
    swing = FunctionTrajectory(lambda t: np.array([start + 0.02 * math.sin(math.pi * t)]), 2.0, name="swing")
    run = fik.FeedbackIK(robot, [opening]).track({opening: swing})
    assert float(np.abs(run.task_errors[opening.name]).max()) <= 5e-5
    assert run.closure_error is not None and float(run.closure_error.max()) <= 1e-10
    for q in run.q[::100]:
        left = robot.transform_frame_to_world(q, "left_fingertip")
        right = robot.transform_frame_to_world(q, "right_fingertip")
        assert np.abs(left.rotation - np.eye(3)).max() <= 1e-9
        assert (
            abs(left.translation[0] + right.translation[0]) <= 1e-9
            and abs(left.translation[2] - right.translation[2]) <= 1e-9
        )
    widest = max(
        float(np.linalg.norm(robot.transform_frame_to_world(q, "left_fingertip").translation
                             - robot.transform_frame_to_world(q, "right_fingertip").translation))
        for q in run.q
    )  # fmt: skip
    assert abs(widest - (start + 0.02)) <= 5e-5


def test_the_command_line_reports_the_actuated_joints_and_the_closures(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["track", "--robot", "five_bar", "--duration", "1"]) == 0
    text = capsys.readouterr().out
    assert "actuated joints: left_motor, right_motor" in text
    worst = float(text.split("Loop closures: worst error ")[1].split(" ")[0])
    assert worst <= 1e-10


def test_bad_actuated_joints_are_refused_by_name() -> None:
    path = robot_descriptor("five_bar").urdf_path
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fik.FeedbackIKWarning)
        with pytest.raises(InvalidParameterError, match=r"no_motor.*in actuated_joints"):
            fik.load_urdf(path, actuated_joints=["no_motor"])
        with pytest.raises(InvalidParameterError, match="name a joint twice"):
            fik.load_urdf(path, actuated_joints=["left_motor", "left_motor"])
        with pytest.raises(InvalidParameterError, match="sequence of joint names"):
            fik.load_urdf(path, actuated_joints="left_motor")
        robot = fik.load_urdf(path, floating_base=True, actuated_joints=["left_motor"])
        with pytest.raises(InvalidParameterError, match="root_joint' has 7 coordinates"):
            fik.load_urdf(path, floating_base=True, actuated_joints=["root_joint"])
    assert robot.passive_joints == ("left_elbow", "right_motor", "right_elbow")  # the floating base is neither


@pytest.fixture(scope="module")
def cassie() -> fik.Robot:
    return fik.load_robot("cassie")


def test_cassie_loads_with_its_leg_closures_closed_and_its_motors_named(cassie: fik.Robot) -> None:
    """example-robot-data's SDF: four closures (each leg's achilles and plantar rods), the
    home closed to round-off, ten motors, and the right foot crank's mirrored limits."""
    assert len(cassie.loops) == 4 and cassie.floating_base == "free-flyer"
    assert loop_residual(cassie, cassie.home) <= 1e-12
    assert len(cassie.actuated_joints) == 10 and "left-knee-op" in cassie.actuated_joints
    crank = cassie.model.joints[cassie.model.getJointId("right-tarsus-crank-joint")].idx_q
    assert (cassie.lower_limits[crank], cassie.upper_limits[crank]) == (0.6109, 2.4435)


def test_cassie_holds_both_feet_while_its_pelvis_follows_a_sagittal_pose_path(cassie: fik.Robot) -> None:
    """Issue 27's Done-when: both feet held (1e-6) while the pelvis follows a 3 cm circle in its
    sagittal plane with a 0.1 rad pitch wobble, the closures within 1e-10 m at every step by
    our FK. (With both feet held and no ankle roll, a Cassie leg leaves the pelvis no sideways
    motion: the path stays in the plane the legs can move it in.)"""
    import pinocchio as pin

    feet = [fik.PoseTask("left-foot"), fik.PoseTask("right-foot")]
    pelvis = fik.PoseTask("pelvis", priority=1)
    start = cassie.transform_frame_to_world(cassie.home, "pelvis")
    period = 4.0

    def pose(t: float) -> pin.SE3:
        phase = 2.0 * math.pi * t / period
        tilt = pin.rpy.rpyToMatrix(0.0, 0.1 * math.sin(phase), 0.0)
        move = 0.03 * np.array([math.cos(phase) - 1.0, 0.0, math.sin(phase)])
        return pin.SE3(tilt @ start.rotation, start.translation + move)

    run = fik.FeedbackIK(cassie, [*feet, pelvis]).track({pelvis: fik.PoseFunctionTrajectory(pose, period)})
    report = run.task_report()
    assert report["pose:left-foot"]["max"] <= 1e-6 and report["pose:right-foot"]["max"] <= 1e-6
    assert report["pose:pelvis"]["max"] <= 1e-5
    assert run.closure_error is not None and float(run.closure_error.max()) <= 1e-10
    for name in ("left-foot", "right-foot"):  # held, by our FK on the logged q
        held = cassie.transform_frame_to_world(cassie.home, name)
        drift = max(
            np.linalg.norm(pin.log6(held.inverse() * cassie.transform_frame_to_world(q, name)).vector)
            for q in run.q[::200]
        )
        assert drift <= 1e-6


def test_joint_limits_that_replace_a_files_are_checked_by_name() -> None:
    path = robot_descriptor("five_bar").urdf_path
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fik.FeedbackIKWarning)
        robot = fik.load_urdf(path, joint_limits={"left_motor": (-1.0, 3.0)})
        with pytest.raises(InvalidParameterError, match=r"no_joint.*\(in joint_limits"):
            fik.load_urdf(path, joint_limits={"no_joint": (-1.0, 1.0)})
        with pytest.raises(InvalidParameterError, match="expected \\(lower, upper\\) with lower < upper"):
            fik.load_urdf(path, joint_limits={"left_motor": (1.0, -1.0)})
        with pytest.raises(InvalidParameterError, match="expected \\{joint: \\(lower, upper\\)\\}"):
            fik.load_urdf(path, joint_limits=[("left_motor", 1.0)])  # type: ignore[arg-type]
    assert (robot.lower_limits[0], robot.upper_limits[0]) == (-1.0, 3.0)


def test_solve_closes_cassies_legs_on_1000_targets_from_closed_configurations(cassie: fik.Robot) -> None:
    """Issue 27's closed-chain solve on Cassie's legs (the pelvis fixed): 1,000 left-foot
    targets from a random walk of the ten motors with the loops held closed; >= 99 % solved,
    each answer checked by our FK (1e-8 m) with its loops within 1e-10 m."""
    descriptor = robot_descriptor("cassie")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fik.FeedbackIKWarning)  # the SDF reader's notes on the file
        legs = fik.load_urdf(
            descriptor.urdf_path,
            end_effector="left-foot",
            home=cassie.home[7:],
            locked_joints=descriptor.locked_joints,
            joint_limits=descriptor.joint_limits,
            actuated_joints=descriptor.actuated_joints,
        )
    motors = legs.actuated_indices()
    walk = fik.FeedbackController(
        fik.FeedbackIK(legs, [fik.JointTask(joints=list(legs.actuated_joints))], posture=None)
    )
    rng = np.random.default_rng(27)
    goal, targets = legs.home.copy(), []
    lower, upper = legs.lower_limits[motors] + 0.05, legs.upper_limits[motors] - 0.05
    while len(targets) < 1000:
        goal[motors] = np.clip(goal[motors] + rng.uniform(-0.3, 0.3, motors.size), lower, upper)
        for _ in range(5):
            q = walk.step(goal)
        if loop_residual(legs, q) <= 1e-10:
            targets.append(legs.transform_frame_to_world(q, "left-foot").translation.copy())
    task = fik.PositionTask("left-foot")
    solved = 0
    for target in targets:
        result = fik.solve(legs, target, task=task, tolerance=1e-9)
        reached = legs.transform_frame_to_world(result.q, "left-foot").translation
        solved += bool(
            result.success and np.linalg.norm(reached - target) <= 1e-8 and loop_residual(legs, result.q) <= 1e-10
        )
    assert solved >= 990, solved
