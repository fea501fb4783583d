"""Batched SE3 maps (feedback_ik.poses) against Pinocchio's own, row by row, and a pose run's
coordinates, computed from its errors, against the forward kinematics of its joints."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik import _compiled, poses


def _rotation_vectors(rng: np.random.Generator) -> np.ndarray:
    """Random directions at angles across [0, pi], with the edge cases: zero, tiny, near and at pi."""
    directions = rng.normal(size=(400, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    angles = np.concatenate(
        [
            rng.uniform(0.0, np.pi, 360),
            [0.0, 1e-12, 1e-9, 5e-5, 1e-4, 2e-4, 1.0, np.pi - 2e-3, np.pi - 1e-3, np.pi - 5e-4],
            [np.pi - 1e-6, np.pi - 1e-9, np.pi, 0.5 * np.pi, 3.0, 1e-3, 1e-2, 2.5, 0.1, 1e-7],
            rng.uniform(np.pi - 1e-2, np.pi, 20),
        ]
    )
    return directions * angles[:, None]


def test_exp3_and_log3_are_pinocchios() -> None:
    vectors = _rotation_vectors(np.random.default_rng(0))
    rotations = poses.exp3(vectors)
    expected = np.array([pin.exp3(vector) for vector in vectors])
    np.testing.assert_allclose(rotations, expected, rtol=0.0, atol=2e-15)
    logs = poses.log3(expected)
    # Each log is the rotation's own (its exp3 gives it back to round-off), and Pinocchio's to
    # 1e-10: near a half turn Pinocchio's formula loses digits that atan2 keeps.
    np.testing.assert_allclose(poses.exp3(logs), expected, rtol=0.0, atol=1e-13)
    reference = np.array([pin.log3(rotation) for rotation in expected])
    np.testing.assert_allclose(logs, reference, rtol=0.0, atol=1e-10)


def test_exp6_is_pinocchios() -> None:
    rng = np.random.default_rng(1)
    twists = np.concatenate([rng.normal(size=(400, 3)), _rotation_vectors(rng)], axis=1)
    rotations, translations = poses.exp6(twists)
    expected = [pin.exp6(twist) for twist in twists]
    np.testing.assert_allclose(rotations, [motion.rotation for motion in expected], rtol=0.0, atol=2e-15)
    # Pinocchio's V(w) loses digits at small angles (7e-14 at 2e-4 rad, where ours is exact to 1e-16)
    np.testing.assert_allclose(translations, [motion.translation for motion in expected], rtol=0.0, atol=1e-12)


def test_xyzquat_is_pinocchios_with_its_sign() -> None:
    """Every branch of the quaternion rule: a positive trace, and each diagonal entry largest."""
    rng = np.random.default_rng(2)
    motions = [pin.SE3.Random() for _ in range(500)]
    motions += [pin.SE3(pin.exp3(axis * angle), rng.normal(size=3)) for axis in np.eye(3) for angle in (3.0, np.pi)]
    matrices = np.array([motion.homogeneous for motion in motions])
    expected = np.array([pin.SE3ToXYZQUAT(motion) for motion in motions])
    np.testing.assert_allclose(poses.xyzquat(matrices), expected, rtol=0.0, atol=1e-15)


def test_pose_samples_read_as_a_sequence_of_se3() -> None:
    motions = [pin.SE3.Random() for _ in range(5)]
    samples = poses.PoseSamples(np.array([motion.homogeneous for motion in motions]))
    assert len(samples) == 5 and repr(samples) == "PoseSamples(5 poses)"
    assert samples[3] == motions[3] and samples[-1] == motions[-1]
    assert isinstance(samples[1:3], poses.PoseSamples) and list(samples[1:3]) == motions[1:3]
    assert list(samples) == motions


@pytest.mark.parametrize("compiled", [True, False])
def test_a_pose_runs_coordinates_are_its_forward_kinematics(ur5: fik.Robot, compiled: bool) -> None:
    """``x`` of a pose run comes from its errors, ``T = T_d exp6(-e)``: the same, to round-off,
    as the forward kinematics of its joint trajectory; its orientation error is ``log3(R^T R_d)``."""
    solver = fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), compiled=compiled)
    run = solver.track(fik.se3_test_path(ur5, duration=0.5), progress=False)
    kinematics = [ur5.transform_frame_to_world(q, ur5.end_effector) for q in run.q]
    np.testing.assert_allclose(run.x, [pin.SE3ToXYZQUAT(motion) for motion in kinematics], rtol=0.0, atol=1e-12)
    targets = [pin.XYZQUATToSE3(row) for row in run.x_d]
    expected = [
        pin.log3(motion.rotation.T @ target.rotation) for motion, target in zip(kinematics, targets, strict=True)
    ]
    np.testing.assert_allclose(run.orientation_error, expected, rtol=0.0, atol=1e-12)


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="numba (the fast extra) is not installed: no compiled twin")
def test_the_compiled_twins_are_their_numpy_references() -> None:
    """Each compiled map of :mod:`feedback_ik._compiled_poses` against its numpy reference."""
    rng = np.random.default_rng(3)
    vectors = _rotation_vectors(rng)
    np.testing.assert_allclose(poses.exp3(vectors), poses.exp3_reference(vectors), rtol=0.0, atol=1e-15)
    matrices = np.array([pin.SE3.Random().homogeneous for _ in range(400)])
    matrices[:3, :3, :3] = poses.exp3_reference(np.pi * np.eye(3))  # each branch of the quaternion rule
    np.testing.assert_allclose(poses.xyzquat(matrices), poses.xyzquat_reference(matrices), rtol=0.0, atol=1e-15)
    task = fik.PoseTask("tool")
    errors = np.concatenate([rng.normal(size=(400, 3)), vectors], axis=1)
    compiled, reference = task.poses_from_errors(matrices, errors), task.poses_from_errors_reference(matrices, errors)
    np.testing.assert_allclose(compiled, reference, rtol=0.0, atol=1e-14)
    start = pin.SE3.Random().homogeneous
    composed = poses.compose(start, poses.exp3_reference(vectors), rng.normal(size=(len(vectors), 3)))
    expected = poses.compose_reference(start, poses.exp3_reference(vectors), rng.normal(size=(len(vectors), 3)))
    np.testing.assert_allclose(composed[:, 3], expected[:, 3], rtol=0.0, atol=0.0)
