"""Two joints coupled by a ratio, as a soft task: ``q_follower = ratio q_primary + offset``."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..checks import check_real
from ..exceptions import FeedbackIKError, InvalidParameterError, unknown_name_message
from .base import FloatArray, VectorTask

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext
    from ..robot import Robot


class GearTask(VectorTask):
    """A gear between two joints: ``x = q_follower - ratio q_primary``, driven to ``offset``.

    ``e = offset - x`` and ``J_x = e_follower^T - ratio e_primary^T`` (one row, on the joints'
    velocity columns). Where a mimic joint holds ``q_follower = ratio q_primary + offset`` by
    construction, a gear task asks for it at its priority: below a task that needs the joints
    otherwise it gives way, as placo's gear task does (a differential, a tendon, two fingers
    that should close together).

    Args:
        primary: The joint that leads.
        follower: The joint that follows.
        ratio: ``q_follower / q_primary``, away from the offset.
        offset: The follower's value when the primary is at 0 [rad or m]; the task's target.
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name``
            (see :class:`~feedback_ik.tasks.base.Task`).

    Raises:
        InvalidParameterError: for joint names that are not text or are one joint, or a ratio
            or offset that is not a finite number.
        FeedbackIKError: for a joint the robot lacks, or one without a single coordinate (at
            binding).
    """

    kind = "gear"
    dim = 1
    coordinate_dim = 1

    def __init__(self, primary: str, follower: str, ratio: float = 1.0, offset: float = 0.0, **options: Any) -> None:
        if not isinstance(primary, str) or not isinstance(follower, str):
            raise InvalidParameterError(f"GearTask joints are names, got {primary!r:.40} and {follower!r:.40}")
        if primary == follower:
            raise InvalidParameterError(f"GearTask couples {primary!r} to itself; expected two joints")
        options.setdefault("name", f"gear:{follower}")
        super().__init__(**options)
        self.primary, self.follower = primary, follower
        self.ratio = check_real(ratio, "GearTask ratio")
        self.offset = check_real(offset, "GearTask offset")
        self.axis_labels = (f"{follower} - {self.ratio:g} {primary} [rad or m]",)
        self._columns: tuple[int, int, int, int] | None = None  # q and v indices of primary, follower

    def bind(self, robot: Robot) -> None:
        model = robot.model
        columns = []
        for name in (self.primary, self.follower):
            if not model.existJointName(name):
                raise FeedbackIKError(unknown_name_message("joint", name, list(model.names)[1:]))
            joint = model.joints[model.getJointId(name)]
            if not (joint.nq == joint.nv == 1):
                raise FeedbackIKError(
                    f"GearTask joint {name!r} has {joint.nq} coordinates; expected a revolute or prismatic joint "
                    "with one"
                )
            columns.append((joint.idx_q, joint.idx_v))
        (primary_q, primary_v), (follower_q, follower_v) = columns
        self._columns = (primary_q, primary_v, follower_q, follower_v)
        self._jacobian = np.zeros((1, model.nv))
        self._jacobian[0, follower_v] = 1.0
        self._jacobian[0, primary_v] -= self.ratio

    def _bound(self) -> tuple[int, int, int, int]:
        if self._columns is None:
            raise FeedbackIKError("GearTask is not bound to a robot yet (the solver binds it)")
        return self._columns

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        primary_q, _, follower_q, _ = self._bound()
        return np.array([context.q[follower_q] - self.ratio * context.q[primary_q]])

    def current_target(self, context: KinematicsContext) -> FloatArray:
        return np.array([self.offset])

    def error(self, context: KinematicsContext, target: FloatArray) -> FloatArray:
        return np.asarray(target, dtype=float) - self.coordinates(context)

    def jacobian(self, context: KinematicsContext, target: Any = None) -> FloatArray:
        self._bound()
        return self._jacobian
