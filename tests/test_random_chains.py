"""Property tests over random serial chains, generated as URDF text.

Hypothesis draws a serial chain of 1 to 10 joints: each joint is revolute (limits
``[-2.5, 2.5]`` rad) or prismatic (``[-0.3, 0.3]`` m) about its local z axis, placed by a
random ``<origin xyz rpy>`` (each coordinate within 0.4 m, each angle within pi), and a
fixed joint carries the ``tip`` link. The chain is loaded with
``feedback_ik.load_urdf(xml, end_effector="tip", home=zeros)``. A target is built from the
forward kinematics of a configuration within the limits, so it is reachable by construction.

* The feedback loop (PD+SMC law, Jacobian transpose, ``dt = 1e-3`` s) tracking that constant
  position from a start perturbed by up to 0.15 rad (0.03 m) per joint, for 1 s:

  - reaches it (final error <= 1e-4 m) when the chain has at least 3 DOF, the target is a
    regular point of the position map, and the target configuration keeps a margin of
    0.5 rad (0.1 m) from every limit, so that the task itself never needs a joint at a limit;
  - for any chain and any target within the limits, ends closer to the target than it
    started (a 1- or 2-DOF chain cannot always reach a 3-D target with the Jacobian transpose, and a
    joint clamped at a limit slows the loop down, but neither may push it away).

  Both run with the default null-space posture (``posture="auto"``) and without it.
* The one-call :func:`feedback_ik.solve` on a full SE3 target of a 6- to 10-DOF chain never
  reports a false success: it reports an error that forward kinematics confirms, and
  ``success`` exactly when that error is within the tolerance.

Every run is also checked for NaN and for joint limits at every sample. Minimal failures
found by a long run are kept as explicit examples, tried first by every run.

Hypothesis runs derandomized (a fixed seed), without an example database, with a bounded
number of examples and without shrinking, so that the file takes well under 40 s on two cores
and a failure is reported at once. Set ``FEEDBACK_IK_LONG_TESTS=1`` for a long run: ten times
the examples, and failing examples shrunk to a minimal chain::

    FEEDBACK_IK_LONG_TESTS=1 python -m pytest tests/test_random_chains.py
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import Phase, assume, example, given, note, settings
from hypothesis import strategies as st

import feedback_ik
from feedback_ik import FeedbackIK, FeedbackIKWarning, FunctionTrajectory, PositionTask, Robot

LONG_TESTS = os.environ.get("FEEDBACK_IK_LONG_TESTS") == "1"


def examples(count: int) -> int:
    """The number of hypothesis examples: ``count``, or ten times it for a long run."""
    return 10 * count if LONG_TESTS else count


def chain_settings(count: int) -> settings:
    """Reproducible, bounded hypothesis settings; shrinking only in a long run."""
    phases = (Phase.explicit, Phase.generate, Phase.shrink) if LONG_TESTS else (Phase.explicit, Phase.generate)
    return settings(
        max_examples=examples(count), derandomize=True, database=None, deadline=None, phases=phases, print_blob=False
    )


LIMITS = {"revolute": (-2.5, 2.5), "prismatic": (-0.3, 0.3)}
#: Largest start perturbation per joint [rad or m].
PERTURBATION = {"revolute": 0.15, "prismatic": 0.03}
#: Distance of the target configuration from every limit, for the convergence property [rad or m].
MARGIN = {"revolute": 0.5, "prismatic": 0.1}
#: Smallest third singular value of the position Jacobian at the target [m/rad or m/m].
REGULAR = 1e-2
DURATION = 1.0  # [s]
LIMIT_SLACK = 1e-12


@dataclass(frozen=True)
class Joint:
    kind: str  # "revolute" or "prismatic", about or along local z
    xyz: tuple[float, float, float]  # [m]
    rpy: tuple[float, float, float]  # [rad]
    geometry: str  # the child link's visual: "none", "box", "sphere" or "cylinder"


@dataclass(frozen=True)
class Chain:
    joints: tuple[Joint, ...]
    tip: tuple[float, float, float]  # origin of the fixed tip joint [m]

    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(joint.kind for joint in self.joints)

    def per_joint(self, table: dict[str, float]) -> np.ndarray:
        return np.array([table[kind] for kind in self.kinds])


def numbers(values: tuple[float, ...]) -> str:
    return " ".join(repr(float(v)) for v in values)


GEOMETRY = {
    "none": "",
    "box": '<visual><geometry><box size="0.04 0.04 0.04"/></geometry></visual>',
    "sphere": '<visual><geometry><sphere radius="0.02"/></geometry></visual>',
    "cylinder": '<visual><geometry><cylinder radius="0.02" length="0.05"/></geometry></visual>',
}


def chain_urdf(chain: Chain) -> str:
    """The URDF text of a serial chain: ``base``, ``link1`` ... ``linkN``, then ``tip``."""
    lines = ['<?xml version="1.0"?>', '<robot name="random_chain">', '  <link name="base"/>']
    parent = "base"
    for index, joint in enumerate(chain.joints, start=1):
        child = f"link{index}"
        lower, upper = LIMITS[joint.kind]
        lines += [
            f'  <joint name="joint{index}" type="{joint.kind}">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{child}"/>',
            f'    <origin xyz="{numbers(joint.xyz)}" rpy="{numbers(joint.rpy)}"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{lower}" upper="{upper}" effort="10" velocity="2"/>',
            "  </joint>",
            f'  <link name="{child}">{GEOMETRY[joint.geometry]}</link>',
        ]
        parent = child
    lines += [
        '  <joint name="tip_joint" type="fixed">',
        f'    <parent link="{parent}"/>',
        '    <child link="tip"/>',
        f'    <origin xyz="{numbers(chain.tip)}" rpy="0 0 0"/>',
        "  </joint>",
        '  <link name="tip"/>',
        "</robot>",
    ]
    return "\n".join(lines) + "\n"


def coordinates(bound: float) -> st.SearchStrategy[tuple[float, float, float]]:
    element = st.floats(-bound, bound, allow_nan=False, allow_infinity=False, allow_subnormal=False)
    return st.tuples(element, element, element)


@st.composite
def chains(draw: st.DrawFn, min_dof: int = 1, max_dof: int = 10) -> Chain:
    """A random serial chain with ``min_dof`` to ``max_dof`` joints."""
    dof = draw(st.integers(min_dof, max_dof))
    joints = tuple(
        Joint(
            kind=draw(st.sampled_from(("revolute", "prismatic"))),
            xyz=draw(coordinates(0.4)),
            rpy=draw(coordinates(math.pi)),
            geometry=draw(st.sampled_from(tuple(GEOMETRY))),
        )
        for _ in range(dof)
    )
    return Chain(joints=joints, tip=draw(coordinates(0.4)))


def unit_vectors(size: int, low: float) -> st.SearchStrategy[np.ndarray]:
    element = st.floats(low, 1.0, allow_nan=False, allow_infinity=False, allow_subnormal=False)
    return st.lists(element, min_size=size, max_size=size).map(np.array)


@dataclass(frozen=True)
class Problem:
    chain: Chain
    q_target: np.ndarray
    q0: np.ndarray


@st.composite
def problems(draw: st.DrawFn, min_dof: int, max_dof: int, margin: bool) -> Problem:
    """A chain, a target configuration within its limits (with a margin from every limit if
    ``margin``), and a start near it, clamped into the limits."""
    chain = draw(chains(min_dof, max_dof))
    lower = np.array([LIMITS[kind][0] for kind in chain.kinds])
    upper = np.array([LIMITS[kind][1] for kind in chain.kinds])
    low, high = (lower + chain.per_joint(MARGIN), upper - chain.per_joint(MARGIN)) if margin else (lower, upper)
    q_target = low + draw(unit_vectors(chain.dof, 0.0)) * (high - low)
    perturbation = draw(unit_vectors(chain.dof, -1.0)) * chain.per_joint(PERTURBATION)
    return Problem(chain=chain, q_target=q_target, q0=np.clip(q_target + perturbation, lower, upper))


def load_chain(chain: Chain) -> Robot:
    xml = chain_urdf(chain)
    note(xml)
    with warnings.catch_warnings():
        warnings.simplefilter("error", FeedbackIKWarning)  # primitive geometry: no missing mesh
        return feedback_ik.load_urdf(xml, end_effector="tip", home=np.zeros(chain.dof))


def position(robot: Robot, q: np.ndarray) -> np.ndarray:
    return np.array(robot.transform_frame_to_world(q).translation)


def position_rank_margin(robot: Robot, q: np.ndarray) -> float:
    """The third singular value of the tip's position Jacobian at ``q`` (0 with < 3 DOF)."""
    jacobian = pin.computeFrameJacobian(robot.model, robot.data, q, robot.frame_id("tip"), pin.LOCAL_WORLD_ALIGNED)
    singular_values = np.linalg.svd(jacobian[:3], compute_uv=False)
    return float(singular_values[2]) if singular_values.size >= 3 else 0.0


def within_limits(robot: Robot, q: np.ndarray) -> bool:
    return bool(np.all(q >= robot.lower_limits - LIMIT_SLACK) and np.all(q <= robot.upper_limits + LIMIT_SLACK))


def run_loop(robot: Robot, problem: Problem, posture: str | None) -> tuple[float, float]:
    """Track the target position of ``problem`` from its start; check the run for NaN and
    joint limits; return the initial and final position errors [m], from forward kinematics."""
    target = position(robot, problem.q_target)
    note(f"q_target = {problem.q_target.tolist()}\nq0 = {problem.q0.tolist()}\np_target = {target.tolist()}")
    trajectory = FunctionTrajectory(lambda t: target, duration=DURATION, velocity=lambda t: np.zeros(3))
    solver = FeedbackIK(robot, PositionTask("tip"), posture=posture)
    result = solver.track(trajectory, q0=problem.q0, progress=False)

    assert result.q.shape == (round(DURATION / solver.dt) + 1, robot.nq)
    for name in ("q", "e", "x"):
        assert np.all(np.isfinite(getattr(result, name))), f"NaN or infinity in result.{name}"
    assert np.all(result.q >= robot.lower_limits - LIMIT_SLACK), "a sample is below a lower joint limit"
    assert np.all(result.q <= robot.upper_limits + LIMIT_SLACK), "a sample is above an upper joint limit"
    np.testing.assert_allclose(result.q[0], problem.q0, rtol=0.0, atol=0.0)

    initial = float(np.linalg.norm(target - position(robot, problem.q0)))
    final = float(np.linalg.norm(target - position(robot, result.q[-1])))
    # The logged error is the error of the logged configuration.
    assert np.linalg.norm(result.e[-1] - (target - position(robot, result.q[-1]))) <= 1e-12
    at_limit = np.flatnonzero(
        np.any((result.q <= robot.lower_limits + 1e-9) | (result.q >= robot.upper_limits - 1e-9), axis=0)
    )
    note(f"initial error {initial:.6g} m, final error {final:.6g} m; joints that touched a limit: {at_limit.tolist()}")
    return initial, final


def plain(kind: str, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> Joint:
    return Joint(kind, xyz, rpy, "none")


#: Minimal failures found by a long run, kept as explicit examples so that every run tries
#: them. A 7-DOF chain started exactly at a solution well inside the limits: the
#: default posture drifts the prismatic joint onto its limit, and the tip leaves the target.
STARTED_AT_THE_SOLUTION = Problem(
    chain=Chain(
        joints=(
            plain("prismatic"),
            plain("revolute", rpy=(0.0, 1.0, 0.0)),
            plain("revolute"),
            plain("revolute", xyz=(0.0, 0.25, 0.0)),
            plain("revolute"),
            plain("revolute"),
            plain("revolute", rpy=(0.0, 1.0, 0.0)),
        ),
        tip=(0.0, 0.25, 0.0),
    ),
    q_target=np.array([-0.2, -2.0, -2.0, -2.0, -2.0, -2.0, -2.0]),
    q0=np.array([-0.2, -2.0, -2.0, -2.0, -2.0, -2.0, -2.0]),
)
#: A 3-DOF chain whose two prismatic joints sit on their lower limits at the target and at the
#: start: the loop turns the revolute joint away from the target.
CLAMPED_AT_THE_TARGET = Problem(
    chain=Chain(
        joints=(
            plain("prismatic"),
            plain("prismatic", rpy=(-0.5, 2.5, 0.0)),
            plain("revolute", rpy=(0.0, 2.5, 2.875)),
        ),
        tip=(0.25, 0.25, 0.0),
    ),
    q_target=np.array([-0.3, -0.3, 0.9375]),
    q0=np.array([-0.3, -0.3, 1.0875]),
)

POSTURES = pytest.mark.parametrize("posture", ["auto", None], ids=["posture-auto", "no-posture"])


def test_generated_chain_loads():
    chain = Chain(
        joints=(
            Joint("revolute", (0.0, 0.0, 0.1), (0.0, 0.0, 0.0), "box"),
            Joint("prismatic", (0.2, 0.0, 0.0), (math.pi / 2, 0.0, 0.0), "none"),
            Joint("revolute", (0.0, 0.3, 0.0), (0.1, -0.2, 0.3), "cylinder"),
        ),
        tip=(0.1, 0.0, 0.0),
    )
    robot = feedback_ik.load_urdf(chain_urdf(chain), end_effector="tip", home=np.zeros(3))
    assert robot.nq == robot.nv == 3
    assert robot.joint_names == ("joint1", "joint2", "joint3")
    np.testing.assert_array_equal(robot.lower_limits, [-2.5, -0.3, -2.5])
    np.testing.assert_array_equal(robot.upper_limits, [2.5, 0.3, 2.5])
    # At zero the joints add nothing: the tip is the product of the fixed origins.
    expected = pin.SE3.Identity()
    for joint in chain.joints:
        expected = expected * pin.SE3(pin.rpy.rpyToMatrix(*joint.rpy), np.array(joint.xyz))
    expected = expected * pin.SE3(np.eye(3), np.array(chain.tip))
    assert robot.transform_frame_to_world(np.zeros(3)).isApprox(expected, 1e-12)


@given(chain=chains())
@chain_settings(50)
def test_random_chain_is_a_valid_urdf(chain):
    robot = load_chain(chain)
    assert robot.nq == robot.nv == chain.dof
    assert robot.end_effector == "tip"
    np.testing.assert_array_equal(robot.home, np.zeros(chain.dof))
    for index, kind in enumerate(chain.kinds, start=1):
        expected = "JointModelRZ" if kind == "revolute" else "JointModelPZ"
        assert robot.model.joints[index].shortname() == expected
    np.testing.assert_array_equal(robot.lower_limits, [LIMITS[kind][0] for kind in chain.kinds])
    np.testing.assert_array_equal(robot.upper_limits, [LIMITS[kind][1] for kind in chain.kinds])


@POSTURES
@given(problem=problems(min_dof=3, max_dof=10, margin=True))
@example(problem=STARTED_AT_THE_SOLUTION)
@chain_settings(30)
def test_loop_reaches_a_reachable_target(problem, posture):
    """At least 3 DOF, a regular target well inside the limits, a start nearby: the loop gets
    there within 1 s."""
    robot = load_chain(problem.chain)
    assume(position_rank_margin(robot, problem.q_target) >= REGULAR)
    initial, final = run_loop(robot, problem, posture)
    assert final <= 1e-4, f"final position error {final:.3g} m from {initial:.3g} m at the start"


@POSTURES
@given(problem=problems(min_dof=1, max_dof=10, margin=False))
@example(problem=CLAMPED_AT_THE_TARGET)
@chain_settings(30)
def test_loop_ends_closer_to_the_target(problem, posture):
    """Any chain, any target within the limits (a start nearby may be clamped at a limit): the
    loop may stall, but it never ends further from the target than it started."""
    robot = load_chain(problem.chain)
    assume(np.linalg.norm(position(robot, problem.q0) - position(robot, problem.q_target)) > 1e-9)
    initial, final = run_loop(robot, problem, posture)
    assert final < initial, f"final position error {final:.3g} m, initial {initial:.3g} m"


@given(chain=chains(min_dof=6, max_dof=10), fractions=unit_vectors(10, 0.0))
@chain_settings(60)
def test_solve_never_reports_a_false_success(chain, fractions):
    robot = load_chain(chain)
    q_target = robot.lower_limits + fractions[: chain.dof] * (robot.upper_limits - robot.lower_limits)
    target = robot.transform_frame_to_world(q_target)
    note(f"q_target = {q_target.tolist()}")
    result = feedback_ik.solve(robot, target)
    note(f"{result}")

    assert result.q.shape == (robot.nq,)
    assert np.all(np.isfinite(result.q))
    assert math.isfinite(result.error)
    assert within_limits(robot, result.q)
    error = float(np.linalg.norm(pin.log6(robot.transform_frame_to_world(result.q).actInv(target)).vector))
    assert result.error == pytest.approx(error, rel=1e-9, abs=1e-12)
    if result.success:
        assert error <= 1e-5
    else:
        assert result.error > 1e-5
        assert result.seeds == 50  # a failure is reported only once every seed is spent
    assert 1 <= result.seeds <= 50
