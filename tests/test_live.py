"""``feedback-ik live``: the online controller in real time, its target dragged in a real
headless Chromium by real mouse events, the robot's frame followed by forward kinematics.

How the loop followed is read in loop time (ticks of ``dt``), from the session's history, so
no outcome depends on the machine's load: the waits below are only bounds on how long a
loaded machine may take."""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pinocchio as pin
import pytest
from browser import CHROMIUM, open_page

import feedback_ik as fik
from feedback_ik.cli import main
from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.live import LiveSession

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("CI"),
    reason="Debian's chromium is not installed (.ci/run installs it; CI never skips this)",
)

#: Ticks of 1 ms the frame has to follow a new target: 0.5 s of loop time.
FOLLOW_TICKS = 500


def wait_for_ticks(session: LiveSession, ticks: int, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    while session.ticks < ticks:
        assert time.monotonic() < deadline, f"the loop took {session.ticks} of {ticks} ticks in {timeout_s} s"
        session.wait(0.05)


def wait_for_the_viewers_camera(page, session: LiveSession, timeout_s: float = 120.0) -> None:
    """Until the page's camera is where the viewer put it (the scene's commands, relayed after
    the page loads, may still be arriving)."""
    expected = session.viewer.camera_position_in_world
    deadline = time.monotonic() + timeout_s
    while True:
        to_world = np.array(page.evaluate("cameraToWorld().toArray()")).reshape(4, 4).T  # three.js: column-major
        if np.allclose(to_world[:3, 3], expected, atol=1e-6):
            return
        assert time.monotonic() < deadline, f"the page's camera is at {to_world[:3, 3]}, the viewer's at {expected}"
        time.sleep(0.2)


def first_tick_with(session: LiveSession, point: np.ndarray) -> int:
    """The first kept tick whose target was ``point``."""
    ticks, _, targets = session.history()
    matching = np.flatnonzero(np.all(targets == point, axis=1))
    assert matching.size, "the target never reached the loop"
    return int(ticks[matching[0]])


@needs_chromium
def test_a_target_dragged_10_cm_in_chromium_is_followed_to_1e_4_within_half_a_second() -> None:
    robot = fik.load_robot("ur5")
    solver = fik.FeedbackIK(robot, fik.PoseTask("tool0"), dt=1e-3)
    with LiveSession(solver) as session, open_page(session.url) as page:
        page.wait_for("window.feedbackIK && window.feedbackIK.ready")
        # The robot came through the scene relay: meshcat's tree holds it.
        page.wait_for(f"viewer.scene.getObjectByName('{robot.name}') !== undefined")
        wait_for_the_viewers_camera(page, session)
        start = session.target_point
        home = robot.transform_frame_to_world(robot.home, "tool0")
        np.testing.assert_allclose(page.evaluate("window.feedbackIK.handle()"), start, atol=1e-12)
        # 10 cm along the camera's right: in the plane the drag moves in.
        right = np.array(page.evaluate("window.feedbackIK.cameraAxes()[0]"))
        goal = start + 0.10 * right / np.linalg.norm(right)
        pixel_start = page.evaluate(f"window.feedbackIK.screenOf({start.tolist()})")
        pixel_goal = page.evaluate(f"window.feedbackIK.screenOf({goal.tolist()})")
        page.drag(tuple(pixel_start), tuple(pixel_goal))
        page.wait_for("window.feedbackIK.sent > 0")
        final = np.array(page.wait_for("window.feedbackIK.handle()"))
        deadline = time.monotonic() + 60.0
        while not np.allclose(session.target_point, final, atol=1e-12):
            assert time.monotonic() < deadline, "the page's last target never reached the session"
            time.sleep(0.05)
        assert page.evaluate("window.feedbackIK.errors.length") == 0
        moved = np.linalg.norm(final - start)
        assert abs(moved - 0.10) <= 0.005 and np.linalg.norm(final - goal) <= 0.005, (moved, final - goal)
        tick = first_tick_with(session, session.target_point)
        wait_for_ticks(session, tick + FOLLOW_TICKS + 1)
        ticks, q, _ = session.history()
        reached = robot.transform_frame_to_world(q[ticks == tick + FOLLOW_TICKS][0], "tool0")
    assert np.linalg.norm(reached.translation - final) <= 1e-4
    assert np.linalg.norm(pin.log3(home.rotation.T @ reached.rotation)) <= 1e-4  # the orientation held
    assert session.follow_error(tick + FOLLOW_TICKS) <= 1e-4


def test_any_task_of_a_stack_can_be_dragged_while_the_others_hold() -> None:
    """Talos's stack, its left hand dragged 10 cm: the hand follows, the feet stay put."""
    robot = fik.load_robot("talos")
    tasks, _ = fik.standard_paths.default_stack(robot, duration=1.0)
    hand = next(task for task in tasks if task.name == "pose:gripper_left_base_link")
    feet = [task for task in tasks if "sole" in task.name]
    assert hand.priority > 0 and len(feet) == 2  # not the primary task: the loop gives it targets=
    solver = fik.FeedbackIK(robot, tasks, dt=1e-3)
    with LiveSession(solver, task=hand.name) as session:
        goal = session.target_point + np.array([0.0, 0.0, 0.10])
        session.set_target_point(goal)
        tick = first_tick_with_after(session, goal)
        wait_for_ticks(session, tick + FOLLOW_TICKS + 1)
        ticks, q, _ = session.history()
        q_then = q[ticks == tick + FOLLOW_TICKS][0]
        assert session.follow_error(tick + FOLLOW_TICKS) <= 1e-4
    for task in feet:
        frame = task.frames[0]
        held = robot.transform_frame_to_world(robot.home, frame).homogeneous
        np.testing.assert_allclose(robot.transform_frame_to_world(q_then, frame).homogeneous, held, atol=1e-6)


def first_tick_with_after(session: LiveSession, point: np.ndarray, timeout_s: float = 60.0) -> int:
    deadline = time.monotonic() + timeout_s
    while True:
        _, _, targets = session.history()
        if np.any(np.all(targets == point, axis=1)):
            return first_tick_with(session, point)
        assert time.monotonic() < deadline, "the target never reached the loop"
        session.wait(0.05)


@pytest.mark.parametrize(
    ("task", "message"),
    [
        ("joint", r"the target of task 'joint' is not a point to drag; the draggable tasks: pose:tool0"),
        ("hand", r"task 'hand' is not a task of this solver; the draggable ones: pose:tool0"),
    ],
)
def test_a_task_that_cannot_be_dragged_is_refused_by_name(task: str, message: str) -> None:
    robot = fik.load_robot("ur5")
    solver = fik.FeedbackIK(robot, [fik.PoseTask("tool0"), fik.JointTask(priority=1)])
    with pytest.raises(InvalidParameterError, match=message):
        LiveSession(solver, task=task)


@pytest.mark.parametrize("point", [[0.0, 0.0], [0.0, float("nan"), 0.0], "abc", None])
def test_a_bad_target_point_is_refused(point) -> None:
    session = LiveSession(fik.FeedbackIK(fik.load_robot("ur5"), fik.PoseTask("tool0")))
    with pytest.raises(InvalidParameterError, match="a target point is three finite numbers"):
        session.set_target_point(point)


def test_live_runs_from_the_command_line_for_a_while(capsys) -> None:
    code = main(["live", "--robot", "ur5", "--duration", "1", "--json"])
    captured = capsys.readouterr()
    started, summary = (json.loads(line) for line in captured.out.splitlines())
    assert code == 0, captured.err
    assert started["url"].startswith("http://127.0.0.1:") and started["task"] == "pose:tool0"
    assert summary["url"] == started["url"] and summary["ticks"] > 0 and summary["targets_received"] == 0
