"""Joint-space maps: ``M`` and the loop matrix ``A = J_x M`` of each map."""

from __future__ import annotations

import numpy as np
import pytest

from feedback_ik import DampedLeastSquares, JacobianTranspose
from feedback_ik.exceptions import InvalidParameterError

SHAPES = ((3, 4), (4, 4), (3, 7), (6, 6), (6, 7), (4, 2))
MAPS = (
    JacobianTranspose(),
    DampedLeastSquares(),
    DampedLeastSquares(max_damping=0.2, threshold=0.5, min_damping=0.01),
    DampedLeastSquares(max_damping=0.0, threshold=0.0),
)


def map_id(joint_map) -> str:
    return repr(joint_map).replace(", name='dls'", "").replace(", name='jt'", "")


def jacobian_with_singular_values(rng: np.random.Generator, m: int, n: int, singular_values) -> np.ndarray:
    """A random ``m x n`` matrix with the given singular values (padded with zeros)."""
    left, _ = np.linalg.qr(rng.normal(size=(m, m)))
    right, _ = np.linalg.qr(rng.normal(size=(n, n)))
    sigma = np.zeros((m, n))
    k = min(m, n, len(singular_values))
    sigma[np.arange(k), np.arange(k)] = singular_values[:k]
    return left @ sigma @ right.T


def random_jacobians(rng: np.random.Generator):
    """Full-rank and rank-deficient Jacobians of several shapes."""
    for m, n in SHAPES:
        yield rng.normal(size=(m, n))
        rank = int(rng.integers(0, min(m, n)))
        yield rng.normal(size=(m, max(rank, 1))) @ rng.normal(size=(max(rank, 1), n)) if rank else np.zeros((m, n))


def test_jacobian_transpose(rng):
    for jacobian in random_jacobians(rng):
        M, A = JacobianTranspose().compute(jacobian)
        np.testing.assert_array_equal(M, jacobian.T)
        np.testing.assert_allclose(A, jacobian @ jacobian.T, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("joint_map", MAPS, ids=map_id)
def test_shapes(joint_map, rng):
    for jacobian in random_jacobians(rng):
        M, A = joint_map.compute(jacobian)
        m, n = jacobian.shape
        assert M.shape == (n, m)
        assert A.shape == (m, m)


@pytest.mark.parametrize("joint_map", MAPS, ids=map_id)
def test_loop_matrix_is_symmetric_psd(joint_map, rng):
    for jacobian in random_jacobians(rng):
        _, A = joint_map.compute(jacobian)
        scale = max(1.0, float(np.linalg.norm(A, 2)))
        np.testing.assert_allclose(A, A.T, rtol=0.0, atol=1e-12 * scale)
        assert np.linalg.eigvalsh(0.5 * (A + A.T)).min() >= -1e-12 * scale


@pytest.mark.parametrize("joint_map", MAPS, ids=map_id)
def test_loop_matrix_is_jacobian_times_map(joint_map, rng):
    """The contract of ``compute``: ``A = J_x M``, rank-deficient Jacobians included."""
    for jacobian in random_jacobians(rng):
        M, A = joint_map.compute(jacobian)
        np.testing.assert_allclose(jacobian @ M, A, rtol=0.0, atol=1e-9 * max(1.0, float(np.linalg.norm(A, 2))))


def test_dls_loop_matrix_eigenvalues_lie_in_unit_interval(rng):
    for jacobian in random_jacobians(rng):
        _, A = DampedLeastSquares().compute(jacobian)
        eigenvalues = np.linalg.eigvalsh(A)
        assert eigenvalues.min() >= -1e-12
        assert eigenvalues.max() <= 1.0 + 1e-12


@pytest.mark.parametrize(("m", "n"), [(3, 3), (3, 7), (4, 6), (6, 7)])
def test_dls_far_from_singularity_is_the_pseudo_inverse(m, n, rng):
    dls = DampedLeastSquares()
    for _ in range(10):
        jacobian = jacobian_with_singular_values(rng, m, n, rng.uniform(0.2, 3.0, size=m))
        M, A = dls.compute(jacobian)
        np.testing.assert_allclose(M, np.linalg.pinv(jacobian), rtol=0.0, atol=1e-10)
        np.testing.assert_allclose(A, np.eye(m), rtol=0.0, atol=1e-10)


def test_dls_undamped_on_full_rank_is_the_pseudo_inverse(rng):
    dls = DampedLeastSquares(max_damping=0.0, threshold=0.0)
    jacobian = jacobian_with_singular_values(rng, 4, 6, [2.0, 1.0, 0.1, 0.01])
    M, A = dls.compute(jacobian)
    np.testing.assert_allclose(M, np.linalg.pinv(jacobian), rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(A, np.eye(4), atol=1e-10)


def test_dls_undamped_on_rank_deficient_is_the_pseudo_inverse(rng):
    """``maps.py``: "a rank-deficient J with no damping: treat zero directions as absent"."""
    dls = DampedLeastSquares(max_damping=0.0, threshold=0.0)
    for _ in range(20):  # the zero eigenvalue of J J^T comes out of eigh as +-1e-17
        jacobian = jacobian_with_singular_values(rng, 3, 7, [2.0, 0.7])
        M, A = dls.compute(jacobian)
        pseudo_inverse = np.linalg.pinv(jacobian, rcond=1e-10)
        np.testing.assert_allclose(M, pseudo_inverse, rtol=0.0, atol=1e-8)
        np.testing.assert_allclose(A, jacobian @ pseudo_inverse, rtol=0.0, atol=1e-8)


@pytest.mark.parametrize("max_damping", [0.01, 0.05, 0.3])
@pytest.mark.parametrize(("m", "n", "rank"), [(3, 4, 2), (3, 7, 2), (6, 6, 5), (6, 7, 3), (4, 4, 0)])
def test_dls_at_a_singularity_stays_bounded(max_damping, m, n, rank, rng):
    dls = DampedLeastSquares(max_damping=max_damping, threshold=0.05)
    for _ in range(5):
        singular_values = rng.uniform(0.01, 3.0, size=rank).tolist()
        # Include the worst case: a singular value equal to the damping itself.
        if rank:
            singular_values[0] = max_damping
        jacobian = jacobian_with_singular_values(rng, m, n, singular_values)
        M, A = dls.compute(jacobian)
        assert np.all(np.isfinite(M))
        assert np.all(np.isfinite(A))
        assert np.linalg.norm(M, 2) <= 1.0 / (2.0 * max_damping) + 1e-9


def test_dls_joint_speed_bound_near_a_singularity(rng):
    """``maps.py`` documents ``||M|| <= 1 / min(threshold, max_damping)`` *everywhere*, not
    only at the singularity: sweep the smallest singular value through the damping threshold."""
    dls = DampedLeastSquares()
    bound = 1.0 / min(dls.threshold, dls.max_damping)
    worst = 0.0
    for sigma_min in np.linspace(0.0, 3.0 * dls.threshold, 301):
        jacobian = jacobian_with_singular_values(rng, 3, 7, [1.5, 0.8, sigma_min])
        M, _ = dls.compute(jacobian)
        worst = max(worst, float(np.linalg.norm(M, 2)))
    assert worst <= bound + 1e-9, f"largest ||M|| = {worst:.6g} > 1 / min(threshold, max_damping) = {bound:.6g}"


def test_dls_damping_schedule():
    dls = DampedLeastSquares(max_damping=0.1, threshold=0.2, min_damping=0.01)
    assert dls.damping_squared(0.0) == pytest.approx(0.01)
    assert dls.damping_squared(0.1) == pytest.approx(0.01 * 0.75)
    # Continuous at the threshold, and min_damping^2 above it.
    assert dls.damping_squared(0.2 - 1e-12) == pytest.approx(1e-4, abs=1e-12)
    assert dls.damping_squared(0.2) == pytest.approx(1e-4)
    assert dls.damping_squared(5.0) == pytest.approx(1e-4)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"max_damping": -0.1},
        {"max_damping": float("nan")},
        {"max_damping": float("inf")},
        {"threshold": -1.0},
        {"threshold": float("nan")},
        {"min_damping": -0.01},
        {"min_damping": float("inf")},
    ],
)
def test_dls_rejects_invalid_parameters(kwargs):
    field = next(iter(kwargs))
    with pytest.raises(InvalidParameterError, match=rf"DampedLeastSquares\.{field} must be finite and >= 0"):
        DampedLeastSquares(**kwargs)


def test_dls_rejects_zero_threshold_with_damping():
    with pytest.raises(InvalidParameterError, match="threshold must be > 0 when max_damping > 0"):
        DampedLeastSquares(max_damping=0.05, threshold=0.0)


def test_map_names():
    assert JacobianTranspose().name == "jt"
    assert DampedLeastSquares().name == "dls"
