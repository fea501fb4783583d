"""World obstacles: shapes placed in the world frame, static or moving.

A :class:`Scene` holds named obstacles. Each is a coal shape (the collision library Pinocchio
uses) and a placement ``transform_obstacle_to_world``, constant or a function of time:

    scene = Scene()
    scene.add_box("table", size=(1.0, 0.6, 0.05), position=(0.5, 0.0, -0.025))
    scene.add_sphere("ball", radius=0.05, position=lambda t: (0.6, 0.5 - 0.5 * t, 0.4))

The shapes are spheres, boxes, capsules and cylinders (along their z axis), meshes (from a
file, through assimp, as their convex hull) and half-spaces ``{x : n . x <= offset}`` (a
floor or a table top that never ends). A scene can also be read from a TOML file
(:func:`load_scene`):

    [[obstacle]]
    name = "box"
    shape = "box"          # sphere, box, capsule, cylinder, mesh, halfspace
    size = [0.1, 0.1, 0.1] # [m]; sphere: radius; capsule, cylinder: radius and length
    position = [0.5, 0.0, 0.4]
    quaternion = [0, 0, 0, 1]   # optional, scalar last

:class:`~feedback_ik.collision.CollisionAvoidance` keeps a robot away from them, and the
viewer draws them.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin
import tomllib
from numpy.typing import ArrayLike, NDArray

from .checks import check_pose, check_real, real_array, unit_quaternion
from .exceptions import FeedbackIKWarning, InvalidParameterError, ShapeMismatchError
from .files import check_input_file
from .native import one_line

FloatArray = NDArray[np.float64]

#: The shapes an obstacle can have.
SHAPES = ("sphere", "box", "capsule", "cylinder", "mesh", "halfspace")

#: Step of the central difference that gives a moving obstacle's velocity [s].
VELOCITY_STEP = 1e-6

PlacementLike = pin.SE3 | ArrayLike | Callable[[float], Any]


@dataclass(frozen=True)
class Obstacle:
    """One obstacle.

    Attributes:
        name: Its name, unique in its scene.
        shape: One of :data:`SHAPES`.
        geometry: The coal shape, in the obstacle's own frame.
        dimensions: What sized it [m]: the radius, the box's sides, radius and length, or for
            a half-space its normal and offset; for a mesh its scale.
        placement: ``transform_obstacle_to_world`` as a constant, or ``None`` when it moves.
        motion: For a moving obstacle, ``t [s] -> transform_obstacle_to_world``.
        mesh_path: The mesh file of a mesh obstacle.
        color: An ``0xRRGGBB`` colour for the viewer.
    """

    name: str
    shape: str
    geometry: coal.CollisionGeometry
    dimensions: tuple[float, ...]
    placement: pin.SE3 | None
    motion: Callable[[float], pin.SE3] | None = None
    mesh_path: str | None = None
    color: int = 0xE0A030

    @property
    def moving(self) -> bool:
        """Whether the obstacle moves."""
        return self.motion is not None

    def transform_obstacle_to_world(self, t: float = 0.0) -> pin.SE3:
        """The obstacle's placement at time ``t`` [s]."""
        if self.motion is None:
            assert self.placement is not None
            return self.placement
        return self.motion(t)

    def velocity_at(self, point_in_world: FloatArray, t: float) -> FloatArray:
        """The world velocity [m/s] of the obstacle's material point at ``point_in_world`` and
        time ``t``: zero for a static obstacle, else by a central difference of its motion."""
        if self.motion is None:
            return np.zeros(3)
        h = VELOCITY_STEP
        now = self.motion(t)
        local = now.actInv(np.asarray(point_in_world, dtype=float))
        before, after = max(t - h, 0.0), t + h
        return (self.motion(after).act(local) - self.motion(before).act(local)) / (after - before)


class Scene:
    """Named obstacles in the world frame (see the module docstring)."""

    def __init__(self) -> None:
        self._obstacles: dict[str, Obstacle] = {}

    def __iter__(self) -> Iterator[Obstacle]:
        return iter(self._obstacles.values())

    def __len__(self) -> int:
        return len(self._obstacles)

    def __getitem__(self, name: str) -> Obstacle:
        try:
            return self._obstacles[name]
        except KeyError:
            raise InvalidParameterError(
                f"the scene has no obstacle {name!r}; it has {', '.join(self._obstacles) or 'none'}"
            ) from None

    def __repr__(self) -> str:
        listed = ", ".join(f"{o.name} ({o.shape}{', moving' if o.moving else ''})" for o in self)
        return f"Scene({listed or 'empty'})"

    def copy(self) -> Scene:
        """A scene of the same obstacles (they are immutable), which later additions to this
        one do not change."""
        copied = Scene()
        copied._obstacles = dict(self._obstacles)
        return copied

    @property
    def moving(self) -> bool:
        """Whether any obstacle moves."""
        return any(obstacle.moving for obstacle in self)

    def add_sphere(self, name: str, radius: float, position: PlacementLike, color: int = 0xE0A030) -> Obstacle:
        """A sphere of ``radius`` [m] centred at ``position`` (a point [m], a pose, or a function of time)."""
        radius = _length(radius, f"sphere {name!r} radius")
        return self._add(name, "sphere", coal.Sphere(radius), (radius,), position, color)

    def add_box(
        self,
        name: str,
        size: ArrayLike,
        position: PlacementLike,
        quaternion: ArrayLike | None = None,
        color: int = 0xE0A030,
    ) -> Obstacle:
        """A box of sides ``size = (x, y, z)`` [m], centred at ``position`` (rotated by
        ``quaternion``, scalar last, if given)."""
        sides = real_array(size, f"box {name!r} size", shape=(3,))
        if not (sides > 0.0).all():
            raise InvalidParameterError(f"box {name!r} size must be three positive lengths [m], got {sides.tolist()}")
        geometry = coal.Box(float(sides[0]), float(sides[1]), float(sides[2]))
        return self._add(name, "box", geometry, tuple(sides.tolist()), position, color, quaternion)

    def add_capsule(
        self,
        name: str,
        radius: float,
        length: float,
        position: PlacementLike,
        quaternion: ArrayLike | None = None,
        color: int = 0xE0A030,
    ) -> Obstacle:
        """A capsule: a segment of ``length`` [m] along its z axis, swept by a sphere of ``radius`` [m]."""
        return self._add_round(name, "capsule", radius, length, position, quaternion, color)

    def add_cylinder(
        self,
        name: str,
        radius: float,
        length: float,
        position: PlacementLike,
        quaternion: ArrayLike | None = None,
        color: int = 0xE0A030,
    ) -> Obstacle:
        """A cylinder of ``radius`` and ``length`` [m] along its z axis."""
        return self._add_round(name, "cylinder", radius, length, position, quaternion, color)

    def _add_round(
        self,
        name: str,
        shape: str,
        radius: float,
        length: float,
        position: PlacementLike,
        quaternion: ArrayLike | None,
        color: int,
    ) -> Obstacle:
        radius = _length(radius, f"{shape} {name!r} radius")
        length = _length(length, f"{shape} {name!r} length")
        geometry = coal.Capsule(radius, length) if shape == "capsule" else coal.Cylinder(radius, length)
        return self._add(name, shape, geometry, (radius, length), position, color, quaternion)

    def add_mesh(
        self,
        name: str,
        path: str | Path,
        position: PlacementLike,
        quaternion: ArrayLike | None = None,
        scale: float = 1.0,
        color: int = 0xE0A030,
    ) -> Obstacle:
        """A mesh file (any format assimp reads), kept as its convex hull: distances to it are
        then never more than to the mesh itself, so a margin kept from the hull is kept from
        the mesh."""
        file = Path(path).expanduser()
        if not file.is_file():
            raise InvalidParameterError(f"mesh obstacle {name!r}: no such file {str(file)!r}")
        scale = _length(scale, f"mesh {name!r} scale")
        try:
            mesh = coal.MeshLoader().load(str(file), np.full(3, scale))
        except (RuntimeError, ValueError) as error:
            raise InvalidParameterError(
                f"mesh obstacle {name!r}: assimp cannot read {str(file)!r}: {one_line(error)}"
            ) from error
        if mesh.num_tris == 0:
            raise InvalidParameterError(f"mesh obstacle {name!r}: {str(file)!r} has no triangles")
        hull = convex_hull(mesh, f"mesh obstacle {name!r} ({str(file)!r})")
        return self._add(name, "mesh", hull, (scale,), position, color, quaternion, mesh_path=str(file))

    def add_halfspace(self, name: str, normal: ArrayLike, offset: float = 0.0, color: int = 0x909090) -> Obstacle:
        """The half-space ``{x : normal . x <= offset}`` of the world, for a floor or a table top:
        ``add_halfspace("floor", (0, 0, 1), 0.0)`` is everything below ``z = 0``."""
        n = real_array(normal, f"half-space {name!r} normal", shape=(3,))
        length = float(np.linalg.norm(n))
        if length < 1e-9:
            raise InvalidParameterError(f"half-space {name!r} normal must be a non-zero vector, got {n.tolist()}")
        offset = check_real(offset, f"half-space {name!r} offset", expected="a distance [m]")
        n = n / length
        geometry = coal.Halfspace(n, float(offset) / length)
        return self._add(name, "halfspace", geometry, (*n.tolist(), float(offset) / length), pin.SE3.Identity(), color)

    def _add(
        self,
        name: str,
        shape: str,
        geometry: coal.CollisionGeometry,
        dimensions: tuple[float, ...],
        position: PlacementLike,
        color: int,
        quaternion: ArrayLike | None = None,
        mesh_path: str | None = None,
    ) -> Obstacle:
        if not isinstance(name, str) or not name:
            raise InvalidParameterError(f"an obstacle needs a non-empty name, got {name!r}")
        if name in self._obstacles:
            raise InvalidParameterError(f"the scene already has an obstacle named {name!r}")
        if isinstance(color, bool) or not isinstance(color, int) or not 0 <= color <= 0xFFFFFF:
            raise InvalidParameterError(f"obstacle {name!r} color must be an integer 0xRRGGBB, got {color!r}")
        rotation = _rotation(quaternion, name)
        if quaternion is not None and (isinstance(position, pin.SE3) or np.shape(position) == (4, 4)):
            raise InvalidParameterError(
                f"obstacle {name!r} is given a pose and a quaternion; give the rotation in one of them"
            )
        placement, motion = None, None
        if callable(position) and not isinstance(position, pin.SE3):
            motion = _motion(position, rotation, name)
            motion(0.0)  # a bad function fails here, with the obstacle's name
        else:
            placement = _placement(position, rotation, name)
        obstacle = Obstacle(name, shape, geometry, dimensions, placement, motion, mesh_path, color)
        self._obstacles[name] = obstacle
        return obstacle


#: The largest scene file read [bytes].
SCENE_FILE_BYTES = 16 * 2**20

#: A mesh whose vertices span less than this share of its largest extent along a direction is
#: flat along it (a plate, a single triangle, a line, a point): qhull cannot make a hull of it.
FLAT_SHARE = 1e-6
#: How far a flat mesh's hull is grown on each side of its flat directions [m].
FLAT_THICKNESS = 1e-3


def convex_hull(mesh: coal.BVHModelBase, what: str = "a mesh") -> coal.ConvexBase:
    """The convex hull of a mesh's vertices, by qhull, as a coal convex body.

    coal's own ``BVHModel.buildConvexRepresentation`` was found to give hulls whose GJK
    distances exceed the mesh's own distance by up to 6 cm on Talos's links (a hull contains
    its mesh, so its distance can only be smaller), and to depend on the previous query; the
    hull built from the points by ``ConvexBase.convexHull`` agrees with the mesh.
    ``tests/test_collision.py`` checks that hull distances never exceed mesh distances.

    Every mesh is checked before qhull sees it: qhull crashes the process on a flat set of
    points. A mesh flat along some direction (:data:`FLAT_SHARE`) gets the hull of its
    vertices moved by :data:`FLAT_THICKNESS` both ways along it, which still contains the mesh
    (so a margin kept from it is kept from the mesh), with a warning naming it.

    Raises:
        InvalidParameterError: for a mesh with no vertices or a non-finite one, naming ``what``.
    """
    points = np.asarray(mesh.vertices(), dtype=float).reshape(-1, 3)
    if points.shape[0] == 0:
        raise InvalidParameterError(f"{what} has no vertices: it has no convex hull")
    if not np.isfinite(points).all():
        raise InvalidParameterError(f"{what} has a non-finite vertex: it has no convex hull")
    points = _with_volume(points, what)
    return coal.ConvexBase.convexHull([point for point in points], False, "")


def _with_volume(points: FloatArray, what: str) -> FloatArray:
    """``points`` themselves where they span a volume, else with copies moved by
    :data:`FLAT_THICKNESS` along each flat direction (principal axes of the points)."""
    spread = points - points.mean(axis=0)
    axes = np.linalg.svd(spread.T @ spread)[2]  # rows: the principal directions, three whatever the points
    extents = np.ptp(spread @ axes.T, axis=0)
    flat = extents <= FLAT_SHARE * float(extents.max())
    if not flat.any() and points.shape[0] >= 4:
        return points
    for axis in axes[flat]:
        points = np.vstack([points - FLAT_THICKNESS * axis, points + FLAT_THICKNESS * axis])
    kind = {1: "a plane", 2: "a line", 3: "a point"}[int(flat.sum())]
    warnings.warn(
        FeedbackIKWarning(
            f"{what} is flat (its vertices lie on {kind}): its convex hull is grown by {1e3 * FLAT_THICKNESS:g} mm "
            "on each side, which still contains it"
        ),
        stacklevel=3,
    )
    return points


def _length(value: Any, what: str) -> float:
    return check_real(value, what, positive=True, expected="a positive length [m]")


def _rotation(quaternion: ArrayLike | None, name: str) -> FloatArray:
    if quaternion is None:
        return np.eye(3)
    q = unit_quaternion(quaternion, f"obstacle {name!r}")
    return pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()


def _placement(position: Any, rotation: FloatArray, name: str) -> pin.SE3:
    if isinstance(position, pin.SE3):
        return check_pose(position, f"obstacle {name!r} pose")
    array = np.asarray(position, dtype=object)
    if array.shape == (4, 4):
        return check_pose(pin.SE3(real_array(position, f"obstacle {name!r} pose", shape=(4, 4))), f"obstacle {name!r}")
    point = real_array(position, f"obstacle {name!r} position", shape=(3,))
    return pin.SE3(rotation, point)


def _motion(function: Callable[[float], Any], rotation: FloatArray, name: str) -> Callable[[float], pin.SE3]:
    def motion(t: float) -> pin.SE3:
        try:
            value = function(float(t))
        except Exception as error:  # the user's function: name the obstacle and the time
            raise InvalidParameterError(f"the motion of obstacle {name!r} failed at t = {t:.6g} s: {error}") from error
        try:
            return _placement(value, rotation, name)
        except (InvalidParameterError, ShapeMismatchError) as error:
            raise type(error)(f"at t = {t:.6g} s: {error}") from error

    return motion


def load_scene(path: str | Path) -> Scene:
    """Read a scene from a TOML file of ``[[obstacle]]`` tables (see the module docstring).

    Raises:
        InvalidParameterError: for a missing or unreadable file, an unknown shape or key, or
            a bad value; the message names the obstacle.
    """
    file = check_input_file(Path(path).expanduser(), "scene file", SCENE_FILE_BYTES)
    try:
        raw = tomllib.loads(file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise InvalidParameterError(f"cannot read scene file {str(file)!r}: {error}") from error
    entries = raw.get("obstacle", [])
    if not isinstance(entries, list) or not all(isinstance(entry, dict) for entry in entries):
        raise InvalidParameterError(f"scene file {str(file)!r}: expected [[obstacle]] tables")
    scene = Scene()
    for index, entry in enumerate(entries):
        name = entry.get("name", f"obstacle{index}")
        where = f"scene file {str(file)!r}, obstacle {name!r}"
        shape = entry.get("shape")
        allowed = {"name", "shape", "size", "position", "quaternion", "color", "file", "scale", "normal", "offset"}
        unknown = sorted(set(entry) - allowed)
        if unknown:
            raise InvalidParameterError(f"{where}: unknown keys {unknown}; expected some of {sorted(allowed)}")
        if shape not in SHAPES:
            raise InvalidParameterError(f"{where}: shape is {shape!r}; expected one of {', '.join(SHAPES)}")
        unused = sorted(set(entry) - _SHAPE_KEYS[shape])
        if unused:
            raise InvalidParameterError(f"{where}: a {shape} takes no {', '.join(unused)}")
        color = entry.get("color", 0x909090 if shape == "halfspace" else 0xE0A030)
        try:
            if shape == "halfspace":
                scene.add_halfspace(name, entry.get("normal", (0.0, 0.0, 1.0)), entry.get("offset", 0.0), color)
                continue
            position, quaternion = entry.get("position", (0.0, 0.0, 0.0)), entry.get("quaternion")
            size = entry.get("size")
            if shape == "mesh":
                mesh = Path(str(entry.get("file", "")))
                mesh = mesh if mesh.is_absolute() else file.parent / mesh
                scene.add_mesh(name, mesh, position, quaternion, entry.get("scale", 1.0), color)
            elif shape == "sphere":
                scene.add_sphere(name, _one(size, where), position, color)
            elif shape == "box":
                scene.add_box(name, size, position, quaternion, color)
            else:
                radius, length = _two(size, where)
                adder = scene.add_capsule if shape == "capsule" else scene.add_cylinder
                adder(name, radius, length, position, quaternion, color)
        except (InvalidParameterError, ShapeMismatchError) as error:
            raise type(error)(f"{where}: {error}") from error
    return scene


_PLACED = {"name", "shape", "position", "quaternion", "color"}
#: The keys each shape of a scene file takes.
_SHAPE_KEYS = {
    "sphere": {"name", "shape", "size", "position", "color"},
    "box": _PLACED | {"size"},
    "capsule": _PLACED | {"size"},
    "cylinder": _PLACED | {"size"},
    "mesh": _PLACED | {"file", "scale"},
    "halfspace": {"name", "shape", "normal", "offset", "color"},
}


def _one(size: Any, where: str) -> Any:
    if isinstance(size, list):
        if len(size) != 1:
            raise InvalidParameterError(f"{where}: a sphere's size is its radius, got {size!r}")
        return size[0]
    return size


def _two(size: Any, where: str) -> tuple[Any, Any]:
    if not isinstance(size, list) or len(size) != 2:
        raise InvalidParameterError(f"{where}: size must be [radius, length] [m], got {size!r}")
    return size[0], size[1]
