"""Pose inputs must be rigid motions: a sheared or scaled rotation, a wrong bottom row or a NaN
is refused with how far off it is, in solve, in a pose trajectory and in the controller."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.exceptions import InvalidParameterError, ShapeMismatchError

SHEAR = np.array([[1.0, 0.3, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="module")
def home_pose(ur5: fik.Robot) -> pin.SE3:
    return ur5.transform_frame_to_world(ur5.home)


def sheared(pose: pin.SE3) -> pin.SE3:
    return pin.SE3(pose.rotation @ SHEAR, pose.translation)


def test_solve_refuses_a_sheared_or_scaled_rotation(ur5: fik.Robot, home_pose: pin.SE3) -> None:
    with pytest.raises(InvalidParameterError, match=r"not a rigid motion: its rotation is 0\.3\d* from orthonormal"):
        fik.solve(ur5, sheared(home_pose))
    scaled = home_pose.homogeneous.copy()
    scaled[:3, :3] *= 1.001
    with pytest.raises(InvalidParameterError, match=r"not a rigid motion"):
        fik.solve(ur5, scaled)


def test_solve_refuses_a_wrong_bottom_row_or_a_nan(ur5: fik.Robot, home_pose: pin.SE3) -> None:
    matrix = home_pose.homogeneous.copy()
    matrix[3] = [5.0, 5.0, 5.0, 7.0]
    with pytest.raises(InvalidParameterError, match=r"bottom row is \[5\.0, 5\.0, 5\.0, 7\.0\]"):
        fik.solve(ur5, matrix)
    matrix = home_pose.homogeneous.copy()
    matrix[3, 0] = np.nan
    with pytest.raises(InvalidParameterError, match="not finite"):
        fik.solve(ur5, matrix)
    with pytest.raises(ShapeMismatchError, match="4x4 homogeneous matrix"):
        fik.solve(ur5, "abc")


def test_a_rigid_target_from_round_off_is_accepted(ur5: fik.Robot, home_pose: pin.SE3) -> None:
    """A pose that is rigid to round-off (a product of many rotations) passes the 1e-9 check."""
    pose = home_pose
    for _ in range(1000):
        pose = pose * pin.exp6(np.array([0.0, 0.0, 0.0, 0.001, 0.002, 0.003]))
    assert fik.solve(ur5, pose).success


def test_tracking_a_sheared_trajectory_is_refused_with_its_time(ur5: fik.Robot, home_pose: pin.SE3) -> None:
    times = np.linspace(0.0, 1.0, 11)
    poses = [home_pose] * 5 + [sheared(home_pose)] + [home_pose] * 5
    with pytest.raises(InvalidParameterError, match=r"pose 5 \(t = 0\.5 s\) .* not a rigid motion"):
        fik.SampledPoseTrajectory(times, poses)  # refused as it is made, before any run


def test_the_controller_refuses_a_sheared_target(ur5: fik.Robot, home_pose: pin.SE3) -> None:
    controller = fik.FeedbackController(fik.FeedbackIK(ur5, fik.PoseTask("tool0")))
    with pytest.raises(InvalidParameterError, match=r"target is not a rigid motion"):
        controller.step(sheared(home_pose))
    assert controller.steps == 0
