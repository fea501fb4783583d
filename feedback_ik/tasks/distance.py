"""The distance between two frames' origins: a gripper's opening, a hand's span, a tether."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..checks import check_text
from ..exceptions import InvalidParameterError
from .base import FloatArray, FrameTask, VectorTask

if TYPE_CHECKING:
    from ..kinematics import KinematicsContext

#: Below this distance [m] the two origins have no direction between them (the row is zero).
COINCIDENT = 1e-12


class DistanceTask(FrameTask, VectorTask):
    """Distance between the origins of ``frame`` and ``other_frame`` [m]:
    ``x = |p_a - p_b|``, ``e = d_d - x``.

    With ``u = (p_a - p_b) / |p_a - p_b|``, ``J_x = u^T (J_a - J_b)`` (the linear parts of the
    world-aligned frame Jacobians): one row, whatever the direction between the frames, so the
    task leaves the rest of their motion free (two fingertips' opening, not where the fingers
    are). Where the origins coincide the direction is undefined and the row is zero.

    Args:
        frame: One frame.
        other_frame: The other.
        **options: ``weight``, ``priority``, ``law``, ``joint_map``, ``name``
            (see :class:`~feedback_ik.tasks.base.Task`).

    Raises:
        InvalidParameterError: for one frame twice.
    """

    kind = "distance"
    dim = 1
    coordinate_dim = 1
    axis_labels = ("d [m]",)

    def __init__(self, frame: str, other_frame: str, **options: Any) -> None:
        options.setdefault("name", f"distance:{frame}:{other_frame}")
        super().__init__(frame, **options)
        self.other_frame = check_text(other_frame, "DistanceTask other_frame")
        if self.other_frame == self.frame:
            raise InvalidParameterError(
                f"DistanceTask's frame and other_frame are both {frame!r}: a frame is at distance 0 from itself "
                "whatever the joints do; expected two different frames"
            )

    @property
    def frames(self) -> tuple[str, ...]:
        return (self.frame, self.other_frame)

    def _apart(self, context: KinematicsContext) -> FloatArray:
        """``p_a - p_b`` [m], in the world."""
        return np.asarray(
            context.transform_frame_to_world(self.frame).translation
            - context.transform_frame_to_world(self.other_frame).translation
        )

    def coordinates(self, context: KinematicsContext) -> FloatArray:
        return np.array([float(np.linalg.norm(self._apart(context)))])

    def error(self, context: KinematicsContext, target: FloatArray) -> FloatArray:
        return np.asarray(target, dtype=float) - self.coordinates(context)

    def jacobian(self, context: KinematicsContext, target: Any = None) -> FloatArray:
        apart = self._apart(context)
        distance = float(np.linalg.norm(apart))
        relative = context.frame_jacobian(self.frame)[:3] - context.frame_jacobian(self.other_frame)[:3]
        if distance < COINCIDENT:
            return np.zeros((1, relative.shape[1]))
        return ((apart / distance) @ relative)[None, :]
