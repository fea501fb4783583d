"""A robot: a Pinocchio model of a URDF, its end-effector frame and its home posture.

:func:`load_urdf` and :func:`~feedback_ik.robots.load_robot` build robots through one path,
:func:`build_robot`: the URDF's Pinocchio model (with an optional floating base and Pinocchio
mimic joints), its home configuration, and the joints locked out of it.
"""

from __future__ import annotations

import math
import threading
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from . import _compiled
from ._compiled_checks import configuration_is_valid
from .checks import LARGEST, check_generator, real_array
from .exceptions import (
    FeedbackIKError,
    FeedbackIKWarning,
    FrameNotFoundError,
    InvalidParameterError,
    JointLimitError,
    ShapeMismatchError,
    unknown_name_message,
)
from .limits import JointLimits
from .memory import check_model_memory
from .urdf import (
    MimicJoint,
    UrdfDocument,
    build_model,
    build_visual_model,
    default_package_dirs,
    floating_base_kind,
    read_mimic_joints,
    reference_configuration,
)
from .workspace import Ball, Workspace

FloatArray = NDArray[np.float64]

#: A configuration's quaternions and (cos, sin) pairs must have a norm within this of 1.
UNIT_NORM_TOLERANCE = 1e-6

#: Half the side of the box, around the neutral position, in which
#: :meth:`Robot.random_configuration` draws a free-flyer's or planar base's position [m], where
#: the model gives the base no finite limits.
FLOATING_BASE_RANGE = 1.0

#: Position limits at or beyond this magnitude mean "no limit": Pinocchio gives a free flyer's
#: and a planar joint's coordinates +-max double.
_NO_LIMIT = 1e300

#: Joints whose configuration holds a unit vector: (its first index past ``idx_q``, its size,
#: what it is). Free flyers store (x, y, z, qx, qy, qz, qw), planar joints (x, y, cos, sin).
_UNIT_PARTS = {
    "JointModelFreeFlyer": (3, 4, "free-flyer quaternion (qx, qy, qz, qw)"),
    "JointModelSpherical": (0, 4, "quaternion (qx, qy, qz, qw)"),
    "JointModelPlanar": (2, 2, "planar heading (cos, sin)"),
    "JointModelRUBX": (0, 2, "continuous joint (cos, sin)"),
    "JointModelRUBY": (0, 2, "continuous joint (cos, sin)"),
    "JointModelRUBZ": (0, 2, "continuous joint (cos, sin)"),
    "JointModelRevoluteUnboundedUnaligned": (0, 2, "continuous joint (cos, sin)"),
}

_MIMIC = "JointModelMimic"

#: A configuration may lie this far beyond a position limit [rad or m] (round-off).
LIMIT_MARGIN = 1e-12


@dataclass(frozen=True)
class _UnitParts:
    """Where the unit quaternions and (cos, sin) pairs of a model's configuration sit."""

    joints: tuple[tuple[str, str, int, int], ...]  # (joint, what, start, stop)

    @cached_property
    def bounds(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Every unit part's start and stop in ``q``, as arrays (for the compiled check)."""
        return (
            np.array([start for _, _, start, _ in self.joints], dtype=np.int64),
            np.array([stop for _, _, _, stop in self.joints], dtype=np.int64),
        )

    @classmethod
    def of(cls, model: pin.Model) -> _UnitParts:
        joints = []
        for joint_id in range(1, model.njoints):
            joint = model.joints[joint_id]
            part = _UNIT_PARTS.get(joint.shortname())
            if part is not None:
                offset, size, what = part
                joints.append((model.names[joint_id], what, joint.idx_q + offset, joint.idx_q + offset + size))
        return cls(tuple(joints))

    def check(self, q: FloatArray, what: str, robot: str) -> None:
        """Raise an InvalidParameterError naming the first joint whose unit part is not unit."""
        if not self.joints:
            return
        values = q.tolist()  # a few short sums: cheaper in Python than in numpy calls
        for joint, part, start, stop in self.joints:
            norm = math.sqrt(sum(v * v for v in values[start:stop]))
            if abs(norm - 1.0) > UNIT_NORM_TOLERANCE:
                entries = ", ".join(f"{v:.6g}" for v in values[start:stop])
                raise InvalidParameterError(
                    f"{what} of {robot!r}: joint {joint!r} has a {part} of norm {norm:.9g} "
                    f"(q[{start}:{stop}] = ({entries})); expected a unit norm, to {UNIT_NORM_TOLERANCE:g}: normalise it"
                )


def _check_configuration(
    model: pin.Model,
    units: _UnitParts,
    q: ArrayLike,
    what: str,
    robot: str,
    limits: bool = True,
    compiled: bool = False,
) -> FloatArray:
    """Size, finiteness, unit quaternions and (cos, sin) pairs, and (with ``limits``) the
    position limits of ``q``; with ``compiled``, a float vector of the right size is first
    offered to the compiled check (:mod:`feedback_ik._compiled_checks`), which passes what the
    checks below pass."""
    fits = compiled and limits and type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (model.nq,)
    if fits and _compiled.AVAILABLE:
        starts, stops = units.bounds
        low, high = model.lowerPositionLimit, model.upperPositionLimit
        if configuration_is_valid(q, low, high, starts, stops, LARGEST, UNIT_NORM_TOLERANCE, LIMIT_MARGIN):
            return q.copy()  # what the checks below return for it
    q_array = real_array(q, what)
    if q_array.shape != (model.nq,):
        joints = ", ".join(model.names[i] for i in range(1, model.njoints) if model.joints[i].nq)
        raise ShapeMismatchError(
            f"{what} has shape {q_array.shape}, expected ({model.nq},) for robot {robot!r} (joints: {joints})"
        )
    units.check(q_array, what, robot)  # real_array has refused non-finite entries
    if not limits:
        return q_array
    low, high = model.lowerPositionLimit, model.upperPositionLimit
    if q_array.size <= 64 and all(  # a short vector: compared in Python floats, the same test
        lo - LIMIT_MARGIN <= value <= hi + LIMIT_MARGIN
        for value, lo, hi in zip(q_array.tolist(), low.tolist(), high.tolist(), strict=True)
    ):
        return q_array
    outside = np.flatnonzero((q_array < low - LIMIT_MARGIN) | (q_array > high + LIMIT_MARGIN))
    if outside.size:
        details = "; ".join(f"q[{i}] = {q_array[i]:.6g} not in [{low[i]:.6g}, {high[i]:.6g}]" for i in outside)
        raise JointLimitError(f"{what} is outside the joint limits of {robot!r}: {details}")
    return q_array


@dataclass
class Robot:
    """A kinematic model and the few facts a feedback IK run needs about it.

    Attributes:
        model: The Pinocchio model.
        data: A Pinocchio data buffer for ``model``; the loops write to it.
        name: A short name, the descriptor's name for stock robots.
        end_effector: The default end-effector frame.
        home: The default start configuration, of size ``model.nq``.
        urdf_path: The URDF file, or ``None`` when the URDF came as a string.
        urdf_xml: The URDF text.
        workspace_model: A reach model from the descriptor, or ``None`` to estimate one.
        default_task: The descriptor's default task kind (``"position"``, ``"position_yaw"``
            or ``"pose"``).
        description: One line for humans.
        locked_joints: URDF joints removed from the model (fixed, such as gripper fingers).
        locked_configuration: The full URDF configuration they are fixed at: a configuration
            of the URDF's model before the joints were locked, with its mimic joints as
            independent joints (the model ``mimic=False`` builds, with the floating base if
            any), so that it has one entry per URDF joint whatever ``mimic`` is; the mimic
            joints' entries obey their rules. The kept joints' entries are the home's.
        floating_base: The root joint between the world and the URDF's root link:
            ``"free-flyer"`` (nq 7, nv 6), ``"planar"`` (nq 4, nv 3) or ``None`` (fixed base).
            Pinocchio names it ``root_joint``.
        mimic_joints: The URDF's mimic joints, ``(mimic, primary, multiplier, offset)``, with
            ``q_mimic = multiplier * q_primary + offset``.
        mimic: Whether the model builds them as Pinocchio mimic joints (no configuration of
            their own, so the rule holds by construction) rather than as independent joints.
        collision_srdf: An SRDF whose ``<disable_collisions>`` pairs the self-collision
            check leaves out (:mod:`feedback_ik.collision`), or ``None``.
        loops: The closures that make the tree a closed chain, ``(frame_a, frame_b, kind)``
            with ``kind`` ``"ball"`` or ``"weld"``: every stepper of the robot holds them
            (:class:`~feedback_ik.constraints.LoopClosure`) above every task.
        actuated_joints: The joints driven by motors, by name (each with one coordinate); the
            others are passive, moved by the closures. Empty: every joint is actuated (a tree).
            A run reports their trajectory (:attr:`~feedback_ik.results.TrackingResult.actuated_q`),
            which is what a closed chain's motors are sent.
    """

    model: pin.Model
    data: pin.Data
    name: str
    end_effector: str
    home: FloatArray
    urdf_path: Path | None = None
    urdf_xml: str = ""
    workspace_model: Workspace | None = None
    default_task: str = "pose"
    description: str = ""
    locked_joints: tuple[str, ...] = ()
    locked_configuration: FloatArray | None = None
    floating_base: str | None = None
    mimic_joints: tuple[MimicJoint, ...] = ()
    mimic: bool = False
    collision_srdf: Path | None = None
    loops: tuple[tuple[str, str, str], ...] = ()
    actuated_joints: tuple[str, ...] = ()
    _frame_names: tuple[str, ...] = field(init=False, repr=False)
    _frame_ids: dict[str, int] = field(init=False, repr=False, compare=False)
    _thread_local: threading.local = field(init=False, repr=False, compare=False)
    _units: _UnitParts = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._thread_local = threading.local()
        self.floating_base = floating_base_kind(self.floating_base)
        self._frame_names = tuple(frame.name for frame in self.model.frames)
        # A URDF link and a fixed joint may share a name; the link (BODY frame) is meant.
        self._frame_ids = {}
        body = pin.FrameType.BODY
        for index, frame in enumerate(self.model.frames):
            known = self._frame_ids.get(frame.name)
            if known is None or (frame.type == body and self.model.frames[known].type != body):
                self._frame_ids[frame.name] = index
        self._units = _UnitParts.of(self.model)
        self.frame_id(self.end_effector)
        for loop in self.loops:
            if not (isinstance(loop, tuple) and len(loop) == 3 and loop[2] in ("ball", "weld")):
                raise InvalidParameterError(
                    f"loop {loop!r:.80}: expected (frame_a, frame_b, kind) with kind 'ball' or 'weld'"
                )
            self.frame_id(loop[0])
            self.frame_id(loop[1])
        self.actuated_joints = tuple(self.actuated_joints)
        self.actuated_indices()  # the names checked
        # Loading a robot runs no compiled code: numba starts with the first run, not with every load.
        self.home = _check_configuration(self.model, self._units, self.home, "home configuration", self.name)

    def __getstate__(self) -> dict[str, Any]:
        """The fields, for pickling (to worker processes): the data buffer, the thread-local
        buffers and the cached values are rebuilt on the other side."""
        kept = {item.name for item in fields(self)} - {"data", "_thread_local"}
        return {name: value for name, value in self.__dict__.items() if name in kept}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.data = self.model.createData()
        self._thread_local = threading.local()

    def __repr__(self) -> str:
        source = str(self.urdf_path) if self.urdf_path is not None else "<URDF string>"
        base = "" if self.floating_base is None else f", floating_base={self.floating_base!r}"
        locked = f", locked_joints={len(self.locked_joints)}" if self.locked_joints else ""
        return (
            f"Robot(name={self.name!r}, nq={self.nq}, nv={self.nv}, end_effector={self.end_effector!r}"
            f"{base}{locked}, urdf={source!r})"
        )

    @property
    def nq(self) -> int:
        """Size of a configuration vector."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Number of degrees of freedom (size of a joint velocity)."""
        return int(self.model.nv)

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Every frame of the model, in Pinocchio's order."""
        return self._frame_names

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints that have a configuration, in configuration order (the root joint of a
        floating base included, Pinocchio mimic joints left out: they follow their primary)."""
        model = self.model
        return tuple(model.names[i] for i in range(1, model.njoints) if model.joints[i].shortname() != _MIMIC)

    @property
    def passive_joints(self) -> tuple[str, ...]:
        """The joints that are not actuated (moved by the loop closures; a floating base is
        neither); empty for a tree."""
        actuated = set(self.actuated_joints)
        if not actuated:
            return ()
        root = self.model.names[1] if self.floating_base is not None else None  # the root joint
        return tuple(name for name in self.joint_names if name not in actuated and name != root)

    def actuated_indices(self) -> NDArray[np.intp]:
        """Where the actuated joints sit in a configuration (``q[indices]``), in the order of
        :attr:`actuated_joints`; every coordinate when none is declared.

        Raises:
            InvalidParameterError: for a name that is not a joint with one coordinate.
        """
        model = self.model
        if not self.actuated_joints:
            return np.arange(model.nq)
        indices = []
        for name in self.actuated_joints:
            if name not in self.joint_names:
                raise InvalidParameterError(
                    unknown_name_message("joint", str(name), self.joint_names) + " (in actuated_joints)"
                )
            joint = model.joints[model.getJointId(name)]
            if joint.nq != 1:
                raise InvalidParameterError(
                    f"actuated joint {name!r} has {joint.nq} coordinates; expected a revolute or prismatic joint (one)"
                )
            indices.append(joint.idx_q)
        if len(set(indices)) != len(indices):
            raise InvalidParameterError(f"actuated_joints {list(self.actuated_joints)} name a joint twice")
        return np.array(indices, dtype=np.intp)

    @property
    def lower_limits(self) -> FloatArray:
        """Lower joint position limits, of size ``nq`` [rad or m]."""
        return np.array(self.model.lowerPositionLimit, dtype=float)

    @property
    def upper_limits(self) -> FloatArray:
        """Upper joint position limits, of size ``nq`` [rad or m]."""
        return np.array(self.model.upperPositionLimit, dtype=float)

    def frame_id(self, frame: str) -> int:
        """The Pinocchio index of a frame.

        Raises:
            FrameNotFoundError: if the model has no such frame; the message lists the
                frames that exist and the closest names.
        """
        if not isinstance(frame, str):
            raise FrameNotFoundError(f"a frame is named by a string, got {type(frame).__name__} {frame!r:.80}")
        index = self._frame_ids.get(frame)
        if index is None:
            raise FrameNotFoundError(unknown_name_message("frame", str(frame), self._frame_names))
        return index

    def check_configuration(self, q: ArrayLike, what: str = "configuration") -> FloatArray:
        """Validate a configuration: its size, finiteness, unit parts and joint limits.

        The quaternion of a free flyer (or spherical joint) and the (cos, sin) pair of a planar
        base or a continuous joint must have a unit norm, to :data:`UNIT_NORM_TOLERANCE`.
        Pinocchio gives a free flyer's and planar base's coordinates no limits (+-max double),
        so any base position passes the limit check.

        Args:
            q: The configuration, of size ``nq``.
            what: How to name it in an error message.

        Returns:
            A float64 copy of ``q``.

        Raises:
            ShapeMismatchError: if ``q`` is not a vector of size ``nq``.
            InvalidParameterError: if ``q`` has a NaN or an infinity, or a quaternion or
                (cos, sin) pair that is not of unit norm (the message names the joint and the norm).
            JointLimitError: if a joint is outside its position limits.
        """
        return _check_configuration(self.model, self._units, q, what, self.name, compiled=True)

    def transform_frame_to_world(self, q: ArrayLike, frame: str | None = None) -> pin.SE3:
        """Forward kinematics: the pose of ``frame`` (default: the end effector) in the world.

        Raises:
            ShapeMismatchError, InvalidParameterError: for a ``q`` that is not a finite vector
                of size ``nq`` with unit quaternions (it may lie outside the joint limits).
            FrameNotFoundError: for an unknown frame.
        """
        frame_id = self.frame_id(self.end_effector if frame is None else frame)
        q_array = _check_configuration(self.model, self._units, q, "configuration", self.name, limits=False)
        data = self.thread_data()
        pin.forwardKinematics(self.model, data, q_array)
        return pin.updateFramePlacement(self.model, data, frame_id).copy()

    def thread_data(self) -> pin.Data:
        """A Pinocchio data buffer of this robot for the calling thread alone, made on its first
        use there: the robot's own computations use it, so that threads never share one."""
        local = self._thread_local
        data = getattr(local, "data", None)
        if data is None:
            data = local.data = self.model.createData()
        return data

    def thread_jacobians(self, q: FloatArray) -> pin.Data:
        """A Pinocchio data buffer of this robot for the calling thread alone, holding the joint
        Jacobians and frame placements at ``q`` (``computeJointJacobians`` and
        ``updateFramePlacements``), computed again only when ``q`` changes: the loop closures of
        one step share one evaluation. Read it before the next call with another ``q``."""
        local = self._thread_local
        cache = getattr(local, "jacobians", None)
        if cache is None:
            cache = local.jacobians = [self.model.createData(), b""]
        data, at = cache
        key = np.asarray(q, dtype=float).tobytes()
        if key != at:
            pin.computeJointJacobians(self.model, data, q)
            pin.updateFramePlacements(self.model, data)
            cache[1] = key
        return data

    def random_configuration(self, rng: np.random.Generator | None = None) -> FloatArray:
        """A configuration drawn within the joint limits, from ``rng`` alone.

        Joints whose configuration is a vector (revolute, prismatic) are drawn uniformly within
        their limits (``[-pi, pi]`` where they have none). A free flyer's position is drawn
        uniformly in the box of half side :data:`FLOATING_BASE_RANGE` around neutral (or within
        its limits, where the model gives finite ones), and its orientation uniformly on the
        unit quaternions; a planar base's position likewise and its heading in ``[-pi, pi]``.
        The other joints (continuous joints stored as cos, sin) get an angle drawn in
        ``[-pi, pi]`` and are placed by Pinocchio's ``integrate`` from neutral. Mimic joints
        follow their primary: they have no configuration of their own.
        """
        rng = check_generator(rng) or np.random.default_rng()
        model = self.model
        plan = self._cached_for_limits("uniform bounds", self._uniform_bounds)
        if plan is not None:  # no floating base: the draws below in two calls, the same numbers
            low, span, bounded, angles, neutral = plan
            if angles.size == 0:
                return low + span * rng.random(low.size)  # rng.uniform(low, high)
            velocity = np.zeros(model.nv)
            velocity[angles] = -np.pi + (np.pi - -np.pi) * rng.random(angles.size)  # rng.uniform(-pi, pi) each
            q = np.array(pin.integrate(model, neutral, velocity))
            q[bounded] = low + span * rng.random(low.size)
            return q
        velocity = np.zeros(model.nv)
        bounded = np.zeros(model.nq, dtype=bool)
        bases = []
        for joint in model.joints[1:]:
            kind = joint.shortname()
            if joint.nq == joint.nv:
                bounded[joint.idx_q : joint.idx_q + joint.nq] = True
            elif kind in ("JointModelFreeFlyer", "JointModelPlanar"):
                bases.append((joint.idx_q, self._random_base(kind, joint.idx_q, rng)))
            else:
                velocity[joint.idx_v : joint.idx_v + joint.nv] = rng.uniform(-np.pi, np.pi, joint.nv)
        q = np.array(pin.integrate(model, pin.neutral(model), velocity))
        for start, values in bases:
            q[start : start + values.size] = values
        low, high = self.lower_limits, self.upper_limits
        low = np.where(np.isfinite(low) & (np.abs(low) < _NO_LIMIT), low, -np.pi)
        high = np.where(np.isfinite(high) & (np.abs(high) < _NO_LIMIT), high, np.pi)
        q[bounded] = rng.uniform(low[bounded], high[bounded])
        return q

    def _cached_for_limits(self, name: str, compute: Callable[[], Any]) -> Any:
        """``compute()``, computed once for the model's current joint limits and kept under
        ``name`` (computed again if the limits are changed)."""
        limits = self.model.lowerPositionLimit.tobytes() + self.model.upperPositionLimit.tobytes()
        cache = self.__dict__.setdefault("_limits_cache", {})
        entry = cache.get(name)
        if entry is None or entry[0] != limits:
            entry = cache[name] = (limits, compute())
        return entry[1]

    def _uniform_bounds(self) -> tuple[FloatArray, ...] | None:
        """What :meth:`random_configuration` draws for a model without a floating base:
        ``(low, high - low)`` of the vector joints' entries, their mask in ``q``, the velocity
        indices of the other joints' angles (drawn first, in joint order) and the neutral
        configuration; ``None`` with a floating base."""
        model = self.model
        bounded, angles = np.zeros(model.nq, dtype=bool), []
        for joint in model.joints[1:]:
            if joint.nq == joint.nv:
                bounded[joint.idx_q : joint.idx_q + joint.nq] = True
            elif joint.shortname() in ("JointModelFreeFlyer", "JointModelPlanar"):
                return None
            else:
                angles += range(joint.idx_v, joint.idx_v + joint.nv)
        low, high = self.lower_limits, self.upper_limits
        low = np.where(np.isfinite(low) & (np.abs(low) < _NO_LIMIT), low, -np.pi)[bounded]
        high = np.where(np.isfinite(high) & (np.abs(high) < _NO_LIMIT), high, np.pi)[bounded]
        return low, np.subtract(high, low), bounded, np.array(angles, dtype=int), np.array(pin.neutral(model))

    def _random_base(self, kind: str, start: int, rng: np.random.Generator) -> FloatArray:
        """A free flyer's (x, y, z, qx, qy, qz, qw) or a planar base's (x, y, cos, sin)."""
        size = 3 if kind == "JointModelFreeFlyer" else 2
        neutral = np.array(pin.neutral(self.model))[start : start + size]
        low = np.asarray(self.model.lowerPositionLimit[start : start + size], dtype=float)
        high = np.asarray(self.model.upperPositionLimit[start : start + size], dtype=float)
        limited = np.isfinite(low) & np.isfinite(high) & (np.abs(low) < _NO_LIMIT) & (np.abs(high) < _NO_LIMIT)
        low = np.where(limited, low, neutral - FLOATING_BASE_RANGE)
        high = np.where(limited, high, neutral + FLOATING_BASE_RANGE)
        position = rng.uniform(low, high)
        if size == 3:
            quaternion = rng.standard_normal(4)
            while np.linalg.norm(quaternion) < 1e-6:  # a draw of probability zero
                quaternion = rng.standard_normal(4)
            return np.concatenate([position, quaternion / np.linalg.norm(quaternion)])
        heading = rng.uniform(-np.pi, np.pi)
        return np.concatenate([position, [math.cos(heading), math.sin(heading)]])

    def joint_values(self, q: ArrayLike) -> dict[str, float]:
        """The value of every movable URDF joint at the configuration ``q``, by name.

        Joints of the model are read from ``q`` (continuous joints as their angle,
        ``atan2(sin, cos)``); locked joints from :attr:`locked_configuration`; Pinocchio mimic
        joints follow their primary, ``multiplier * q_primary + offset``. The root joint of a
        floating base, and URDF floating or planar joints, have no single value and are left out.

        Args:
            q: A configuration of the model, of size ``nq``.

        Returns:
            The joint values [rad or m], in the order of the URDF's Pinocchio model.

        Raises:
            ShapeMismatchError: if ``q`` is not a vector of size ``nq``.
        """
        q_array = _check_configuration(self.model, self._units, q, "q", self.name, limits=False)
        model = self.model
        # The joints of the URDF, and where locked_configuration keeps the locked ones.
        urdf_model = self._urdf_model if self.locked_joints and self.locked_configuration is not None else model
        rules = {name: (primary, k, offset) for name, primary, k, offset in self.mimic_joints}
        values: dict[str, float | None] = {}
        for joint_id in range(1, urdf_model.njoints):
            name = urdf_model.names[joint_id]
            values[name] = None  # dropped unless filled
            if joint_id == 1 and self.floating_base is not None:
                continue
            if model.existJointName(name):
                joint = model.joints[model.getJointId(name)]
                if joint.shortname() == _MIMIC:
                    continue  # follows its primary, below
                entries = q_array[joint.idx_q : joint.idx_q + joint.nq]
            else:
                joint = urdf_model.joints[joint_id]
                entries = self.locked_configuration[joint.idx_q : joint.idx_q + joint.nq]
            if joint.nq == 1 and joint.nv == 1:
                values[name] = float(entries[0])
            elif joint.nq == 2 and joint.nv == 1:
                values[name] = math.atan2(entries[1], entries[0])
        for name in values:
            if (
                name in rules
                and model.existJointName(name)
                and model.joints[model.getJointId(name)].shortname() == _MIMIC
            ):
                primary, multiplier, offset = rules[name]
                values[name] = multiplier * values[primary] + offset
        return {name: value for name, value in values.items() if value is not None}

    @cached_property
    def _urdf_model(self) -> pin.Model:
        """The URDF's model before its joints were locked, with its mimic joints as independent
        joints: the layout of :attr:`locked_configuration`."""
        return build_model(self.document, self.floating_base, mimic=False)

    @property
    def document(self) -> UrdfDocument:
        """The URDF this robot was built from."""
        return UrdfDocument(xml=self.urdf_xml, path=self.urdf_path)

    def visual_model(self, package_dirs: list[Path] | None = None) -> pin.GeometryModel:
        """The robot's visual geometry, with ``package://`` mesh URIs resolved.

        Args:
            package_dirs: Folders to look for mesh packages in; by default those of
                :func:`~feedback_ik.urdf.default_package_dirs`.

        Raises:
            URDFError: if a mesh file cannot be found.
        """
        return self._geometry_model(pin.GeometryType.VISUAL, package_dirs)

    def collision_model(self, package_dirs: list[Path] | None = None) -> pin.GeometryModel:
        """The robot's collision geometry (the URDF's ``<collision>`` elements), as
        :meth:`visual_model` builds the visual one, with no collision pair yet
        (:class:`~feedback_ik.collision.CollisionModel` chooses them)."""
        return self._geometry_model(pin.GeometryType.COLLISION, package_dirs)

    def _geometry_model(self, kind: pin.GeometryType, package_dirs: list[Path] | None) -> pin.GeometryModel:
        document = self.document
        folders = default_package_dirs(document) if package_dirs is None else [Path(p) for p in package_dirs]
        if not self.locked_joints:
            return build_visual_model(self.model, document, folders, kind)
        full_model = build_model(document, self.floating_base, self.mimic)
        configuration = np.asarray(self.locked_configuration, dtype=float)
        if configuration.size == full_model.nq + _mimic_count(full_model):
            configuration = _from_independent(full_model, configuration, "locked_configuration")
        geometry = build_visual_model(full_model, document, folders, kind)
        locked = [full_model.getJointId(name) for name in self.locked_joints]
        _, reduced = pin.buildReducedModel(full_model, geometry, locked, configuration)
        return reduced

    @cached_property
    def joint_limits(self) -> JointLimits:
        """The model's limit tables (position bounds per configuration entry, limits per
        velocity index), built once."""
        return JointLimits.of(self.model)

    @property
    def workspace(self) -> Workspace | None:
        """The proven reach model of the end-effector frame, or ``None`` (see :meth:`reach_model`)."""
        return self.reach_model()[0]

    def reach_model(self, frame: str | None = None) -> tuple[Workspace | None, str]:
        """A reach model of ``frame`` that is proven, and how it was obtained.

        The descriptor's model (the SCARA's cylindrical shell, from its geometry) for its own
        end-effector; otherwise :func:`reach_ball`, a bound from the chain's link lengths.
        Where neither holds (a floating base, an unbounded prismatic joint, a joint kind
        without a bound), the model is ``None`` and the text says why: no out-of-reach time
        or lower bound on the error is then claimed.

        Args:
            frame: The frame; the end-effector by default.

        Returns:
            ``(workspace or None, reason)``, cached per frame.
        """
        frame = self.end_effector if frame is None else frame
        self.frame_id(frame)
        cache = self.__dict__.setdefault("_reach_models", {})
        if frame not in cache:
            if self.workspace_model is not None and frame == self.end_effector:
                cache[frame] = (self.workspace_model, f"the descriptor's {type(self.workspace_model).__name__}")
            else:
                ball, reason = self.proven_reach_ball(frame)
                cache[frame] = (ball, reason)
        return cache[frame]

    def proven_reach_ball(self, frame: str) -> tuple[Ball | None, str]:
        """:func:`reach_ball` of ``frame``, computed once per frame: ``(the ball, what it is)``,
        or ``(None, why there is none)``."""
        cache = self.__dict__.setdefault("_reach_balls", {})
        if frame not in cache:
            try:
                ball = reach_ball(self, frame)
                cache[frame] = (ball, f"a proven reach ball of radius {ball.radius:.6g} m")
            except InvalidParameterError as error:
                cache[frame] = (None, f"no proven reach model: {error}")
        return cache[frame]


#: Joints that keep the distance of every point of their child from their origin: rotations.
_ROTATIONS = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelRUBX",
    "JointModelRUBY",
    "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
    "JointModelSpherical",
    "JointModelSphericalZYX",
}
#: Joints that translate their child along one axis, by their coordinate [m].
_TRANSLATIONS = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}


def _joint_travel(robot: Robot, joint_id: int) -> float:
    """The farthest a joint moves the origin of its child frame from where it sits at zero
    [m]: 0 for a rotation, the larger limit's size for a translation.

    Raises:
        InvalidParameterError: for a joint with no such bound, naming it and why.
    """
    model = robot.model
    joint, name = model.joints[joint_id], model.names[joint_id]
    kind = joint.shortname()
    if kind == "JointModelMimic":
        rule = next((m for m in robot.mimic_joints if m[0] == name), None)
        if rule is None or rule[1] not in model.names:
            raise InvalidParameterError(f"joint {name!r} is a mimic joint whose primary joint is not in the model")
        primary = model.getJointId(rule[1])
        travel = _joint_travel(robot, primary)
        if travel == 0.0:
            return 0.0
        index = model.joints[primary].idx_q
        low, high = float(model.lowerPositionLimit[index]), float(model.upperPositionLimit[index])
        return max(abs(rule[2] * low + rule[3]), abs(rule[2] * high + rule[3]))
    if kind in _ROTATIONS:
        return 0.0
    if kind in _TRANSLATIONS:
        low = float(model.lowerPositionLimit[joint.idx_q])
        high = float(model.upperPositionLimit[joint.idx_q])
        if not (math.isfinite(low) and math.isfinite(high)):
            raise InvalidParameterError(f"prismatic joint {name!r} has no finite limits, so its reach is unbounded")
        return max(abs(low), abs(high))
    if kind in ("JointModelFreeFlyer", "JointModelPlanar", "JointModelTranslation"):
        raise InvalidParameterError(f"joint {name!r} is a {kind[10:]} joint (a moving base), so the reach is unbounded")
    raise InvalidParameterError(f"joint {name!r} is a {kind}, for which no reach bound is derived")


def reach_ball(robot: Robot, frame: str) -> Ball:
    """A proven outer bound on the positions a frame can take: a ball around the origin of
    the first movable joint of its chain.

    Let ``j_1 .. j_n`` be the movable joints from the root to ``frame``, ``o_i`` the origin
    of joint ``i``'s frame at zero and ``c_i`` that origin after the joint moves. A rotation
    keeps ``c_i = o_i`` and every point of its subtree at a fixed distance from it; a
    translation moves ``c_i`` by at most ``s_i``, the larger of its limits' sizes. Joint
    ``i+1`` sits at the fixed offset ``T_i,i+1`` from ``c_i`` (Pinocchio's joint placement), and
    the frame at ``T_n,f`` from ``c_n``, so by the triangle inequality, for every configuration,

        ``|p_f - o_1| <= sum_i s_i + sum_{i<n} |t(T_i,i+1)| + |t(T_n,f)|``,

    and ``o_1`` is fixed in the world because nothing above ``j_1`` moves. For a chain of
    one-axis revolute joints the point of each joint may be anywhere on its axis, and the
    points that make the sum smallest are found (:func:`_axis_points_bound`): the bound then
    comes within 0.1 % of the true reach on the stock arms. The bound ignores
    the joint limits of rotations, so it is an outer bound, never an estimate; the error of
    any method is at least the reference's distance outside it.

    Args:
        robot: The robot.
        frame: The frame.

    Returns:
        The ball; for a frame no joint moves, the frame's own position (radius 1e-9 m).

    Raises:
        InvalidParameterError: if no bound holds, naming the joint: a floating or planar base,
            a prismatic joint without finite limits, or a joint kind with no derived bound.
    """
    model = robot.model
    frame_id = robot.frame_id(frame)
    chain = [int(i) for i in model.supports[model.frames[frame_id].parentJoint]][1:]  # root first, universe dropped
    data = model.createData()  # its own buffer: safe beside other threads
    pin.forwardKinematics(model, data, robot.home)
    if not chain:
        position = pin.updateFramePlacement(model, data, frame_id).translation
        return Ball(center=tuple(float(v) for v in position), radius=1e-9)  # type: ignore[arg-type]
    first = chain[0]
    origin = data.oMi[model.parents[first]] * model.jointPlacements[first]
    radius = sum(_joint_travel(robot, joint) for joint in chain)
    radius += sum(float(np.linalg.norm(model.jointPlacements[joint].translation)) for joint in chain[1:])
    radius += float(np.linalg.norm(model.frames[frame_id].placement.translation))
    center = origin.translation
    axes = [_revolute_axis(robot, data, joint) for joint in chain]
    if all(axis is not None for axis in axes):
        tip = pin.updateFramePlacement(model, data, frame_id).translation
        points = [np.array(data.oMi[joint].translation) for joint in chain]
        tight_center, tight_radius = _axis_points_bound(points, [axis for axis in axes if axis is not None], tip)
        if tight_radius < radius:
            center, radius = tight_center, tight_radius
    return Ball(center=(float(center[0]), float(center[1]), float(center[2])), radius=max(radius, 1e-9))


#: Joints that rotate about one axis through their origin.
_ONE_AXIS = {
    "JointModelRX": 0,
    "JointModelRY": 1,
    "JointModelRZ": 2,
    "JointModelRUBX": 0,
    "JointModelRUBY": 1,
    "JointModelRUBZ": 2,
}


def _revolute_axis(robot: Robot, data: pin.Data, joint_id: int) -> FloatArray | None:
    """The world direction of a one-axis revolute joint's axis at the configuration of
    ``data``, or ``None`` for any other joint."""
    model = robot.model
    joint, kind = model.joints[joint_id], model.joints[joint_id].shortname()
    if kind == "JointModelMimic":
        rule = next((m for m in robot.mimic_joints if m[0] == model.names[joint_id]), None)
        if rule is None or not model.existJointName(rule[1]):
            return None
        kind = model.joints[model.getJointId(rule[1])].shortname()
    rotation = np.asarray(data.oMi[joint_id].rotation)
    if kind in _ONE_AXIS:
        return rotation[:, _ONE_AXIS[kind]].copy()
    if kind in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned"):
        axis = np.asarray(joint.extract().axis if hasattr(joint.extract(), "axis") else [np.nan] * 3, dtype=float)
        return rotation @ axis if np.isfinite(axis).all() else None
    return None


def _axis_points_bound(
    origins: list[FloatArray], axes: list[FloatArray], tip: FloatArray, iterations: int = 200
) -> tuple[FloatArray, float]:
    """The smallest radius the triangle-inequality bound of :func:`reach_ball` takes when
    each joint's point slides along its axis.

    Any point ``p_i = o_i + s_i a_i`` on revolute joint ``i``'s axis is fixed in the links on
    both sides of the joint, so ``|p_{i+1} - p_i|`` and ``|tip - p_n|`` are constants of
    the motion and ``|tip - p_1| <= sum_i |p_{i+1} - p_i| + |tip - p_n|`` holds for every
    ``s``. The sum is convex in ``s``; it is minimised by iteratively reweighted least squares
    (each term's weight the inverse of its last length), and whatever ``s`` the iteration
    ends at, the bound it gives is sound.

    Returns:
        ``(p_1, the bound)``.
    """
    count = len(origins)
    # Term k is |B_k s + c_k|: k < count - 1 joins axes k and k + 1, the last joins axis n to the tip.
    blocks, offsets = [], []
    for k in range(count):
        block = np.zeros((3, count))
        block[:, k] = -axes[k]
        if k + 1 < count:
            block[:, k + 1] = axes[k + 1]
            offsets.append(origins[k + 1] - origins[k])
        else:
            offsets.append(tip - origins[k])
        blocks.append(block)

    def lengths(s: FloatArray) -> FloatArray:
        return np.array([np.linalg.norm(b @ s + c) for b, c in zip(blocks, offsets, strict=True)])

    s = np.zeros(count)
    best_s, best = s, float(lengths(s).sum())
    for _ in range(iterations):
        weights = 1.0 / np.maximum(lengths(s), 1e-9)
        normal = sum(w * b.T @ b for w, b in zip(weights, blocks, strict=True)) + 1e-12 * np.eye(count)
        right = -sum(w * b.T @ c for w, b, c in zip(weights, blocks, offsets, strict=True))
        s = np.linalg.solve(normal, right)
        total = float(lengths(s).sum())
        if total < best - 1e-15:
            best_s, best = s, total
        elif total > best - 1e-12 * max(best, 1.0):
            break
    return origins[0] + best_s[0] * axes[0], best


#: ``<robot name>`` values that say nothing about the robot (exporters write them).
GENERIC_ROBOT_NAMES = frozenset({"", "main", "robot", "model", "urdf", "default", "untitled", "my_robot", "unnamed"})


def _robot_name(urdf_name: str, path: Path | None) -> str:
    """The URDF's ``<robot name>``, or its file's name where that is generic (two exported
    robots both named "main" would otherwise share a name in tables, maps and files)."""
    if path is not None and urdf_name.strip().lower() in GENERIC_ROBOT_NAMES:
        return path.name.removesuffix(".xacro").rsplit(".", 1)[0] or urdf_name
    return urdf_name


def _inside_limits(model: pin.Model, q: FloatArray) -> FloatArray:
    """``q`` with each revolute or prismatic entry outside its limits moved to mid-limits (or
    clipped, where a limit is infinite); the other joints' entries are left as they are."""
    low, high = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    vector = np.zeros(model.nq, dtype=bool)
    for joint in model.joints[1:]:
        if joint.nq == joint.nv:
            vector[joint.idx_q : joint.idx_q + joint.nq] = True
    outside = vector & ((q < low) | (q > high))
    finite = np.isfinite(low) & np.isfinite(high)  # a free-flyer's or planar joint's are infinite
    middle = 0.5 * (np.where(finite, low, 0.0) + np.where(finite, high, 0.0))
    moved = np.where(finite, middle, np.clip(q, low, high))
    return np.where(outside, moved, q)


def _from_independent(model: pin.Model, values: FloatArray, where: str) -> FloatArray:
    """A configuration of a mimic model from a configuration of the model built with
    ``mimic=False`` (one more entry per mimic joint, in the same joint order); each mimic
    joint's entry must obey its rule, to 1e-9."""
    q, cursor = np.empty(model.nq), 0
    for joint_id in range(1, model.njoints):
        joint = model.joints[joint_id]
        if joint.shortname() == _MIMIC:
            mimic = joint.extract()
            expected = mimic.scaling * q[mimic.idx_q] + mimic.offset
            if abs(values[cursor] - expected) > 1e-9:
                raise InvalidParameterError(
                    f"{where}: mimic joint {model.names[joint_id]!r} is given {values[cursor]:.9g}, but it follows its "
                    f"primary: {mimic.scaling:g} * {q[mimic.idx_q]:.9g} + {mimic.offset:g} = {expected:.9g}"
                )
            cursor += 1
        else:
            q[joint.idx_q : joint.idx_q + joint.nq] = values[cursor : cursor + joint.nq]
            cursor += joint.nq
    return q


def _to_independent(model: pin.Model, q: FloatArray) -> FloatArray:
    """The configuration of the model built with ``mimic=False`` that matches the configuration
    ``q`` of a model with Pinocchio mimic joints: each mimic joint gets its rule's value."""
    values = []
    for joint in model.joints[1:]:
        if joint.shortname() == _MIMIC:
            mimic = joint.extract()
            values.append([mimic.scaling * q[mimic.idx_q] + mimic.offset])
        else:
            values.append(q[joint.idx_q : joint.idx_q + joint.nq])
    return np.concatenate(values) if values else np.zeros(0)


def _mimic_count(model: pin.Model) -> int:
    return sum(1 for joint in model.joints[1:] if joint.shortname() == _MIMIC)


def _resolve_full(
    model: pin.Model,
    value: ArrayLike,
    what: str,
    where: str,
    locked: tuple[NDArray[np.bool_], NDArray[np.bool_], FloatArray] | None = None,
) -> FloatArray:
    """A configuration of the full (unlocked) ``model`` from any of the sizes :func:`build_robot` accepts.

    ``locked`` is ``(kept configuration entries, kept velocity entries, full configuration that
    gives the locked joints' values)`` when joints are locked, so that a configuration of the
    model without them can be given too.
    """
    array = real_array(value, f"{where}: {what}").ravel()
    mimics = _mimic_count(model)
    if array.size == model.nq:
        return array
    if mimics and array.size == model.nq + mimics:
        return _from_independent(model, array, f"{where}: {what}")
    if array.size == model.nv and model.nv != model.nq:
        return np.array(pin.integrate(model, pin.neutral(model), array))
    if locked is not None:
        kept, kept_velocity, fill = locked
        reduced_nq, reduced_nv = int(kept.sum()), int(kept_velocity.sum())
        if array.size in (reduced_nq, reduced_nv):
            full = fill.copy()
            if array.size == reduced_nq:
                full[kept] = array
            else:  # joint angles of the kept joints, integrated from neutral joint by joint
                velocity = np.zeros(model.nv)
                velocity[kept_velocity] = array
                full[kept] = np.array(pin.integrate(model, pin.neutral(model), velocity))[kept]
            return full
    sizes = [f"nq = {model.nq} (a configuration of the URDF's model)"]
    if mimics:
        sizes.append(f"{model.nq + mimics} (a configuration with its {mimics} mimic joints as independent joints)")
    if model.nv != model.nq:
        sizes.append(f"nv = {model.nv} (joint angles, integrated from neutral)")
    if locked is not None:
        sizes.append(f"{int(locked[0].sum())} (a configuration of the model without its locked joints)")
    raise ShapeMismatchError(f"{where}: {what} has {array.size} values; expected " + ", or ".join(sizes))


def _joints_to_lock(
    model: pin.Model, names: Sequence[str], mimic_joints: tuple[MimicJoint, ...], mimic: bool, where: str
) -> tuple[str, ...]:
    """The joints to remove: ``names``, checked, and (Pinocchio mimic joints) their mimic joints."""
    if isinstance(names, str) or not isinstance(names, Sequence | set | frozenset):
        raise InvalidParameterError(
            f"{where}: locked_joints is {names!r:.80}; expected a sequence of joint names such as ['finger']"
        )
    known = [model.names[i] for i in range(1, model.njoints)]
    for name in names:
        if not isinstance(name, str) or not model.existJointName(name) or name == "universe":
            raise InvalidParameterError(
                unknown_name_message("joint", str(name), known) + f" (in locked_joints, {where})"
            )
    locked = list(dict.fromkeys(names))
    if mimic:
        primaries = {name: primary for name, primary, _, _ in mimic_joints}
        for name in locked:
            if name in primaries and primaries[name] not in locked:
                raise InvalidParameterError(
                    f"{where}: locked_joints has {name!r}, a mimic joint of {primaries[name]!r}, without it; a mimic "
                    f"joint follows its primary: lock {primaries[name]!r}, which locks its mimic joints too"
                )
        locked += [name for name, primary, _, _ in mimic_joints if primary in locked and name not in locked]
    return tuple(locked)


def _replace_limits(model: pin.Model, limits: Mapping[str, Sequence[float]], where: str) -> None:
    """Set the position limits of the named one-coordinate joints of ``model``, checked."""
    if not isinstance(limits, Mapping):
        raise InvalidParameterError(f"{where}: joint_limits is {limits!r:.80}; expected {{joint: (lower, upper)}}")
    known = [model.names[i] for i in range(1, model.njoints)]
    lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    for name, bounds in limits.items():
        if not isinstance(name, str) or not model.existJointName(name) or name == "universe":
            raise InvalidParameterError(
                unknown_name_message("joint", str(name), known) + f" (in joint_limits, {where})"
            )
        joint = model.joints[model.getJointId(name)]
        values = real_array(bounds, f"{where}: joint_limits of {name!r}")
        if joint.nq != 1 or values.shape != (2,) or not values[0] < values[1]:
            raise InvalidParameterError(
                f"{where}: joint_limits of {name!r} is {bounds!r:.60}; expected (lower, upper) with lower < upper, for "
                "a joint with one coordinate"
            )
        lower[joint.idx_q], upper[joint.idx_q] = values
    model.lowerPositionLimit, model.upperPositionLimit = lower, upper


def build_robot(
    document: UrdfDocument,
    *,
    end_effector: str | None = None,
    home: ArrayLike | None = None,
    name: str | None = None,
    floating_base: bool | str | None = False,
    locked_joints: Sequence[str] = (),
    locked_configuration: ArrayLike | None = None,
    mimic: bool = True,
    reference_posture: tuple[Path, str] | None = None,
    where: str = "load_urdf",
    joint_limits: Mapping[str, Sequence[float]] | None = None,
    **fields: object,
) -> Robot:
    """Build a :class:`Robot` from a URDF document: the one path of :func:`load_urdf` and
    :func:`~feedback_ik.robots.load_robot`.

    ``home`` and ``locked_configuration`` may be given as a configuration of the URDF's model
    (size nq, with the floating base and without Pinocchio mimic joints); as a configuration of
    the model built with ``mimic=False``, which has one entry per mimic joint too, at the same
    place in Pinocchio's joint order (each must obey its rule; stock descriptors written before
    mimic support use it); or as nv joint angles integrated from neutral (for models with
    continuous joints or a floating base). ``home`` may also be a configuration of the model
    without its locked joints (nq or nv values). The first size that matches, in that order,
    is taken.

    Args:
        document: The URDF.
        end_effector: The end-effector frame; by default the model's last frame.
        home: The home configuration; by default the SRDF's ``reference_posture``, or else
            Pinocchio's neutral configuration moved inside the limits.
        name: A short name; by default the URDF's ``<robot name>``.
        floating_base: ``False`` (fixed base), ``True`` or ``"free-flyer"``, or ``"planar"``.
        locked_joints: Joints removed with ``pin.buildReducedModel``, fixed at their value in
            ``locked_configuration``. With Pinocchio mimic joints, locking a primary joint locks
            its mimic joints too; a mimic joint cannot be locked without its primary.
        locked_configuration: The configuration the locked joints are fixed at; by default the home.
        mimic: Build the URDF's mimic joints as Pinocchio mimic joints (``False``: as independent
            joints, with a :class:`~feedback_ik.exceptions.FeedbackIKWarning`).
        reference_posture: ``(SRDF file, group state name)`` to take the home from, when
            ``home`` is ``None``.
        where: Who asked, for error messages (such as the descriptor's file).
        joint_limits: Position limits that replace the file's, ``{joint: (lower, upper)}`` [rad
            or m], for joints with one coordinate (a file whose limits are wrong, left as it is).
        **fields: Further :class:`Robot` fields (``workspace_model``, ``default_task``, ``description``).

    Returns:
        The robot, with its own data buffer.

    Raises:
        InvalidParameterError: for a bad ``floating_base``, an unknown or mimic-only locked
            joint, non-finite values or a non-unit quaternion.
        ShapeMismatchError: if ``home`` or ``locked_configuration`` has a size that fits no layout.
        JointLimitError: if a locked joint's value or the home is outside the limits.
        URDFError: if the URDF or the SRDF cannot be read or built.
        MemoryBudgetError: if Pinocchio's data for the model would not fit in memory
            (:func:`~feedback_ik.memory.check_model_memory`: nv <= 500 or so on 24 GiB).
        FrameNotFoundError: if ``end_effector`` is not a frame of the model.
    """
    kind = floating_base_kind(floating_base)
    if not isinstance(mimic, bool):
        raise InvalidParameterError(f"{where}: mimic is {mimic!r}; expected True or False")
    for label, value in (("end_effector", end_effector), ("name", name)):
        if value is not None and not isinstance(value, str):
            raise InvalidParameterError(f"{where}: {label} must be a string or None, got {value!r:.80}")
    full_model = build_model(document, kind, mimic)
    if joint_limits:
        _replace_limits(full_model, joint_limits, where)
    mimic_joints = read_mimic_joints(document)
    if mimic_joints and not mimic:
        listed = ", ".join(f"{joint} (mimics {primary})" for joint, primary, _, _ in mimic_joints)
        warnings.warn(
            FeedbackIKWarning(
                f"{document.origin}: mimic=False, so its mimic joints are treated as independent joints: {listed}"
            ),
            stacklevel=3,
        )
    robot_name = name or _robot_name(full_model.name, document.path)
    units = _UnitParts.of(full_model)
    locked = _joints_to_lock(full_model, locked_joints, mimic_joints, mimic, where)

    if home is None and reference_posture is not None:
        default_full = reference_configuration(full_model, Path(reference_posture[0]), reference_posture[1])
    else:
        default_full = _inside_limits(full_model, np.array(pin.neutral(full_model)))

    kept = np.ones(full_model.nq, dtype=bool)
    kept_velocity = np.ones(full_model.nv, dtype=bool)
    for joint_name in locked:
        joint = full_model.joints[full_model.getJointId(joint_name)]
        kept[joint.idx_q : joint.idx_q + joint.nq] = False
        kept_velocity[joint.idx_v : joint.idx_v + joint.nv] = False
    layout = (kept, kept_velocity, default_full) if locked else None
    full_home = default_full if home is None else _resolve_full(full_model, home, "home", where, layout)
    if locked_configuration is not None:
        fixed = _resolve_full(full_model, locked_configuration, "locked_configuration", where)
        fixed = _check_configuration(full_model, units, fixed, "locked_configuration", robot_name)
        full_home = np.where(kept, full_home, fixed)
    # The full configuration: the home of the kept joints, the values of the locked ones.
    full_home = _check_configuration(full_model, units, full_home, "home configuration", robot_name)
    model = full_model
    check_model_memory(full_model.nv - int(np.count_nonzero(~kept_velocity)), f"{where} ({document.origin})")
    if locked:
        try:
            model = pin.buildReducedModel(full_model, [full_model.getJointId(j) for j in locked], full_home)
        except (ValueError, RuntimeError) as error:
            raise FeedbackIKError(f"{where}: Pinocchio could not lock joints {list(locked)}: {error}") from error
    return Robot(
        model=model,
        data=model.createData(),
        name=robot_name,
        end_effector=end_effector or model.frames[model.nframes - 1].name,
        home=full_home[kept],
        urdf_path=document.path,
        urdf_xml=document.xml,
        locked_joints=locked,
        locked_configuration=_to_independent(full_model, full_home) if _mimic_count(full_model) else full_home,
        floating_base=kind,
        mimic_joints=mimic_joints,
        mimic=mimic,
        **fields,  # type: ignore[arg-type]
    )
