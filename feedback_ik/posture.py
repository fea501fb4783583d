"""A null-space posture objective: what a redundant arm does with its spare DOF.

On an arm with more DOF than the task has dimensions, the joints can move without moving
the task, and nothing in the feedback law holds them: they drift. The posture objective
adds, in the null space of the task Jacobian, a pull toward a reference configuration:

    dq/dt = M u + N w,     w = gain * (q_ref (-) q),     N = I - J_x^T (J_x J_x^T + eps I)^-1 J_x,

where ``(-)`` is Pinocchio's ``difference`` (a joint velocity). ``N w`` leaves the task
untouched up to ``J_x N w = eps (J_x J_x^T + eps I)^-1 J_x w``, and the integrator feeds
that small remainder to the law as part of the reference rate, so the loop solve stays
exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .exceptions import InvalidParameterError
from .laws import solve_spd

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Posture:
    """Pull the spare DOF toward a configuration.

    Attributes:
        gain: Rate of the pull [1/s].
        configuration: The reference configuration; the robot's home when ``None``.
        regularization: ``eps`` of the projector [task units^2], > 0; keeps it defined at
            singularities and with joints held at their limits.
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

    def null_space_velocity(
        self,
        model: pin.Model,
        q: FloatArray,
        reference: FloatArray,
        jacobian: FloatArray,
        free: FloatArray | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """``(N w, J_x N w)``: the posture's joint velocity and what little it moves the task.

        Args:
            model: The Pinocchio model.
            q: The configuration.
            reference: The posture to pull toward.
            jacobian: The task Jacobian ``J_x`` (``m x nv``).
            free: 1 for the joints that may move, 0 for those held (at a joint limit); the
                held joints' columns of ``jacobian`` must be zero too.
        """
        pull = self.gain * pin.difference(model, q, reference)
        if free is not None:
            pull = pull * free
        task_pull = np.dot(jacobian, pull)
        gram = np.dot(jacobian, jacobian.T)
        gram[np.diag_indices_from(gram)] += self.regularization
        weights = solve_spd(gram, task_pull)
        return pull - np.dot(jacobian.T, weights), task_pull - np.dot(gram, weights) + self.regularization * weights
