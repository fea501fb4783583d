"""A robot: a Pinocchio model of a URDF, its end-effector frame and its home posture."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .exceptions import (
    FrameNotFoundError,
    InvalidParameterError,
    JointLimitError,
    ShapeMismatchError,
    unknown_name_message,
)
from .urdf import (
    UrdfDocument,
    UrdfSource,
    build_model,
    build_visual_model,
    default_package_dirs,
    read_urdf,
    warn_missing_meshes,
)
from .workspace import Ball, Workspace

FloatArray = NDArray[np.float64]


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
        locked_configuration: The full URDF configuration they are fixed at.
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
    _frame_names: tuple[str, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._frame_names = tuple(frame.name for frame in self.model.frames)
        self.frame_id(self.end_effector)
        self.home = self.check_configuration(self.home, what="home configuration")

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
        """The movable joints, in configuration order."""
        return tuple(self.model.names[i] for i in range(1, self.model.njoints))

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
        matches = [i for i, name in enumerate(self._frame_names) if name == frame]
        if not matches:
            raise FrameNotFoundError(unknown_name_message("frame", str(frame), self._frame_names))
        if len(matches) > 1:
            # A URDF link and a fixed joint may share a name; the link (BODY frame) is meant.
            bodies = [i for i in matches if self.model.frames[i].type == pin.FrameType.BODY]
            matches = bodies or matches
        return matches[0]

    def check_configuration(self, q: ArrayLike, what: str = "configuration") -> FloatArray:
        """Validate a configuration: its size, finiteness and joint limits.

        Args:
            q: The configuration, of size ``nq``.
            what: How to name it in an error message.

        Returns:
            A float64 copy of ``q``.

        Raises:
            ShapeMismatchError: if ``q`` is not a vector of size ``nq``.
            InvalidParameterError: if ``q`` has a NaN or an infinity.
            JointLimitError: if a joint is outside its position limits.
        """
        q_array = np.array(q, dtype=float)
        if q_array.shape != (self.nq,):
            raise ShapeMismatchError(
                f"{what} has shape {q_array.shape}, expected ({self.nq},) for robot {self.name!r} "
                f"(joints: {', '.join(self.joint_names)})"
            )
        if not np.all(np.isfinite(q_array)):
            raise InvalidParameterError(f"{what} has non-finite entries: {q_array}")
        low, high = self.lower_limits, self.upper_limits
        outside = np.flatnonzero((q_array < low - 1e-12) | (q_array > high + 1e-12))
        if outside.size:
            details = "; ".join(f"q[{i}] = {q_array[i]:.6g} not in [{low[i]:.6g}, {high[i]:.6g}]" for i in outside)
            raise JointLimitError(f"{what} is outside the joint limits of {self.name!r}: {details}")
        return q_array

    def transform_frame_to_world(self, q: ArrayLike, frame: str | None = None) -> pin.SE3:
        """Forward kinematics: the pose of ``frame`` (default: the end effector) in the world."""
        frame_id = self.frame_id(frame or self.end_effector)
        q_array = np.asarray(q, dtype=float)
        pin.forwardKinematics(self.model, self.data, q_array)
        return pin.updateFramePlacement(self.model, self.data, frame_id).copy()

    def random_configuration(self, rng: np.random.Generator | None = None) -> FloatArray:
        """A configuration drawn uniformly within the joint limits, from ``rng`` alone.

        Joints whose configuration is a vector (revolute, prismatic) are drawn within their
        limits; the others (continuous joints stored as cos, sin) get an angle drawn in
        ``[-pi, pi]`` and are placed by Pinocchio's ``integrate`` from neutral.
        """
        rng = rng or np.random.default_rng()
        model = self.model
        velocity = np.zeros(model.nv)
        bounded = np.zeros(model.nq, dtype=bool)
        for joint in model.joints[1:]:
            if joint.nq == joint.nv:
                bounded[joint.idx_q : joint.idx_q + joint.nq] = True
            else:
                velocity[joint.idx_v : joint.idx_v + joint.nv] = rng.uniform(-np.pi, np.pi, joint.nv)
        q = np.array(pin.integrate(model, pin.neutral(model), velocity))
        low = np.where(np.isfinite(self.lower_limits), self.lower_limits, -np.pi)
        high = np.where(np.isfinite(self.upper_limits), self.upper_limits, np.pi)
        q[bounded] = rng.uniform(low[bounded], high[bounded])
        return q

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
        document = self.document
        folders = default_package_dirs(document) if package_dirs is None else [Path(p) for p in package_dirs]
        if not self.locked_joints:
            return build_visual_model(self.model, document, folders)
        full_model = build_model(document)
        geometry = build_visual_model(full_model, document, folders)
        locked = [full_model.getJointId(name) for name in self.locked_joints]
        _, reduced = pin.buildReducedModel(full_model, geometry, locked, self.locked_configuration)
        return reduced

    @cached_property
    def workspace(self) -> Workspace:
        """The reach model: the descriptor's, or a ball estimated by sampling."""
        if self.workspace_model is not None:
            return self.workspace_model
        return estimate_reach(self, self.end_effector)


def estimate_reach(robot: Robot, frame: str, samples: int = 4096, seed: int = 0) -> Ball:
    """Estimate an arm's reach as a ball around its first joint.

    The centre is the origin of the first movable joint at the home posture; the radius is
    the largest distance of ``frame`` from it over ``samples`` random configurations, which
    is a slight underestimate of the true reach.
    """
    rng = np.random.default_rng(seed)
    frame_id = robot.frame_id(frame)
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, robot.home)
    center = np.array(data.oMi[1].translation)
    radius = 0.0
    for _ in range(samples):
        pin.forwardKinematics(model, data, robot.random_configuration(rng))
        position = pin.updateFramePlacement(model, data, frame_id).translation
        radius = max(radius, float(np.linalg.norm(position - center)))
    return Ball(center=(float(center[0]), float(center[1]), float(center[2])), radius=max(radius, 1e-9))


def load_urdf(
    source: UrdfSource,
    end_effector: str | None = None,
    home: ArrayLike | None = None,
    name: str | None = None,
) -> Robot:
    """Load any URDF, from a file path or an XML string, as a :class:`Robot`.

    Args:
        source: A path to a ``.urdf`` file, or the URDF text itself.
        end_effector: The end-effector frame; by default the model's last frame, which for a
            serial chain is the tip link.
        home: The start configuration; by default Pinocchio's neutral configuration, moved
            inside the limits where neutral is outside them.
        name: A short name; by default the URDF's ``<robot name>``.

    Returns:
        The robot.

    Raises:
        URDFError: if the URDF cannot be read or built.
        FrameNotFoundError: if ``end_effector`` is not a frame of the model.
    """
    document = read_urdf(source)
    model = build_model(document)
    warn_missing_meshes(document, default_package_dirs(document))
    if home is None:
        neutral = np.array(pin.neutral(model))
        low, high = model.lowerPositionLimit, model.upperPositionLimit
        home = np.where(
            (neutral < low) | (neutral > high),
            np.where(np.isfinite(low) & np.isfinite(high), 0.5 * (low + high), np.clip(neutral, low, high)),
            neutral,
        )
    return Robot(
        model=model,
        data=model.createData(),
        name=name or model.name,
        end_effector=end_effector or model.frames[model.nframes - 1].name,
        home=np.asarray(home, dtype=float),
        urdf_path=document.path,
        urdf_xml=document.xml,
    )
