"""The task stack: the new tasks' Jacobians against finite differences, strict priority on
whole-body robots, a task defined here running through the one stepper, and mimic joints."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.kinematics import KinematicsContext
from feedback_ik.tasks import Task
from feedback_ik.trajectories import PoseCoordinatesTrajectory

STEP = 1e-6
DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def talos() -> fik.Robot:
    return fik.load_robot("talos")


@pytest.fixture(scope="module")
def baxter() -> fik.Robot:
    return fik.load_robot("baxter")


def finite_difference_jacobian(robot: fik.Robot, task: Task, q: np.ndarray, target) -> np.ndarray:
    """``-(de/dq)`` column by column, by central differences on the manifold."""
    context = KinematicsContext(robot, task.frames, task.needs_center_of_mass)
    columns = []
    for i in range(robot.nv):
        dq = np.zeros(robot.nv)
        dq[i] = STEP
        context.update(pin.integrate(robot.model, q, dq))
        forward = task.error(context, target)
        context.update(pin.integrate(robot.model, q, -dq))
        backward = task.error(context, target)
        columns.append((backward - forward) / (2 * STEP))
    return np.array(columns).T


def random_target(task: Task, context: KinematicsContext, rng: np.random.Generator):
    held = task.current_target(context)
    if isinstance(held, pin.SE3):
        return held * pin.exp6(rng.normal(scale=0.2, size=6))
    if isinstance(task, fik.AxisTask):
        return held + rng.normal(scale=0.3, size=3)
    if isinstance(task, fik.JointTask):
        return np.array(pin.integrate(context.model, held, rng.normal(scale=0.2, size=context.model.nv)))
    return held + rng.normal(scale=0.05, size=held.size)


NEW_TASKS = {
    "orientation": lambda robot: fik.OrientationTask(robot.end_effector),
    "axis": lambda robot: fik.AxisTask(robot.end_effector, axis=(0.0, 0.3, 1.0)),
    "relative_pose": lambda robot: fik.RelativePoseTask(robot.end_effector, robot.frame_names[3]),
    "center_of_mass": lambda robot: fik.CenterOfMassTask(),
    "joint": lambda robot: fik.JointTask(),
    "pose": lambda robot: fik.PoseTask(robot.end_effector),
}


@pytest.mark.parametrize("robot_name", ["ur5", "panda", "talos", "kinova"])
@pytest.mark.parametrize("kind", sorted(NEW_TASKS))
def test_new_task_jacobians_match_finite_differences(robot_name: str, kind: str) -> None:
    robot = fik.load_robot(robot_name)
    task = NEW_TASKS[kind](robot)
    task.bind(robot)
    rng = np.random.default_rng(3)
    context = KinematicsContext(robot, task.frames, task.needs_center_of_mass)
    for _ in range(4):
        q = robot.random_configuration(rng)
        context.update(q)
        target = random_target(task, context, rng)
        target = task.check_target(target)
        jacobian = np.array(task.jacobian(context, target))
        assert jacobian.shape == (task.dim, robot.nv)
        expected = finite_difference_jacobian(robot, task, q, target)
        np.testing.assert_allclose(jacobian, expected, atol=2e-6 * max(1.0, np.abs(expected).max()))


def test_axis_task_error_is_zero_when_aligned_and_free_about_the_axis(ur5: fik.Robot) -> None:
    task = fik.AxisTask("tool0")
    context = KinematicsContext(ur5, task.frames)
    context.update(ur5.home)
    direction = task.current_target(context)
    assert np.abs(task.error(context, direction)).max() < 1e-15
    # Turning the tool about its own axis changes nothing.
    q = ur5.home.copy()
    q[5] += 0.7  # the UR5's last joint turns about tool0's z axis
    context.update(q)
    assert np.abs(task.error(context, direction)).max() < 1e-10  # round-off through six rotations


def whole_body_tasks(robot: fik.Robot, hand_priority: int = 1) -> list[Task]:
    return [
        fik.PoseTask("left_sole_link"),
        fik.PoseTask("right_sole_link"),
        fik.CenterOfMassTask(),
        fik.PoseTask("gripper_left_base_link", priority=hand_priority),
        fik.PoseTask("gripper_right_base_link", priority=hand_priority),
    ]


def test_talos_whole_body_feet_and_com_hold_while_both_hands_track(talos: fik.Robot) -> None:
    """Floating base, dt = 1 ms: feet and CoM on the top level, both hands on 5 cm SE3
    circles below them, the posture below all (2 s here; the example runs the full 10 s)."""
    tasks = whole_body_tasks(talos)
    solver = fik.FeedbackIK(talos, tasks)
    assert [level.priority for level in solver.stepper.levels] == [0, 1, 2]
    paths = {
        task: fik.CirclePoseTrajectory(
            talos.transform_frame_to_world(talos.home, task.frame), radius=0.05, duration=2.0
        )
        for task in tasks[3:]
    }
    result = solver.track(paths, progress=False)
    errors = result.task_errors
    for foot in ("pose:left_sole_link", "pose:right_sole_link"):
        assert np.abs(errors[foot]).max() <= 1e-6, foot
    com = errors["center_of_mass"]
    assert np.linalg.norm(com, axis=1).max() <= 1e-3
    for hand in ("pose:gripper_left_base_link", "pose:gripper_right_base_link"):
        translation_iae = np.trapezoid(np.abs(errors[hand][:, :3]), result.t, axis=0)
        assert translation_iae.max() <= 1e-4, (hand, translation_iae)
    # The floating base really moved: the whole body takes part.
    assert np.abs(result.q[-1, :3] - result.q[0, :3]).max() > 1e-5


def out_of_reach_path(talos: fik.Robot, frame: str, duration: float = 2.0) -> fik.PoseFunctionTrajectory:
    """The hand's pose sent 20 cm beyond its reach (measured from the shoulder over random arm
    configurations) along a smooth 1 s path, then held there."""
    start = talos.transform_frame_to_world(talos.home, frame)
    rng = np.random.default_rng(0)
    reach = 0.0
    for _ in range(2000):
        q = talos.random_configuration(rng)
        q[:7] = talos.home[:7]
        hand = talos.transform_frame_to_world(q, frame).translation
        arm_base = talos.transform_frame_to_world(q, "arm_left_1_link").translation
        reach = max(reach, float(np.linalg.norm(hand - arm_base)))
    shoulder = talos.transform_frame_to_world(talos.home, "arm_left_1_link").translation
    direction = (start.translation - shoulder) / np.linalg.norm(start.translation - shoulder)
    far = shoulder + direction * (reach + 0.2)

    def pose(t: float) -> pin.SE3:
        a = min(t, 1.0) ** 2 * (3.0 - 2.0 * min(t, 1.0))
        return pin.SE3(start.rotation, (1.0 - a) * start.translation + a * far)

    return fik.PoseFunctionTrajectory(pose, duration=duration, name="out-of-reach")


def test_strict_priority_holds_with_a_hand_out_of_reach(talos: fik.Robot) -> None:
    """A hand sent 20 cm beyond its reach (measured from the shoulder over random arm
    configurations) along a smooth 1 s path: the top level stays put, the hand reports its
    residual and its time off target, and the joint rates stay bounded.

    On the way a leg joint stops on its limit; the steps around that event take their
    Jacobians at the true midpoint, which keeps the feet within 1e-6 (7.5e-7 measured)."""
    tasks = whole_body_tasks(talos)
    left = tasks[3]
    path = out_of_reach_path(talos, left.frame)
    result = fik.FeedbackIK(talos, tasks).track({left: path}, progress=False)
    errors = result.task_errors
    for name in ("pose:left_sole_link", "pose:right_sole_link", "center_of_mass"):
        assert np.abs(errors[name]).max() <= 1e-6, name
    report = result.task_report(tolerance=1e-3)
    hand = report["pose:gripper_left_base_link"]
    assert hand["residual"] > 0.1  # out of reach: it cannot get there
    assert hand["out_of_reach_seconds"] > 1.0
    assert report["pose:left_sole_link"]["out_of_reach_seconds"] == 0.0
    rates = np.abs(np.diff(result.q[:, 7:], axis=0)) / result.dt
    assert np.isfinite(rates).all()
    assert rates.max() < 20.0  # rad/s: bounded through the stretched-arm singularity


def test_baxter_carries_a_virtual_box_with_both_hands(baxter: fik.Robot) -> None:
    """The right hand held relative to the left (top level) while the left hand follows a
    circle: the relative pose error stays within 1e-5 throughout."""
    carry = fik.RelativePoseTask("right_gripper", "left_gripper")
    lead = fik.PoseTask("left_gripper", priority=1)
    start = baxter.transform_frame_to_world(baxter.home, "left_gripper")
    path = fik.CirclePoseTrajectory(start, radius=0.05, duration=3.0)
    result = fik.FeedbackIK(baxter, [carry, lead]).track({lead: path}, progress=False)
    assert np.abs(result.task_errors["relative_pose:right_gripper:left_gripper"]).max() <= 1e-5
    lead_iae = np.trapezoid(np.abs(result.task_errors["pose:left_gripper"]), result.t, axis=0)
    assert lead_iae.max() <= 3e-3  # measured 2.0e-3 m s over 3 s: the J^T map on the projected Jacobian


def test_allegro_four_fingertips_track_their_circles() -> None:
    """Four fingertip position tasks on one level, each on a 5 mm circle in the plane of the
    two strongest directions of its finger's position Jacobian at home: IAE <= 1e-4 each."""
    hand = fik.load_robot("allegro")
    tips = ["link_3.0_tip", "link_7.0_tip", "link_11.0_tip", "link_15.0_tip"]
    context = KinematicsContext(hand, tips)
    context.update(hand.home)
    tasks, paths = [], {}
    for tip in tips:
        directions = np.linalg.svd(context.frame_jacobian(tip)[:3])[0]
        plane = np.column_stack([directions[:, 0], directions[:, 1], np.cross(directions[:, 0], directions[:, 1])])
        start = pin.SE3(plane, context.transform_frame_to_world(tip).translation.copy())
        task = fik.PositionTask(tip)
        tasks.append(task)
        paths[task] = PoseCoordinatesTrajectory(fik.CirclePoseTrajectory(start, radius=0.005, duration=3.0))
    result = fik.FeedbackIK(hand, tasks).track(paths, progress=False)
    for task in tasks:
        iae = np.trapezoid(np.abs(result.task_errors[task.name]), result.t, axis=0)
        assert iae.max() <= 1e-4, (task.name, iae)


def test_quadruped_body_follows_its_path_with_the_feet_planted() -> None:
    """solo12 on its floating base: the four feet held on the top level, the body on a
    3 cm / 0.1 rad pose path below them."""
    robot = fik.load_robot("solo12")
    feet = [fik.PositionTask(foot) for foot in ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")]
    body = fik.PoseTask("base_link", priority=1)
    start = robot.transform_frame_to_world(robot.home, "base_link")
    omega = np.pi  # [rad/s]: one period in 2 s

    def wobble(t: float) -> pin.SE3:
        s, s2 = np.sin(omega * t), np.sin(2 * omega * t)
        return start * pin.exp6(
            np.array([0.03 * s, 0.015 * s2, 0.015 * (1 - np.cos(omega * t)), 0.1 * s, 0.05 * s, 0.05 * s2])
        )

    result = fik.FeedbackIK(robot, [*feet, body]).track(
        {body: fik.PoseFunctionTrajectory(wobble, duration=4.0, name="body-wobble")}, progress=False
    )
    for foot in feet:
        assert np.abs(result.task_errors[foot.name]).max() <= 1e-6, foot.name
    assert np.abs(result.task_errors[body.name]).max() <= 1e-4
    assert np.abs(result.q[:, :3] - result.q[0, :3]).max() > 0.01  # the base did move


class ElbowHeightTask(Task):
    """A task written in a user's own file: the height of one frame [m]."""

    kind = "elbow_height"
    dim = 1
    coordinate_dim = 1
    axis_labels = ("z [m]",)

    def __init__(self, frame: str, **options) -> None:
        super().__init__(**options)
        self.frame = frame

    @property
    def frames(self) -> tuple[str, ...]:
        return (self.frame,)

    def coordinates(self, context):
        return np.array([context.transform_frame_to_world(self.frame).translation[2]])

    def current_target(self, context):
        return self.coordinates(context)

    def check_target(self, target, what="target"):
        return np.asarray(target, dtype=float).reshape(1)

    def sample(self, trajectory, t):
        return np.asarray(trajectory.positions(t), dtype=float).reshape(-1, 1)

    def error(self, context, target):
        return target - self.coordinates(context)

    def jacobian(self, context, target=None):
        return context.frame_jacobian(self.frame)[2:3]


def test_a_task_defined_in_a_test_file_runs_through_track_solve_and_the_controller(panda: fik.Robot) -> None:
    tool = fik.PoseTask(panda.end_effector)
    elbow = ElbowHeightTask("panda_link4", priority=1)
    solver = fik.FeedbackIK(panda, [tool, elbow])
    context = KinematicsContext(panda, ("panda_link4",))
    context.update(panda.home)
    height = float(elbow.coordinates(context)[0])
    lower = fik.FunctionTrajectory(lambda t: [height - 0.02 * min(t, 1.0)], duration=1.5, name="lower-elbow")
    result = solver.track({elbow: lower}, progress=False)
    assert np.abs(result.task_errors["pose:panda_hand_tcp"]).max() <= 1e-5
    assert abs(result.task_errors["elbow_height:panda_link4"][-1, 0]) <= 1e-4
    # The pose solve runs the same step toward a constant target, for this task too.
    solution = fik.solve(panda, [height - 0.05], task=ElbowHeightTask("panda_link4"), q0=panda.home)
    assert solution.success and solution.error <= 1e-5
    context.update(solution.q)
    assert abs(float(elbow.coordinates(context)[0]) - (height - 0.05)) <= 1e-5
    # The controller runs the same step: the same joint trajectory, tick by tick.
    controller = fik.FeedbackController(solver)
    start = panda.transform_frame_to_world(panda.home, panda.end_effector)
    targets = lower.positions(result.t)
    for k in range(200):
        q = controller.step(start, start, targets={elbow: (targets[k], targets[k + 1])})
        np.testing.assert_allclose(q, result.q[k + 1], atol=1e-12)


def test_setting_dt_after_construction_rebinds_the_stepper(ur5: fik.Robot) -> None:
    solver = fik.FeedbackIK(ur5, fik.PoseTask("tool0"))
    first = solver.stepper
    solver.dt = 2e-3
    assert solver.stepper is not first and solver.stepper.dt == 2e-3
    with pytest.raises(AttributeError, match="frozen"):
        solver.stepper.dt = 1e-3


def test_mimic_rules_hold_through_track_and_solve() -> None:
    robot = fik.load_urdf(DATA / "mimic_gripper.urdf")
    assert robot.mimic_joints
    tip = robot.end_effector
    start = robot.transform_frame_to_world(robot.home, tip)
    path = fik.CirclePoseTrajectory(start, radius=0.02, duration=1.0)
    run = fik.FeedbackIK(robot, fik.PositionTask(tip)).track(PoseCoordinatesTrajectory(path), progress=False)
    solution = fik.solve(robot, start * pin.exp6(np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.0])))
    model = yourdfpy_model(robot)
    for q in [*run.q[::100], solution.q]:
        values = robot.joint_values(q)
        for mimic, primary, multiplier, offset in robot.mimic_joints:
            assert abs(values[mimic] - (multiplier * values[primary] + offset)) <= 1e-12
        model.update_cfg({name: values[name] for name in model.actuated_joint_names})
        for frame in ("finger_left", "finger_right"):
            if frame in robot.frame_names:
                expected = model.get_transform(frame)
                np.testing.assert_allclose(robot.transform_frame_to_world(q, frame).homogeneous, expected, atol=1e-12)


def yourdfpy_model(robot: fik.Robot):
    import yourdfpy

    return yourdfpy.URDF.load(str(robot.urdf_path), load_meshes=False, build_scene_graph=True)


def test_the_whole_body_example_runs_shortened() -> None:
    import runpy

    module = runpy.run_path(str(Path(__file__).parent.parent / "examples" / "whole_body_talos.py"))
    figures = module["main"](duration=0.5)
    assert figures["feet_max_error"] <= 1e-6
    assert figures["com_max_error_m"] <= 1e-3
    assert figures["hands_position_iae_m_s"] <= 1e-4


@pytest.mark.parametrize("name", ["talos", "baxter", "allegro", "tiago", "solo12"])
def test_each_multi_limb_robot_runs_its_own_stack(name: str) -> None:
    """The descriptor's [[stack]] on a 1 s run: every task that holds stays within 1e-5, and
    every task that moves tracks its path within 1e-4."""
    from feedback_ik.standard_paths import default_stack

    robot = fik.load_robot(name)
    tasks, paths = default_stack(robot, duration=1.0)
    assert paths, "a stock stack moves at least one task"
    report = fik.FeedbackIK(robot, tasks).track(paths, progress=False).task_report()
    for task in tasks:
        if task.name != "posture":
            assert report[task.name]["max"] <= (1e-4 if task in paths else 1e-5), (task.name, report[task.name])


def test_cli_track_runs_the_whole_body_stack(capsys) -> None:
    import json

    from feedback_ik.cli import main

    assert main(["track", "--robot", "talos", "--duration", "0.3", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["task"] == "stack"
    assert summary["priorities"]["center_of_mass"] == 0
    assert summary["tasks"]["pose:left_sole_link"]["max"] <= 1e-6
    assert main(["track", "--robot", "talos", "--duration", "0.2"]) == 0
    text = capsys.readouterr().out
    assert "pose:gripper_right_base_link" in text and "priority" in text


@pytest.mark.parametrize("name", ["talos", "baxter", "allegro", "tiago", "solo12"])
def test_compiled_stack_matches_the_numpy_step(name: str) -> None:
    """The compiled stack stage against its oracle, the numpy step, on each robot's stack."""
    pytest.importorskip("numba", reason="the compiled stage needs numba (the 'fast' extra)")
    from feedback_ik.standard_paths import default_stack

    robot = fik.load_robot(name)
    tasks, paths = default_stack(robot, duration=0.5)
    runs = [fik.FeedbackIK(robot, tasks, compiled=compiled) for compiled in (True, False)]
    assert runs[0].compiled_kind == "stack" and runs[1].compiled_kind is None
    compiled, reference = (solver.track(paths, progress=False) for solver in runs)
    np.testing.assert_allclose(compiled.q, reference.q, rtol=0.0, atol=1e-11)
    for task_name, errors in reference.task_errors.items():
        np.testing.assert_allclose(compiled.task_errors[task_name], errors, rtol=0.0, atol=1e-11)


def test_compiled_stack_with_weights_mixed_laws_and_a_joint_on_its_limit(panda: fik.Robot) -> None:
    """Weights other than 1, a level whose tasks have different laws (P and PD+SMC), a second
    PD level, and a start with a joint on its limit that the step pushes further."""
    pytest.importorskip("numba", reason="the compiled stage needs numba (the 'fast' extra)")
    q0 = panda.home.copy()
    q0[3] = panda.upper_limits[3]  # panda_joint4 on its upper limit
    start = panda.transform_frame_to_world(q0, panda.end_effector)
    lowered = pin.SE3(start.rotation, start.translation + np.array([0.0, 0.0, -0.05]))

    def tasks() -> list[Task]:
        return [
            fik.PositionTask(panda.end_effector, weight=4.0),
            fik.OrientationTask(panda.end_effector, weight=0.25, law=fik.ProportionalLaw(kp=50.0)),
            fik.PositionTask("panda_link4", priority=1, law=fik.PDLaw(kp=20.0, kd=1.0)),
        ]

    results = []
    for compiled in (True, False):
        stack = tasks()
        path = PoseCoordinatesTrajectory(fik.PoseFunctionTrajectory(lambda t: lowered, duration=0.5))
        solver = fik.FeedbackIK(panda, stack, compiled=compiled)
        assert (solver.compiled_kind == "stack") == compiled
        results.append(solver.track({stack[0]: path}, q0=q0, progress=False))
    np.testing.assert_allclose(results[0].q, results[1].q, rtol=0.0, atol=1e-11)
    assert np.all(results[0].q[:, 3] <= panda.upper_limits[3])
    assert np.abs(results[0].task_errors["position:panda_hand_tcp"][-1]).max() < 1e-3


@pytest.mark.parametrize("kind", ["orientation", "axis"])
def test_cli_track_takes_every_frame_task(kind: str, capsys) -> None:
    """--task reads the task registry: the orientation follows the test circle's rotations and
    the axis task its tool z axis."""
    import json

    from feedback_ik.cli import main

    assert main(["track", "--robot", "ur5", "--task", kind, "--duration", "0.5", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["task"] == kind
    assert max(summary["max"].values()) <= 1e-6


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_the_controller_gives_track_s_run_through_a_limit_event(talos: fik.Robot, compiled: bool) -> None:
    """The out-of-reach run, in which a leg joint stops on its limit at t = 0.55 s (the steps
    around it take the true midpoint): tick by tick, the controller gives track's joint
    trajectory exactly."""
    tasks = whole_body_tasks(talos)
    left = tasks[3]
    path = out_of_reach_path(talos, left.frame, duration=0.6)
    solver = fik.FeedbackIK(talos, tasks, compiled=compiled)
    result = solver.track({left: path}, progress=False)
    on_limit = np.isclose(result.q[:, 7:], talos.lower_limits[7:], rtol=0.0, atol=1e-12) | np.isclose(
        result.q[:, 7:], talos.upper_limits[7:], rtol=0.0, atol=1e-12
    )
    assert on_limit[-1].any() and not on_limit[0].any(), "a joint reached its limit during the run"
    controller = fik.FeedbackController(solver)
    poses = path.poses(result.t)
    for k in range(result.t.size - 1):
        q = controller.step(targets={left: (poses[k], poses[k + 1])})
        np.testing.assert_array_equal(q, result.q[k + 1])


def test_a_locked_joint_never_moves() -> None:
    """A joint locked at load time is out of the model: through track and solve its value
    stays the one it was locked at, while the mimic rules still hold."""
    robot = fik.load_urdf(DATA / "mimic_gripper.urdf", locked_joints=["joint2"])
    assert "joint2" not in robot.joint_names
    locked = robot.joint_values(robot.home)["joint2"]
    tip = robot.end_effector
    q0 = robot.random_configuration(np.random.default_rng(0))  # the all-zero home is a stretched singularity
    start = robot.transform_frame_to_world(q0, tip)
    circle = PoseCoordinatesTrajectory(fik.CirclePoseTrajectory(start, radius=0.01, duration=0.5))
    run = fik.FeedbackIK(robot, fik.PositionTask(tip)).track(circle, q0=q0, progress=False)
    reachable = robot.transform_frame_to_world(robot.random_configuration(np.random.default_rng(1)), tip)
    solution = fik.solve(robot, reachable.translation, task=fik.PositionTask(tip))
    assert solution.success
    assert np.abs(run.q - run.q[0]).max() > 1e-3  # the other joints did move
    for q in [*run.q[::25], solution.q]:
        values = robot.joint_values(q)
        assert values["joint2"] == locked
        for mimic, primary, multiplier, offset in robot.mimic_joints:
            assert abs(values[mimic] - (multiplier * values[primary] + offset)) <= 1e-12


def _mimic_gripper_text(linkage_limits: str = 'lower="-0.2" upper="0.2"', multiplier: str = "0.5") -> str:
    text = (DATA / "mimic_gripper.urdf").read_text()
    text = text.replace(
        '<mimic joint="finger_left_joint" multiplier="0.5" offset="0.01"/>',
        f'<mimic joint="finger_left_joint" multiplier="{multiplier}" offset="0.01"/>',
    )
    return text.replace(
        '<limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>',
        f'<limit {linkage_limits} effort="1" velocity="1"/>',
    )


def test_a_mimic_joint_keeps_its_own_limits_through_its_primary(tmp_path: Path) -> None:
    """``linkage = 0.5 finger + 0.01`` within [-0.2, 0.2] bounds the finger to [-0.42, 0.38],
    inside its own [-0.6, 0.6]: the model's limits, random configurations, track and solve all
    keep the mimic joint within its limits (its limits were ignored: a solve left it at 0.29
    and called it success)."""
    path = tmp_path / "gripper.urdf"
    path.write_text(_mimic_gripper_text())
    robot = fik.load_urdf(path)
    model = robot.model
    finger = model.joints[model.getJointId("finger_left_joint")].idx_q
    assert robot.lower_limits[finger] == pytest.approx(-0.42) and robot.upper_limits[finger] == pytest.approx(0.38)

    def linkage(q: np.ndarray) -> float:
        rules = {name: (primary, k, o) for name, primary, k, o in robot.mimic_joints}
        primary, k, o = rules["linkage_joint"]
        return k * q[model.joints[model.getJointId(primary)].idx_q] + o

    rng = np.random.default_rng(3)
    assert all(abs(linkage(robot.random_configuration(rng))) <= 0.2 + 1e-12 for _ in range(200))
    held = robot.home.copy()
    held[finger] = 0.38
    beyond = held.copy()
    beyond[finger] = 0.55  # within the finger's own limits, beyond what the linkage allows
    target = robot.transform_frame_to_world(beyond, "linkage_link")
    result = fik.solve(robot, target, q0=held, frame="linkage_link", max_seeds=5)
    assert abs(linkage(result.q)) <= 0.2 + 1e-12 and not result.success
    run = fik.FeedbackIK(robot, fik.PoseTask("linkage_link"), fik.ProportionalLaw(), fik.DampedLeastSquares()).track(
        fik.SampledPoseTrajectory(np.array([0.0, 0.5]), [target, target]), q0=held, progress=False
    )
    assert max(abs(linkage(q)) for q in run.q) <= 0.2 + 1e-12


def test_mimic_limits_that_leave_no_configuration_and_huge_multipliers_are_refused(tmp_path: Path) -> None:
    from feedback_ik.exceptions import URDFError

    path = tmp_path / "gripper.urdf"
    path.write_text(_mimic_gripper_text('lower="0.5" upper="0.6"'))  # needs the finger at 0.98 or more
    with pytest.raises(URDFError, match=r"mimic joint 'linkage_joint' .* no value of 'finger_left_joint'"):
        fik.load_urdf(path)
    path.write_text(_mimic_gripper_text(multiplier="1e300"))
    with pytest.raises(URDFError, match=r"multiplier of at most 1e\+06 in size"):
        fik.load_urdf(path)


def test_two_tasks_of_one_name_are_refused_by_name(panda: fik.Robot) -> None:
    """Reports and the controller's errors are by task name: a second task of the same name
    used to hide the first's."""
    from feedback_ik.exceptions import InvalidParameterError

    hand = fik.PoseTask("panda_hand_tcp")
    with pytest.raises(InvalidParameterError, match=r"tasks 0 and 1 are both named 'pose:panda_hand_tcp'.*once"):
        fik.FeedbackIK(panda, [hand, hand])
    with pytest.raises(InvalidParameterError, match=r"tasks 0 and 1 are both named 'elbow'"):
        fik.FeedbackIK(
            panda, [fik.PositionTask("panda_link4", name="elbow"), fik.PositionTask("panda_link5", name="elbow")]
        )
    renamed = fik.FeedbackIK(panda, [hand, fik.PoseTask("panda_hand_tcp", priority=1, name="hand, again")])
    assert [task.name for task in renamed.stepper.tasks][:2] == ["pose:panda_hand_tcp", "hand, again"]


def test_a_relative_pose_of_a_frame_to_itself_is_refused() -> None:
    from feedback_ik.exceptions import InvalidParameterError

    with pytest.raises(InvalidParameterError, match=r"frame and reference_frame are both 'tool0'"):
        fik.RelativePoseTask("tool0", "tool0")
