"""Shared fixtures: the stock robots, each loaded once per session, and a seeded generator."""

from __future__ import annotations

import numpy as np
import pytest

import feedback_ik
from feedback_ik import Robot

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
