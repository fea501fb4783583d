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

from .exceptions import InvalidParameterError

FloatArray = NDArray[np.float64]


class JointMap(ABC):
    """A map from task-space commands to joint velocities."""

    name: str

    @abstractmethod
    def compute(self, jacobian: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Return ``(M, A)`` for a task Jacobian ``J_x`` (``m x nv``), with ``A = J_x M``."""


@dataclass(frozen=True)
class JacobianTranspose(JointMap):
    """``M = J^T``: the paper's inversion-free map, and the default for PD+SMC.

    Nothing is inverted, so nothing blows up at a singularity: there ``A = J J^T`` loses
    rank and the loop simply cannot push along the lost direction.
    """

    name: str = "jt"

    def compute(self, jacobian: FloatArray) -> tuple[FloatArray, FloatArray]:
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
    below ``1 / min(threshold, max_damping)`` everywhere and is ``1 / (2 max_damping)`` at
    most at an exact singularity: joint velocities stay bounded.

    Attributes:
        max_damping: Damping at a singularity [task units].
        threshold: Smallest singular value below which damping starts [task units].
        min_damping: Damping kept everywhere [task units].
    """

    max_damping: float = 0.05
    threshold: float = 0.05
    min_damping: float = 0.0
    name: str = "dls"

    def __post_init__(self) -> None:
        for field_name in ("max_damping", "threshold", "min_damping"):
            value = getattr(self, field_name)
            if not np.isfinite(value) or value < 0.0:
                raise InvalidParameterError(f"DampedLeastSquares.{field_name} must be finite and >= 0, got {value}")
        if self.threshold == 0.0 and self.max_damping > 0.0:
            raise InvalidParameterError("DampedLeastSquares.threshold must be > 0 when max_damping > 0")

    def damping_squared(self, sigma_min: float) -> float:
        """``lambda^2`` for a given smallest singular value."""
        if sigma_min < self.threshold:
            ratio = sigma_min / self.threshold
            return max(self.max_damping**2 * (1.0 - ratio * ratio), self.min_damping**2)
        return self.min_damping**2

    def compute(self, jacobian: FloatArray) -> tuple[FloatArray, FloatArray]:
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


MAPS: dict[str, type[JointMap]] = {"jt": JacobianTranspose, "dls": DampedLeastSquares}
