"""Compiled predicates for the checks a solve makes of its inputs (the ``fast`` extra).

Each says only "valid": :func:`pose_is_valid` whether a pose passes
:func:`feedback_ik.poses.target_pose` (finite, at most ``LARGEST`` in size, a rotation
orthonormal with determinant +1 to ``RIGID_TOLERANCE``), and :func:`configuration_is_valid`
whether a configuration of the right size and type passes
:meth:`feedback_ik.robot.Robot.check_configuration` (finite, at most ``LARGEST`` in size,
unit quaternions and (cos, sin) pairs, within the position limits). They compute the numpy
checks' own sums in the same order, so that they pass exactly what those pass; an input they
do not pass goes to the numpy check, which raises the error that names what is wrong.
"""

from __future__ import annotations

import math

import numpy as np

from ._compiled import _jit, _jit_inline
from .checks import rotation_entries_error

#: :func:`feedback_ik.checks.rotation_entries_error`, compiled: the numpy check's own sums.
_rotation_entries_error = _jit_inline(rotation_entries_error)


@_jit
def pose_is_valid(homogeneous: np.ndarray, largest: float, tolerance: float) -> bool:
    """Whether a ``4 x 4`` homogeneous matrix's top three rows are finite and at most
    ``largest`` in size, and its rotation is orthonormal with determinant +1 to ``tolerance``
    (:func:`feedback_ik.checks.rotation_entries_error`). Its bottom row is not read."""
    for i in range(3):
        for j in range(4):
            if not abs(homogeneous[i, j]) <= largest:  # NaN fails <=
                return False
    gram, determinant = _rotation_entries_error(
        homogeneous[0, 0], homogeneous[0, 1], homogeneous[0, 2],
        homogeneous[1, 0], homogeneous[1, 1], homogeneous[1, 2],
        homogeneous[2, 0], homogeneous[2, 1], homogeneous[2, 2],
    )  # fmt: skip
    return gram <= tolerance and determinant <= tolerance


@_jit
def poses_are_valid(matrices: np.ndarray, largest: float, tolerance: float) -> bool:
    """Whether every ``4 x 4`` matrix of an ``(N, 4, 4)`` array passes :func:`pose_is_valid`."""
    for n in range(matrices.shape[0]):  # noqa: SIM110 (a loop numba compiles, not a generator)
        if not pose_is_valid(matrices[n], largest, tolerance):
            return False
    return True


@_jit
def configuration_is_valid(
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    unit_starts: np.ndarray,
    unit_stops: np.ndarray,
    largest: float,
    unit_tolerance: float,
    margin: float,
) -> bool:
    """Whether every entry of ``q`` is finite, at most ``largest`` in size and within
    ``[lower - margin, upper + margin]``, and every unit part ``q[start:stop]`` has a norm
    within ``unit_tolerance`` of 1."""
    for n in range(q.shape[0]):
        value = q[n]
        if not (abs(value) <= largest and lower[n] - margin <= value <= upper[n] + margin):
            return False
    for p in range(unit_starts.shape[0]):
        total = 0.0
        for n in range(unit_starts[p], unit_stops[p]):
            total += q[n] * q[n]
        if abs(math.sqrt(total) - 1.0) > unit_tolerance:
            return False
    return True
