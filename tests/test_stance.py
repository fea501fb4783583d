"""A floating-base robot's default home is a stance: its feet level (as in the URDF's zero
configuration) and on one plane, on humanoids and quadrupeds that the project has no
descriptor for, loaded by path with ``floating_base=True``."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.conditioning import well_conditioned_configuration
from feedback_ik.exceptions import FeedbackIKWarning
from feedback_ik.robots import robot_descriptor
from feedback_ik.stance import STANCE_TOLERANCE, find_feet

ROBOTS = robot_descriptor("ur5").urdf_path.parents[2]
LEGGED = {
    "talos": (robot_descriptor("talos").urdf_path, ("left_sole_link", "right_sole_link")),
    "romeo": (ROBOTS / "romeo_description/urdf/romeo.urdf", ("l_sole", "r_sole")),
    "g1": (ROBOTS / "g1_description/urdf/g1_29dof_rev_1_0.urdf", ("left_ankle_roll_link", "right_ankle_roll_link")),
    "solo12": (robot_descriptor("solo12").urdf_path, ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")),
    "go2": (ROBOTS / "go2_description/urdf/go2.urdf", ("FL_foot", "FR_foot", "RL_foot", "RR_foot")),
}


@pytest.mark.parametrize("name", sorted(LEGGED))
def test_a_floating_base_home_stands_on_level_feet_on_one_plane(name: str) -> None:
    path, feet = LEGGED[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackIKWarning)  # missing meshes, some mimic notes
        robot = fik.load_urdf(path, floating_base=True)
    assert find_feet(robot) == feet
    zero = np.array(pin.neutral(robot.model))
    poses = [robot.transform_frame_to_world(robot.home, foot) for foot in feet]
    for foot, pose in zip(feet, poses, strict=True):  # level: the orientation of the standing URDF
        level = robot.transform_frame_to_world(zero, foot).rotation
        assert np.linalg.norm(pin.log3(level.T @ pose.rotation)) <= STANCE_TOLERANCE, foot
    heights = [pose.translation[2] for pose in poses]
    assert max(heights) - min(heights) <= STANCE_TOLERANCE
    assert robot.check_configuration(robot.home) is not None  # within the limits


@pytest.mark.parametrize("name", ["ur5", "panda", "baxter"])
def test_a_robot_without_legs_has_no_feet_even_on_a_floating_base(name: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackIKWarning)
        robot = fik.load_urdf(robot_descriptor(name).urdf_path, floating_base=True)
    assert find_feet(robot) == () == find_feet(fik.load_urdf(robot_descriptor(name).urdf_path))
    np.testing.assert_array_equal(robot.home, well_conditioned_configuration(robot))  # no stance solve
