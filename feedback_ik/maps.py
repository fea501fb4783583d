"""Joint-space maps: how a task-space command ``u`` becomes joint velocities ``dq/dt = M u``.

Each map returns ``M`` (``nv x m``) and the loop matrix ``A = J_x M`` (``m x m``) that the
feedback laws need to resolve their algebraic loop. Both maps give a symmetric positive
semi-definite ``A``, which the PD+SMC resolver relies on. Any map works with any law.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .checks import check_real, check_text
from .exceptions import InvalidParameterError

FloatArray = NDArray[np.float64]


class JointMap(ABC):
    """A map from task-space commands to joint velocities.

    Attributes:
        name: Its name on the command line.
        compiled_kind: The compiled steps (:mod:`feedback_ik._compiled`) that compute this
            map, or ``None``; a subclass that changes :meth:`compute` must reset it.
    """

    name: str
    compiled_kind: str | None = None

    def __post_init__(self) -> None:
        check_text(self.name, f"{type(self).__name__} name")
        if self.compiled_kind is not None:
            check_text(self.compiled_kind, f"{type(self).__name__} compiled_kind")

    @abstractmethod
    def compute(self, jacobian: FloatArray, error: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
        """Return ``(M, A)`` for a task Jacobian ``J_x`` (``m x nv``), with ``A = J_x M``.

        Args:
            jacobian: The task Jacobian.
            error: The task error, for maps whose damping depends on it.
        """


@dataclass(frozen=True)
class JacobianTranspose(JointMap):
    """``M = J^T``: the paper's inversion-free map, and the default for PD+SMC.

    Nothing is inverted, so nothing blows up at a singularity: there ``A = J J^T`` loses
    rank and the loop simply cannot push along the lost direction.
    """

    name: str = "jt"
    compiled_kind: str | None = "jt"

    def compute(self, jacobian: FloatArray, error: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
        transpose = jacobian.T
        return transpose, np.dot(jacobian, transpose)  # np.dot: less call overhead than @


@dataclass(frozen=True)
class DampedLeastSquares(JointMap):
    """``M = J^T (J J^T + lambda^2 I)^-1``, with damping that grows near singularities.

    With ``sigma_min`` the smallest singular value of ``J`` (the square root of the
    smallest eigenvalue of ``J J^T``), the damping is the classic adaptive one
    (Nakamura & Hanafusa; Maciejewski & Klein)

        lambda^2 = max_damping^2 (1 - (sigma_min / threshold)^2)   if sigma_min < threshold,
        lambda^2 = min_damping^2                                     otherwise,

    so far from singularities ``M`` is the pseudo-inverse ``J^+`` and ``A = I``. Each
    singular direction maps a unit command to ``sigma / (sigma^2 + lambda^2)``, which stays
    below ``1 / min(threshold, max_damping)`` everywhere; near a singularity it peaks at
    ``1 / (2 lambda)`` where ``sigma = lambda``, and it is 0 at an exact one (``sigma = 0``):
    joint velocities stay bounded.

    Attributes:
        max_damping: Damping at a singularity [task units].
        threshold: Smallest singular value below which damping starts [task units].
        min_damping: Damping kept everywhere [task units].
    """

    max_damping: float = 0.05
    threshold: float = 0.05
    min_damping: float = 0.0
    name: str = "dls"
    compiled_kind: str | None = "dls"

    def __post_init__(self) -> None:
        super().__post_init__()
        for field_name in ("max_damping", "threshold", "min_damping"):
            value = check_real(getattr(self, field_name), f"DampedLeastSquares.{field_name}", nonnegative=True)
            object.__setattr__(self, field_name, value)
        if self.threshold == 0.0 and self.max_damping > 0.0:
            raise InvalidParameterError("DampedLeastSquares.threshold must be > 0 when max_damping > 0")

    def damping_squared(self, sigma_min: float) -> float:
        """``lambda^2`` for a given smallest singular value."""
        if sigma_min < self.threshold:
            ratio = sigma_min / self.threshold
            return max(self.max_damping**2 * (1.0 - ratio * ratio), self.min_damping**2)
        return self.min_damping**2

    def compute(self, jacobian: FloatArray, error: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
        eigenvalues, eigenvectors = np.linalg.eigh(jacobian @ jacobian.T)
        # Eigenvalues below round-off of the largest are zero: J lost those directions.
        eigenvalues = np.where(eigenvalues > 1e-12 * max(float(eigenvalues[-1]), 1e-300), eigenvalues, 0.0)
        damping = self.damping_squared(float(np.sqrt(eigenvalues[0])))
        denominator = eigenvalues + damping
        # A rank-deficient J with no damping: treat zero directions as absent (pseudo-inverse).
        inverse = np.divide(1.0, denominator, out=np.zeros_like(denominator), where=denominator > 0.0)
        M = jacobian.T @ (eigenvectors * inverse) @ eigenvectors.T
        A = (eigenvectors * (eigenvalues * inverse)) @ eigenvectors.T
        return M, A


@dataclass(frozen=True)
class LevenbergMarquardt(JointMap):
    """``M = J^T (J J^T + lambda^2 I)^-1`` with ``lambda^2 = min(damping E, tr(J J^T) / m) + floor^2``
    and ``E = |e|^2 / 2``: large far from the target, where the linear model is poor, and
    vanishing at the solution (Sugihara's choice), but never above the Jacobian's own scale.

    Sugihara's ``damping E`` alone grows without bound with the error: a 30 m error on a
    prismatic gantry (``J J^T = I``) gives ``lambda^2 = 45`` and a step of 1/46 of the error,
    which the solve's stall rule reads as no progress. With the cap, in the directions whose
    squared gain ``sigma_i^2`` is at least the mean ``tr(J J^T) / m``, each step takes at least
    half of the Gauss-Newton step ``sigma_i^2 / (sigma_i^2 + lambda^2) >= 1/2``, whatever the
    error's size; near the target, where ``damping E`` is the smaller, the step is Sugihara's.

    Attributes:
        damping: The factor on ``E`` [-].
        floor: Damping kept at the solution [task units].
    """

    damping: float = 0.1
    floor: float = 1e-6
    name: str = "lm"
    compiled_kind: str | None = "lm"

    def __post_init__(self) -> None:
        super().__post_init__()
        for field_name in ("damping", "floor"):
            value = check_real(getattr(self, field_name), f"LevenbergMarquardt.{field_name}", positive=True)
            object.__setattr__(self, field_name, value)

    def damping_squared(self, error: FloatArray, gram: FloatArray) -> float:
        """``lambda^2`` for an error and the Gram matrix ``J J^T``."""
        scale = float(np.trace(gram)) / gram.shape[0]
        return min(0.5 * self.damping * float(np.dot(error, error)), scale) + self.floor * self.floor

    def compute(self, jacobian: FloatArray, error: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
        if error is None:
            raise InvalidParameterError("the Levenberg-Marquardt map needs the task error")
        gram = np.dot(jacobian, jacobian.T)
        system = gram + self.damping_squared(error, gram) * np.eye(gram.shape[0])
        inverse = np.linalg.inv(system)
        return np.dot(jacobian.T, inverse), np.dot(gram, inverse)


MAPS: dict[str, type[JointMap]] = {"jt": JacobianTranspose, "dls": DampedLeastSquares}
