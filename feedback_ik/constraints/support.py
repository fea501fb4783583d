"""Static balance: the centre of mass kept over the support polygon of the feet in contact."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..checks import check_real, real_array
from ..exceptions import InvalidParameterError
from .base import BoundConstraint, Constraint, FloatArray

if TYPE_CHECKING:
    from ..robot import Robot


def convex_hull(points: FloatArray) -> FloatArray:
    """The convex hull of 2-D points, counter-clockwise, without collinear points (Andrew's
    monotone chain); fewer than three points when they are collinear."""
    ordered = sorted({(float(x), float(y)) for x, y in points})

    def turn(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    upper: list[tuple[float, float]] = []
    for point in ordered:
        while len(lower) >= 2 and turn(lower[-2], lower[-1], point) <= 0.0:
            lower.pop()
        lower.append(point)
    for point in reversed(ordered):
        while len(upper) >= 2 and turn(upper[-2], upper[-1], point) <= 0.0:
            upper.pop()
        upper.append(point)
    return np.array(lower[:-1] + upper[:-1])


class CenterOfMassInSupport(Constraint):
    """The centre of mass's ground projection stays inside the support polygon, the convex hull
    of the contact points of the feet, shrunk by ``margin`` (static balance, as placo's support
    polygon constraint).

    The contact points are fixed in their foot frames (a sole's corners); each step takes the
    feet where they are. For each edge of the hull, with ``n`` its outward normal in the ground
    plane and ``h`` its offset (``n . x <= h`` inside), the row on the centre of mass ``c`` and
    its Jacobian ``J_c`` is ``-n^T J_c,xy dq >= n^T c_xy - (h - margin)``: linear in the step.

    Args:
        contacts: For each foot frame in contact, its contact points in that frame, ``(k, 3)``
            [m]; or a sequence of frames, each touching at its origin.
        margin: How far inside the polygon the centre of mass stays [m].
        sole: With ``contacts`` a sequence of frames: a rectangle ``(length, width)`` [m]
            centred on each frame's origin in its x-y plane, instead of the origin alone.

    Raises:
        InvalidParameterError: for fewer than one frame, a point that is not finite, a
            negative margin, or a sole that is not two positive lengths.
        FrameNotFoundError: for a frame the robot lacks (at :meth:`bind`).
    """

    def __init__(
        self,
        contacts: Mapping[str, ArrayLike] | Sequence[str],
        margin: float = 0.01,
        sole: tuple[float, float] | None = None,
    ) -> None:
        if isinstance(contacts, str) or not isinstance(contacts, Mapping | Sequence) or not contacts:
            raise InvalidParameterError(
                f"CenterOfMassInSupport contacts are foot frames (with their contact points), got {contacts!r:.80}"
            )
        if isinstance(contacts, Mapping):
            if sole is not None:
                raise InvalidParameterError(
                    "CenterOfMassInSupport: sole= applies to a sequence of frames, not to points"
                )
            points = {
                str(frame): real_array(given, f"contact points of {frame!r}").reshape(-1, 3)
                for frame, given in contacts.items()
            }
        else:
            if sole is None:
                corners = np.zeros((1, 3))
            else:
                length, width = (
                    check_real(value, "CenterOfMassInSupport sole", positive=True) for value in tuple(sole)[:2]
                )
                corners = np.array([[sx * length / 2, sy * width / 2, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
            points = {str(frame): corners for frame in contacts}
        self.contacts = points
        self.margin = check_real(margin, "CenterOfMassInSupport margin", nonnegative=True)

    def __repr__(self) -> str:
        return f"CenterOfMassInSupport({list(self.contacts)}, margin={self.margin})"

    def bind(self, robot: Robot, dt: float) -> BoundConstraint:
        frames = {robot.frame_id(frame): points for frame, points in self.contacts.items()}
        return _BoundSupport(robot, frames, self.margin)


class _BoundSupport(BoundConstraint):
    """:class:`CenterOfMassInSupport` with its own Pinocchio data."""

    def __init__(self, robot: Robot, frames: dict[int, FloatArray], margin: float) -> None:
        self.model, self.data = robot.model, robot.model.createData()
        self.frames, self.margin = frames, margin

    def polygon(self, q: FloatArray) -> FloatArray:
        """The support polygon's corners at ``q``, counter-clockwise in the ground plane [m]."""
        pin.framesForwardKinematics(self.model, self.data, q)
        points = [self.data.oMf[frame].act(point)[:2] for frame, corners in self.frames.items() for point in corners]
        return convex_hull(np.array(points))

    def rows(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray] | None:
        hull = self.polygon(q)
        if len(hull) < 3:
            return None  # a line or a point supports nothing: no polygon to stay in
        jacobian = pin.jacobianCenterOfMass(self.model, self.data, q)[:2]
        centre = self.data.com[0][:2]
        edges = np.roll(hull, -1, axis=0) - hull
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward for a counter-clockwise hull
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        offsets = np.einsum("ij,ij->i", normals, hull)
        return -normals @ jacobian, normals @ centre - (offsets - self.margin)
