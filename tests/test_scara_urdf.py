"""The SCARA URDF against the paper's closed-form forward kinematics, eq. (7)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from feedback_ik import PaperTrajectory
from feedback_ik.tasks import wrap_angle, yaw_of

L11, L12, L2, L4 = 1.0, 0.1, 1.0, 1.0
SAMPLES = 500


def paper_position(t1: float, t2: float, d3: float) -> np.ndarray:
    """Eq. (7), position of the tool frame."""
    return np.array(
        [
            L2 * math.cos(t1 + t2) + L11 * math.cos(t1),
            L2 * math.sin(t1 + t2) + L11 * math.sin(t1),
            L12 + d3 - L4,
        ]
    )


def paper_rotation(t1: float, t2: float, t4: float) -> np.ndarray:
    """Eq. (7), orientation of the tool frame."""
    c, s = math.cos(t1 + t2 - t4), math.sin(t1 + t2 - t4)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


@pytest.fixture
def configurations(scara, rng) -> np.ndarray:
    """Random configurations drawn uniformly within the SCARA's joint limits."""
    return rng.uniform(scara.lower_limits, scara.upper_limits, size=(SAMPLES, scara.nq))


def test_joint_names_and_order(scara):
    assert scara.joint_names == ("theta1", "theta2", "d3", "theta4")
    assert scara.nq == scara.nv == 4


def test_tool_frame_exists_and_is_the_end_effector(scara):
    assert "tool" in scara.frame_names
    assert scara.end_effector == "tool"


def test_sampled_configurations_respect_limits(scara, configurations):
    assert np.all(configurations >= scara.lower_limits)
    assert np.all(configurations <= scara.upper_limits)
    # The prismatic quill d3 spans its whole range, so z is exercised too.
    assert np.ptp(configurations[:, 2]) > 2.5


def test_tool_position_matches_eq7(scara, configurations):
    for q in configurations:
        t1, t2, d3, _ = q
        position = scara.transform_frame_to_world(q, "tool").translation
        np.testing.assert_allclose(position, paper_position(t1, t2, d3), rtol=0.0, atol=1e-12)


def test_tool_rotation_matches_eq7(scara, configurations):
    for q in configurations:
        t1, t2, _, t4 = q
        rotation = scara.transform_frame_to_world(q, "tool").rotation
        np.testing.assert_allclose(rotation, paper_rotation(t1, t2, t4), rtol=0.0, atol=1e-12)


def test_yaw_is_theta1_plus_theta2_minus_theta4(scara, configurations):
    for q in configurations:
        t1, t2, _, t4 = q
        yaw = yaw_of(scara.transform_frame_to_world(q, "tool").rotation)
        expected = wrap_angle(t1 + t2 - t4)
        assert -math.pi < yaw <= math.pi
        # Compare on the circle: both sides may sit on either side of the +-pi cut.
        assert abs(wrap_angle(yaw - expected)) <= 1e-12


def test_home_posture_starts_the_reachable_paper_trajectory(scara):
    """The descriptor's home is the configuration of eq. (20)-(22) at t = 0 without offset."""
    pose = scara.transform_frame_to_world(scara.home)
    start = PaperTrajectory(reachable=True).positions(np.array([0.0]))[0]
    np.testing.assert_allclose(pose.translation, start[:3], atol=1e-12)
    assert abs(yaw_of(pose.rotation) - start[3]) <= 1e-12
