"""Reachable-workspace models: is a reference position in reach, and where is the nearest
point that is?

A workspace is used after a run, never inside the loop: it marks the intervals where the
reference was out of reach and the lower bound that those intervals put on any tracking
error. Positions are in the world frame, in metres.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .exceptions import InvalidParameterError

FloatArray = NDArray[np.float64]


class Workspace(ABC):
    """The set of positions a robot's end-effector frame can reach."""

    @abstractmethod
    def project(self, position_in_world: FloatArray) -> FloatArray:
        """Nearest reachable position to each row of an ``(N, 3)`` array [m]."""

    def distance(self, position_in_world: FloatArray) -> FloatArray:
        """Distance of each row of an ``(N, 3)`` array to the workspace [m] (0 inside)."""
        points = np.atleast_2d(position_in_world)
        return np.linalg.norm(points - self.project(points), axis=1)

    def contains(self, position_in_world: FloatArray, tolerance: float = 1e-9) -> NDArray[np.bool_]:
        """Whether each row of an ``(N, 3)`` array is within ``tolerance`` [m] of reach."""
        return self.distance(position_in_world) <= tolerance


@dataclass(frozen=True)
class CylindricalShell(Workspace):
    """Points whose distance to a vertical axis lies in ``[radius_min, radius_max]`` and whose
    height lies in ``[z_min, z_max]``: the workspace of a SCARA (an annulus swept in z).

    Attributes:
        center_xy: Where the axis crosses the world xy plane [m].
        radius_min: Inner radius, ``|L11 - L2|`` for a SCARA [m].
        radius_max: Outer radius, ``L11 + L2`` for a SCARA [m].
        z_min: Lowest reachable height [m].
        z_max: Highest reachable height [m].
    """

    center_xy: tuple[float, float]
    radius_min: float
    radius_max: float
    z_min: float
    z_max: float

    def __post_init__(self) -> None:
        if not 0.0 <= self.radius_min <= self.radius_max or self.z_min > self.z_max:
            raise InvalidParameterError(
                f"invalid cylindrical workspace: need 0 <= radius_min <= radius_max and "
                f"z_min <= z_max, got radii ({self.radius_min}, {self.radius_max}) and "
                f"heights ({self.z_min}, {self.z_max})"
            )

    def project(self, position_in_world: FloatArray) -> FloatArray:
        points = np.array(np.atleast_2d(position_in_world), dtype=float)
        planar = points[:, :2] - np.asarray(self.center_xy)
        radius = np.linalg.norm(planar, axis=1)
        clamped = np.clip(radius, self.radius_min, self.radius_max)
        # On the axis itself any direction is nearest; take +x.
        direction = np.where(radius[:, None] > 0.0, planar / np.maximum(radius, 1e-300)[:, None], [1.0, 0.0])
        points[:, :2] = np.asarray(self.center_xy) + direction * clamped[:, None]
        points[:, 2] = np.clip(points[:, 2], self.z_min, self.z_max)
        return points


@dataclass(frozen=True)
class Ball(Workspace):
    """Points within ``radius`` of ``center``: an outer bound on an arm's reach.

    Attributes:
        center: The shoulder, in the world frame [m].
        radius: The largest distance of the end-effector from ``center`` [m].
    """

    center: tuple[float, float, float]
    radius: float

    def __post_init__(self) -> None:
        if not np.isfinite(self.radius) or self.radius <= 0.0:
            raise InvalidParameterError(f"ball workspace radius must be positive, got {self.radius}")

    def project(self, position_in_world: FloatArray) -> FloatArray:
        points = np.array(np.atleast_2d(position_in_world), dtype=float)
        offset = points - np.asarray(self.center)
        norm = np.linalg.norm(offset, axis=1)
        scale = np.where(norm > self.radius, self.radius / np.maximum(norm, 1e-300), 1.0)
        return np.asarray(self.center) + offset * scale[:, None]

    def distance(self, position_in_world: FloatArray) -> FloatArray:
        """``max(|p - center| - radius, 0)`` for each row: the distance to the projection,
        without making it."""
        offset = np.atleast_2d(np.asarray(position_in_world, dtype=float)) - np.asarray(self.center)
        return np.maximum(np.sqrt(np.einsum("ij,ij->i", offset, offset)) - self.radius, 0.0)


def out_of_reach_intervals(t: FloatArray, outside: NDArray[np.bool_]) -> list[tuple[float, float]]:
    """Turn a per-sample "out of reach" mask into closed time intervals ``[(t_start, t_end)]``.

    Args:
        t: Sample times [s], increasing.
        outside: Whether the reference is out of reach at each sample.

    Returns:
        The maximal runs of ``True`` samples, as ``(first time, last time)`` pairs [s].
    """
    mask = np.asarray(outside, dtype=bool)
    if not mask.any():
        return []
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [(float(t[s]), float(t[e])) for s, e in zip(starts, ends, strict=True)]
