"""Task errors and Jacobians: finite-difference checks on every stock robot.

The convention is ``de/dt = rate - J_x dq/dt``: at a fixed target the error decreases
along ``J_x``, so ``(e(q - h dq) - e(q + h dq)) / (2 h) = J_x dq + O(h^2)``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik import PoseTask, PositionTask, PositionYawTask, Robot
from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.tasks import FRAME_JACOBIAN_REFERENCE, Task, make_task, wrap_angle, wrap_angles, yaw_of

ROBOTS = ("scara", "ur5", "panda")
TASK_TYPES = (PositionTask, PositionYawTask, PoseTask)
SAMPLES = 25
STEP = 1e-6
TOLERANCE = 1e-6


class At:
    """A kinematics context of one frame pose (and Jacobian), as a task reads it."""

    def __init__(self, transform: pin.SE3, frame_jacobian: np.ndarray | None = None) -> None:
        self.transform, self.jacobian = transform, frame_jacobian

    def transform_frame_to_world(self, frame: str) -> pin.SE3:
        return self.transform

    def frame_jacobian(self, frame: str) -> np.ndarray:
        return self.jacobian


def placement(robot: Robot, q: np.ndarray, frame_id: int) -> pin.SE3:
    pin.forwardKinematics(robot.model, robot.data, q)
    return pin.updateFramePlacement(robot.model, robot.data, frame_id).copy()


def task_jacobian(robot: Robot, task: Task, q: np.ndarray, target) -> np.ndarray:
    """``J_x`` exactly as the loop builds it: frame Jacobian, then the frame's placement."""
    frame_id = robot.frame_id(task.frame)
    frame_jacobian = pin.computeFrameJacobian(robot.model, robot.data, q, frame_id, FRAME_JACOBIAN_REFERENCE)
    transform = pin.updateFramePlacement(robot.model, robot.data, frame_id)
    return np.asarray(task.jacobian(At(transform, frame_jacobian), target))


def task_error(robot: Robot, task: Task, q: np.ndarray, target) -> np.ndarray:
    return np.asarray(task.error(At(placement(robot, q, robot.frame_id(task.frame))), target))


def horizontal_norm_squared(transform: pin.SE3) -> float:
    ax, ay, _ = transform.rotation[:, 0]
    return ax * ax + ay * ay


def random_configuration(robot: Robot, task: Task, rng: np.random.Generator) -> np.ndarray:
    """A random configuration; for the yaw task, one where the yaw is well defined."""
    frame_id = robot.frame_id(task.frame)
    while True:
        q = robot.random_configuration(rng)
        if not isinstance(task, PositionYawTask) or horizontal_norm_squared(placement(robot, q, frame_id)) > 0.05:
            return q


def random_target(task: Task, transform: pin.SE3, rng: np.random.Generator):
    """A random target near the current pose, away from the cut of the yaw and of log6."""
    if isinstance(task, PositionTask):
        return transform.translation + rng.normal(scale=0.3, size=3)
    if isinstance(task, PositionYawTask):
        yaw = yaw_of(transform.rotation) + rng.uniform(-2.5, 2.5)
        return np.concatenate([transform.translation + rng.normal(scale=0.3, size=3), [wrap_angle(yaw)]])
    axis = rng.normal(size=3)
    rotation = rng.uniform(0.0, 2.5) * axis / np.linalg.norm(axis)
    return transform * pin.exp6(np.concatenate([rng.normal(scale=0.3, size=3), rotation]))


def satisfied_target(task: Task, transform: pin.SE3):
    if isinstance(task, PoseTask):
        return transform.copy()
    return np.array(task.coordinates(At(transform)))


def finite_difference(robot: Robot, task: Task, q: np.ndarray, target, dq: np.ndarray) -> np.ndarray:
    model = robot.model
    forward = task_error(robot, task, pin.integrate(model, q, STEP * dq), target)
    backward = task_error(robot, task, pin.integrate(model, q, -STEP * dq), target)
    return (backward - forward) / (2.0 * STEP)


def assert_close(finite: np.ndarray, analytic: np.ndarray) -> None:
    scale = max(1.0, float(np.linalg.norm(analytic)))
    assert np.linalg.norm(finite - analytic) <= TOLERANCE * scale, (finite, analytic)


@pytest.mark.parametrize("task_type", TASK_TYPES, ids=lambda cls: cls.__name__)
@pytest.mark.parametrize("robot_name", ROBOTS)
def test_jacobian_matches_finite_differences(request, robot_name, task_type, rng):
    robot = request.getfixturevalue(robot_name)
    task = task_type(robot.end_effector)
    frame_id = robot.frame_id(task.frame)
    for _ in range(SAMPLES):
        q = random_configuration(robot, task, rng)
        target = random_target(task, placement(robot, q, frame_id), rng)
        jacobian = task_jacobian(robot, task, q, target)
        assert jacobian.shape == (task.dim, robot.nv)
        dq = rng.normal(size=robot.nv)
        dq /= np.linalg.norm(dq)
        assert_close(finite_difference(robot, task, q, target, dq), jacobian @ dq)


@pytest.mark.parametrize("task_type", TASK_TYPES, ids=lambda cls: cls.__name__)
@pytest.mark.parametrize("robot_name", ROBOTS)
def test_jacobian_columns_match_finite_differences(request, robot_name, task_type, rng):
    """Every joint separately, at a few configurations: no column is wrong or swapped."""
    robot = request.getfixturevalue(robot_name)
    task = task_type(robot.end_effector)
    frame_id = robot.frame_id(task.frame)
    for _ in range(3):
        q = random_configuration(robot, task, rng)
        target = random_target(task, placement(robot, q, frame_id), rng)
        jacobian = task_jacobian(robot, task, q, target)
        for joint in range(robot.nv):
            dq = np.zeros(robot.nv)
            dq[joint] = 1.0
            assert_close(finite_difference(robot, task, q, target, dq), jacobian[:, joint])


@pytest.mark.parametrize("task_type", TASK_TYPES, ids=lambda cls: cls.__name__)
@pytest.mark.parametrize("robot_name", ROBOTS)
def test_satisfied_task_has_zero_error(request, robot_name, task_type, rng):
    robot = request.getfixturevalue(robot_name)
    task = task_type(robot.end_effector)
    frame_id = robot.frame_id(task.frame)
    for _ in range(10):
        q = random_configuration(robot, task, rng)
        target = satisfied_target(task, placement(robot, q, frame_id))
        error = task_error(robot, task, q, target)
        assert error.shape == (task.dim,)
        np.testing.assert_allclose(error, 0.0, atol=1e-12)


@pytest.mark.parametrize("task_type", TASK_TYPES, ids=lambda cls: cls.__name__)
def test_error_is_target_minus_measured_in_sign(scara, task_type):
    """Moving the target ahead of the frame along +x gives a positive first error component."""
    task = task_type("tool")
    transform = placement(scara, scara.home, scara.frame_id("tool"))
    if isinstance(task, PoseTask):
        ahead = pin.SE3(np.eye(3), np.array([0.01, 0.0, 0.0]))
        target = transform * ahead
    else:
        target = satisfied_target(task, transform)
        target[0] += 0.01
    error = task.error(At(transform), target)
    assert error[0] == pytest.approx(0.01, abs=1e-12)
    np.testing.assert_allclose(error[1:], 0.0, atol=1e-12)


@pytest.mark.parametrize("robot_name", ["ur5", "panda"])
def test_yaw_row_on_a_tilted_x_axis(request, robot_name, rng):
    """Where the frame's x axis is not horizontal, the yaw rate is not omega_z alone."""
    robot = request.getfixturevalue(robot_name)
    task = PositionYawTask(robot.end_effector)
    frame_id = robot.frame_id(task.frame)
    checked = 0
    while checked < SAMPLES:
        q = robot.random_configuration(rng)
        transform = placement(robot, q, frame_id)
        a_z = transform.rotation[2, 0]
        if abs(a_z) < 0.3 or horizontal_norm_squared(transform) < 0.05:
            continue
        target = random_target(task, transform, rng)
        jacobian = task_jacobian(robot, task, q, target)
        frame_jacobian = pin.computeFrameJacobian(robot.model, robot.data, q, frame_id, pin.LOCAL_WORLD_ALIGNED)
        # The omega_z-only row (right for a SCARA) is measurably wrong here...
        assert np.linalg.norm(jacobian[3] - frame_jacobian[5]) > 1e-3
        # ...and the full row passes the finite-difference check.
        dq = rng.normal(size=robot.nv)
        dq /= np.linalg.norm(dq)
        assert_close(finite_difference(robot, task, q, target, dq), jacobian @ dq)
        checked += 1


def test_yaw_row_on_scara_is_omega_z(scara, rng):
    task = PositionYawTask("tool")
    frame_id = scara.frame_id("tool")
    for _ in range(10):
        q = scara.random_configuration(rng)
        target = random_target(task, placement(scara, q, frame_id), rng)
        jacobian = task_jacobian(scara, task, q, target)
        np.testing.assert_allclose(jacobian[3], [1.0, 1.0, 0.0, -1.0], atol=1e-12)


def test_yaw_row_stays_finite_with_a_vertical_x_axis(rng):
    task = PositionYawTask("tool")
    # x axis along world z: the yaw is undefined there.
    rotation = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    transform = pin.SE3(rotation, np.zeros(3))
    jacobian = task.jacobian(At(transform, rng.normal(size=(6, 5))), np.zeros(4))
    assert jacobian.shape == (4, 5)
    assert np.all(np.isfinite(jacobian))


def test_pose_jacobian_at_the_target_is_the_local_frame_jacobian(ur5, rng):
    task = PoseTask(ur5.end_effector)
    frame_id = ur5.frame_id(task.frame)
    q = ur5.random_configuration(rng)
    target = placement(ur5, q, frame_id)
    local = pin.computeFrameJacobian(ur5.model, ur5.data, q, frame_id, pin.LOCAL)
    np.testing.assert_allclose(task_jacobian(ur5, task, q, target), local, atol=1e-12)


def test_frame_jacobian_reference_updates_the_placement(ur5):
    """The integrator reads the frame pose right after the Jacobian call: the reference
    frame must be one for which Pinocchio updates it (LOCAL does not)."""
    frame_id = ur5.frame_id("tool0")
    q = ur5.random_configuration(np.random.default_rng(3))
    data = ur5.model.createData()
    pin.computeFrameJacobian(ur5.model, data, q, frame_id, FRAME_JACOBIAN_REFERENCE)
    placement = pin.updateFramePlacement(ur5.model, data, frame_id)
    expected = ur5.transform_frame_to_world(q)
    assert np.allclose(placement.homogeneous, expected.homogeneous, atol=1e-12)


@pytest.mark.parametrize(
    ("angle", "expected"),
    [
        (0.0, 0.0),
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (3.0 * math.pi, math.pi),
        (2.0 * math.pi, 0.0),
        (0.5 + 4.0 * math.pi, 0.5),
        (-0.5 - 6.0 * math.pi, -0.5),
    ],
)
def test_wrap_angle(angle, expected):
    assert wrap_angle(angle) == pytest.approx(expected, abs=1e-12)
    assert float(wrap_angles(np.array([angle]))[0]) == pytest.approx(expected, abs=1e-12)


def test_wrap_angles_lands_in_half_open_interval(rng):
    angles = rng.uniform(-50.0, 50.0, size=10_000)
    wrapped = wrap_angles(angles)
    assert np.all(wrapped > -math.pi)
    assert np.all(wrapped <= math.pi)
    np.testing.assert_allclose(np.cos(wrapped), np.cos(angles), atol=1e-12)
    np.testing.assert_allclose(np.sin(wrapped), np.sin(angles), atol=1e-12)


def test_yaw_error_is_wrapped(scara, rng):
    task = PositionYawTask("tool")
    transform = placement(scara, scara.random_configuration(rng), scara.frame_id("tool"))
    coordinates = np.array(task.coordinates(At(transform)))
    for turns in (-3, -1, 1, 2, 5):
        for delta in (-3.0, -0.3, 0.0, 0.7, 3.1):
            target = coordinates.copy()
            target[3] += delta + 2.0 * math.pi * turns
            assert task.error(At(transform), target)[3] == pytest.approx(delta, abs=1e-9)
    for yaw in rng.uniform(-50.0, 50.0, size=500):
        target = coordinates.copy()
        target[3] = yaw
        error = task.error(At(transform), target)[3]
        assert -math.pi < error <= math.pi


def test_coordinates_of_each_task(scara):
    transform = placement(scara, scara.home, scara.frame_id("tool"))
    np.testing.assert_array_equal(PositionTask("tool").coordinates(At(transform)), transform.translation)
    position_yaw = PositionYawTask("tool").coordinates(At(transform))
    np.testing.assert_array_equal(position_yaw[:3], transform.translation)
    assert position_yaw[3] == pytest.approx(yaw_of(transform.rotation))
    pose = PoseTask("tool").coordinates(At(transform))
    assert pose.shape == (7,)
    np.testing.assert_allclose(pin.XYZQUATToSE3(pose).homogeneous, transform.homogeneous, atol=1e-12)


def test_coordinates_from_errors_inverts_the_error(rng):
    targets = rng.uniform(-3.0, 3.0, size=(20, 4))
    coordinates = rng.uniform(-3.0, 3.0, size=(20, 4))
    errors = targets - coordinates
    errors[:, 3] = wrap_angles(errors[:, 3])
    np.testing.assert_allclose(PositionYawTask("f").coordinates_from_errors(targets, errors), coordinates, atol=1e-12)
    np.testing.assert_allclose(
        PositionTask("f").coordinates_from_errors(targets[:, :3], errors[:, :3]), coordinates[:, :3], atol=1e-12
    )
    with pytest.raises(NotImplementedError):
        PoseTask("f").coordinates_from_errors(targets, errors)


def test_target_rates_wrap_the_yaw():
    targets = np.array([[0.0, 0.0, 0.0, math.pi - 0.01], [0.1, 0.0, 0.0, -math.pi + 0.01]])
    rates = PositionYawTask("f").target_rates(targets, 0.1)
    np.testing.assert_allclose(rates, [[1.0, 0.0, 0.0, 0.2]], atol=1e-9)
    np.testing.assert_allclose(PositionTask("f").target_rates(targets[:, :3], 0.1), [[1.0, 0.0, 0.0]])


def test_make_task():
    assert type(make_task("position", "tool")) is PositionTask
    assert type(make_task("position_yaw", "tool")) is PositionYawTask
    assert type(make_task("pose", "tool")) is PoseTask
    assert make_task("pose", "tool").frame == "tool"
    with pytest.raises(InvalidParameterError, match="unknown task kind 'wrench'"):
        make_task("wrench", "tool")


def test_a_centre_of_mass_task_on_a_robot_without_mass_is_refused_by_its_cause() -> None:
    """A massless URDF's centre of mass is undefined: the run used to stop on a non-finite
    state with advice to check the gains."""
    light = (
        '<robot name="light"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/>'
        '<child link="b"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    robot = fik.load_urdf(light, end_effector="b")
    with pytest.raises(InvalidParameterError, match=r"robot 'light' has no mass .* centre of mass is undefined"):
        fik.FeedbackIK(robot, fik.CenterOfMassTask())
