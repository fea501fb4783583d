"""Forward kinematics, the frame Jacobian, ``log6`` and ``Jlog6`` in compiled code (numba).

Pinocchio is the reference. These functions compute the same quantities inside a compiled
loop, so that a tracking run or a pose solve crosses from Python to compiled code once per
run instead of once per Pinocchio function. They are fed from the Pinocchio model's own joint
placements and axes (:class:`KinematicChain`), and the tests check them against Pinocchio to
1e-14 on every stock robot and on random chains.

Joint kinds (the chain's joints, from the root to the frame's parent joint):

* revolute, any axis ``a``: ``M_j(q) = (exp3(a q), 0)``, motion subspace ``S = (0, a)``;
* prismatic, any axis: ``M_j(q) = (I, a q)``, ``S = (a, 0)``;
* unbounded revolute, ``q = (cos theta, sin theta)``:
  ``M_j = (c I + s [a]_x + (1 - c) a a^T, 0)`` with ``(c, s)`` as stored, ``S = (0, a)``;
* free flyer, ``q = (p, x, y, z, w)`` with a unit quaternion: ``M_j = (R(quat), p)`` and
  ``S = I_6`` in the joint frame.

Any other joint on the chain (planar, spherical, helical, mimic, composite ...) gives no chain,
and the caller keeps Pinocchio's functions.

The placement of joint ``i`` composes as Pinocchio does, ``oMi = oMparent (M_placement M_j(q))``,
and the frame is ``oMf = oMi M_frame``. The Jacobian is Pinocchio's ``LOCAL_WORLD_ALIGNED``
one (the frame's origin, world axes): a revolute column is ``((p_i - p_f) x w, w)`` with
``w = R_oi a``, a prismatic column ``(R_oi a, 0)``, computed in Pinocchio's order of
operations, so that the two agree to the last bit or nearly.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ._compiled import _jit, _jit_inline

REVOLUTE, PRISMATIC, REVOLUTE_UNBOUNDED, FREE_FLYER = 0, 1, 2, 3
_KINDS = {
    **dict.fromkeys(("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"), REVOLUTE),
    **dict.fromkeys(("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"), PRISMATIC),
    **dict.fromkeys(
        ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"),
        REVOLUTE_UNBOUNDED,
    ),
    "JointModelFreeFlyer": FREE_FLYER,
}
#: Pinocchio's names of the joints whose configuration is a plain vector (revolute, prismatic).
VECTOR_JOINT_NAMES = frozenset(name for name, kind in _KINDS.items() if kind in (REVOLUTE, PRISMATIC))
#: Columns of a chain's float table: the joint placement's rotation (row-major), its translation, the axis.
ROTATION, TRANSLATION, AXIS, FLOAT_COLUMNS = 0, 9, 12, 15
#: Columns of a chain's integer table (the axis code: 0, 1, 2 for a revolute joint about +x, +y,
#: +z, else -1).
KIND, INDEX_Q, INDEX_V, AXIS_CODE = 0, 1, 2, 3

_EPS = np.finfo(float).eps
_PRECISION_2 = _EPS ** (1.0 / 3.0)  # Pinocchio's TaylorSeriesExpansion precision<2>
_PRECISION_3 = _EPS ** (1.0 / 4.0)  # and precision<3>


class KinematicChain:
    """The tables of one frame's chain, as the compiled functions read them.

    Args:
        model: The Pinocchio model.
        frame_id: The frame.

    Attributes:
        joints: ``(n, 4)`` integers per joint of the chain, root first: kind, ``idx_q``,
            ``idx_v`` and the axis code (:data:`AXIS_CODE`).
        values: ``(n + 1, 15)`` floats per joint: the placement in its parent joint's frame
            (rotation row-major, translation) and the axis; the last row is the frame's own
            placement in its parent joint's frame (axis unused).
        nv: The model's ``nv``: the width of the Jacobian.
    """

    def __init__(self, joints: np.ndarray, values: np.ndarray, nv: int) -> None:
        self.joints, self.values, self.nv = joints, values, nv

    @classmethod
    def build(cls, model: pin.Model, frame_id: int) -> KinematicChain | None:
        """The chain to ``frame_id``, or ``None`` when a joint on it is of a kind not listed
        in the module docstring."""
        frame = model.frames[frame_id]
        support = list(model.supports[frame.parentJoint])[1:]
        joints = np.full((len(support), 4), -1, dtype=np.int64)
        values = np.zeros((len(support) + 1, FLOAT_COLUMNS))
        for row, index in enumerate(support):
            joint = model.joints[index]
            kind = _KINDS.get(joint.shortname())
            if kind is None:
                return None
            joints[row, :AXIS_CODE] = kind, joint.idx_q, joint.idx_v
            values[row, :TRANSLATION] = model.jointPlacements[index].rotation.reshape(9)
            values[row, TRANSLATION:AXIS] = model.jointPlacements[index].translation
            if kind != FREE_FLYER:
                values[row, AXIS:] = _axis(joint, kind)
            for code in range(3):
                if kind == REVOLUTE and np.array_equal(values[row, AXIS:], np.eye(3)[code]):
                    joints[row, AXIS_CODE] = code
        values[-1, :TRANSLATION] = frame.placement.rotation.reshape(9)
        values[-1, TRANSLATION:AXIS] = frame.placement.translation
        return cls(joints, values, model.nv)

    def jacobians(self, configurations: np.ndarray) -> np.ndarray:
        """The frame's ``6 x nv`` world-aligned Jacobian at each configuration (rows), ``(N, 6, nv)``."""
        out = np.empty((configurations.shape[0], 6, self.nv))
        frame_jacobians_into(self.joints, self.values, np.ascontiguousarray(configurations, dtype=float), out)
        return out

    def placement_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The frame's rotation (frame to world), its position [m] and its ``6 x nv``
        world-aligned Jacobian at ``q``, as new arrays (for tests and one-off calls)."""
        rotation, translation, jacobian = np.empty((3, 3)), np.empty(3), np.zeros((6, self.nv))
        frame_kinematics(
            self.joints, self.values, np.ascontiguousarray(q, dtype=float), rotation, translation, jacobian
        )
        return rotation, translation, jacobian


def joint_axis(joint: pin.JointModel) -> np.ndarray:
    """The unit axis of a revolute, continuous or prismatic joint in its own frame."""
    return _axis(joint, _KINDS[joint.shortname()])


def plain_vector(model: pin.Model) -> bool:
    """Whether ``q`` is a plain vector: every joint revolute or prismatic, ``nq == nv``, so
    that ``q (-) q0 = q - q0`` and a step integrates by addition."""
    return model.nq == model.nv and all(joint.shortname() in VECTOR_JOINT_NAMES for joint in model.joints[1:])


def _axis(joint: pin.JointModel, kind: int) -> np.ndarray:
    """The unit axis of a one-degree-of-freedom joint, read from its motion subspace."""
    data = joint.createData()
    configuration = np.zeros(joint.nq)
    if kind == REVOLUTE_UNBOUNDED:
        configuration[0] = 1.0  # (cos, sin) of the angle 0
    joint.calc(data, configuration)
    subspace = np.asarray(data.S).reshape(6)
    return subspace[:3] if kind == PRISMATIC else subspace[3:]


@_jit_inline
def _product(a: tuple, b: tuple) -> tuple:
    """The product of two 3 x 3 matrices held as row-major 9-tuples."""
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6],
        a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
        a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6],
        a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )


@_jit_inline
def _act(r: tuple, v: tuple, p: tuple) -> tuple:
    """``r v + p`` for a row-major 9-tuple ``r`` (the product first, as in Pinocchio's SE3 product)."""
    return (
        (r[0] * v[0] + r[1] * v[1] + r[2] * v[2]) + p[0],
        (r[3] * v[0] + r[4] * v[1] + r[5] * v[2]) + p[1],
        (r[6] * v[0] + r[7] * v[1] + r[8] * v[2]) + p[2],
    )


@_jit_inline
def _rotate_about(r: tuple, axis: int, c: float, s: float) -> tuple:
    """``r R_axis(theta)`` for the x (0), y (1) or z (2) axis, ``(c, s) = (cos, sin) theta``:
    the entries :func:`_product` gives with Rodrigues' matrix (its zero terms are exact), in fewer products."""
    if axis == 2:
        return (
            r[0] * c + r[1] * s, r[0] * -s + r[1] * c, r[2],
            r[3] * c + r[4] * s, r[3] * -s + r[4] * c, r[5],
            r[6] * c + r[7] * s, r[6] * -s + r[7] * c, r[8],
        )  # fmt: skip
    if axis == 1:
        return (
            r[0] * c + r[2] * -s, r[1], r[0] * s + r[2] * c,
            r[3] * c + r[5] * -s, r[4], r[3] * s + r[5] * c,
            r[6] * c + r[8] * -s, r[7], r[6] * s + r[8] * c,
        )  # fmt: skip
    return (
        r[0], r[1] * c + r[2] * s, r[1] * -s + r[2] * c,
        r[3], r[4] * c + r[5] * s, r[4] * -s + r[5] * c,
        r[6], r[7] * c + r[8] * s, r[7] * -s + r[8] * c,
    )  # fmt: skip


@_jit_inline
def _axis_rotation(ax: float, ay: float, az: float, c: float, s: float) -> tuple:
    """``c I + s [a]_x + (1 - c) a a^T`` (Rodrigues, with the cosine and sine given), row-major;
    about a coordinate axis its entry on the axis is exactly 1, as in Pinocchio's matrix."""
    v = 1.0 - c
    return (
        1.0 if ax * ax == 1.0 else c + v * ax * ax,
        v * ax * ay - s * az,
        v * ax * az + s * ay,
        v * ax * ay + s * az,
        1.0 if ay * ay == 1.0 else c + v * ay * ay,
        v * ay * az - s * ax,
        v * ax * az - s * ay,
        v * ay * az + s * ax,
        1.0 if az * az == 1.0 else c + v * az * az,
    )


@_jit_inline
def _quaternion_rotation(x: float, y: float, z: float, w: float) -> tuple:
    """The rotation of a unit quaternion, row-major, as Eigen computes it (no normalisation)."""
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    return (
        1.0 - (ty * y + tz * z),
        tx * y - tz * w,
        tx * z + ty * w,
        tx * y + tz * w,
        1.0 - (tx * x + tz * z),
        ty * z - tx * w,
        tx * z - ty * w,
        ty * z + tx * w,
        1.0 - (tx * x + ty * y),
    )


@_jit_inline
def frame_kinematics(
    joints: np.ndarray,
    values: np.ndarray,
    q: np.ndarray,
    rotation: np.ndarray,
    translation: np.ndarray,
    jacobian: np.ndarray,
) -> None:
    """The frame's placement and world-aligned Jacobian at ``q`` (module docstring).

    Args:
        joints, values: A :class:`KinematicChain`'s tables.
        q: The configuration.
        rotation: ``(3, 3)``, receives ``R`` (frame to world).
        translation: ``(3,)``, receives the frame's origin in the world [m].
        jacobian: ``(6, nv)``, receives the chain's columns; the others are left as they are
            (zero them once).
    """
    r_world = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    p_world = (0.0, 0.0, 0.0)
    zero = (0.0, 0.0, 0.0)
    for row in range(joints.shape[0]):
        kind, iq, iv = joints[row, KIND], joints[row, INDEX_Q], joints[row, INDEX_V]
        c = values[row]
        r_placement = (c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8])
        p_placement = (c[9], c[10], c[11])
        ax, ay, az = c[AXIS], c[AXIS + 1], c[AXIS + 2]
        p_joint = zero
        if kind == REVOLUTE and joints[row, AXIS_CODE] >= 0:  # about a coordinate axis: fewer products
            r_local = _rotate_about(r_placement, joints[row, AXIS_CODE], math.cos(q[iq]), math.sin(q[iq]))
            p_world = _act(r_world, p_placement, p_world)  # oMi = oMparent liMi, liMi = (R_placement R_j, p_placement)
            r_world = _product(r_world, r_local)
            wx, wy, wz = _act(r_world, (ax, ay, az), zero)
            jacobian[0, iv], jacobian[1, iv], jacobian[2, iv] = p_world
            jacobian[3, iv], jacobian[4, iv], jacobian[5, iv] = wx, wy, wz
            continue
        if kind == REVOLUTE:
            r_joint = _axis_rotation(ax, ay, az, math.cos(q[iq]), math.sin(q[iq]))
        elif kind == REVOLUTE_UNBOUNDED:
            r_joint = _axis_rotation(ax, ay, az, q[iq], q[iq + 1])
        elif kind == PRISMATIC:
            r_joint = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
            p_joint = (ax * q[iq], ay * q[iq], az * q[iq])
        else:  # FREE_FLYER
            r_joint = _quaternion_rotation(q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6])
            p_joint = (q[iq], q[iq + 1], q[iq + 2])
        r_local = _product(r_placement, r_joint)  # liMi = M_placement M_j(q)
        p_local = _act(r_placement, p_joint, p_placement)
        p_world = _act(r_world, p_local, p_world)  # oMi = oMparent liMi
        r_world = _product(r_world, r_local)
        # Each column's angular part, and for now the joint's origin p_i in its linear rows.
        if kind == FREE_FLYER:
            for a in range(3):
                wx, wy, wz = r_world[a], r_world[3 + a], r_world[6 + a]
                jacobian[0, iv + a], jacobian[1, iv + a], jacobian[2, iv + a] = wx, wy, wz
                jacobian[3, iv + a] = jacobian[4, iv + a] = jacobian[5, iv + a] = 0.0
                column = iv + 3 + a
                jacobian[0, column], jacobian[1, column], jacobian[2, column] = p_world
                jacobian[3, column], jacobian[4, column], jacobian[5, column] = wx, wy, wz
            continue
        wx, wy, wz = _act(r_world, (ax, ay, az), zero)
        if kind == PRISMATIC:
            jacobian[0, iv], jacobian[1, iv], jacobian[2, iv] = wx, wy, wz
            jacobian[3, iv] = jacobian[4, iv] = jacobian[5, iv] = 0.0
        else:
            jacobian[0, iv], jacobian[1, iv], jacobian[2, iv] = p_world
            jacobian[3, iv], jacobian[4, iv], jacobian[5, iv] = wx, wy, wz
    c = values[joints.shape[0]]
    r_frame = _product(r_world, (c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8]))
    px, py, pz = _act(r_world, (c[9], c[10], c[11]), p_world)
    for i in range(3):
        for j in range(3):
            rotation[i, j] = r_frame[3 * i + j]
    translation[0], translation[1], translation[2] = px, py, pz
    # The rotational columns' linear part at the frame's origin: (p_i - p_f) x w.
    for row in range(joints.shape[0]):
        kind, iv = joints[row, KIND], joints[row, INDEX_V]
        if kind == PRISMATIC:
            continue
        first, count = (iv + 3, 3) if kind == FREE_FLYER else (iv, 1)
        for column in range(first, first + count):
            dx, dy, dz = jacobian[0, column] - px, jacobian[1, column] - py, jacobian[2, column] - pz
            wx, wy, wz = jacobian[3, column], jacobian[4, column], jacobian[5, column]
            jacobian[0, column] = dy * wz - dz * wy
            jacobian[1, column] = dz * wx - dx * wz
            jacobian[2, column] = dx * wy - dy * wx


@_jit
def frame_jacobians_into(joints: np.ndarray, values: np.ndarray, configurations: np.ndarray, out: np.ndarray) -> None:
    """The frame's world-aligned Jacobian (:func:`frame_kinematics`) at each configuration
    (rows of ``configurations``) into ``out[n]``, ``(N, 6, nv)``, zero outside the chain's columns."""
    rotation, translation = np.empty((3, 3)), np.empty(3)
    for n in range(configurations.shape[0]):
        out[n] = 0.0
        frame_kinematics(joints, values, configurations[n], rotation, translation, out[n])


@_jit_inline
def _log3_singular_axis(value: float, rotation: np.ndarray, i0: int, axis: np.ndarray) -> float:
    """Near ``theta = pi``: the angle, and the axis in ``axis``, from the diagonal entry
    ``i0`` (``value = 2 R_ii - tr R + 1 = 4 a_i^2 sin^2(theta / 2)``, the largest of the three)."""
    i1, i2 = (i0 + 1) % 3, (i0 + 2) % 3
    sign = 1.0 if rotation[i2, i1] >= rotation[i1, i2] else -1.0
    s = math.sqrt(value + _EPS + _EPS * _EPS) * sign
    axis[i0] = s / 2.0
    axis[i1] = (rotation[i1, i0] + rotation[i0, i1]) / (2.0 * s)
    axis[i2] = (rotation[i2, i0] + rotation[i0, i2]) / (2.0 * s)
    w = (rotation[i2, i1] - rotation[i1, i2]) / (2.0 * s)
    norm = math.sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2])
    for i in range(3):
        axis[i] /= norm
    return 2.0 * math.atan2(norm, w)


@_jit
def log3(rotation: np.ndarray, out: np.ndarray, normed: np.ndarray) -> float:
    """``out <- log3(R)`` (the rotation vector ``theta a``); returns ``theta`` in ``[0, pi]``.

    As Pinocchio's: ``R`` is first re-orthonormalised (``normed`` receives it); away from
    ``theta = pi``, ``w = t * unskew(R)`` with ``t = theta / sin(theta)``, or its series
    ``1 + |u|^2 / 6 + 3 |u|^4 / 40`` for ``theta`` below ``eps^(1/3)``; with
    ``cos(theta) < -1 + eps^(1/3)``, the axis comes from the largest diagonal entry
    (:func:`_log3_singular_axis`).
    """
    norm0 = math.sqrt(rotation[0, 0] ** 2 + rotation[1, 0] ** 2 + rotation[2, 0] ** 2)
    norm1 = math.sqrt(rotation[0, 1] ** 2 + rotation[1, 1] ** 2 + rotation[2, 1] ** 2)
    c0 = (rotation[0, 0] / norm0, rotation[1, 0] / norm0, rotation[2, 0] / norm0)
    c1 = (rotation[0, 1] / norm1, rotation[1, 1] / norm1, rotation[2, 1] / norm1)
    c2 = (c0[1] * c1[2] - c0[2] * c1[1], c0[2] * c1[0] - c0[0] * c1[2], c0[0] * c1[1] - c0[1] * c1[0])
    c0 = (c1[1] * c2[2] - c1[2] * c2[1], c1[2] * c2[0] - c1[0] * c2[2], c1[0] * c2[1] - c1[1] * c2[0])
    for i in range(3):
        normed[i, 0], normed[i, 1], normed[i, 2] = c0[i], c1[i], c2[i]
    trace = normed[0, 0] + normed[1, 1] + normed[2, 2]
    cosine = (trace - 1.0) / 2.0
    ux = 0.5 * (normed[2, 1] - normed[1, 2])
    uy = 0.5 * (normed[0, 2] - normed[2, 0])
    uz = 0.5 * (normed[1, 0] - normed[0, 1])
    if cosine < -1.0 + _PRECISION_2:
        values = (2.0 * normed[0, 0] - trace + 1.0, 2.0 * normed[1, 1] - trace + 1.0, 2.0 * normed[2, 2] - trace + 1.0)
        first, second = (0, 2) if values[0] >= values[1] else (1, 2)  # the largest, ties to the lower index
        best = first if values[first] >= values[second] else second
        theta = _log3_singular_axis(values[best], normed, best, out)
        for i in range(3):
            out[i] *= theta
        return theta
    expansion = math.sqrt(2.0 * (1.0 - cosine) + _EPS * _EPS)
    if trace > 3.0 - _PRECISION_2:
        theta = expansion
    elif trace < -1.0 + _PRECISION_2:
        theta = math.pi - expansion
    else:
        theta = math.acos(cosine)
    if theta >= _PRECISION_2:
        t = theta / math.sin(theta)
    else:
        u2 = ux * ux + uy * uy + uz * uz
        t = 1.0 + u2 / 6.0 + u2 * u2 * 3.0 / 40.0
    out[0], out[1], out[2] = t * ux, t * uy, t * uz
    return theta


@_jit
def log6(rotation: np.ndarray, translation: np.ndarray, out: np.ndarray, normed: np.ndarray) -> float:
    """``out <- log6(R, p)`` as ``(linear, angular)``; returns ``theta``.

    ``w = log3(R)``, ``v = alpha p - w x p / 2 + beta (w . p) w`` with
    ``alpha = theta sin(theta) / (2 (1 - cos theta))`` and
    ``beta = 1 / theta^2 - sin(theta) / (2 theta (1 - cos theta))``, or their series in
    ``|unskew(R)|^2`` where ``tr R > 3 - eps^(1/3)`` (Pinocchio's branches)."""
    angular = out[3:6]
    theta = log3(rotation, angular, normed)
    ux = 0.5 * (rotation[2, 1] - rotation[1, 2])
    uy = 0.5 * (rotation[0, 2] - rotation[2, 0])
    uz = 0.5 * (rotation[1, 0] - rotation[0, 1])
    t2 = ux * ux + uy * uy + uz * uz
    trace = rotation[0, 0] + rotation[1, 1] + rotation[2, 2]
    if trace >= 3.0 - _PRECISION_2:
        alpha = 1.0 - t2 / 12.0 - t2 * t2 / 720.0
        beta = 1.0 / 12.0 + t2 / 720.0
    else:
        st, ct = math.sin(theta), math.cos(theta)
        alpha = theta * st / (2.0 * (1.0 - ct))
        beta = 1.0 / (theta * theta) - st / (2.0 * theta * (1.0 - ct))
    wx, wy, wz = angular[0], angular[1], angular[2]
    px, py, pz = translation[0], translation[1], translation[2]
    wp = beta * (wx * px + wy * py + wz * pz)
    out[0] = alpha * px - 0.5 * (wy * pz - wz * py) + wp * wx
    out[1] = alpha * py - 0.5 * (wz * px - wx * pz) + wp * wy
    out[2] = alpha * pz - 0.5 * (wx * py - wy * px) + wp * wz
    return theta


@_jit_inline
def _add_half_skew(matrix: np.ndarray, x: float, y: float, z: float) -> None:
    """``matrix += [v]_x / 2`` for ``v = (x, y, z)`` (Pinocchio's ``addSkew(v / 2)``)."""
    matrix[0, 1] -= 0.5 * z
    matrix[0, 2] += 0.5 * y
    matrix[1, 0] += 0.5 * z
    matrix[1, 2] -= 0.5 * x
    matrix[2, 0] -= 0.5 * y
    matrix[2, 1] += 0.5 * x


@_jit
def jlog6(rotation: np.ndarray, translation: np.ndarray, out: np.ndarray, normed: np.ndarray, w: np.ndarray) -> None:
    """``out <- Jlog6(R, p)``, the ``6 x 6`` Jacobian of ``log6`` (Pinocchio's
    convention): ``[[A, B], [0, A]]`` with ``A = Jlog3(theta, w)`` and ``B = C A``.

    ``Jlog3 = alpha w w^T + d I + [w]_x / 2`` with ``alpha = 1 / theta^2 - s / (2 theta (1 - c))``
    and ``d = theta s / (2 (1 - c))`` (series below ``eps^(1/4)``);
    ``C = (beta' (w . p) w - (theta^2 beta' + 2 beta) p) w^T + beta w p^T + (w . p) beta I + [p]_x / 2``
    with ``beta = 1 / theta^2 - s / (2 theta (1 - c))`` and
    ``beta' = -2 / theta^4 + (1 + s / theta) / (2 theta^2 (1 - c))``."""
    t = log3(rotation, w, normed)
    st, ct = math.sin(t), math.cos(t)
    if t < _PRECISION_3:
        alpha = 1.0 / 12.0 + t * t / 720.0
        diagonal = 0.5 * (2.0 - t * t / 6.0)
        beta = 1.0 / 12.0 + t * t / 720.0
        beta_dot = 1.0 / 360.0
    else:
        st_1mct = st / (1.0 - ct)
        alpha = 1.0 / (t * t) - st_1mct / (2.0 * t)
        diagonal = 0.5 * (t * st_1mct)
        tinv = 1.0 / t
        t2inv = tinv * tinv
        inv_2_2ct = 1.0 / (2.0 * (1.0 - ct))
        beta = t2inv - st * tinv * inv_2_2ct
        beta_dot = -2.0 * t2inv * t2inv + (1.0 + st * tinv) * t2inv * inv_2_2ct
    a = out[0:3, 0:3]
    for i in range(3):
        for j in range(3):
            a[i, j] = alpha * w[i] * w[j]
        a[i, i] += diagonal
    _add_half_skew(a, w[0], w[1], w[2])
    p = translation
    wp = w[0] * p[0] + w[1] * p[1] + w[2] * p[2]
    c = out[3:6, 0:3]  # C, built in the lower-left block and cleared once B = C A is written
    for i in range(3):
        v = beta_dot * wp * w[i] - (t * t * beta_dot + 2.0 * beta) * p[i]
        for j in range(3):
            c[i, j] = v * w[j] + beta * w[i] * p[j]
        c[i, i] += wp * beta
    _add_half_skew(c, p[0], p[1], p[2])
    for i in range(3):
        for j in range(3):
            out[i, 3 + j] = c[i, 0] * a[0, j] + c[i, 1] * a[1, j] + c[i, 2] * a[2, j]
    for i in range(3):
        for j in range(3):
            out[3 + i, j] = 0.0
            out[3 + i, 3 + j] = a[i, j]


#: Joint kinds of an integration table.
VECTOR_JOINT, CONTINUOUS_JOINT = 0, 1


def integration_table(model: pin.Model) -> np.ndarray | None:
    """``(n, 4)`` integers per joint of ``model``: kind (:data:`VECTOR_JOINT`,
    :data:`CONTINUOUS_JOINT`), ``idx_q``, ``idx_v``, ``nv``; or ``None`` when a joint is of
    another kind (the caller keeps Pinocchio's ``integrate``)."""
    rows = []
    for joint in model.joints[1:]:
        kind = _KINDS.get(joint.shortname())
        if kind in (REVOLUTE, PRISMATIC):
            rows.append((VECTOR_JOINT, joint.idx_q, joint.idx_v, joint.nv))
        elif kind == REVOLUTE_UNBOUNDED:
            rows.append((CONTINUOUS_JOINT, joint.idx_q, joint.idx_v, joint.nv))
        else:
            return None
    return np.array(rows, dtype=np.int64).reshape(-1, 4)


@_jit
def integrate_into(
    table: np.ndarray, q: np.ndarray, increment: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> None:
    """``q <- clamp(integrate(q, increment), lower, upper)``, as Pinocchio integrates: ``q + v``
    for a vector joint; for a continuous joint's ``(c, s)``, the rotation by ``v`` then
    Pinocchio's first-order renormalisation, ``(c', s') (3 - |(c', s')|^2) / 2``."""
    for row in range(table.shape[0]):
        kind, iq, iv = table[row, 0], table[row, 1], table[row, 2]
        if kind == VECTOR_JOINT:
            q[iq] = min(max(q[iq] + increment[iv], lower[iq]), upper[iq])
        else:
            c, s = q[iq], q[iq + 1]
            sine, cosine = math.sin(increment[iv]), math.cos(increment[iv])
            c_next, s_next = cosine * c - sine * s, sine * c + cosine * s
            scale = (3.0 - (c_next * c_next + s_next * s_next)) / 2.0
            q[iq] = min(max(c_next * scale, lower[iq]), upper[iq])
            q[iq + 1] = min(max(s_next * scale, lower[iq + 1]), upper[iq + 1])
