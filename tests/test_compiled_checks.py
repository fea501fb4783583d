"""The compiled input checks of the solve pass exactly what the numpy checks pass: poses
sheared, scaled, reflected, non-finite or far away, and configurations off their limits, not
finite or with a quaternion or (cos, sin) pair off the unit norm, on both sides of each
tolerance."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.checks import LARGEST, RIGID_TOLERANCE
from feedback_ik.exceptions import InvalidParameterError, JointLimitError
from feedback_ik.poses import target_pose
from feedback_ik.robot import LIMIT_MARGIN, UNIT_NORM_TOLERANCE

pytest.importorskip("numba", reason="the compiled checks need numba (the 'fast' extra)")
from feedback_ik._compiled_checks import configuration_is_valid, pose_is_valid


def numpy_accepts_pose(matrix: np.ndarray) -> bool:
    try:
        target_pose(matrix)  # an array takes the numpy path
    except fik.FeedbackIKError:
        return False
    return True


def test_the_compiled_pose_check_is_the_numpy_one() -> None:
    rng = np.random.default_rng(3)
    verdicts = []
    for _ in range(400):
        matrix = pin.SE3.Random().homogeneous
        kind = rng.integers(8)
        if kind == 1:  # a shear or a scale on either side of the tolerance
            matrix[rng.integers(3), rng.integers(3)] += rng.choice([0.3, 0.6, 1.0, 1.4]) * RIGID_TOLERANCE
        elif kind == 2:
            matrix[:3, :3] *= 1.0 + rng.choice([-1.0, 1.0]) * rng.choice([0.2, 0.45, 0.55, 2.0]) * RIGID_TOLERANCE
        elif kind == 3:
            matrix[:3, 0] *= -1.0  # a reflection
        elif kind == 4:
            matrix[rng.integers(3), rng.integers(4)] = rng.choice([np.nan, np.inf, -np.inf])
        elif kind == 5:
            matrix[rng.integers(3), 3] = rng.choice([0.999, 1.001]) * LARGEST
        elif kind == 6:
            matrix[:3, :3] = np.linalg.qr(rng.normal(size=(3, 3)))[0]  # orthonormal, det +-1
        compiled = bool(pose_is_valid(matrix, LARGEST, RIGID_TOLERANCE))
        assert compiled == numpy_accepts_pose(matrix), (kind, matrix)
        verdicts.append(compiled)
    assert 50 < sum(verdicts) < 350  # both verdicts, many times


@pytest.mark.parametrize("name", ["panda", "kinova", "talos"])
def test_the_compiled_configuration_check_is_the_numpy_one(name: str) -> None:
    """The Kinova has continuous joints (cos, sin), Talos a free flyer (a quaternion)."""
    robot = fik.load_robot(name)
    model = robot.model
    starts, stops = robot._units.bounds
    low, high = model.lowerPositionLimit, model.upperPositionLimit
    limited = np.flatnonzero(np.isfinite(low) & (np.abs(low) < 1e300))
    rng = np.random.default_rng(5)
    verdicts = []
    for _ in range(300):
        q = robot.random_configuration(rng)
        kind = rng.integers(6)
        if kind == 1 and limited.size:  # just inside or just outside a limit
            i = rng.choice(limited)
            side = rng.choice([-1.0, 1.0])
            edge = high[i] if side > 0 else low[i]
            q[i] = edge + side * rng.choice([0.5, 2.0]) * LIMIT_MARGIN
        elif kind == 2:
            q[rng.integers(q.size)] = rng.choice([np.nan, np.inf])
        elif kind == 3 and starts.size:  # a unit part off its norm, on either side of the tolerance
            p = rng.integers(starts.size)
            q[starts[p] : stops[p]] *= 1.0 + rng.choice([0.5, 2.0]) * UNIT_NORM_TOLERANCE
        compiled = bool(configuration_is_valid(q, low, high, starts, stops, LARGEST, UNIT_NORM_TOLERANCE, LIMIT_MARGIN))
        try:
            robot.check_configuration(q.tolist())  # a list takes the numpy path
            plain = True
        except fik.FeedbackIKError:
            plain = False
        assert compiled == plain, (kind, q)
        verdicts.append(compiled)
        if compiled:  # and the fast path returns what the numpy path does
            np.testing.assert_array_equal(robot.check_configuration(q), q)
    assert 0 < sum(verdicts) < len(verdicts)


def test_a_bad_seed_or_target_still_gets_its_named_error() -> None:
    robot = fik.load_robot("ur5")
    q = robot.home.copy()
    q[2] = robot.upper_limits[2] + 0.1
    with pytest.raises(JointLimitError, match=r"seed q0 is outside the joint limits.*q\[2\]"):
        fik.solve(robot, robot.transform_frame_to_world(robot.home), q0=q)
    sheared = robot.transform_frame_to_world(robot.home)
    rotation = sheared.rotation
    rotation[0, 1] += 1e-3
    sheared.rotation = rotation
    with pytest.raises(InvalidParameterError, match="not a rigid motion"):
        fik.solve(robot, sheared)
