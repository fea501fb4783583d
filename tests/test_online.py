"""The loop one control tick at a time (FeedbackController): the same run as ``track``, a
satisfied task stays put, a held target is reached, and bad targets get clear errors."""

from __future__ import annotations

import collections
import itertools
import re
import runpy
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik import _compiled, _compiled_run
from feedback_ik.exceptions import InvalidParameterError, JointLimitError, NonFiniteStateError, ShapeMismatchError
from feedback_ik.kinematics import KinematicsContext
from feedback_ik.trajectories import PoseCoordinatesTrajectory, PoseTrajectory, Trajectory

CASES = {
    "scara-paper": ("scara", "position_yaw", fik.PDSMCLaw, fik.JacobianTranspose),
    "scara-dls": ("scara", "position_yaw", fik.ProportionalLaw, fik.DampedLeastSquares),
    "ur5-pose-dls": ("ur5", "pose", fik.ProportionalLaw, fik.DampedLeastSquares),
    "panda-pose": ("panda", "pose", fik.PDSMCLaw, fik.JacobianTranspose),
    "kinova-position": ("kinova", "position", fik.PDSMCLaw, fik.JacobianTranspose),
    "panda-position-pd": ("panda", "position", fik.PDLaw, fik.JacobianTranspose),
}
#: More cases, with a compiled tick (the Kinova's continuous joints have none).
TICK_CASES = {"ur5-position": ("ur5", "position", fik.PDSMCLaw, fik.JacobianTranspose)}
TASKS = {"position": fik.PositionTask, "position_yaw": fik.PositionYawTask, "pose": fik.PoseTask}


def reference(robot: fik.Robot, task_kind: str, duration: float) -> Trajectory:
    if robot.name == "scara":
        return fik.PaperTrajectory(reachable=False, duration=duration)
    path = fik.se3_test_path(robot, duration=duration)
    return path if task_kind == "pose" else PoseCoordinatesTrajectory(path, yaw=task_kind == "position_yaw")


def samples(solver: fik.FeedbackIK, trajectory: Trajectory) -> list:
    t = trajectory.sample_times(solver.dt)
    return trajectory.poses(t) if isinstance(trajectory, PoseTrajectory) else list(trajectory.positions(t))


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
@pytest.mark.parametrize("case", CASES)
def test_steps_along_a_trajectory_give_the_tracked_run(
    case: str, compiled: bool, request: pytest.FixtureRequest
) -> None:
    """Feeding the trajectory's samples tick by tick reproduces ``track`` bit for bit: the
    same step, compiled or not, with the SCARA's out-of-reach stretch and its singularity."""
    name, task_kind, law, joint_map = CASES[case]
    robot: fik.Robot = request.getfixturevalue(name)
    solver = fik.FeedbackIK(robot, TASKS[task_kind](robot.end_effector), law(), joint_map(), compiled=compiled)
    trajectory = reference(robot, task_kind, duration=1.0)
    tracked = solver.track(trajectory, progress=False)
    targets = samples(solver, trajectory)
    controller = fik.FeedbackController(solver)
    configurations = [controller.q.copy()]
    errors = []
    for target, target_next in itertools.pairwise(targets):
        configurations.append(controller.step(target, target_next))
        errors.append(controller.error)
    assert controller.steps == len(targets) - 1
    np.testing.assert_array_equal(np.array(configurations), tracked.q)
    np.testing.assert_array_equal(np.array(errors), tracked.e[:-1])


@pytest.mark.parametrize("case", CASES)
def test_a_satisfied_task_stays_put(case: str, request: pytest.FixtureRequest) -> None:
    """A target at the current pose, held: the error is zero to round-off and so is the step."""
    name, task_kind, law, joint_map = CASES[case]
    robot: fik.Robot = request.getfixturevalue(name)
    task = TASKS[task_kind](robot.end_effector)
    solver = fik.FeedbackIK(robot, task, law(), joint_map(), posture=None)
    q0 = robot.home
    pose = robot.transform_frame_to_world(q0)
    context = KinematicsContext(robot, [task.frame])
    context.update(q0)
    target = pose if task_kind == "pose" else task.coordinates(context)
    controller = fik.FeedbackController(solver, q0)
    for _ in range(5):
        q = controller.step(target)
    assert np.abs(controller.error).max() < 1e-12
    assert np.abs(pin.difference(robot.model, q0, q)).max() < 1e-12


def test_a_held_target_is_reached(ur5: fik.Robot) -> None:
    """A pose 3 cm and 0.1 rad away, held: the error shrinks every tick and is below 1e-9
    within 300 ticks (0.3 s at the P law's 5 ms time constant)."""
    solver = fik.FeedbackIK(ur5, fik.PoseTask("tool0"), fik.ProportionalLaw(), fik.DampedLeastSquares())
    start = ur5.transform_frame_to_world(ur5.home)
    target = start * pin.SE3(pin.exp3(np.array([0.1, 0.0, 0.0])), np.array([0.03, 0.0, 0.0]))
    controller = fik.FeedbackController(solver)
    norms = []
    for _ in range(300):
        controller.step(target)
        norms.append(np.linalg.norm(controller.error))
    norms = np.array(norms)
    assert np.all(np.diff(norms)[norms[:-1] > 1e-12] < 0.0)  # shrinks until round-off
    assert norms[-1] < 1e-9
    reached = ur5.transform_frame_to_world(controller.q)
    assert np.linalg.norm(pin.log6(reached.actInv(target)).vector) < 1e-9


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_no_target_holds_the_last_one_given_not_the_start(ur5: fik.Robot, compiled: bool) -> None:
    """``step()`` with no target holds the last reference given (as documented): on hardware
    the arm stays where it was sent, it does not drive back to where the controller started."""
    solver = fik.FeedbackIK(
        ur5, fik.PoseTask("tool0"), fik.ProportionalLaw(), fik.DampedLeastSquares(), compiled=compiled
    )
    start = ur5.transform_frame_to_world(ur5.home)
    target = start * pin.SE3(pin.exp3(np.array([0.1, 0.0, 0.0])), np.array([0.03, 0.0, 0.0]))
    controller = fik.FeedbackController(solver)
    for _ in range(300):
        controller.step(target)
    for _ in range(300):
        controller.step()
    reached = ur5.transform_frame_to_world(controller.q)
    assert np.linalg.norm(pin.log6(reached.actInv(target)).vector) < 1e-9
    # target_next is the last reference of a tick that gives one: that is what is held.
    following = target * pin.SE3(np.eye(3), np.array([0.0, 0.01, 0.0]))
    controller.step(target, following)
    for _ in range(300):
        controller.step()
    reached = ur5.transform_frame_to_world(controller.q)
    assert np.linalg.norm(pin.log6(reached.actInv(following)).vector) < 1e-9


def test_a_task_given_a_target_once_holds_it_after(panda: fik.Robot) -> None:
    """A second task given a target through ``targets=`` holds it on the ticks that give it
    none, whichever path (the common tick or the generic one) takes them."""
    from feedback_ik.tasks import PositionTask

    hand = fik.PoseTask("panda_hand_tcp")
    elbow = PositionTask("panda_link4", priority=1)
    controller = fik.FeedbackController(fik.FeedbackIK(panda, [hand, elbow]))
    start = panda.transform_frame_to_world(panda.home, "panda_hand_tcp")
    elbow_start = panda.transform_frame_to_world(panda.home, "panda_link4").translation
    moved = elbow_start + np.array([0.0, 0.02, 0.0])

    def elbow_at() -> np.ndarray:
        return panda.transform_frame_to_world(controller.q, "panda_link4").translation

    for _ in range(1000):
        controller.step(start, targets={elbow: moved})
    given = elbow_at()  # as near the target as the hand's pose leaves the elbow free to go
    assert np.linalg.norm(given - elbow_start) > 5e-3
    for _ in range(300):
        controller.step(start)  # the common tick: the elbow holds what it was given
    for _ in range(300):
        controller.step()  # no target at all
    assert np.linalg.norm(elbow_at() - given) < 1e-5  # held, not driven back toward its start
    hand_error = pin.log6(panda.transform_frame_to_world(controller.q, "panda_hand_tcp").actInv(start)).vector
    assert np.linalg.norm(hand_error) < 1e-6


def test_the_controller_takes_a_start_and_checks_it(scara: fik.Robot) -> None:
    solver = fik.FeedbackIK(scara, fik.PositionYawTask("tool"))
    q0 = scara.home + 0.01
    controller = fik.FeedbackController(solver, q0)
    np.testing.assert_array_equal(controller.q, q0)
    assert controller.error is None and controller.steps == 0
    outside = scara.upper_limits + 1.0
    with pytest.raises(JointLimitError, match="start configuration q0 is outside the joint limits"):
        fik.FeedbackController(solver, outside)


@pytest.mark.parametrize(
    ("target", "error", "message"),
    [
        (
            np.zeros(3),
            ShapeMismatchError,
            re.escape("target of a position_yaw task must have shape (4,) (x [m], y [m], z [m], yaw [rad]), got (3,)"),
        ),
        ("nope", ShapeMismatchError, r"target of a position_yaw task must be 4 numbers"),
        (np.array([0.5, 0.5, 0.1, np.nan]), InvalidParameterError, r"target is not finite"),
        (pin.SE3.Identity(), ShapeMismatchError, r"must have shape \(4,\)"),
    ],
)
def test_bad_targets_of_a_vector_task(scara: fik.Robot, target, error, message) -> None:
    controller = fik.FeedbackController(fik.FeedbackIK(scara, fik.PositionYawTask("tool")))
    with pytest.raises(error, match=message):
        controller.step(target)
    with pytest.raises(error, match=message.replace("target", "target_next", 1)):
        controller.step(np.array([0.5, 0.5, 0.1, 0.0]), target)
    assert controller.steps == 0


def test_bad_targets_of_a_pose_task(ur5: fik.Robot) -> None:
    controller = fik.FeedbackController(fik.FeedbackIK(ur5, fik.PoseTask("tool0")))
    with pytest.raises(ShapeMismatchError, match=r"target of a pose task must be a pinocchio\.SE3, got ndarray"):
        controller.step(np.eye(4))
    bad = pin.SE3.Identity()
    bad.translation = np.array([np.inf, 0.0, 0.0])
    with pytest.raises(InvalidParameterError, match="target_next is not finite"):
        controller.step(pin.SE3.Identity(), bad)


def test_the_controller_needs_a_solver() -> None:
    with pytest.raises(InvalidParameterError, match="needs a FeedbackIK solver, got str"):
        fik.FeedbackController("ur5")


def test_the_online_example_tracks_its_stream() -> None:
    """examples/online_ur5.py, shortened: its streamed figure-eight is tracked closely."""
    path = Path(__file__).parent.parent / "examples" / "online_ur5.py"
    figures = runpy.run_path(str(path))["main"](duration=0.5)
    assert figures["ticks"] == 500
    assert figures["worst_error_after_0.1_s"] < 1e-6


def test_the_controller_binds_its_step_once(panda: fik.Robot, monkeypatch: pytest.MonkeyPatch) -> None:
    """A tick writes its targets into the sequences bound when the controller was made: the
    stepper is bound again only when the set of tasks given a target changes, and a stack's
    task holds its last target, at rest, once it is no longer given one."""
    binds = []
    bind = fik.stepper.Stepper.bind

    def counted(self, *args, **kwargs):
        binds.append(1)
        return bind(self, *args, **kwargs)

    monkeypatch.setattr(fik.stepper.Stepper, "bind", counted)
    hand = fik.PoseTask(panda.end_effector)
    elbow = fik.PositionTask("panda_link4", priority=1)
    solver = fik.FeedbackIK(panda, [hand, elbow])
    path = fik.se3_test_path(panda, duration=0.2)
    poses = path.poses(path.sample_times(solver.dt))
    controller = fik.FeedbackController(solver)
    start = controller.errors
    assert start == {} and len(binds) == 1
    for k in range(50):
        controller.step(poses[k], poses[k + 1])
    assert len(binds) == 1
    held = controller._held[1]
    controller.step(poses[50], poses[51], targets={"position:panda_link4": held + 0.001})
    assert len(binds) == 2
    for k in range(51, 60):
        controller.step(poses[k], poses[k + 1])
    assert len(binds) == 3
    np.testing.assert_array_equal(controller._sequences[1], [held + 0.001, held + 0.001])


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="the compiled tick needs numba (the fast extra)")
@pytest.mark.parametrize("case", ["scara-paper", "scara-dls", "ur5-pose-dls", "panda-pose", "ur5-position"])
def test_the_compiled_tick_is_the_generic_tick(case: str, request: pytest.FixtureRequest, monkeypatch) -> None:
    """The common tick in one compiled call (``BoundStep.tick``: the targets checked and
    written, the step, the state checked; the yaw's rate wrapped, the posture's rows written
    after) against the generic tick (the targets written, then ``BoundStep.take``) and the
    numpy controller, tick by tick: the generic tick's configurations and errors exactly, the
    numpy ones to 1e-11 (but on the SCARA, whose singular out-of-reach stretch amplifies
    round-off: there the compiled and numpy runs part, in ``track`` too), and the compiled
    call takes the ticks, all of them off the SCARA's stretch."""
    outcomes: collections.Counter[int] = collections.Counter()

    def counting(original):
        def counted(*args):
            outcome = original(*args)
            outcomes[outcome] += 1
            return outcome

        return counted

    for name in ("pose_tick", "vector_tick"):
        monkeypatch.setattr(_compiled_run, name, counting(getattr(_compiled_run, name)))
    name, task_kind, law, joint_map = TICK_CASES.get(case) or CASES[case]
    robot: fik.Robot = request.getfixturevalue(name)
    controllers = [
        fik.FeedbackController(
            fik.FeedbackIK(robot, TASKS[task_kind](robot.end_effector), law(), joint_map(), compiled=compiled)
        )
        for compiled in (True, True, False)
    ]
    controllers[1]._tick = None  # the generic tick
    trajectory = reference(robot, task_kind, duration=1.0)
    targets = samples(controllers[0].solver, trajectory)
    largest = 0.0
    for target, target_next in itertools.pairwise(targets):
        ticked, generic, numpy_q = (controller.step(target, target_next) for controller in controllers)
        np.testing.assert_array_equal(ticked, generic)
        largest = max(largest, float(np.abs(ticked - numpy_q).max()))
        errors, generic_errors, numpy_errors = (controller.errors for controller in controllers)
        for task_name, error in errors.items():
            np.testing.assert_array_equal(error, generic_errors[task_name])
            largest = max(largest, float(np.abs(error - numpy_errors[task_name]).max()))
    ticks = len(targets) - 1
    taken = outcomes[_compiled_run.TICK_TAKEN] + outcomes[_compiled_run.TICK_MOVED]
    if name != "scara":
        assert largest <= 1e-11
    assert taken >= (0.9 if name == "scara" else 1.0) * ticks, outcomes
    assert controllers[0].steps == controllers[1].steps == ticks


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="the compiled tick needs numba (the fast extra)")
def test_a_compiled_tick_that_leaves_a_non_finite_state_stops_the_controller(ur5: fik.Robot) -> None:
    """A compiled tick whose state turns non-finite (here a configuration poisoned inside the
    controller, as a bad model could) stops the controller on the configuration before it,
    as the numpy tick does."""
    path = fik.se3_test_path(ur5, duration=0.01)
    poses = path.poses(path.sample_times(1e-3))
    solver = fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), fik.ProportionalLaw(), fik.DampedLeastSquares())
    controller = fik.FeedbackController(solver)
    controller.step(poses[0], poses[1])
    controller._q[2] = np.nan
    with pytest.raises(NonFiniteStateError, match=r"step 1 left a non-finite state \(q = \[nan"):
        controller.step(poses[1], poses[2])
    assert controller.steps == 1 and np.isnan(controller.q[2])
    with pytest.raises(NonFiniteStateError, match=r"the controller stopped"):
        controller.step(poses[2], poses[3])


def test_setting_q_moves_the_controller(ur5: fik.Robot) -> None:
    """``controller.q = q`` is checked as ``q0`` is and moves the next tick's start; reading
    ``q`` gives a copy."""
    solver = fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector))
    controller = fik.FeedbackController(solver)
    start = ur5.home + 0.1
    controller.q = start
    held = ur5.transform_frame_to_world(start)
    moved = controller.step(held)
    np.testing.assert_allclose(moved, start, atol=1e-9)
    controller.q[0] = 5.0  # a copy: the controller is not changed
    np.testing.assert_array_equal(controller.q, moved)
    with pytest.raises(JointLimitError, match="configuration q"):
        controller.q = np.full(ur5.nq, 100.0)
