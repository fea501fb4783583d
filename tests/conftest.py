"""Shared fixtures: the stock robots, each loaded once per session, and a seeded generator."""

from __future__ import annotations

import os

import numpy as np
import pytest

import feedback_ik
from feedback_ik import Robot

#: Every process this test session starts carries this variable (subprocesses inherit it), so
#: that a test can tell its own helper processes, orphaned or not, from those of the session's
#: other workers (pytest-xdist runs several sessions side by side).
SESSION_MARKER = "FEEDBACK_IK_TEST_SESSION"
os.environ[SESSION_MARKER] = str(os.getpid())

ROBOT_NAMES = ("scara", "ur5", "panda")


@pytest.fixture(scope="session")
def scara() -> Robot:
    """The paper's 4-DOF SCARA, from this project's ``urdf/scara.urdf``."""
    return feedback_ik.load_robot("scara")


@pytest.fixture(scope="session")
def ur5() -> Robot:
    """The 6-DOF UR5 of example-robot-data."""
    return feedback_ik.load_robot("ur5")


@pytest.fixture(scope="session")
def panda() -> Robot:
    """The 7-DOF Panda of example-robot-data, fingers locked."""
    return feedback_ik.load_robot("panda")


@pytest.fixture
def rng() -> np.random.Generator:
    """A generator seeded afresh for every test, so each test is reproducible alone."""
    return np.random.default_rng(0)


#: Every stock arm of example-robot-data (the SCARA is this project's own URDF).
ARM_NAMES = ("ur5", "ur10", "panda", "xarm7", "kinova", "z1", "so101", "talos_arm")


@pytest.fixture(scope="session")
def ur10() -> Robot:
    """The 6-DOF UR10 of example-robot-data."""
    return feedback_ik.load_robot("ur10")


@pytest.fixture(scope="session")
def xarm7() -> Robot:
    """The 7-DOF xArm7 of example-robot-data."""
    return feedback_ik.load_robot("xarm7")


@pytest.fixture(scope="session")
def kinova() -> Robot:
    """The 6-DOF Kinova JACO2 of example-robot-data; joints 1, 4 and 6 are continuous (nq = 9)."""
    return feedback_ik.load_robot("kinova")


@pytest.fixture(scope="session")
def z1() -> Robot:
    """The 6-DOF Unitree Z1 of example-robot-data, gripper locked."""
    return feedback_ik.load_robot("z1")


@pytest.fixture(scope="session")
def so101() -> Robot:
    """The 5-DOF SO-101 of example-robot-data, gripper locked."""
    return feedback_ik.load_robot("so101")


@pytest.fixture(scope="session")
def talos_arm() -> Robot:
    """The 6-DOF left arm of Talos from example-robot-data, gripper locked."""
    return feedback_ik.load_robot("talos_arm")


@pytest.fixture(scope="session", params=ARM_NAMES)
def arm(request: pytest.FixtureRequest) -> Robot:
    """Each stock arm in turn; the same object as its own session fixture, so loaded once."""
    return request.getfixturevalue(request.param)
