"""Property tests over random kinematic trees: several branches, and a random mix of
revolute, continuous, prismatic and fixed joints about random axes.

Hypothesis draws a tree of 1 to 9 joints. Joint ``i`` hangs link ``l{i+1}`` from a link drawn
among ``l0 .. l{i}`` (so branches form), has a kind drawn among ``revolute`` (limits
``[-2.5, 2.5]`` rad), ``continuous``, ``prismatic`` (``[-0.3, 0.3]`` m) and ``fixed``, a random
``<origin xyz rpy>`` (coordinates within 0.4 m, angles within pi) and a random axis (a unit
axis, or a random direction of norm 0.2 to 1, which Pinocchio normalises). At least one joint
moves. The tree is loaded with :func:`feedback_ik.load_urdf`; every leaf link is a frame.

* **Model.** ``nv`` counts the movable joints and ``nq`` adds one per continuous joint.
* **Jacobians.** At a random configuration, the position Jacobian of every leaf, as the
  loop's :class:`~feedback_ik.kinematics.KinematicsContext` gives it, matches central finite
  differences of :meth:`~feedback_ik.robot.Robot.transform_frame_to_world` along
  ``pin.integrate`` to 1e-6.
* **Reach.** Every link stays inside its proven reach ball
  (:func:`~feedback_ik.robot.reach_ball`) at 40 random configurations, rotations anywhere.
* **Loop.** Tracking a constant position of a random leaf, reachable by construction, for
  0.3 s from the home: no NaN and joint limits held at every sample, under the PD+SMC law
  (compiled and numpy, equal to 1e-9: the numpy step is the oracle) and the PD law; the PD
  law's final error no larger than its first. (Under the PD+SMC law the error can grow where
  the task Jacobian is rank-deficient: its per-axis switching term is then not a descent
  direction; see docs/method.md.)
* **Solve.** :func:`feedback_ik.solve` on that leaf's position never reports a false success.

Hypothesis runs derandomized, without a database, with bounded examples and no shrinking, so
the file takes about 20 s on two cores; ``FEEDBACK_IK_LONG_TESTS=1`` runs ten times the
examples, with shrinking::

    FEEDBACK_IK_LONG_TESTS=1 python -m pytest tests/test_random_trees.py
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import Phase, given, note, settings
from hypothesis import strategies as st

import feedback_ik as fik
from feedback_ik.kinematics import KinematicsContext
from feedback_ik.robot import reach_ball

LONG_TESTS = os.environ.get("FEEDBACK_IK_LONG_TESTS") == "1"
KINDS = ("revolute", "continuous", "prismatic", "fixed")
LIMITS = {"revolute": (-2.5, 2.5), "prismatic": (-0.3, 0.3)}


def tree_settings(count: int) -> settings:
    phases = (Phase.explicit, Phase.generate, Phase.shrink) if LONG_TESTS else (Phase.explicit, Phase.generate)
    return settings(
        max_examples=10 * count if LONG_TESTS else count,
        derandomize=True,
        database=None,
        deadline=None,
        phases=phases,
        print_blob=False,
    )


@dataclass(frozen=True)
class TreeJoint:
    parent: int  # index of the parent link
    kind: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]


def numbers(values: tuple[float, ...]) -> str:
    return " ".join(repr(float(v)) for v in values)


def tree_urdf(joints: tuple[TreeJoint, ...]) -> str:
    lines = ['<robot name="random_tree">', '<link name="l0"/>']
    for index, joint in enumerate(joints):
        limit = ""
        if joint.kind in LIMITS:
            lower, upper = LIMITS[joint.kind]
            limit = f'<limit lower="{lower}" upper="{upper}" effort="10" velocity="2"/>'
        axis = "" if joint.kind == "fixed" else f'<axis xyz="{numbers(joint.axis)}"/>'
        lines.append(
            f'<link name="l{index + 1}"/><joint name="j{index + 1}" type="{joint.kind}">'
            f'<parent link="l{joint.parent}"/><child link="l{index + 1}"/>'
            f'<origin xyz="{numbers(joint.xyz)}" rpy="{numbers(joint.rpy)}"/>{axis}{limit}</joint>'
        )
    lines.append("</robot>")
    return "\n".join(lines)


coordinate = st.floats(-0.4, 0.4, allow_nan=False)
angle = st.floats(-np.pi, np.pi, allow_nan=False)
unit_axes = st.sampled_from([(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)])
free_axes = (
    st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 3)
    .filter(lambda v: 0.2 <= float(np.linalg.norm(v)) <= 1.0)
    .map(lambda v: tuple(round(float(c), 6) for c in v))
    .filter(lambda v: float(np.linalg.norm(v)) >= 0.2)
)


@st.composite
def trees(draw: st.DrawFn) -> tuple[TreeJoint, ...]:
    count = draw(st.integers(1, 9))
    joints = []
    for index in range(count):
        joints.append(
            TreeJoint(
                parent=draw(st.integers(0, index)),
                kind=draw(st.sampled_from(KINDS)),
                xyz=draw(st.tuples(coordinate, coordinate, coordinate)),
                rpy=draw(st.tuples(angle, angle, angle)),
                axis=draw(st.one_of(unit_axes, free_axes)),
            )
        )
    if all(joint.kind == "fixed" for joint in joints):
        joints[-1] = TreeJoint(joints[-1].parent, "revolute", joints[-1].xyz, joints[-1].rpy, (0.0, 0.0, 1.0))
    return tuple(joints)


def load_tree(joints: tuple[TreeJoint, ...], annotate: bool = True) -> fik.Robot:
    xml = tree_urdf(joints)
    if annotate:
        note(xml)
    with warnings.catch_warnings():
        warnings.simplefilter("error", fik.FeedbackIKWarning)
        return fik.load_urdf(xml)


def leaves(joints: tuple[TreeJoint, ...]) -> list[str]:
    parents = {joint.parent for joint in joints}
    return [f"l{index + 1}" for index in range(len(joints)) if index + 1 not in parents]


def any_configuration(robot: fik.Robot, rng: np.random.Generator) -> np.ndarray:
    return robot.random_configuration(rng)


@given(joints=trees(), seed=st.integers(0, 2**16))
@tree_settings(150)
def test_a_random_tree_loads_with_the_right_sizes_and_jacobians(joints, seed) -> None:
    robot = load_tree(joints)
    kinds = [joint.kind for joint in joints]
    assert robot.nv == sum(kind != "fixed" for kind in kinds)
    assert robot.nq == robot.nv + kinds.count("continuous")
    rng = np.random.default_rng(seed)
    q = any_configuration(robot, rng)
    frames = leaves(joints)
    context = KinematicsContext(robot, frames)
    context.update(q)
    step = 1e-6
    for frame in frames:
        jacobian = context.frame_jacobian(frame)[:3]
        numeric = np.empty((3, robot.nv))
        for i in range(robot.nv):
            tangent = np.zeros(robot.nv)
            tangent[i] = step
            plus = robot.transform_frame_to_world(pin.integrate(robot.model, q, tangent), frame).translation
            minus = robot.transform_frame_to_world(pin.integrate(robot.model, q, -tangent), frame).translation
            numeric[:, i] = (plus - minus) / (2 * step)
        np.testing.assert_allclose(jacobian, numeric, atol=1e-6, err_msg=frame)


@given(joints=trees(), seed=st.integers(0, 2**16))
@tree_settings(150)
def test_every_link_of_a_random_tree_stays_in_its_reach_ball(joints, seed) -> None:
    robot = load_tree(joints)
    rng = np.random.default_rng(seed)
    frames = [f"l{index + 1}" for index in range(len(joints))]
    balls = {frame: reach_ball(robot, frame) for frame in frames}
    for _ in range(40):
        q = any_configuration(robot, rng)
        for frame, ball in balls.items():
            position = robot.transform_frame_to_world(q, frame).translation
            assert np.linalg.norm(position - ball.center) <= ball.radius + 1e-12, frame


def leaf_problem(joints: tuple[TreeJoint, ...], seed: int, pick: int) -> tuple[fik.Robot, str, np.ndarray]:
    """The tree, one of its leaves, and a position of that leaf reached at a random configuration."""
    robot = load_tree(joints)
    frames = leaves(joints)
    frame = frames[pick % len(frames)]
    configuration = any_configuration(robot, np.random.default_rng(seed))
    return robot, frame, robot.transform_frame_to_world(configuration, frame).translation


@given(joints=trees(), seed=st.integers(0, 2**16), pick=st.integers(0, 8))
@tree_settings(60)
def test_the_loop_on_a_random_tree_is_safe_and_compiled_equals_numpy(joints, seed, pick) -> None:
    robot, frame, target = leaf_problem(joints, seed, pick)
    path = fik.FunctionTrajectory(lambda t: target, 0.3, name="hold")
    runs = {}
    for law, compiled in ((fik.PDSMCLaw(), True), (fik.PDSMCLaw(), False), (fik.PDLaw(), False)):
        solver = fik.FeedbackIK(robot, fik.PositionTask(frame), law=law, compiled=compiled)
        runs[law.name, compiled] = result = solver.track(path, progress=False)
        assert np.isfinite(result.q).all() and np.isfinite(result.e).all()
        lower, upper = robot.lower_limits, robot.upper_limits
        bounded = np.isfinite(lower) & np.isfinite(upper)
        assert (result.q[:, bounded] >= lower[bounded] - 1e-12).all()
        assert (result.q[:, bounded] <= upper[bounded] + 1e-12).all()
    np.testing.assert_allclose(runs["pd-smc", True].q, runs["pd-smc", False].q, atol=1e-9)
    # The PD law's loop gives de/dt = -A (I + kd A)^-1 kp e with A = J J^T >= 0: a descent for
    # any rank of J. (The PD+SMC law's per-axis switching is not, where J J^T is singular.)
    norms = np.linalg.norm(runs["pd", False].e, axis=1)
    assert norms[-1] <= norms[0] + 1e-9


@given(joints=trees(), seed=st.integers(0, 2**16), pick=st.integers(0, 8))
@tree_settings(80)
def test_solve_on_a_random_tree_never_reports_a_false_success(joints, seed, pick) -> None:
    robot, frame, target = leaf_problem(joints, seed, pick)
    task = fik.PositionTask(frame)
    result = fik.solve(robot, target, task=task, max_seeds=5)
    reached = robot.transform_frame_to_world(result.q, frame).translation
    assert np.isfinite(result.q).all()
    assert abs(np.linalg.norm(reached - target) - result.error) <= 1e-9
    assert result.success == (result.error <= 1e-5)


@pytest.mark.parametrize("kind", ["revolute", "continuous", "prismatic"])
def test_one_joint_of_each_kind_tracks(kind: str) -> None:
    joints = (
        TreeJoint(0, kind, (0.0, 0.0, 0.1), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
        TreeJoint(1, "fixed", (0.3, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
    )
    robot = load_tree(joints, annotate=False)
    assert robot.nv == 1
    q = robot.random_configuration(np.random.default_rng(0))
    target = robot.transform_frame_to_world(q, "l2").translation
    result = fik.solve(robot, target, task=fik.PositionTask("l2"))
    assert result.success
