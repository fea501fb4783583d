"""The null-space posture: what a redundant robot does with its spare DOF.

On a robot with more DOF than its tasks have dimensions, the joints can move without
moving the tasks, and nothing in the feedback laws holds them: they drift. A posture is a
:class:`~feedback_ik.tasks.joint.JointTask` toward a reference configuration, at the lowest
priority, with the rate-free P law ``u = gain * (q_ref (-) q)`` and the Jacobian transpose
map. The stack (:mod:`feedback_ik.stack`) projects it through the null space of every level
above it,

    dq/dt = ... + P_p w,     w = gain * (q_ref (-) q),

where ``(-)`` is Pinocchio's ``difference`` and ``P_p`` the projector (S3) with
regularization ``eps``. Since ``w`` does not depend on the loop, the stack computes it first
and the levels above see its small leak ``J_i P_p w`` exactly, so the loop solve stays exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numpy.typing import ArrayLike

from .exceptions import InvalidParameterError


@dataclass(frozen=True)
class Posture:
    """Pull the spare DOF toward a configuration.

    Attributes:
        gain: Rate of the pull [1/s].
        configuration: The reference configuration; when ``None``, each run's start
            configuration (``q0`` of :meth:`~feedback_ik.FeedbackIK.track`, of the controller,
            or the solve's seed), so that the spare DOF stay where the run began.
        regularization: ``eps`` of the stack's projectors [task units^2], > 0; keeps them
            defined at singularities and with joints held at their limits.
    """

    gain: float = 1.0
    configuration: ArrayLike | None = None
    regularization: float = 1e-9

    def __post_init__(self) -> None:
        gain, regularization = self.gain, self.regularization
        if not isinstance(gain, int | float) or not math.isfinite(gain) or gain < 0.0:
            raise InvalidParameterError(f"Posture.gain must be a finite number >= 0, got {gain!r}")
        if not isinstance(regularization, int | float) or not math.isfinite(regularization) or regularization <= 0.0:
            raise InvalidParameterError(
                f"Posture.regularization must be a finite number > 0, got {regularization!r}: it keeps "
                "J J^T + eps I invertible at singularities and with joints held at their limits (the default is 1e-9)"
            )
