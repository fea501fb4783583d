"""The pose solve on large workspaces: the Levenberg-Marquardt damping is capped by the
Jacobian's scale, so an error of metres or kilometres is closed at a fixed rate per
iteration instead of stalling (a 3-prismatic gantry with limits of 1e6 m used to fail to
reach x = 30 m after 50 seeds)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.maps import LevenbergMarquardt


def gantry(limit: float, axes: tuple[str, ...] = ("1 0 0", "0 1 0", "0 0 1")) -> fik.Robot:
    lines = ['<robot name="gantry">', '<link name="base"/>']
    parent = "base"
    for i, axis in enumerate(axes):
        lines.append(f'<link name="l{i}"/>')
        lines.append(
            f'<joint name="p{i}" type="prismatic"><parent link="{parent}"/><child link="l{i}"/><axis xyz="{axis}"/>'
            f'<limit lower="{-limit}" upper="{limit}" effort="1" velocity="1"/></joint>'
        )
        parent = f"l{i}"
    lines.append(
        f'<link name="tip"/><joint name="t" type="fixed"><parent link="{parent}"/><child link="tip"/>'
        '<origin xyz="0 0 0.1"/></joint></robot>'
    )
    return fik.load_urdf("\n".join(lines), end_effector="tip")


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("x", [30.0, 1e3, 1e5, -9e5])
def test_a_gantry_reaches_far_targets_from_its_first_seed(compiled: bool, x: float) -> None:
    robot = gantry(1e6)
    target = pin.SE3(np.eye(3), np.array([x, 0.5 * x, 0.1 - 0.3 * x]))
    result = fik.solve(robot, target, compiled=compiled)
    assert result.success and result.seeds == 1
    reached = robot.transform_frame_to_world(result.q, "tip")
    assert np.linalg.norm(reached.translation - target.translation) <= 1e-9 * max(1.0, abs(x))


def test_a_skewed_gantry_of_mixed_scales_converges() -> None:
    """Axes that are not orthogonal, so J J^T is not the identity."""
    robot = gantry(1e4, axes=("1 0 0", "1 1 0", "0 0.3 1"))
    target = pin.SE3(np.eye(3), np.array([2500.0, -700.0, 40.0]))
    result = fik.solve(robot, target)
    assert result.success and result.seeds == 1


def test_the_damping_is_sugiharas_near_the_target_and_capped_far_from_it() -> None:
    lm = LevenbergMarquardt(damping=0.1, floor=1e-6)
    gram = np.diag([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    near = np.full(6, 1e-2)
    assert lm.damping_squared(near, gram) == pytest.approx(0.05 * 6e-4 + 1e-12, rel=1e-15)
    far = np.array([30.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert lm.damping_squared(far, gram) == pytest.approx(0.5 + 1e-12, rel=1e-15)


def test_arms_still_solve_as_before() -> None:
    robot = fik.load_robot("ur5")
    rng = np.random.default_rng(11)
    solved = 0
    for _ in range(40):
        target = robot.transform_frame_to_world(robot.random_configuration(rng))
        result = fik.solve(robot, target)
        solved += result.success
        if result.success:
            reached = robot.transform_frame_to_world(result.q)
            assert np.linalg.norm(pin.log6(reached.actInv(target)).vector) <= 1e-5
    assert solved == 40
