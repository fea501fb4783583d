"""The compiled kinematics (feedback_ik._compiled_kinematics) against Pinocchio, its oracle,
and the compiled runs (feedback_ik._compiled_run) against the numpy loop."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik._compiled_kinematics import KinematicChain, jlog6, log6
from feedback_ik.results import TrackingResult
from feedback_ik.robots import list_robots
from feedback_ik.tasks import Task

pytest.importorskip("numba", reason="the compiled kinematics need numba (the 'fast' extra)")

#: Agreement with Pinocchio's placements and Jacobians [m, rad].
KINEMATICS_TOLERANCE = 1e-14


def random_configuration(model: pin.Model, rng: np.random.Generator) -> np.ndarray:
    """A configuration within finite limits (angles in [-pi, pi] where a joint has none)."""
    lower = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    upper = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    lower, upper = np.maximum(lower, -np.pi), np.minimum(upper, np.pi)
    return pin.normalize(model, rng.uniform(lower, upper))


def pinocchio_frame(model: pin.Model, data: pin.Data, q: np.ndarray, frame_id: int) -> tuple[pin.SE3, np.ndarray]:
    jacobian = pin.computeFrameJacobian(model, data, q, frame_id, pin.LOCAL_WORLD_ALIGNED)
    return pin.updateFramePlacement(model, data, frame_id), jacobian.reshape(6, model.nv)


def largest_difference(model: pin.Model, frame_id: int, configurations: list[np.ndarray]) -> float:
    chain = KinematicChain.build(model, frame_id)
    assert chain is not None
    data = model.createData()
    worst = 0.0
    for q in configurations:
        rotation, translation, jacobian = chain.placement_and_jacobian(q)
        placement, expected = pinocchio_frame(model, data, q, frame_id)
        worst = max(
            worst,
            np.abs(rotation - placement.rotation).max(),
            np.abs(translation - placement.translation).max(),
            np.abs(jacobian - expected).max(),
        )
    return worst


@pytest.mark.parametrize("name", [d.name for d in list_robots()])
def test_every_stock_frame_matches_pinocchio(name: str) -> None:
    """Every frame of every stock robot whose chain has a compiled twin: placement and
    world-aligned Jacobian within 1e-14 of Pinocchio's at 10 random configurations."""
    robot = fik.load_robot(name)
    model, rng = robot.model, np.random.default_rng(1)
    configurations = [random_configuration(model, rng) for _ in range(10)]
    checked = 0
    for frame_id in range(1, model.nframes):
        if KinematicChain.build(model, frame_id) is None:
            continue
        assert largest_difference(model, frame_id, configurations) <= KINEMATICS_TOLERANCE, model.frames[frame_id].name
        checked += 1
    if name == "tiago":  # its base is a planar joint, which has no compiled twin
        assert KinematicChain.build(model, robot.frame_id(robot.end_effector)) is None
    else:
        assert KinematicChain.build(model, robot.frame_id(robot.end_effector)) is not None
        assert checked > 0


_JOINTS = (
    lambda rng: pin.JointModelRX(),
    lambda rng: pin.JointModelRY(),
    lambda rng: pin.JointModelRZ(),
    lambda rng: pin.JointModelRevoluteUnaligned(*_unit(rng)),
    lambda rng: pin.JointModelPX(),
    lambda rng: pin.JointModelPZ(),
    lambda rng: pin.JointModelPrismaticUnaligned(*_unit(rng)),
    lambda rng: pin.JointModelRUBY(),
    lambda rng: pin.JointModelRUBZ(),
)


def _unit(rng: np.random.Generator) -> np.ndarray:
    vector = rng.normal(size=3)
    return vector / np.linalg.norm(vector)


def random_model(rng: np.random.Generator, joints: int, free_flyer: bool) -> tuple[pin.Model, int]:
    """A random tree of the joint kinds that have a compiled twin, random placements, and a
    frame on a random joint; returns the model and the frame."""
    model = pin.Model()
    parents = [0]
    if free_flyer:
        parents.append(model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Random(), "root"))
    for index in range(joints):
        joint = _JOINTS[rng.integers(len(_JOINTS))](rng)
        parent = int(rng.choice(parents[1:] or parents))
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.5, 0.5, 3))
        joint_id = model.addJoint(parent, joint, placement, f"joint{index}")
        model.lowerPositionLimit[model.joints[joint_id].idx_q :][: joint.nq] = -3.0
        model.upperPositionLimit[model.joints[joint_id].idx_q :][: joint.nq] = 3.0
        parents.append(joint_id)
    target = int(rng.choice(parents[1:]))
    frame = pin.Frame("tip", target, pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.3, 0.3, 3)), pin.OP_FRAME)
    return model, model.addFrame(frame)


@pytest.mark.parametrize("free_flyer", [False, True])
def test_random_trees_match_pinocchio(free_flyer: bool) -> None:
    """Random trees of 1 to 12 joints, every kind with a twin (aligned and unaligned
    revolute and prismatic, continuous, a free-flyer root): within 1e-14 of Pinocchio."""
    rng = np.random.default_rng(7 if free_flyer else 3)
    for _ in range(60):
        model, frame_id = random_model(rng, int(rng.integers(1, 13)), free_flyer)
        configurations = [random_configuration(model, rng) for _ in range(4)]
        assert largest_difference(model, frame_id, configurations) <= KINEMATICS_TOLERANCE


def test_a_joint_without_twin_gives_no_chain() -> None:
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    frame = model.addFrame(pin.Frame("tip", joint, pin.SE3.Identity(), pin.OP_FRAME))
    assert KinematicChain.build(model, frame) is None


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-5, 1e-3, 0.1, 1.0, 2.5, np.pi - 1e-4, np.pi - 1e-9, np.pi])
def test_log6_and_jlog6_match_pinocchio(angle: float) -> None:
    """log6 and Jlog6 at rotation angles from 0 to pi (each branch of Pinocchio's).

    log6 agrees to 1e-13. Jlog6's coefficients are differences of terms that grow as
    theta^-4 and meet 1/360 as theta -> 0, so two correct evaluations differ by about
    eps / theta^2 there; the bound is 1e-13 where theta >= 0.1 and 2e-16 / theta^2 (at most
    1e-11) below, which the Taylor branch under eps^(1/4) keeps from growing."""
    rng = np.random.default_rng(int(angle * 1e6) % 1000)
    out, jacobian, normed, axis = np.empty(6), np.empty((6, 6)), np.empty((3, 3)), np.empty(3)
    bound = 1e-13 if angle >= 0.1 else min(1e-11, max(1e-13, 2e-16 / angle**2 if angle > 0 else 0.0))
    for _ in range(50):
        placement = pin.SE3(pin.exp3(angle * _unit(rng)), rng.uniform(-1.0, 1.0, 3))
        rotation, translation = np.array(placement.rotation), np.array(placement.translation)
        log6(rotation, translation, out, normed)
        jlog6(rotation, translation, jacobian, normed, axis)
        assert np.abs(out - pin.log6(placement).vector).max() <= 1e-13
        assert np.abs(jacobian - pin.Jlog6(placement)).max() <= bound


def _runs(robot: fik.Robot, task: Task, *parts: object, **options: object) -> list[TrackingResult]:
    trajectory = options.pop("trajectory")
    solvers = [fik.FeedbackIK(robot, task, *parts, compiled=compiled, **options) for compiled in (True, False)]
    stage = solvers[0].make_stepper().compiled_stage
    assert stage is not None and stage.chain is not None, "the run should go through the compiled run loop"
    return [solver.track(trajectory, progress=False) for solver in solvers]


@pytest.mark.parametrize("name", ["ur5", "panda"])
@pytest.mark.parametrize("linear", [False, True])
def test_compiled_pose_run_matches_the_numpy_loop(name: str, linear: bool) -> None:
    """The whole run in compiled code (kinematics, log6, Jlog6 and the step, many steps per
    call) gives the numpy run to 1e-11, for PD+SMC + J^T and P + DLS on the SE3 circle."""
    robot = fik.load_robot(name)
    parts = (fik.ProportionalLaw(), fik.DampedLeastSquares()) if linear else ()
    compiled, generic = _runs(
        robot, fik.PoseTask(robot.end_effector), *parts, trajectory=fik.se3_test_path(robot, duration=1.0)
    )
    np.testing.assert_allclose(compiled.q, generic.q, rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(compiled.e, generic.e, rtol=0.0, atol=1e-11)
    assert compiled.solver_iterations == generic.solver_iterations  # the Newton's, counted alike


def test_compiled_vector_run_matches_the_numpy_loop() -> None:
    """The paper's reachable SCARA run (PD+SMC + J^T, position + yaw) through the run loop: the
    numpy run to 1e-11."""
    robot = fik.load_robot("scara")
    compiled, generic = _runs(
        robot, fik.PositionYawTask("tool"), trajectory=fik.PaperTrajectory(reachable=True, duration=2.0)
    )
    np.testing.assert_allclose(compiled.q, generic.q, rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(compiled.e, generic.e, rtol=0.0, atol=1e-11)
    assert compiled.solver_iterations == generic.solver_iterations  # the Newton's, counted alike


@pytest.mark.parametrize("name", ["ur5", "panda", "kinova"])
def test_compiled_solve_seeds_match_the_numpy_solve(name: str) -> None:
    """solve's seeds in one compiled call each (kinematics, log6, the damped Newton step and
    Pinocchio's integrate, continuous joints included): the numpy solve's iterates, restarts,
    iteration counts and outcomes on 40 random targets, a quarter or so needing restarts.
    The iterates agree to 1e-9, as in test_solve's oracle test: the Kinova's continuous
    joints' (cos, sin) round apart by up to 4e-11 by the last iteration."""
    from feedback_ik.solve import _solve_stepper

    robot = fik.load_robot(name)
    stepper = _solve_stepper(robot, fik.PoseTask(robot.end_effector), 0.1, True, custom=False)
    assert stepper.compiled_stage.seed_runner() is not None, "the solve should take the seed path"
    rng, restarts = np.random.default_rng(31), 0
    for _ in range(40):
        target = robot.transform_frame_to_world(robot.random_configuration(rng))
        compiled = fik.solve(robot, target, compiled=True, rng=np.random.default_rng(8))
        plain = fik.solve(robot, target, compiled=False, rng=np.random.default_rng(8))
        np.testing.assert_allclose(compiled.q, plain.q, rtol=0.0, atol=1e-9)
        assert (compiled.iterations, compiled.seeds, compiled.success) == (plain.iterations, plain.seeds, plain.success)
        restarts += compiled.seeds > 1
    assert restarts >= 3
