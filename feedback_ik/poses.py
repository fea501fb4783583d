"""Rigid motions in batches: many poses as one ``(N, 4, 4)`` array, and Pinocchio's SE3 maps
on every row at once.

A run samples its pose references and logs its errors at every step: 10,001 samples for 10 s
at 1 kHz. Making a ``pinocchio.SE3`` of each and mapping them one by one costs more than the
compiled run itself, so sampled poses are kept as :class:`PoseSamples` (an array, with an SE3
made only when one is read) and the maps below work on whole arrays. Each agrees with its
Pinocchio counterpart (``exp3``, ``log3``, ``exp6``, ``SE3ToXYZQUAT``) to round-off; the tests
hold them to it.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import overload

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from . import _compiled, _compiled_poses
from ._compiled_checks import pose_is_valid
from .checks import LARGEST, RIGID_TOLERANCE, check_rotation, check_translation, float_array
from .exceptions import InvalidParameterError, ShapeMismatchError

FloatArray = NDArray[np.float64]

#: Below this angle [rad] the maps use their Taylor series (the closed forms divide by it).
SMALL_ANGLE = 1e-4
#: Within this of pi [rad], ``log3`` takes Pinocchio's own, row by row (the closed form
#: divides by ``sin(angle)``).
NEAR_PI = 1e-3


class PoseSamples(Sequence[pin.SE3]):
    """Poses sampled along a run, held as one ``(N, 4, 4)`` array of homogeneous matrices.

    Indexing gives a ``pinocchio.SE3`` (made when first read, and kept: do not change it),
    slicing gives :class:`PoseSamples`,
    and :attr:`matrices` gives the array itself to whatever works on many poses at once.

    Args:
        matrices: ``(N, 4, 4)`` homogeneous matrices, target frame to world, already checked
            to be rigid motions.
    """

    __slots__ = ("_made", "matrices")

    def __init__(self, matrices: FloatArray) -> None:
        self.matrices = np.ascontiguousarray(matrices, dtype=float)
        self._made: list[pin.SE3 | None] | None = None  # the SE3 of each pose read so far

    def __len__(self) -> int:
        return self.matrices.shape[0]

    @overload
    def __getitem__(self, index: int) -> pin.SE3: ...

    @overload
    def __getitem__(self, index: slice) -> PoseSamples: ...

    def __getitem__(self, index: int | slice) -> pin.SE3 | PoseSamples:
        if isinstance(index, slice):
            return PoseSamples(self.matrices[index])
        made = self._made
        if made is None:
            made = self._made = [None] * self.matrices.shape[0]
        pose = made[index]
        if pose is None:  # a step reads poses k and k + 1: each is made once
            pose = made[index] = pin.SE3(self.matrices[index])
        return pose

    def __iter__(self) -> Iterator[pin.SE3]:
        for matrix in self.matrices:
            yield pin.SE3(matrix)

    def __repr__(self) -> str:
        return f"PoseSamples({len(self)} poses)"


def pose_matrices(targets: Sequence[pin.SE3]) -> FloatArray:
    """Sampled pose targets as ``(N, 4, 4)`` homogeneous matrices: a :class:`PoseSamples`'
    own array, else one matrix per SE3."""
    if isinstance(targets, PoseSamples):
        return targets.matrices
    return np.array([target.homogeneous for target in targets], dtype=float).reshape(-1, 4, 4)


def _half_sinc_squared(angle: FloatArray) -> FloatArray:
    """``(1 - cos a) / a^2`` as ``(sin(a/2) / (a/2))^2 / 2``, with no cancellation at small ``a``."""
    half = 0.5 * angle
    ratio = np.sin(half) / half
    return 0.5 * ratio * ratio


def exp3_reference(rotation_vectors: FloatArray) -> FloatArray:
    """``exp3`` of each row of an ``(N, 3)`` array of rotation vectors ``w`` [rad], by
    Rodrigues' formula ``I + sin(a)/a K + (1 - cos(a))/a^2 K^2`` with ``K = [w]_x`` and
    ``K^2 = w w^T - a^2 I`` (its Taylor series below :data:`SMALL_ANGLE`), entry by entry."""
    x, y, z = rotation_vectors[:, 0], rotation_vectors[:, 1], rotation_vectors[:, 2]
    xx, yy, zz = x * x, y * y, z * z
    angle_squared = xx + yy + zz
    angle = np.sqrt(angle_squared)
    small = angle < SMALL_ANGLE
    safe = np.where(small, 1.0, angle)
    a = np.where(small, 1.0 - angle_squared / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - angle_squared / 24.0, _half_sinc_squared(safe))
    out = np.empty((rotation_vectors.shape[0], 3, 3))
    bxy, bxz, byz = b * x * y, b * x * z, b * y * z
    ax, ay, az = a * x, a * y, a * z
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = 1.0 - b * (yy + zz), bxy - az, bxz + ay
    out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = bxy + az, 1.0 - b * (xx + zz), byz - ax
    out[:, 2, 0], out[:, 2, 1], out[:, 2, 2] = bxz - ay, byz + ax, 1.0 - b * (xx + yy)
    return out


def log3(rotations: FloatArray) -> FloatArray:
    """``log3`` of each rotation of an ``(N, 3, 3)`` array: the rotation vectors [rad], of
    angle in ``[0, pi]``. With ``u = vee(R - R^T)``, ``sin a = |u| / 2`` and
    ``cos a = (tr R - 1) / 2`` give the angle by ``atan2`` (well conditioned at every angle),
    and ``w = a / |u| u`` (its series below :data:`SMALL_ANGLE`); rows within
    :data:`NEAR_PI` of a half turn, where ``u`` vanishes, take ``pinocchio.log3``."""
    trace = rotations[:, 0, 0] + rotations[:, 1, 1] + rotations[:, 2, 2]
    vee = np.stack(
        [
            rotations[:, 2, 1] - rotations[:, 1, 2],
            rotations[:, 0, 2] - rotations[:, 2, 0],
            rotations[:, 1, 0] - rotations[:, 0, 1],
        ],
        axis=1,
    )
    norm = np.linalg.norm(vee, axis=1)
    angle = np.arctan2(0.5 * norm, 0.5 * (trace - 1.0))
    small = angle < SMALL_ANGLE
    factor = np.where(small, 0.5 + angle * angle / 12.0, angle / np.where(small, 1.0, norm))
    out = factor[:, None] * vee
    for index in np.flatnonzero(angle > np.pi - NEAR_PI):
        out[index] = pin.log3(rotations[index])
    return out


def exp6(twists: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``exp6`` of each row of an ``(N, 6)`` array of twists ``(v, w)`` (linear part first,
    Pinocchio's order): the rotations ``exp3(w)`` ``(N, 3, 3)`` and the translations
    ``V(w) v`` ``(N, 3)``, with ``V = I + (1 - cos a)/a^2 K + (a - sin a)/a^3 K^2``."""
    linear, angular = twists[:, :3], twists[:, 3:]
    angle = np.linalg.norm(angular, axis=1)
    small = angle < SMALL_ANGLE
    safe = np.where(small, 1.0, angle)
    angle_squared = angle * angle
    first = np.where(small, 0.5 - angle_squared / 24.0, _half_sinc_squared(safe))
    second = np.where(small, 1.0 / 6.0 - angle_squared / 120.0, (safe - np.sin(safe)) / (safe * safe * safe))
    k_linear = np.cross(angular, linear)
    translations = linear + first[:, None] * k_linear + second[:, None] * np.cross(angular, k_linear)
    return exp3_reference(angular), translations


def quaternions(rotations: FloatArray) -> FloatArray:
    """The unit quaternions ``(x, y, z, w)`` of an ``(N, 3, 3)`` array of rotations, by
    Eigen's rule (as ``pinocchio.SE3ToXYZQUAT``): from the trace where it is positive, else
    from the largest diagonal entry, so that the sign is Pinocchio's too."""
    m = rotations
    count = m.shape[0]
    out = np.empty((count, 4))
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    positive = trace > 0.0
    s = np.sqrt(np.where(positive, trace, 0.0) + 1.0)
    half = 0.5 / s
    out[:, 3] = 0.5 * s
    out[:, 0] = (m[:, 2, 1] - m[:, 1, 2]) * half
    out[:, 1] = (m[:, 0, 2] - m[:, 2, 0]) * half
    out[:, 2] = (m[:, 1, 0] - m[:, 0, 1]) * half
    rest = np.flatnonzero(~positive)
    if rest.size:
        d = m[rest][:, [0, 1, 2], [0, 1, 2]]
        largest = np.where(d[:, 1] > d[:, 0], 1, 0)
        largest = np.where(d[:, 2] > d[np.arange(rest.size), largest], 2, largest)
        for i in range(3):
            rows = rest[largest == i]
            if not rows.size:
                continue
            j, k = (i + 1) % 3, (i + 2) % 3
            r = m[rows]
            s = np.sqrt(r[:, i, i] - r[:, j, j] - r[:, k, k] + 1.0)
            half = 0.5 / s
            out[rows, i] = 0.5 * s
            out[rows, 3] = (r[:, k, j] - r[:, j, k]) * half
            out[rows, j] = (r[:, j, i] + r[:, i, j]) * half
            out[rows, k] = (r[:, k, i] + r[:, i, k]) * half
    return out


def xyzquat_reference(matrices: FloatArray) -> FloatArray:
    """``[p, quaternion (x, y, z, w)]`` of each pose of an ``(N, 4, 4)`` array, ``(N, 7)``:
    ``pinocchio.SE3ToXYZQUAT`` on every row."""
    return np.concatenate([matrices[:, :3, 3], quaternions(matrices[:, :3, :3])], axis=1)


def exp3(rotation_vectors: FloatArray) -> FloatArray:
    """:func:`exp3_reference`, compiled where numba is installed."""
    if not _compiled.AVAILABLE:
        return exp3_reference(rotation_vectors)
    vectors = np.ascontiguousarray(rotation_vectors, dtype=float)
    out = np.empty((vectors.shape[0], 3, 3))
    _compiled_poses.exp3_into(vectors, out)
    return out


def xyzquat(matrices: FloatArray) -> FloatArray:
    """:func:`xyzquat_reference`, compiled where numba is installed."""
    if not _compiled.AVAILABLE:
        return xyzquat_reference(matrices)
    matrices = np.ascontiguousarray(matrices, dtype=float)
    out = np.empty((matrices.shape[0], 7))
    _compiled_poses.xyzquat_into(matrices, out)
    return out


def compose_reference(start: FloatArray, rotations: FloatArray, translations: FloatArray) -> FloatArray:
    """``T_0 (R_n, p_n) = (R_0 R_n, p_0 + R_0 p_n)`` for each of ``(N, 3, 3)`` rotations and
    ``(N, 3)`` translations, ``start`` the ``4 x 4`` ``T_0``: ``(N, 4, 4)`` poses."""
    rotation, translation = start[:3, :3], start[:3, 3]
    return homogeneous(np.matmul(rotation, rotations), translation + translations @ rotation.T)


def compose(start: FloatArray, rotations: FloatArray, translations: FloatArray) -> FloatArray:
    """:func:`compose_reference`, compiled where numba is installed."""
    if not _compiled.AVAILABLE:
        return compose_reference(start, rotations, translations)
    out = np.empty((rotations.shape[0], 4, 4))
    _compiled_poses.compose_into(
        np.ascontiguousarray(start, dtype=float),
        np.ascontiguousarray(rotations, dtype=float),
        np.ascontiguousarray(translations, dtype=float),
        out,
    )
    return out


def homogeneous(rotations: FloatArray, translations: FloatArray) -> FloatArray:
    """``(N, 4, 4)`` homogeneous matrices of ``(N, 3, 3)`` rotations and ``(N, 3)`` translations."""
    out = np.zeros((rotations.shape[0], 4, 4))
    out[:, :3, :3] = rotations
    out[:, :3, 3] = translations
    out[:, 3, 3] = 1.0
    return out


def target_pose(target: pin.SE3 | ArrayLike) -> pin.SE3:
    """A pose target of the solve, checked: a ``pinocchio.SE3`` or a ``4 x 4`` homogeneous
    matrix, finite, at most ``LARGEST`` in size and rigid, or an error that names what is
    wrong (a valid SE3 passes the compiled check, :func:`feedback_ik._compiled_checks.pose_is_valid`)."""
    if isinstance(target, pin.SE3):
        if _compiled.AVAILABLE and pose_is_valid(target.homogeneous, LARGEST, RIGID_TOLERANCE):
            return target  # what the checks below pass
        pose = target
    else:
        matrix = float_array(target, "target", "a pinocchio.SE3 or a 4x4 homogeneous matrix")
        if matrix.shape != (4, 4):
            raise ShapeMismatchError(
                f"target must be a pinocchio.SE3 or a 4x4 homogeneous matrix, got shape {matrix.shape}"
            )
        if not np.all(np.isfinite(matrix)):
            raise InvalidParameterError(f"target pose is not finite: {matrix.tolist()}")
        if not np.array_equal(matrix[3], [0.0, 0.0, 0.0, 1.0]):
            raise InvalidParameterError(
                f"target's bottom row is {matrix[3].tolist()}; a homogeneous transform has [0, 0, 0, 1]"
            )
        pose = pin.SE3(matrix)
    homogeneous = pose.homogeneous
    if not all(abs(value) <= LARGEST for row in homogeneous.tolist()[:3] for value in row):  # NaN fails <=
        if not np.all(np.isfinite(homogeneous)):
            raise InvalidParameterError(f"target pose is not finite: {pose}")
        check_translation(pose.translation, "target pose")
    check_rotation(homogeneous[:3, :3], "target pose")
    return pose
