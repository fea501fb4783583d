"""Every stock arm of example-robot-data: loading, forward kinematics against an independent
URDF library (yourdfpy), SE3 tracking, joint limits under every law and map, the null-space
posture of redundant arms, an over-determined 5-DOF arm, velocity limits, and start
configurations outside the limits."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import feedback_ik as fik
import feedback_ik.cli
import feedback_ik.robots
from feedback_ik.exceptions import InvalidParameterError, JointLimitError
from feedback_ik.results import TrackingResult

#: (nv, nq) each descriptor means its arm to have, once grippers and fingers are locked.
EXPECTED_SIZES = {
    "ur5": (6, 6),
    "ur10": (6, 6),
    "panda": (7, 7),
    "xarm7": (7, 7),
    "kinova": (6, 9),  # continuous joints 1, 4 and 6 are stored as (cos, sin)
    "z1": (6, 6),
    "so101": (5, 5),
    "talos_arm": (6, 6),
}

SCARA_URDF = Path(__file__).resolve().parents[1] / "urdf" / "scara.urdf"

#: A joint step faster than this moves a joint by more than 1 rad in one 1 ms step.
MAX_JOINT_SPEED = 1e3  # [rad/s]


def within_limits(robot: fik.Robot, q: np.ndarray) -> bool:
    """Whether every row of ``q`` lies within the robot's position limits (to 1e-12)."""
    q = np.atleast_2d(q)
    return bool(np.all(q >= robot.lower_limits - 1e-12) and np.all(q <= robot.upper_limits + 1e-12))


def joint_speeds(robot: fik.Robot, result: TrackingResult) -> np.ndarray:
    """``|dq/dt|`` of each step of a run, ``(N - 1, nv)``, on the configuration manifold."""
    steps = [pin.difference(robot.model, a, b) for a, b in itertools.pairwise(result.q)]
    return np.abs(np.array(steps)) / result.dt


def draw_configuration(robot: fik.Robot, rng: np.random.Generator) -> np.ndarray:
    """A configuration drawn from ``rng`` alone: joint angles uniform within the limits,
    continuous joints uniform in ``[-pi, pi]`` and stored as (cos, sin)."""
    q = np.empty(robot.nq)
    for joint in robot.model.joints[1:]:
        start = joint.idx_q
        if joint.nq == 2:
            angle = rng.uniform(-math.pi, math.pi)
            q[start : start + 2] = math.cos(angle), math.sin(angle)
        else:
            q[start] = rng.uniform(robot.lower_limits[start], robot.upper_limits[start])
    return q


def urdf_configuration(robot: fik.Robot, full_model: pin.Model, q: np.ndarray) -> dict[str, float]:
    """The URDF joint values, by name, of a configuration of the (reduced) robot model.

    Joints the descriptor locks take their value from ``robot.locked_configuration`` (a
    configuration of the full URDF model); continuous joints become angles.
    """
    values = {}
    for joint_id in range(1, full_model.njoints):
        name = full_model.names[joint_id]
        if robot.model.existJointName(name):
            joint = robot.model.joints[robot.model.getJointId(name)]
            entries = q[joint.idx_q : joint.idx_q + joint.nq]
        else:
            joint = full_model.joints[joint_id]
            entries = robot.locked_configuration[joint.idx_q : joint.idx_q + joint.nq]
        values[name] = math.atan2(entries[1], entries[0]) if len(entries) == 2 else float(entries[0])
    return values


class UrdfScene:
    """An arm's URDF in yourdfpy, and the Pinocchio model of the whole URDF."""

    def __init__(self, robot: fik.Robot) -> None:
        self.robot = robot
        self.urdf = yourdfpy.URDF.load(
            str(robot.urdf_path), build_scene_graph=True, load_meshes=False, load_collision_meshes=False
        )
        self.full_model = pin.buildModelFromXML(robot.urdf_xml)

    def configure(self, q: np.ndarray) -> dict[str, float]:
        """Set yourdfpy to the configuration ``q`` of the robot; returns the joint values given."""
        values = urdf_configuration(self.robot, self.full_model, q)
        actuated = {name: values[name] for name in self.urdf.actuated_joint_names}
        self.urdf.update_cfg(actuated)
        return actuated

    def transform(self, link: str) -> np.ndarray:
        """The pose of ``link`` in the URDF's root link (Pinocchio's universe), 4 x 4."""
        return self.urdf.get_transform(frame_to=link, frame_from=self.urdf.base_link)


@pytest.fixture(scope="module")
def scene(arm: fik.Robot) -> UrdfScene:
    return UrdfScene(arm)


def home_pose_trajectory(robot: fik.Robot, offset: np.ndarray, duration: float) -> fik.PoseFunctionTrajectory:
    """A constant target: the home pose of the end effector, translated by ``offset`` [m]."""
    home = robot.transform_frame_to_world(robot.home)
    target = pin.SE3(home.rotation, home.translation + offset)
    return fik.PoseFunctionTrajectory(lambda t: target, duration=duration, name="constant")


# --- loading ------------------------------------------------------------------------------


def test_every_stock_arm_is_covered() -> None:
    # The robots with a default stack (several limbs) are covered by tests/test_stack.py, the
    # closed chains by tests/test_closed_chains.py.
    assert {d.name for d in fik.list_robots() if not d.stack and not d.loops} - {"scara"} == set(EXPECTED_SIZES)


def test_arm_dof_matches_descriptor(arm: fik.Robot) -> None:
    assert (arm.nv, arm.nq) == EXPECTED_SIZES[arm.name]
    assert len(arm.joint_names) == arm.nv


def test_arm_locked_joints_are_not_in_the_model(arm: fik.Robot) -> None:
    assert not set(arm.locked_joints) & set(arm.joint_names)


def test_arm_home_is_within_limits(arm: fik.Robot) -> None:
    assert arm.home.shape == (arm.nq,)
    assert within_limits(arm, arm.home)


def test_cli_robots_json_lists_every_arm(capsys: pytest.CaptureFixture[str]) -> None:
    assert feedback_ik.cli.main(["robots", "--json"]) == 0
    rows = {row["name"]: row for row in json.loads(capsys.readouterr().out)}
    for name, (nv, _) in EXPECTED_SIZES.items():
        descriptor = feedback_ik.robots.robot_descriptor(name)
        assert rows[name]["dof"] == nv, name
        assert rows[name]["end_effector"] == descriptor.end_effector, name
        assert rows[name]["task"] == "pose", name


def test_random_configuration_is_within_limits(arm: fik.Robot, rng: np.random.Generator) -> None:
    for _ in range(50):
        assert within_limits(arm, arm.random_configuration(rng))


def test_random_configuration_is_reproducible_from_its_generator(arm: fik.Robot) -> None:
    """The same seed gives the same draw, also on arms with continuous joints."""
    first = arm.random_configuration(np.random.default_rng(3))
    second = arm.random_configuration(np.random.default_rng(3))
    np.testing.assert_array_equal(first, second)


# --- forward kinematics against yourdfpy --------------------------------------------------


def test_every_actuated_urdf_joint_gets_a_value(scene: UrdfScene) -> None:
    given = scene.configure(scene.robot.home)
    assert set(given) == set(scene.urdf.actuated_joint_names)
    assert all(math.isfinite(value) for value in given.values())


def test_end_effector_fk_matches_yourdfpy(scene: UrdfScene) -> None:
    robot = scene.robot
    rng = np.random.default_rng(11)
    for _ in range(20):
        q = draw_configuration(robot, rng)
        scene.configure(q)
        np.testing.assert_allclose(
            robot.transform_frame_to_world(q).homogeneous,
            scene.transform(robot.end_effector),
            rtol=0.0,
            atol=1e-9,
        )


def test_every_link_fk_matches_yourdfpy(scene: UrdfScene) -> None:
    """Links past the locked joints (fingers, grippers) too: they sit at the locked value."""
    robot = scene.robot
    links = [link for link in scene.urdf.link_map if link in robot.frame_names]
    assert robot.end_effector in links
    rng = np.random.default_rng(12)
    for _ in range(5):
        q = draw_configuration(robot, rng)
        scene.configure(q)
        for link in links:
            np.testing.assert_allclose(
                robot.transform_frame_to_world(q, link).homogeneous,
                scene.transform(link),
                rtol=0.0,
                atol=1e-9,
                err_msg=link,
            )


# --- tracking the SE3 test path -----------------------------------------------------------


@pytest.fixture(scope="module")
def circle_run(arm: fik.Robot) -> TrackingResult:
    """The arm's SE3 test path, 2 s, with the default law and map."""
    trajectory = feedback_ik.standard_paths.se3_test_path(arm, duration=2.0)
    return fik.FeedbackIK(arm, fik.PoseTask(arm.end_effector), dt=1e-3).track(trajectory)


def test_test_path_run_is_finite(circle_run: TrackingResult) -> None:
    assert circle_run.steps == 2001
    assert np.all(np.isfinite(circle_run.e))
    assert np.all(np.isfinite(circle_run.q))


def test_test_path_is_tracked(circle_run: TrackingResult) -> None:
    assert np.all(circle_run.position_iae < 1e-5), circle_run.position_iae
    assert circle_run.orientation_iae is not None
    assert np.all(circle_run.orientation_iae < 1e-4), circle_run.orientation_iae


def test_test_path_keeps_joint_limits(arm: fik.Robot, circle_run: TrackingResult) -> None:
    assert within_limits(arm, circle_run.q)


# --- every law with every map, toward an unreachable target --------------------------------

LAW_MAPS = list(
    itertools.product(
        (fik.PDSMCLaw(), fik.PDLaw(), fik.ProportionalLaw()), (fik.JacobianTranspose(), fik.DampedLeastSquares())
    )
)


@pytest.fixture(scope="module", params=LAW_MAPS, ids=[f"{law.name}-{m.name}" for law, m in LAW_MAPS])
def unreachable_run(arm: fik.Robot, request: pytest.FixtureRequest) -> TrackingResult:
    """The home pose translated 2 m along world x, held for 0.5 s.

    The damped least-squares map amplifies a command by up to 1 / min(threshold, damping)
    near the singularity that an out-of-reach target drives the arm into, and the laws
    command ``kp |e|``, hundreds of m/s for a 2 m error: without joint velocity limits it
    reaches thousands of rad/s. So the DLS runs honour the URDF's velocity limits, as a user
    driving an arm toward unreachable targets with DLS must; the J^T map is bounded alone.
    """
    law, joint_map = request.param
    trajectory = home_pose_trajectory(arm, np.array([2.0, 0.0, 0.0]), duration=0.5)
    velocity_limits = isinstance(joint_map, fik.DampedLeastSquares)
    return fik.FeedbackIK(
        arm, fik.PoseTask(arm.end_effector), law, joint_map, dt=1e-3, velocity_limits=velocity_limits
    ).track(trajectory)


def test_unreachable_target_stays_finite(unreachable_run: TrackingResult) -> None:
    assert np.all(np.isfinite(unreachable_run.q))
    assert np.all(np.isfinite(unreachable_run.e))
    # The premise: the target really is out of reach.
    assert np.linalg.norm(unreachable_run.position_d[-1] - unreachable_run.position[-1]) > 0.5


def test_unreachable_target_keeps_joint_limits(arm: fik.Robot, unreachable_run: TrackingResult) -> None:
    assert within_limits(arm, unreachable_run.q)


def test_unreachable_target_keeps_joint_speeds_bounded(arm: fik.Robot, unreachable_run: TrackingResult) -> None:
    speeds = joint_speeds(arm, unreachable_run)
    assert np.all(np.isfinite(speeds))
    worst = int(np.argmax(speeds.max(axis=1)))
    assert speeds.max() < MAX_JOINT_SPEED, f"{speeds.max():.4g} rad/s at step {worst}"


# --- redundant arms: the null-space posture ------------------------------------------------


def test_posture_auto_is_on_only_for_redundant_arms(arm: fik.Robot) -> None:
    solver = fik.FeedbackIK(arm, fik.PoseTask(arm.end_effector))
    assert (solver.active_posture is not None) == (arm.nv > 6)


@pytest.fixture(scope="module", params=["panda", "xarm7"])
def posture_runs(request: pytest.FixtureRequest) -> tuple[fik.Robot, dict[str, TrackingResult]]:
    """The 10 s test path with the default posture and without one."""
    robot: fik.Robot = request.getfixturevalue(request.param)
    trajectory = feedback_ik.standard_paths.se3_test_path(robot, duration=10.0)
    runs = {
        label: fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector), dt=1e-3, posture=posture).track(trajectory)
        for label, posture in (("auto", "auto"), ("none", None))
    }
    return robot, runs


def test_posture_holds_redundant_arm_near_home(posture_runs) -> None:
    robot, runs = posture_runs
    drift = {
        label: float(np.linalg.norm(pin.difference(robot.model, robot.home, run.q[-1]))) for label, run in runs.items()
    }
    assert drift["none"] > 0.0
    assert drift["auto"] * 5.0 <= drift["none"], drift


def test_posture_leaves_tracking_unchanged(posture_runs) -> None:
    _, runs = posture_runs
    np.testing.assert_allclose(runs["auto"].iae, runs["none"].iae, rtol=0.1)


# --- SO-101: 5 DOF, 6-D task -----------------------------------------------------------------


@pytest.fixture(scope="module")
def so101_infeasible_run(so101: fik.Robot) -> TrackingResult:
    """A 6-D circle with a wobbling orientation: not reachable by a 5-DOF arm."""
    start = so101.transform_frame_to_world(so101.home)
    trajectory = fik.CirclePoseTrajectory(start, radius=0.05, wobble=0.1, duration=3.0)
    return fik.FeedbackIK(so101, fik.PoseTask(so101.end_effector), dt=1e-3).track(trajectory)


def test_so101_infeasible_circle_does_not_blow_up(so101: fik.Robot, so101_infeasible_run) -> None:
    result = so101_infeasible_run
    assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.e))
    assert within_limits(so101, result.q)
    assert joint_speeds(so101, result).max() < MAX_JOINT_SPEED


def test_so101_infeasible_circle_reports_its_error(so101_infeasible_run) -> None:
    worst = so101_infeasible_run.summary()["max"]
    assert all(math.isfinite(value) for value in worst.values())
    # The part of the path 5 DOF cannot follow shows up in the error; it is not hidden.
    assert max(worst.values()) > 1e-3


def test_so101_feasible_test_path_is_tracked(so101: fik.Robot, so101_infeasible_run) -> None:
    trajectory = feedback_ik.standard_paths.se3_test_path(so101, duration=3.0)
    result = fik.FeedbackIK(so101, fik.PoseTask(so101.end_effector), dt=1e-3).track(trajectory)
    assert np.all(result.position_iae < 1e-5), result.position_iae
    assert np.all(so101_infeasible_run.position_iae.max() > 100.0 * result.position_iae)


# --- velocity limits --------------------------------------------------------------------------


def max_speed_ratio(robot: fik.Robot, result: TrackingResult) -> float:
    """Largest ``|dq/dt| / limit`` over the run (plain differences: no continuous joints)."""
    return float((np.abs(np.diff(result.q, axis=0)) / result.dt / robot.model.velocityLimit).max())


def assert_within_velocity_limits(robot: fik.Robot, result: TrackingResult) -> None:
    speeds = np.abs(np.diff(result.q, axis=0)) / result.dt
    excess = speeds - np.asarray(robot.model.velocityLimit)
    assert excess.max() <= 1e-9, f"{excess.max():.3g} rad/s over the limit"


def test_velocity_limits_hold_on_scara_literal_path(scara: fik.Robot) -> None:
    trajectory = fik.PaperTrajectory(reachable=False, duration=3.0)
    runs = {
        limited: fik.FeedbackIK(scara, fik.PositionYawTask("tool"), dt=1e-3, velocity_limits=limited).track(trajectory)
        for limited in (False, True)
    }
    assert max_speed_ratio(scara, runs[False]) > 1.0  # the premise: unlimited, the loop is faster
    assert_within_velocity_limits(scara, runs[True])
    assert within_limits(scara, runs[True].q)


def test_velocity_limits_hold_on_ur5_test_path(ur5: fik.Robot) -> None:
    trajectory = feedback_ik.standard_paths.se3_test_path(ur5, duration=2.0)
    result = fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), dt=1e-3, velocity_limits=True).track(trajectory)
    assert_within_velocity_limits(ur5, result)
    assert np.all(result.position_iae < 1e-5)


def test_velocity_limits_hold_on_ur5_jump(ur5: fik.Robot) -> None:
    """A 2 m jump of the target, which the unlimited loop answers far above the limits."""
    trajectory = home_pose_trajectory(ur5, np.array([2.0, 0.0, 0.0]), duration=0.5)
    runs = {
        limited: fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), dt=1e-3, velocity_limits=limited).track(trajectory)
        for limited in (False, True)
    }
    assert max_speed_ratio(ur5, runs[False]) > 1.0
    assert_within_velocity_limits(ur5, runs[True])
    assert np.all(np.isfinite(runs[True].q)) and within_limits(ur5, runs[True].q)


SPINNER_URDF = """<robot name="spinner">
  <link name="base"/>
  <link name="tip"/>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="tip"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
  </joint>
</robot>"""


@pytest.mark.parametrize(
    ("xml", "frame"),
    [
        # A zero velocity limit on the SCARA's quill.
        (SCARA_URDF.read_text(encoding="utf-8").replace('velocity="1.0"', 'velocity="0"', 1), "tool"),
        # A continuous joint with no <limit> at all: Pinocchio gives it an infinite one.
        (SPINNER_URDF, "tip"),
    ],
    ids=["zero-limit", "no-limit"],
)
def test_velocity_limits_need_finite_positive_limits(xml: str, frame: str) -> None:
    robot = fik.load_urdf(xml, end_effector=frame)
    limits = np.asarray(robot.model.velocityLimit)
    assert not np.all(np.isfinite(limits) & (limits > 0.0))  # the premise
    fik.FeedbackIK(robot, fik.PositionTask(frame))  # fine without velocity limits
    with pytest.raises(InvalidParameterError, match="velocity"):
        fik.FeedbackIK(robot, fik.PositionTask(frame), velocity_limits=True)


# --- start configurations outside the limits --------------------------------------------------


@pytest.mark.parametrize("side", ["below", "above"])
def test_start_outside_limits_names_joint_and_limits(arm: fik.Robot, side: str) -> None:
    index = next(joint.idx_q for joint in arm.model.joints[1:] if joint.nq == 1)
    low, high = arm.lower_limits[index], arm.upper_limits[index]
    q0 = arm.home.copy()
    q0[index] = low - 0.1 if side == "below" else high + 0.1
    solver = fik.FeedbackIK(arm, fik.PoseTask(arm.end_effector))
    trajectory = home_pose_trajectory(arm, np.zeros(3), duration=0.01)
    with pytest.raises(JointLimitError) as raised:
        solver.track(trajectory, q0)
    message = str(raised.value)
    assert f"q[{index}]" in message
    assert f"[{low:.6g}, {high:.6g}]" in message
