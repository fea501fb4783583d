"""Constraints (feedback_ik.constraints): joint acceleration limits give a jerk-free start from
rest, and a constraint defined here, in the test file alone, runs through ``track``, the
online controller and ``solve`` with no edit to the package."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.constraints import BoundConstraint, Constraint
from feedback_ik.exceptions import InvalidParameterError, ShapeMismatchError

DT = 1e-3  # [s]


class ToolAbovePlane(Constraint):
    """A frame's origin may not go below a horizontal plane at ``height`` [m]: the row
    ``J_z dq >= height - z(q)``, the frame's height after the step to first order."""

    def __init__(self, frame: str, height: float) -> None:
        self.frame, self.height = frame, height

    def bind(self, robot: fik.Robot, dt: float) -> BoundConstraint:
        return _BoundPlane(robot, robot.frame_id(self.frame), self.height)


class _BoundPlane(BoundConstraint):
    def __init__(self, robot: fik.Robot, frame_id: int, height: float) -> None:
        self.model, self.data, self.frame_id, self.height = robot.model, robot.model.createData(), frame_id, height

    def rows(self, q: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        jacobian = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        height = self.data.oMf[self.frame_id].translation[2]
        return jacobian[2:3], np.array([self.height - height])


def _rates(q: np.ndarray) -> np.ndarray:
    """The joint velocities of each step of a logged run, from rest: ``v_k = (q_{k+1} - q_k) / dt``."""
    return np.vstack([np.zeros((1, q.shape[1])), np.diff(q, axis=0) / DT])


@pytest.fixture(scope="module")
def dip(ur5: fik.Robot) -> tuple[fik.PoseFunctionTrajectory, float]:
    """The UR5's tool lowered 5 cm from home and raised back over 2 s, and a plane 2 cm below
    home: the last 3 cm of the way down lie below it."""
    start = ur5.transform_frame_to_world(ur5.home)

    def pose(t: float) -> pin.SE3:
        return pin.SE3(start.rotation, start.translation - np.array([0.0, 0.0, 0.05 * np.sin(np.pi * t / 2.0)]))

    return fik.PoseFunctionTrajectory(pose, duration=2.0, name="dip"), float(start.translation[2] - 0.02)


def test_acceleration_limits_start_from_rest_without_a_jump(ur5: fik.Robot) -> None:
    """Without the limits the first step jumps to the circle's speed (the feed-forward); with
    them every joint's velocity changes by at most ``a_max dt`` a step, the first included, and
    the run catches up with the circle."""
    limit = 5.0  # [rad/s^2]
    path = fik.se3_test_path(ur5, duration=2.0)
    free = fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), dt=DT).track(path, progress=False)
    assert np.abs(np.diff(_rates(free.q), axis=0)).max() / DT > 10 * limit
    solver = fik.FeedbackIK(
        ur5, fik.PoseTask(ur5.end_effector), dt=DT, constraints=[fik.JointAccelerationLimits(limit)]
    )
    run = solver.track(path, progress=False)
    accelerations = np.abs(np.diff(_rates(run.q), axis=0)) / DT
    assert accelerations.max() <= limit * (1.0 + 1e-9), accelerations.max()
    assert np.linalg.norm(run.position_d[-1] - run.position[-1]) < 1e-6
    # The controller runs the same step: its ticks from rest keep the same bound.
    controller = fik.FeedbackController(solver)
    poses = path.poses(path.sample_times(DT))
    ticks = np.array([controller.q] + [controller.step(a, b) for a, b in itertools.pairwise(poses[:300])])
    np.testing.assert_allclose(ticks, run.q[:300], rtol=0.0, atol=1e-12)


def test_a_constraint_of_the_users_own_holds_in_track(ur5: fik.Robot, dip) -> None:
    circle, height = dip
    free = fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), fik.ProportionalLaw(), fik.DampedLeastSquares())
    assert free.track(circle, progress=False).position[:, 2].min() < height - 0.02  # the circle dips below
    solver = fik.FeedbackIK(
        ur5,
        fik.PoseTask(ur5.end_effector),
        fik.ProportionalLaw(),
        fik.DampedLeastSquares(),
        constraints=[ToolAbovePlane(ur5.end_effector, height)],
    )
    assert not solver.uses_compiled_step  # the compiled stages carry no constraint rows yet
    run = solver.track(circle, progress=False)
    assert run.position[:, 2].min() >= height - 1e-6  # the row is linear: second-order slack
    above = run.position_d[:, 2] > height + 1e-3
    assert np.abs(run.position_d[above] - run.position[above]).max() < 2e-3  # on the circle where it can be


def test_a_constraint_of_the_users_own_holds_online_and_in_solve(ur5: fik.Robot, dip) -> None:
    circle, height = dip
    plane = ToolAbovePlane(ur5.end_effector, height)
    solver = fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), constraints=[plane])
    controller = fik.FeedbackController(solver)
    poses = circle.poses(circle.sample_times(DT))
    heights = [ur5.transform_frame_to_world(controller.step(a, b)).translation[2] for a, b in itertools.pairwise(poses)]
    assert min(heights) >= height - 1e-6
    below = poses[int(np.argmin([pose.translation[2] for pose in poses]))]
    free = fik.solve(ur5, below)
    assert free.success and ur5.transform_frame_to_world(free.q).translation[2] < height - 0.02
    held = fik.solve(ur5, below, constraints=[plane], max_seeds=3)
    assert not held.success  # no configuration above the plane reaches the target
    # The row holds to first order in each iteration's step, and a solve's steps are long:
    # measured 4.2e-5 m past the plane here (the tracking loop's 1 ms steps: < 1e-6).
    assert ur5.transform_frame_to_world(held.q).translation[2] >= height - 1e-4
    reachable = fik.solve(ur5, poses[0], constraints=[plane])
    assert reachable.success and ur5.transform_frame_to_world(reachable.q).translation[2] >= height - 1e-6


def test_bad_constraints_are_refused_by_name(ur5: fik.Robot) -> None:
    with pytest.raises(InvalidParameterError, match="constraints must be feedback_ik Constraint objects"):
        fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), constraints=["below the table"])
    for limits, error in ((0.0, InvalidParameterError), (np.inf, InvalidParameterError), ([], Exception)):
        with pytest.raises(error):
            fik.JointAccelerationLimits(limits)
    with pytest.raises(ShapeMismatchError, match="nv = 6"):
        fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), constraints=[fik.JointAccelerationLimits([1.0, 2.0])])
    with pytest.raises(InvalidParameterError, match="objective='speed'"):
        fik.solve(ur5, ur5.transform_frame_to_world(ur5.home), constraints=[fik.JointAccelerationLimits(1.0)],
                  objective="distance")  # fmt: skip


def _fast_circle(robot: fik.Robot) -> fik.CirclePoseTrajectory:
    """A 5 cm circle in half a second, in the tool's y-z plane: faster than 3 rad/s on some
    joint of the UR5."""
    start = robot.transform_frame_to_world(robot.home)
    return fik.CirclePoseTrajectory(start, radius=0.05, period=0.5, duration=0.5, plane_axes=(1, 2))


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_joint_velocity_limits_slow_every_step_and_keep_the_run_compiled(ur5: fik.Robot, compiled: bool) -> None:
    """``JointVelocityLimits(0.5)``: no joint moves faster than 0.5 rad/s in ``track`` or the
    controller, where the free run moves one 6x faster; a bound per joint keeps the compiled
    stage; ``velocity_limits=True`` is ``JointVelocityLimits()`` to the last bit, and
    ``scale`` scales the URDF's limits."""
    circle = _fast_circle(ur5)
    task = fik.PoseTask(ur5.end_effector)
    free = fik.FeedbackIK(ur5, task, compiled=compiled).track(circle, progress=False)
    solver = fik.FeedbackIK(ur5, task, constraints=[fik.JointVelocityLimits(0.5)], compiled=compiled)
    assert solver.uses_compiled_step == (compiled and fik.stepper._compiled.AVAILABLE)
    run = solver.track(circle, progress=False)
    speed = np.abs(np.diff(run.q, axis=0)).max() / DT
    assert np.abs(np.diff(free.q, axis=0)).max() / DT > 3.0
    assert 0.5 - 1e-9 <= speed <= 0.5 + 1e-12
    controller = fik.FeedbackController(solver)
    poses = circle.poses(circle.sample_times(DT))
    ticks = np.array([controller.q] + [controller.step(a, b) for a, b in itertools.pairwise(poses)])
    np.testing.assert_array_equal(ticks, run.q)
    shorthand = fik.FeedbackIK(ur5, task, velocity_limits=True, compiled=compiled).track(circle, progress=False)
    spelled = fik.FeedbackIK(ur5, task, constraints=[fik.JointVelocityLimits()], compiled=compiled)
    np.testing.assert_array_equal(spelled.track(circle, progress=False).q, shorthand.q)
    half = fik.FeedbackIK(ur5, task, constraints=[fik.JointVelocityLimits(scale=0.5)], compiled=compiled)
    rates = np.abs(np.diff(half.track(circle, progress=False).q, axis=0)) / DT
    assert np.all(rates <= 0.5 * np.array(ur5.model.velocityLimit) + 1e-12)


def test_bad_joint_velocity_limits_are_refused_by_name(ur5: fik.Robot, tmp_path) -> None:
    for limits, scale, error, message in (
        (-1.0, 1.0, InvalidParameterError, "positive and finite"),
        ([[1.0]], 1.0, ShapeMismatchError, "one number or one per joint"),
        (None, 0.0, InvalidParameterError, r"scale must be a number in \(0, 1\]"),
        (None, 2.0, InvalidParameterError, r"scale must be in \(0, 1\], got 2.0"),
    ):
        with pytest.raises(error, match=message):
            fik.JointVelocityLimits(limits, scale)
    with pytest.raises(ShapeMismatchError, match="2 values; 'ur5' has nv = 6"):
        fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), constraints=[fik.JointVelocityLimits([1.0, 2.0])])
    urdf = tmp_path / "ur5_no_elbow_speed.urdf"  # a URDF whose elbow has no velocity limit
    urdf.write_text(re.sub(r'(<joint name="elbow_joint".*?velocity=")[^"]*', r"\g<1>0", ur5.urdf_xml, flags=re.S))
    robot = fik.load_urdf(urdf, end_effector=ur5.end_effector)
    with pytest.raises(InvalidParameterError, match=r"gives none for elbow_joint \(0\).*JointVelocityLimits\(limits="):
        fik.FeedbackIK(robot, fik.PoseTask(ur5.end_effector), velocity_limits=True)
    fik.FeedbackIK(robot, fik.PoseTask(ur5.end_effector), constraints=[fik.JointVelocityLimits(3.0)])


def test_joint_half_spaces_hold_along_a_run_online_and_in_solve(ur5: fik.Robot) -> None:
    """``JointHalfSpaces``: ``q_lift + q_elbow <= c``, which the free run breaks by 10 mrad,
    holds to round-off in ``track``, in the controller (the same steps) and in ``solve``."""
    from feedback_ik.constraints import JointHalfSpaces
    from feedback_ik.standard_paths import se3_test_path

    path = se3_test_path(ur5, duration=2.0)
    task = fik.PoseTask("tool0")
    free = fik.FeedbackIK(ur5, task).track(path, progress=False)
    coupled = free.q[:, 1] + free.q[:, 2]
    bound = coupled.max() - 0.01
    wedge = JointHalfSpaces([[1.0, 1.0]], [bound], joints=["shoulder_lift_joint", "elbow_joint"])
    solver = fik.FeedbackIK(ur5, task, constraints=[wedge])
    run = solver.track(path, progress=False)
    assert (run.q[:, 1] + run.q[:, 2] - bound).max() <= 1e-12
    assert run.position_iae.max() > 100 * free.position_iae.max()  # the task gave way, as it must
    controller = fik.FeedbackController(solver)
    poses = path.poses(path.sample_times(DT))
    ticks = np.array([controller.q] + [controller.step(a, b) for a, b in itertools.pairwise(poses)])
    np.testing.assert_allclose(ticks, run.q, atol=1e-12)
    target = path.poses(np.array([path.duration / 4]))[0]
    held = fik.solve(ur5, target, constraints=[wedge], max_seeds=3)
    assert held.q[1] + held.q[2] <= bound + 1e-9


def test_joint_half_spaces_refuse_what_they_cannot_hold_by_name(ur5: fik.Robot) -> None:
    from feedback_ik.constraints import JointHalfSpaces

    with pytest.raises(ShapeMismatchError, match=r"A is \(1, 2\) and b is \(2,\)"):
        JointHalfSpaces([[1.0, 1.0]], [0.1, 0.2])
    with pytest.raises(InvalidParameterError, match="row 1 of A is all zeros"):
        JointHalfSpaces([[1.0, 0.0], [0.0, 0.0]], [0.1, 0.2], joints=["elbow_joint", "wrist_1_joint"])
    with pytest.raises(InvalidParameterError, match="JointHalfSpaces matrix A"):
        JointHalfSpaces([[np.nan, 1.0]], [0.1], joints=["elbow_joint", "wrist_1_joint"])
    with pytest.raises(ShapeMismatchError, match="A has 2 columns for 1 joints"):
        JointHalfSpaces([[1.0, 1.0]], [0.1], joints=["elbow_joint"])
    task = fik.PoseTask("tool0")
    with pytest.raises(InvalidParameterError, match="has no joint 'knee'; its joints: shoulder_pan_joint"):
        fik.FeedbackIK(ur5, task, constraints=[JointHalfSpaces([[1.0]], [0.1], joints=["knee"])])
    with pytest.raises(ShapeMismatchError, match="A has 2 columns; 'ur5' has 6 joints"):
        fik.FeedbackIK(ur5, task, constraints=[JointHalfSpaces([[1.0, 1.0]], [0.1])])
    wheel = fik.load_urdf(
        '<robot name="w"><link name="a"/><link name="b"/><joint name="spin" type="continuous">'
        '<parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>',
        end_effector="b",
    )
    with pytest.raises(InvalidParameterError, match="joint 'spin' has 2 coordinates"):
        fik.FeedbackIK(wheel, fik.PositionTask("b"), constraints=[JointHalfSpaces([[1.0]], [0.1], joints=["spin"])])


def _tool_to_base(robot: fik.Robot, q: np.ndarray) -> float:
    apart = (
        robot.transform_frame_to_world(q, "tool0").translation
        - robot.transform_frame_to_world(q, "base_link").translation
    )
    return float(np.linalg.norm(apart))


def test_a_frame_distance_is_kept_within_its_bounds_online_and_in_solve(ur5: fik.Robot) -> None:
    """``FrameDistance``: the tool kept at least 1 cm farther from the base than the free
    circle comes (the bound holds to 1e-6 m, the tracking loop's second order), and at most
    1 cm nearer than home, which starts outside and is brought in at the first step."""
    from feedback_ik.constraints import FrameDistance
    from feedback_ik.standard_paths import se3_test_path

    path = se3_test_path(ur5, duration=2.0)
    task = fik.PoseTask("tool0")
    free = np.array([_tool_to_base(ur5, q) for q in fik.FeedbackIK(ur5, task).track(path, progress=False).q])
    nearest = free.min() + 0.01
    kept = fik.FeedbackIK(ur5, task, constraints=[FrameDistance("tool0", "base_link", minimum=nearest)])
    run = kept.track(path, progress=False)
    assert min(_tool_to_base(ur5, q) for q in run.q) >= nearest - 1e-6
    controller = fik.FeedbackController(kept)
    poses = path.poses(path.sample_times(DT))
    ticks = np.array([controller.q] + [controller.step(a, b) for a, b in itertools.pairwise(poses)])
    np.testing.assert_allclose(ticks, run.q, atol=1e-12)
    farthest = _tool_to_base(ur5, ur5.home) - 0.01
    pulled = fik.FeedbackIK(ur5, task, constraints=[FrameDistance("tool0", "base_link", maximum=farthest)])
    distances = [_tool_to_base(ur5, q) for q in pulled.track(path, progress=False).q]
    assert distances[0] > farthest + 0.009 and max(distances[1:]) <= farthest + 1e-6
    target = path.poses(np.array([0.0]))[0]  # home's pose: beyond the maximum
    held = fik.solve(ur5, target, constraints=[FrameDistance("tool0", "base_link", maximum=farthest)], max_seeds=2)
    assert not held.success and _tool_to_base(ur5, held.q) <= farthest + 1e-4


def test_a_frame_distance_refuses_what_it_cannot_hold_by_name(ur5: fik.Robot) -> None:
    from feedback_ik.constraints import FrameDistance
    from feedback_ik.exceptions import FrameNotFoundError

    with pytest.raises(InvalidParameterError, match="needs minimum=, maximum= or both"):
        FrameDistance("tool0", "base_link")
    with pytest.raises(InvalidParameterError, match=r"minimum 0\.5 m is above its maximum 0\.2 m"):
        FrameDistance("tool0", "base_link", 0.5, 0.2)
    with pytest.raises(InvalidParameterError, match="FrameDistance minimum"):
        FrameDistance("tool0", "base_link", minimum=-0.1)
    with pytest.raises(InvalidParameterError, match="'tool0' and itself"):
        FrameDistance("tool0", "tool0", maximum=0.1)
    with pytest.raises(FrameNotFoundError, match="hand"):
        fik.FeedbackIK(ur5, fik.PoseTask("tool0"), constraints=[FrameDistance("tool0", "hand", maximum=0.1)])


def test_an_axis_kept_in_a_cone_online_and_in_solve(ur5: fik.Robot) -> None:
    """``AxisInCone``: the circle's orientation wobble tilts the tool's z axis 0.125 rad from
    home's; kept within a 0.05 rad cone, the axis stays within it to 1e-5 rad along the run
    and in the controller (the same steps), and a solve to a tilted pose stops at the cone."""
    from feedback_ik.constraints import AxisInCone
    from feedback_ik.standard_paths import se3_test_path

    path = se3_test_path(ur5, duration=5.0)
    task = fik.PoseTask("tool0")
    down = ur5.transform_frame_to_world(ur5.home).rotation[:, 2]

    def tilt(q: np.ndarray) -> float:
        return float(np.arccos(np.clip(ur5.transform_frame_to_world(q).rotation[:, 2] @ down, -1.0, 1.0)))

    free = fik.FeedbackIK(ur5, task).track(path, progress=False)
    assert max(tilt(q) for q in free.q) > 0.12
    cone = AxisInCone("tool0", "z", down, half_angle=0.05)
    kept = fik.FeedbackIK(ur5, task, constraints=[cone])
    run = kept.track(path, progress=False)
    assert max(tilt(q) for q in run.q) <= 0.05 + 1e-5
    controller = fik.FeedbackController(kept)
    poses = path.poses(path.sample_times(DT))[:1001]
    ticks = np.array([controller.q] + [controller.step(a, b) for a, b in itertools.pairwise(poses)])
    np.testing.assert_allclose(ticks, run.q[:1001], atol=1e-12)
    home = ur5.transform_frame_to_world(ur5.home)
    inside = home * pin.SE3(pin.exp3(np.array([0.03, 0.0, 0.0])), np.array([0.02, 0.0, 0.0]))
    solved = fik.solve(ur5, inside, constraints=[cone], max_seeds=4)
    assert solved.success and tilt(solved.q) <= 0.05 + 1e-6
    outside = home * pin.SE3(pin.exp3(np.array([0.3, 0.0, 0.0])), np.zeros(3))
    with pytest.warns(fik.FeedbackIKWarning, match=r"no configuration that keeps the constraints \(AxisInCone"):
        held = fik.solve(ur5, outside, constraints=[cone], max_seeds=2)
    assert not held.success  # a converged pose that breaks the cone is no solution


def test_an_axis_in_cone_refuses_what_it_cannot_hold_by_name(ur5: fik.Robot) -> None:
    from feedback_ik.constraints import AxisInCone
    from feedback_ik.exceptions import FrameNotFoundError

    with pytest.raises(InvalidParameterError, match="axis 'w'; expected one of x, y, z"):
        AxisInCone("tool0", "w")
    with pytest.raises(InvalidParameterError, match="has no length"):
        AxisInCone("tool0", "z", (0.0, 0.0, 0.0))
    with pytest.raises(InvalidParameterError, match=r"half_angle 3\.5 rad; expected an angle in \[0, pi\)"):
        AxisInCone("tool0", "z", half_angle=3.5)
    with pytest.raises(FrameNotFoundError, match="camera"):
        fik.FeedbackIK(ur5, fik.PoseTask("tool0"), constraints=[AxisInCone("camera")])


def test_the_centre_of_mass_stays_over_the_support_polygon_while_a_hand_reaches() -> None:
    """``CenterOfMassInSupport``: Talos's feet held, its left hand sent 50 cm forward and 30 cm
    down. Free, the loop leans the body over and the centre of mass leaves the feet's polygon
    by 28 cm; held 2 cm inside it, the centre of mass stays (to 1e-6 m) and the hand still
    reaches its target."""
    from feedback_ik.constraints import CenterOfMassInSupport

    talos = fik.load_robot("talos")
    feet = [fik.PoseTask("left_sole_link"), fik.PoseTask("right_sole_link")]
    hand = fik.PoseTask("gripper_left_base_link", priority=1)
    support = CenterOfMassInSupport(["left_sole_link", "right_sole_link"], margin=0.02, sole=(0.2, 0.1))
    start = talos.transform_frame_to_world(talos.home, hand.frame)
    goal = start.translation + np.array([0.5, 0.0, -0.3])
    check = support.bind(talos, DT)
    outcomes = []
    for constraints in ([], [support]):
        controller = fik.FeedbackController(fik.FeedbackIK(talos, [*feet, hand], constraints=constraints))
        outside = -np.inf
        for k in range(1300):
            share = min(1.0, k / 1000)
            target = pin.SE3(start.rotation, (1.0 - share) * start.translation + share * goal)
            q = controller.step(targets={hand.name: target})
            outside = max(outside, float(check.rows(q, 0.0)[1].max()))  # > 0: beyond the margin
        reached = np.linalg.norm(talos.transform_frame_to_world(q, hand.frame).translation - goal)
        outcomes.append((outside, reached))
    (free_outside, _), (held_outside, held_reached) = outcomes
    assert free_outside > 0.1 and held_outside <= 1e-6 and held_reached <= 1e-6


def test_a_support_polygon_is_the_convex_hull_of_the_contacts() -> None:
    from feedback_ik.constraints.support import convex_hull

    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.5, 0.0]], dtype=float)
    np.testing.assert_array_equal(convex_hull(square), [[0, 0], [1, 0], [1, 1], [0, 1]])
    assert len(convex_hull(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]))) == 2  # collinear: no polygon


def test_a_support_polygon_refuses_what_it_cannot_hold_by_name() -> None:
    from feedback_ik.constraints import CenterOfMassInSupport

    with pytest.raises(InvalidParameterError, match="contacts are foot frames"):
        CenterOfMassInSupport("left_sole_link")
    with pytest.raises(InvalidParameterError, match="CenterOfMassInSupport margin"):
        CenterOfMassInSupport(["a", "b"], margin=-0.01)
    with pytest.raises(InvalidParameterError, match="CenterOfMassInSupport sole"):
        CenterOfMassInSupport(["a", "b"], sole=(0.2, 0.0))
    with pytest.raises(InvalidParameterError, match="contact points of 'a'"):
        CenterOfMassInSupport({"a": [[0.0, np.nan, 0.0]]})


def test_a_tool_kept_within_10_degrees_of_vertical_through_a_path_that_tilts_it_30(ur5: fik.Robot) -> None:
    """Issue 27's cone: the UR5's tool, pointing down at home, asked to tilt 30 degrees; kept
    within 10 degrees of vertical at every step (to 1e-4 degree, second order in the step),
    the orientation gives way and the position holds."""
    from feedback_ik.constraints import AxisInCone
    from feedback_ik.trajectories import PoseFunctionTrajectory

    start = ur5.transform_frame_to_world(ur5.home, "tool0")
    down = np.array([0.0, 0.0, -1.0])
    assert start.rotation[:, 2] @ down > 1.0 - 1e-12

    def pose(t: float) -> pin.SE3:
        return start * pin.SE3(pin.exp3(np.array([np.radians(30.0) * min(t / 2.0, 1.0), 0.0, 0.0])), np.zeros(3))

    def tilt(q: np.ndarray) -> float:  # [deg]
        return float(
            np.degrees(np.arccos(np.clip(ur5.transform_frame_to_world(q, "tool0").rotation[:, 2] @ down, -1, 1)))
        )

    path = PoseFunctionTrajectory(pose, duration=3.0)
    task = fik.PoseTask("tool0")
    assert max(tilt(q) for q in fik.FeedbackIK(ur5, task).track(path, progress=False).q) > 29.9
    cone = AxisInCone("tool0", "z", down, np.radians(10.0))
    held = fik.FeedbackIK(ur5, task, constraints=[cone]).track(path, progress=False)
    assert max(tilt(q) for q in held.q) <= 10.0 + 1e-4
    assert held.position_iae.max() <= 1e-5


def test_talos_on_one_foot_keeps_its_centre_of_mass_over_it_while_the_other_foot_and_a_hand_move() -> None:
    """Issue 27's balance: the centre of mass first moved over the left foot; then the right
    foot lifted 10 cm and the left hand sent 50 cm forward and 20 cm down. Free, the centre of
    mass leaves the left sole's polygon by 23 cm; held 2 cm inside it, it stays there at every
    step (to 1e-7 m, checked on each tick's q) while the foot and the hand reach their targets
    and the left sole holds."""
    from feedback_ik.constraints import CenterOfMassInSupport
    from feedback_ik.kinematics import KinematicsContext

    talos = fik.load_robot("talos")
    left, com = fik.PoseTask("left_sole_link"), fik.CenterOfMassTask()
    sole = talos.transform_frame_to_world(talos.home, "left_sole_link")
    context = KinematicsContext(talos, (), center_of_mass=True)
    context.update(talos.home)
    start_com = com.coordinates(context)
    over_left = np.array([sole.translation[0], sole.translation[1], start_com[2]])
    shift = fik.FeedbackController(fik.FeedbackIK(talos, [left, fik.PoseTask("right_sole_link"), com]))
    for k in range(3000):
        share = min(1.0, k / 2000)
        q = shift.step(targets={"center_of_mass": (1.0 - share) * start_com + share * over_left})
    support = CenterOfMassInSupport(["left_sole_link"], margin=0.02, sole=(0.2, 0.1))
    check = support.bind(talos, DT)
    right, hand = fik.PoseTask("right_sole_link", priority=1), fik.PoseTask("gripper_left_base_link", priority=1)
    foot_start, hand_start = (talos.transform_frame_to_world(q, task.frame) for task in (right, hand))
    lift, reach = np.array([0.0, 0.0, 0.1]), np.array([0.5, 0.0, -0.2])
    outcomes = []
    for constraints in ([], [support]):
        controller = fik.FeedbackController(fik.FeedbackIK(talos, [left, right, hand], constraints=constraints), q)
        outside = -np.inf
        for k in range(2000):
            share = min(1.0, k / 1500)
            targets = {
                right.name: pin.SE3(foot_start.rotation, foot_start.translation + share * lift),
                hand.name: pin.SE3(hand_start.rotation, hand_start.translation + share * reach),
            }
            q_k = controller.step(targets=targets)
            outside = max(outside, float(check.rows(q_k, 0.0)[1].max()))
        outcomes.append((outside, q_k))
    (free_outside, _), (held_outside, q_end) = outcomes
    assert free_outside > 0.1 and held_outside <= 1e-7
    foot = talos.transform_frame_to_world(q_end, "right_sole_link").translation
    assert np.linalg.norm(foot - (foot_start.translation + lift)) <= 1e-6
    assert (
        np.linalg.norm(talos.transform_frame_to_world(q_end, hand.frame).translation - (hand_start.translation + reach))
        <= 1e-6
    )
    np.testing.assert_allclose(
        talos.transform_frame_to_world(q_end, "left_sole_link").homogeneous, sole.homogeneous, atol=1e-9
    )


def test_a_rolling_base_never_slides_sideways_while_the_hand_reaches_to_the_side() -> None:
    """TIAGo's tool sent 30 cm to its left over 2 s. Free, the planar base slides sideways;
    with ``RollingBase`` every step's base motion is an arc along the base's heading (its
    sideways part, against the heading half-way through the step, within 1e-12 m, by the
    logged q), and the tool still gets there (1e-4 m) by turning and driving the base."""
    from feedback_ik.constraints import RollingBase

    robot = fik.load_robot("tiago")
    start = robot.transform_frame_to_world(robot.home)
    goal = pin.SE3(start.rotation, start.translation + np.array([0.0, 0.3, 0.0]))

    def pose(t: float) -> pin.SE3:
        share = min(t / 2.0, 1.0)
        share = share * share * (3.0 - 2.0 * share)  # smooth from rest to rest
        return pin.SE3(start.rotation, (1.0 - share) * start.translation + share * goal.translation)

    path = fik.PoseFunctionTrajectory(pose, duration=3.0, name="to the left")
    task = fik.PoseTask("arm_tool_link")

    def sideways(run: fik.TrackingResult) -> float:
        x, y, cos, sin = run.q[:, 0], run.q[:, 1], run.q[:, 2], run.q[:, 3]
        heading = np.unwrap(np.arctan2(sin, cos))
        middle = 0.5 * (heading[1:] + heading[:-1])
        return float(np.abs(-np.sin(middle) * np.diff(x) + np.cos(middle) * np.diff(y)).max())

    free = fik.FeedbackIK(robot, task).track(path)
    held = fik.FeedbackIK(robot, task, constraints=[RollingBase()]).track(path)
    assert sideways(free) > 1e-5
    assert sideways(held) <= 1e-12
    reached = robot.transform_frame_to_world(held.q[-1])
    assert np.linalg.norm(reached.translation - goal.translation) <= 1e-4


def test_a_rolling_base_needs_a_planar_base_and_says_so() -> None:
    from feedback_ik.constraints import RollingBase

    with pytest.raises(InvalidParameterError, match=r"needs a planar joint .* 'ur5' has a fixed base"):
        fik.FeedbackIK(fik.load_robot("ur5"), fik.PoseTask("tool0"), constraints=[RollingBase()])
    with pytest.raises(InvalidParameterError, match="RollingBase joint is a joint name"):
        RollingBase(3)  # type: ignore[arg-type]
