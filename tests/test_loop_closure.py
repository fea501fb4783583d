"""Closed chains as a spanning tree and a ``LoopClosure``: a planar four-bar whose rocker is
checked against the linkage's closed-form position, its assembly from an open guess, and a
weld that makes one branch follow another."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik.constraints import LoopClosure
from feedback_ik.exceptions import FeedbackIKWarning, FrameNotFoundError, InvalidParameterError
from feedback_ik.trajectories import WaypointTrajectory

FOUR_BAR = Path(__file__).resolve().parent / "data" / "four_bar.urdf"
CRANK, COUPLER, ROCKER, GROUND = 0.1, 0.35, 0.3, 0.4  # [m], as in the URDF


def closed_configuration(crank: float) -> np.ndarray:
    """The four-bar's joints at a crank angle [rad], in closed form: the coupler's tip is the
    upper intersection of the circle of radius COUPLER about the crank's end and the circle of
    radius ROCKER about the rocker's pivot."""
    ax, ay = CRANK * math.cos(crank), CRANK * math.sin(crank)
    dx, dy = GROUND - ax, -ay
    apart = math.hypot(dx, dy)
    along = (COUPLER**2 - ROCKER**2 + apart**2) / (2.0 * apart)
    height = math.sqrt(COUPLER**2 - along**2)
    bx, by = ax + (along * dx - height * dy) / apart, ay + (along * dy + height * dx) / apart
    return np.array([crank, math.atan2(by - ay, bx - ax) - crank, math.atan2(by, bx - GROUND)])


@pytest.fixture(scope="module")
def four_bar() -> fik.Robot:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackIKWarning)  # three joints for a 2-D coupler point: no pose task
        return fik.load_urdf(FOUR_BAR, end_effector="coupler_tip", home=closed_configuration(math.pi / 2))


def test_a_four_bar_stays_closed_and_its_rocker_moves_as_the_linkage_does(four_bar: fik.Robot) -> None:
    """The crank turned 60 degrees in 1 s: the loop stays closed to 1e-10 m at every step (the
    run projects each step's end onto the closure) and the rocker, which no task drives, is
    where the closed form puts it, to 1e-6 rad."""
    closure = LoopClosure("coupler_tip", "rocker_tip")
    times = np.linspace(0.0, 1.0, 11)
    crank = fik.JointTask(joints=["crank_joint"])
    path = WaypointTrajectory(
        times, np.array([closed_configuration(math.pi / 2 + math.radians(60) * t) for t in times])
    )
    run = fik.FeedbackIK(four_bar, [crank], constraints=[closure], posture=None).track({crank: path}, progress=False)
    bound = closure.bind(four_bar, 1e-3)
    assert max(float(np.linalg.norm(bound.residual(q))) for q in run.q) <= 1e-10
    rocker = np.array([closed_configuration(q[0])[2] for q in run.q])
    assert np.abs(run.q[:, 2] - rocker).max() <= 1e-6
    assert abs(run.q[-1, 0] - (math.pi / 2 + math.radians(60))) <= 1e-5


def test_an_open_guess_is_assembled_in_a_few_ticks(four_bar: fik.Robot) -> None:
    """From a tree whose tips are 13.6 cm apart, the closure's rows close the loop: the error
    falls quadratically, below 1e-12 m within five ticks."""
    closure = LoopClosure("coupler_tip", "rocker_tip")
    guess = closed_configuration(math.pi / 2) + np.array([0.0, 0.2, -0.3])
    bound = closure.bind(four_bar, 1e-3)
    assert np.linalg.norm(bound.residual(guess)) > 0.1
    crank = fik.JointTask(joints=["crank_joint"])
    controller = fik.FeedbackController(fik.FeedbackIK(four_bar, [crank], constraints=[closure], posture=None), guess)
    residuals = [float(np.linalg.norm(bound.residual(controller.step(guess)))) for _ in range(5)]
    assert residuals[-1] <= 1e-12 and residuals[1] < residuals[0] ** 1.5


def test_a_weld_makes_one_branch_follow_the_other() -> None:
    """Two one-link arms on one pivot, their tips welded: turning the first turns the second
    with it, position and orientation, to 1e-10."""
    link = (
        '<link name="{0}"/><joint name="{0}_joint" type="revolute"><parent link="base"/><child link="{0}"/>'
        '<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="5"/></joint>'
        '<link name="{0}_tip"/><joint name="{0}_tip_joint" type="fixed"><parent link="{0}"/><child link="{0}_tip"/>'
        '<origin xyz="0.3 0 0"/></joint>'
    )
    robot = fik.load_urdf(f'<robot name="twins"><link name="base"/>{link.format("a")}{link.format("b")}</robot>',
                          end_effector="a_tip", home=[0.0, 0.0])  # fmt: skip
    weld = LoopClosure("a_tip", "b_tip", kind="weld")
    turn = fik.JointTask(joints=["a_joint"])
    path = WaypointTrajectory(np.array([0.0, 1.0]), np.array([[0.0, 0.0], [1.0, 0.0]]))
    run = fik.FeedbackIK(robot, [turn], constraints=[weld], posture=None).track({turn: path}, progress=False)
    assert np.abs(run.q[:, 1] - run.q[:, 0]).max() <= 1e-10 and abs(run.q[-1, 0] - 1.0) <= 1e-5


def test_a_closure_refuses_what_it_cannot_close_by_name(four_bar: fik.Robot) -> None:
    with pytest.raises(InvalidParameterError, match="kind 'hinge'; expected one of ball, weld"):
        LoopClosure("coupler_tip", "rocker_tip", kind="hinge")
    with pytest.raises(InvalidParameterError, match="closes two frames"):
        LoopClosure("coupler_tip", "coupler_tip")
    with pytest.raises(FrameNotFoundError, match="no_tip"):
        fik.FeedbackIK(four_bar, [fik.JointTask()], constraints=[LoopClosure("coupler_tip", "no_tip")])


def test_a_robot_loaded_with_its_loops_holds_them_in_every_run_and_starts_assembled() -> None:
    """``load_urdf(..., loops=[...])``: the default home, drawn open, is assembled (1e-10), and
    ``track`` and ``solve`` hold the closure with no constraint given."""
    from feedback_ik.assembly import loop_residual

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackIKWarning)
        robot = fik.load_urdf(FOUR_BAR, end_effector="coupler_tip", loops=[("coupler_tip", "rocker_tip")])
    assert robot.loops == (("coupler_tip", "rocker_tip", "ball"),)
    assert loop_residual(robot, robot.home) <= 1e-10
    crank = fik.JointTask(joints=["crank_joint"])
    start = robot.home[0]
    times = np.linspace(0.0, 1.0, 11)
    # Whichever branch the assembly found, the crank turns and the loop stays closed.
    path = WaypointTrajectory(times, np.array([robot.home + np.array([0.5 * t, 0.0, 0.0]) for t in times]))
    run = fik.FeedbackIK(robot, [crank], posture=None).track({crank: path}, progress=False)
    assert max(loop_residual(robot, q) for q in run.q) <= 1e-10 and abs(run.q[-1, 0] - (start + 0.5)) <= 1e-5
    target = robot.home + np.array([0.3, 0.0, 0.0])
    solved = fik.solve(robot, target, task=fik.JointTask(joints=["crank_joint"]), tolerance=1e-9)
    assert solved.success and loop_residual(robot, solved.q) <= 1e-9 and abs(solved.q[0] - target[0]) <= 1e-8


def test_bad_loops_are_refused_by_name() -> None:
    with pytest.raises(InvalidParameterError, match=r"loop \('coupler_tip',\): expected \(frame_a, frame_b\)"):
        fik.load_urdf(FOUR_BAR, end_effector="coupler_tip", loops=[("coupler_tip",)])
    with pytest.raises(FrameNotFoundError, match="nowhere"):
        fik.load_urdf(FOUR_BAR, end_effector="coupler_tip", loops=[("coupler_tip", "nowhere")])
    with pytest.raises(InvalidParameterError, match=r"'hinge'\): expected .* with kind 'ball' or 'weld'"):
        fik.load_urdf(FOUR_BAR, end_effector="coupler_tip", loops=[("coupler_tip", "rocker_tip", "hinge")])


def test_a_descriptor_names_its_loops_as_data(tmp_path: Path) -> None:
    """A robot descriptor's ``[[loop]]`` tables: the closures of a stock closed chain, checked."""
    from feedback_ik.exceptions import FeedbackIKError
    from feedback_ik.robots import _parse_descriptor

    head = (
        'name = "probe"\nend_effector = "coupler_tip"\nhome = [0.0, 0.0, 0.0]\n'
        '[urdf]\nsource = "project"\npath = "scara.urdf"\n'
    )
    file = tmp_path / "probe.toml"
    file.write_text(head + '[[loop]]\nframes = ["coupler_tip", "rocker_tip"]\n', encoding="utf-8")
    assert _parse_descriptor(file).loops == (("coupler_tip", "rocker_tip", "ball"),)
    file.write_text(head + '[[loop]]\nframes = ["coupler_tip"]\n', encoding="utf-8")
    with pytest.raises(FeedbackIKError, match=r"loop entry 0 .* expected frames = \[frame_a, frame_b\]"):
        _parse_descriptor(file)
    file.write_text(head + '[[loop]]\nframes = ["a", "b"]\nkind = "hinge"\n', encoding="utf-8")
    with pytest.raises(FeedbackIKError, match="loop entry 0 has kind 'hinge'"):
        _parse_descriptor(file)
