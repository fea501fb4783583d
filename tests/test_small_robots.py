"""Robots at the small end: one degree of freedom (Pinocchio returns its frame Jacobians as
``(6,)`` vectors) and none at all."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.laws import FeedbackLaw
from feedback_ik.maps import JointMap
from feedback_ik.tasks import make_task
from feedback_ik.trajectories import PoseCoordinatesTrajectory

DATA = Path(__file__).parent / "data"
LAWS = [(fik.PDSMCLaw(), fik.JacobianTranspose()), (fik.ProportionalLaw(), fik.DampedLeastSquares())]


@pytest.fixture(scope="module")
def one_joint() -> fik.Robot:
    return fik.load_urdf(DATA / "one_joint.urdf")


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
@pytest.mark.parametrize(("law", "joint_map"), LAWS, ids=["pd-smc-jt", "p-dls"])
@pytest.mark.parametrize("kind", ["pose", "position", "position_yaw"])
def test_one_joint_tracks_with_every_task_law_and_map(
    one_joint: fik.Robot, law: FeedbackLaw, joint_map: JointMap, kind: str, compiled: bool
) -> None:
    """A target the single joint can reach, from 0.1 rad away: every task, law and map, compiled
    or not, gets there (the tip turns on a circle about the joint's z axis)."""
    assert one_joint.nq == one_joint.nv == 1
    start = one_joint.transform_frame_to_world(np.array([0.3]))
    path = fik.CirclePoseTrajectory(start, radius=0.0, wobble=0.0, duration=0.3)
    trajectory = path if kind == "pose" else PoseCoordinatesTrajectory(path, yaw=kind == "position_yaw")
    solver = fik.FeedbackIK(one_joint, make_task(kind, "tip"), law, joint_map, compiled=compiled)
    result = solver.track(trajectory, q0=[0.2], progress=False)
    assert np.isfinite(result.q).all()
    assert np.abs(result.e[-1]).max() <= 1e-5
    assert abs(result.q[-1, 0] - 0.3) <= 1e-5


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_one_joint_solves_and_steps_online(one_joint: fik.Robot, compiled: bool) -> None:
    target = one_joint.transform_frame_to_world(np.array([-1.1]))
    solution = fik.solve(one_joint, target, compiled=compiled)
    assert solution.success and abs(solution.q[0] + 1.1) <= 1e-5
    controller = fik.FeedbackController(fik.FeedbackIK(one_joint, fik.PoseTask("tip"), compiled=compiled), q0=[-1.0])
    for _ in range(300):
        q = controller.step(target)
    assert abs(q[0] + 1.1) <= 1e-4


def test_a_robot_without_a_movable_joint_is_refused_clearly() -> None:
    robot = fik.load_urdf(DATA / "no_joint.urdf")
    assert robot.nv == 0
    assert robot.workspace.radius <= 1e-9  # it reaches only where its frame is
    with pytest.raises(InvalidParameterError, match=r"no movable joint \(nv = 0\)"):
        fik.FeedbackIK(robot, fik.PositionTask("tip"))
    with pytest.raises(InvalidParameterError, match=r"no movable joint"):
        fik.solve(robot, robot.transform_frame_to_world(np.zeros(0)))
