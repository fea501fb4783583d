"""Joint positions: a posture, or some joints to given values."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..checks import real_array
from ..exceptions import FeedbackIKError, InvalidParameterError, unknown_name_message
from ..maps import JacobianTranspose
from .base import FloatArray, VectorTask

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext
    from ..robot import Robot

#: Root joints that a posture leaves free by default: the robot's base.
_BASE_JOINTS = frozenset(("JointModelFreeFlyer", "JointModelPlanar"))


class JointTask(VectorTask):
    """Joint positions: ``e = (q_d (-) q)[S]``, the joint velocity that takes ``q`` to the
    target configuration ``q_d`` in unit time (Pinocchio's ``difference``), on the velocity
    indices ``S`` of the chosen joints, and ``J_x = I[S]`` (the rows ``S`` of the identity),
    since ``d(q_d (-) q)/dt = -dq/dt`` on every joint whose configuration is a vector or an
    angle. At the lowest priority it is the null-space posture of a redundant robot. Its map
    is the Jacobian transpose unless given: ``J_x^T`` of a selection is its pseudo-inverse.

    Targets are whole configurations (``nq`` values); the task reads only its joints.

    Args:
        configuration: A constant target for :meth:`current_target` to hold; ``None`` holds
            where the robot starts.
        joints: Names of the joints to drive; by default every joint but a floating base.
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name``
            (see :class:`~feedback_ik.tasks.base.Task`).
    """

    kind = "joint"

    def __init__(
        self, configuration: ArrayLike | None = None, joints: Sequence[str] | None = None, **options: Any
    ) -> None:
        options.setdefault("joint_map", JacobianTranspose())
        super().__init__(**options)
        self.configuration = None if configuration is None else real_array(configuration, "JointTask configuration")
        if joints is not None and (
            isinstance(joints, str) or not isinstance(joints, Sequence) or not all(isinstance(j, str) for j in joints)
        ):
            raise InvalidParameterError(f"JointTask joints must be a list of joint names, got {joints!r:.80}")
        self.joints = None if joints is None else tuple(joints)
        self.dim = 0
        self.coordinate_dim = 0
        self.axis_labels = ()
        self._model: pin.Model | None = None
        self.velocity_indices = np.zeros(0, dtype=np.intp)
        self.covers_every_joint = False

    def bind(self, robot: Robot) -> None:
        model = robot.model
        names = list(model.names)[1:]
        if self.joints is None:
            chosen = [
                name for index, name in enumerate(names, 1) if model.joints[index].shortname() not in _BASE_JOINTS
            ]
        else:
            missing = [name for name in self.joints if name not in names]
            if missing:
                raise FeedbackIKError(unknown_name_message("joint", missing[0], names))
            chosen = list(self.joints)
        indices = []
        labels = []
        for name in chosen:
            joint = model.joints[model.getJointId(name)]
            indices.extend(range(joint.idx_v, joint.idx_v + joint.nv))
            labels.extend(f"{name} [rad or m]" if joint.nv == 1 else f"{name}[{i}]" for i in range(joint.nv))
        self.velocity_indices = np.array(indices, dtype=np.intp)
        self.covers_every_joint = self.velocity_indices.size == model.nv and bool(
            np.all(self.velocity_indices == np.arange(model.nv))
        )
        self.dim = len(indices)
        self.coordinate_dim = model.nq
        self.axis_labels = tuple(labels)
        self._model = model
        self._selection = np.eye(model.nv)[self.velocity_indices]
        if self.configuration is not None:
            self.configuration = robot.check_configuration(self.configuration, what="joint task configuration")

    @property
    def model(self) -> pin.Model:
        if self._model is None:
            raise FeedbackIKError("JointTask is not bound to a robot yet (the solver binds it)")
        return self._model

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        return np.array(context.q)

    def current_target(self, context: KinematicsContext) -> FloatArray:
        return np.array(context.q) if self.configuration is None else self.configuration

    def error(self, context: KinematicsContext, target: FloatArray) -> FloatArray:
        difference = pin.difference(self.model, context.q, target)
        return difference if self.covers_every_joint else difference[self.velocity_indices]

    def jacobian(self, context: KinematicsContext, target: Any = None) -> FloatArray:
        return self._selection

    def target_rates(self, targets: FloatArray, dt: float) -> FloatArray:
        model, indices = self.model, self.velocity_indices
        rates = np.array([pin.difference(model, a, b)[indices] for a, b in itertools.pairwise(targets)])
        return rates.reshape(len(targets) - 1, self.dim) / dt

    def coordinates_from_errors(self, targets: FloatArray, errors: FloatArray) -> FloatArray:
        raise NotImplementedError("joint-task errors live in velocity space; read q from the run")
