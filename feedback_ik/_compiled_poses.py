"""Compiled twins of :mod:`feedback_ik.poses` (the ``fast`` extra): the same maps, one row at
a time in a compiled loop, with no temporary array per operation. Each computes its numpy
reference's formulas in the same order; the tests hold each pair to round-off.
"""

from __future__ import annotations

import math

import numpy as np

from ._compiled import _jit, _jit_inline

#: :data:`feedback_ik.poses.SMALL_ANGLE`: below it, the Taylor series.
SMALL_ANGLE = 1e-4


@_jit_inline
def _rodrigues(x: float, y: float, z: float, out: np.ndarray) -> None:
    """``exp3((x, y, z))`` into the ``3 x 3`` block ``out``."""
    xx, yy, zz = x * x, y * y, z * z
    angle_squared = xx + yy + zz
    angle = math.sqrt(angle_squared)
    if angle < SMALL_ANGLE:
        a = 1.0 - angle_squared / 6.0
        b = 0.5 - angle_squared / 24.0
    else:
        a = math.sin(angle) / angle
        half = 0.5 * angle
        ratio = math.sin(half) / half
        b = 0.5 * ratio * ratio
    bxy, bxz, byz = b * x * y, b * x * z, b * y * z
    ax, ay, az = a * x, a * y, a * z
    out[0, 0], out[0, 1], out[0, 2] = 1.0 - b * (yy + zz), bxy - az, bxz + ay
    out[1, 0], out[1, 1], out[1, 2] = bxy + az, 1.0 - b * (xx + zz), byz - ax
    out[2, 0], out[2, 1], out[2, 2] = bxz - ay, byz + ax, 1.0 - b * (xx + yy)


@_jit
def exp3_into(rotation_vectors: np.ndarray, out: np.ndarray) -> None:
    """:func:`feedback_ik.poses.exp3` of each row of ``(N, 3)`` into ``out`` ``(N, 3, 3)``."""
    for n in range(rotation_vectors.shape[0]):
        _rodrigues(rotation_vectors[n, 0], rotation_vectors[n, 1], rotation_vectors[n, 2], out[n])


@_jit
def compose_into(start: np.ndarray, rotations: np.ndarray, translations: np.ndarray, out: np.ndarray) -> None:
    """:func:`feedback_ik.poses.compose_reference`: ``T_0 (R_n, p_n)`` for each ``n`` into
    ``out`` ``(N, 4, 4)``, ``start`` the ``4 x 4`` ``T_0``."""
    for n in range(rotations.shape[0]):
        rotation, translation, pose = rotations[n], translations[n], out[n]
        for i in range(3):
            for j in range(3):
                pose[i, j] = start[i, 0] * rotation[0, j] + start[i, 1] * rotation[1, j] + start[i, 2] * rotation[2, j]
            pose[i, 3] = start[i, 3] + (
                start[i, 0] * translation[0] + start[i, 1] * translation[1] + start[i, 2] * translation[2]
            )
            pose[3, i] = 0.0
        pose[3, 3] = 1.0


@_jit_inline
def _quaternion(m: np.ndarray, out: np.ndarray) -> None:
    """The quaternion ``(x, y, z, w)`` of the rotation block ``m`` by Eigen's rule, into ``out``."""
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = math.sqrt(trace + 1.0)
        half = 0.5 / s
        out[3] = 0.5 * s
        out[0] = (m[2, 1] - m[1, 2]) * half
        out[1] = (m[0, 2] - m[2, 0]) * half
        out[2] = (m[1, 0] - m[0, 1]) * half
        return
    i = 1 if m[1, 1] > m[0, 0] else 0
    if m[2, 2] > m[i, i]:
        i = 2
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(m[i, i] - m[j, j] - m[k, k] + 1.0)
    half = 0.5 / s
    out[i] = 0.5 * s
    out[3] = (m[k, j] - m[j, k]) * half
    out[j] = (m[j, i] + m[i, j]) * half
    out[k] = (m[k, i] + m[i, k]) * half


@_jit
def xyzquat_into(matrices: np.ndarray, out: np.ndarray) -> None:
    """:func:`feedback_ik.poses.xyzquat` of ``(N, 4, 4)`` poses into ``out`` ``(N, 7)``."""
    for n in range(matrices.shape[0]):
        out[n, 0], out[n, 1], out[n, 2] = matrices[n, 0, 3], matrices[n, 1, 3], matrices[n, 2, 3]
        _quaternion(matrices[n], out[n, 3:])


@_jit
def poses_from_errors_into(targets: np.ndarray, errors: np.ndarray, out: np.ndarray) -> None:
    """:meth:`feedback_ik.tasks.pose.PoseTask.poses_from_errors`, ``T = T_d exp6(-e)``, of
    ``(N, 4, 4)`` targets and ``(N, 6)`` errors into ``out`` ``(N, 4, 4)``."""
    rotation = np.empty((3, 3))
    for n in range(targets.shape[0]):
        vx, vy, vz = -errors[n, 0], -errors[n, 1], -errors[n, 2]
        wx, wy, wz = -errors[n, 3], -errors[n, 4], -errors[n, 5]
        angle = math.sqrt(wx * wx + wy * wy + wz * wz)
        angle_squared = angle * angle
        if angle < SMALL_ANGLE:
            first = 0.5 - angle_squared / 24.0
            second = 1.0 / 6.0 - angle_squared / 120.0
        else:
            half = 0.5 * angle
            ratio = math.sin(half) / half
            first = 0.5 * ratio * ratio
            second = (angle - math.sin(angle)) / (angle * angle * angle)
        # V(w) v = v + first (w x v) + second (w x (w x v))
        cx, cy, cz = wy * vz - wz * vy, wz * vx - wx * vz, wx * vy - wy * vx
        ccx, ccy, ccz = wy * cz - wz * cy, wz * cx - wx * cz, wx * cy - wy * cx
        px, py, pz = vx + first * cx + second * ccx, vy + first * cy + second * ccy, vz + first * cz + second * ccz
        _rodrigues(wx, wy, wz, rotation)
        target = targets[n]
        for r in range(3):
            for c in range(3):
                out[n, r, c] = (
                    target[r, 0] * rotation[0, c] + target[r, 1] * rotation[1, c] + target[r, 2] * rotation[2, c]
                )
            out[n, r, 3] = target[r, 3] + target[r, 0] * px + target[r, 1] * py + target[r, 2] * pz
            out[n, 3, r] = 0.0
        out[n, 3, 3] = 1.0
