"""Collision avoidance: a hard constraint above every task of the stack.

**Geometry.** :class:`CollisionModel` takes the robot's ``<collision>`` bodies (Pinocchio's
COLLISION geometry model), replaces each mesh by its convex hull, and adds the obstacles of a
:class:`~feedback_ik.scene.Scene`. The distance between two convex bodies is then one GJK
call in coal, the collision library Pinocchio uses. A hull contains its mesh, so a distance
between hulls is never more than between the meshes: a margin kept between the hulls is kept
between the meshes.

**Pairs.** Every robot body is paired with every obstacle. Pairs of robot bodies are checked
for self-collision, less those left out: the ``<disable_collisions>`` pairs of the robot's
SRDF (``Robot.collision_srdf``: a stock robot's descriptor names it); without an SRDF, the
bodies of adjacent links (one joint apart); and in every case the pairs of one rigid body and
those already in contact at the home configuration, which no motion could separate safely.
:attr:`CollisionModel.notes` says what was left out and why.

**The constraint** (Faverjon and Tournassoud's velocity damper). For a pair at distance
``d`` with witness points ``p_1`` and ``p_2`` and unit normal ``n`` from body 1 to body 2,

    d_dot = n^T (v_2(p_2) - v_1(p_1)),     v_i(p) = J_p,i dq + v_obstacle,            (C1)

where ``J_p = J_v - [p - o_j]_x J_w`` is the world-aligned Jacobian of the point ``p`` of the
body on joint ``j`` (origin ``o_j``), and an obstacle's point has its own velocity. Each pair
closer than the influence distance ``d_i`` becomes the row

    n^T (J_p,2 - J_p,1) dq >= -xi (d - d_s) / (d_i - d_s) - n^T v_obstacle,            (C2)

with ``d_s`` the safety distance and ``xi`` the approach speed [m/s] allowed at ``d_i``. Over
one step ``dt`` it lets ``d - d_s`` shrink by at most the factor ``1 - xi dt / (d_i - d_s)``:
it never crosses zero (to second order in the step). The stepper (:mod:`feedback_ik.stepper`)
holds the rows that the tasks' step would break as equalities, with the tasks solved in
what they leave free, so a task gives way and is never projected through an obstacle. In
free space (no pair within ``d_i``) there is no row, and the step is the step without the
constraint: the compiled stage takes it, and nothing scales it.
"""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .checks import check_instance, check_real
from .exceptions import InvalidParameterError, URDFError
from .robot import Robot
from .scene import Obstacle, Scene, convex_hull

FloatArray = NDArray[np.float64]

#: Halvings of a step that would cross the margin before it is not taken at all.
BACKTRACKS = 8
#: Round-off allowed below the margin by :meth:`CollisionConstraint.safe_fraction` [m].
SAFE_TOLERANCE = 1e-9

#: coal's GJK (and EPA, for overlaps) stop when the distance is this accurate [m]; coal's
#: default, 1e-6, leaves a distance rate by finite differences noisy.
GJK_TOLERANCE = 1e-9

#: Pairs closer than this at the home configuration are in contact there [m].
CONTACT_AT_HOME = 1e-4


@dataclass(frozen=True)
class CollisionPair:
    """Two bodies whose distance is checked.

    Attributes:
        first: The robot body's geometry name.
        second: The other body: a robot geometry, or an obstacle's name.
        obstacle: The obstacle, for a pair with the world; ``None`` for a self pair.
    """

    first: str
    second: str
    obstacle: Obstacle | None = None


class CollisionModel:
    """The robot's collision bodies and the scene's obstacles, with the pairs to check.

    Args:
        robot: The robot.
        scene: World obstacles, or ``None``.
        self_collisions: Whether pairs of robot bodies are checked.
        srdf: An SRDF of disabled pairs; by default the robot's ``collision_srdf``.

    Attributes:
        pairs: The pairs checked, in the order of :meth:`distances`.
        notes: What the pair selection left out, and why.

    Raises:
        URDFError: if the robot has no collision geometry or an SRDF cannot be read.
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene | None = None,
        *,
        self_collisions: bool = True,
        srdf: str | Path | None = None,
    ) -> None:
        check_instance(robot, Robot, "CollisionModel robot")
        if scene is not None:
            check_instance(scene, Scene, "CollisionModel scene")
        self.robot = robot
        self.scene = scene.copy() if scene is not None else Scene()  # what is avoided, later additions aside
        model = robot.model
        geometry = robot.collision_model()
        if geometry.ngeoms == 0:
            raise URDFError(f"robot {robot.name!r} has no <collision> geometry: there is nothing to keep apart")
        for body in geometry.geometryObjects:
            if isinstance(body.geometry, coal.BVHModelBase):
                body.geometry = convex_hull(body.geometry)
        self.robot_bodies = geometry.ngeoms
        self.obstacles = list(self.scene)
        for obstacle in self.obstacles:
            placement = obstacle.transform_obstacle_to_world(0.0)
            body = pin.GeometryObject(obstacle.name, 0, 0, placement, obstacle.geometry)
            geometry.addGeometryObject(body)
        self.geometry = geometry
        notes: list[str] = []
        pairs: list[tuple[int, int]] = []
        if self_collisions:
            pairs = self._self_pairs(srdf if srdf is not None else robot.collision_srdf, notes)
        fixed = [i for i in range(self.robot_bodies) if geometry.geometryObjects[i].parentJoint == 0]
        for index in range(self.robot_bodies):
            for obstacle_index, obstacle in enumerate(self.obstacles):
                if index in fixed and not obstacle.moving:
                    continue  # neither moves: nothing to keep apart
                pairs.append((index, self.robot_bodies + obstacle_index))
        if fixed and any(not obstacle.moving for obstacle in self.obstacles):
            names = ", ".join(geometry.geometryObjects[i].name for i in fixed)
            notes.append(f"the fixed base's bodies ({names}) are not paired with the static obstacles")
        for first, second in pairs:
            geometry.addCollisionPair(pin.CollisionPair(first, second))
        self.notes = tuple(notes)
        self.data = model.createData()
        self.geometry_data = pin.GeometryData(geometry)
        for request in self.geometry_data.distanceRequests:
            request.gjk_tolerance = GJK_TOLERANCE
            request.epa_tolerance = GJK_TOLERANCE
            request.enable_signed_distance = True  # an overlap has its (negative) depth, by EPA
        names = [body.name for body in geometry.geometryObjects]
        self.pairs = tuple(
            CollisionPair(
                names[pair.first],
                names[pair.second],
                self.obstacles[pair.second - self.robot_bodies] if pair.second >= self.robot_bodies else None,
            )
            for pair in geometry.collisionPairs
        )
        self._moving = [
            (self.robot_bodies + i, obstacle) for i, obstacle in enumerate(self.obstacles) if obstacle.moving
        ]
        # The broad phase of update(within=...): each body's bounding sphere about its origin.
        radius = np.array([_bounding_radius(body.geometry) for body in geometry.geometryObjects])
        self._first = np.array([pair.first for pair in geometry.collisionPairs], dtype=int)
        self._second = np.array([pair.second for pair in geometry.collisionPairs], dtype=int)
        self._reach = radius[self._first] + radius[self._second]

    def __repr__(self) -> str:
        world = sum(pair.obstacle is not None for pair in self.pairs)
        return (
            f"CollisionModel(robot={self.robot.name!r}, bodies={self.robot_bodies}, obstacles={len(self.obstacles)}, "
            f"pairs={len(self.pairs)} ({len(self.pairs) - world} self, {world} world))"
        )

    def _self_pairs(self, srdf: str | Path | None, notes: list[str]) -> list[tuple[int, int]]:
        """The self pairs (geometry indices), with the notes of what was left out."""
        model, geometry = self.robot.model, self.geometry
        bodies = range(self.robot_bodies)
        joint_of = [geometry.geometryObjects[i].parentJoint for i in bodies]
        candidates = [(a, b) for a, b in itertools.combinations(bodies, 2) if joint_of[a] != joint_of[b]]
        same = self.robot_bodies * (self.robot_bodies - 1) // 2 - len(candidates)
        if same:
            notes.append(f"{same} pairs of bodies on one rigid link left out (they cannot move apart)")
        if srdf is not None:
            disabled = _srdf_disabled_links(Path(srdf))
            links = [model.frames[geometry.geometryObjects[i].parentFrame].name for i in bodies]
            kept = [(a, b) for a, b in candidates if frozenset((links[a], links[b])) not in disabled]
            notes.append(f"{len(candidates) - len(kept)} pairs left out by the SRDF {Path(srdf).name}")
        else:
            parents = model.parents

            def adjacent(a: int, b: int) -> bool:
                ja, jb = joint_of[a], joint_of[b]
                return parents[ja] == jb or parents[jb] == ja

            kept = [(a, b) for a, b in candidates if not adjacent(a, b)]
            notes.append(f"{len(candidates) - len(kept)} pairs of adjacent links left out (no SRDF)")
        # Pairs in contact at home: no step could take them apart within the margin.
        data, geometry_data = self.robot.model.createData(), pin.GeometryData(geometry)
        pin.updateGeometryPlacements(model, data, geometry, geometry_data, self.robot.home)
        touching = []
        for a, b in kept:
            request, result = coal.DistanceRequest(), coal.DistanceResult()
            distance = coal.distance(
                geometry.geometryObjects[a].geometry,
                _transform(geometry_data.oMg[a]),
                geometry.geometryObjects[b].geometry,
                _transform(geometry_data.oMg[b]),
                request,
                result,
            )
            if distance < CONTACT_AT_HOME:
                touching.append((a, b))
        if touching:
            listed = ", ".join(
                f"{geometry.geometryObjects[a].name}-{geometry.geometryObjects[b].name}" for a, b in touching[:6]
            )
            more = f" and {len(touching) - 6} more" if len(touching) > 6 else ""
            notes.append(f"{len(touching)} pairs in contact at home left out: {listed}{more}")
        return [pair for pair in kept if pair not in set(touching)]

    def update(self, q: FloatArray, t: float = 0.0, within: float | None = None) -> FloatArray:
        """Place every body at configuration ``q`` and time ``t`` [s] and compute the distance
        of every pair [m] (negative when they overlap), in the order of :attr:`pairs`.

        Args:
            q: The configuration.
            t: The time, for moving obstacles [s].
            within: Compute exactly only the pairs that may be closer than this [m]: each body
                has a bounding sphere about its origin, and a pair whose spheres are farther
                apart than ``within`` gets that sphere distance, a lower bound, instead (most
                pairs of a humanoid are far apart). ``None`` computes every pair exactly.
        """
        geometry, geometry_data = self.geometry, self.geometry_data
        self._place(q, t)
        if within is None or not self.pairs:
            pin.computeDistances(geometry, geometry_data)
            return np.array([result.min_distance for result in geometry_data.distanceResults])
        distances = self._lower_bounds()
        compute = pin.computeDistance
        for index in np.flatnonzero(distances < within).tolist():
            distances[index] = compute(geometry, geometry_data, index).min_distance
        return distances

    def _place(self, q: FloatArray, t: float) -> None:
        """Place every body at configuration ``q`` and every obstacle at time ``t`` [s]."""
        pin.updateGeometryPlacements(self.robot.model, self.data, self.geometry, self.geometry_data, q)
        for index, obstacle in self._moving:
            self.geometry_data.oMg[index] = obstacle.transform_obstacle_to_world(t)

    def _lower_bounds(self) -> FloatArray:
        """Each pair's bounding-sphere distance at the placements of the last update [m], a
        lower bound of its distance (``-inf`` for a half-space)."""
        origins = np.array([placement.translation for placement in self.geometry_data.oMg])
        apart = np.linalg.norm(origins[self._first] - origins[self._second], axis=1) - self._reach
        return np.where(np.isfinite(apart), apart, -np.inf)

    def smallest(self, q: FloatArray, t: float, offsets: Sequence[FloatArray]) -> list[tuple[float, int]]:
        """For each array of per-pair ``offsets``, the exact smallest ``d - offset`` over the
        pairs at ``q`` and ``t`` [m] and its pair, computing exact distances only in the order
        of their lower bounds until the next bound cannot beat the best (branch and bound:
        one or two GJK calls, most often, where :meth:`update` makes one per pair)."""
        geometry, geometry_data = self.geometry, self.geometry_data
        self._place(q, t)
        bounds = self._lower_bounds()
        exact: dict[int, float] = {}
        found = []
        for offset in offsets:
            shifted = bounds - offset
            best, best_index = np.inf, -1
            for index in np.argsort(shifted, kind="stable").tolist():
                if shifted[index] >= best:
                    break
                if index not in exact:
                    exact[index] = pin.computeDistance(geometry, geometry_data, index).min_distance
                value = exact[index] - offset[index]
                if value < best:
                    best, best_index = value, index
            found.append((float(best), best_index))
        return found

    def min_distance(self, q: FloatArray, t: float = 0.0) -> float:
        """The smallest distance over the pairs at ``q`` and ``t`` [m]; ``inf`` with no pair."""
        return self.smallest(q, t, [np.zeros(len(self.pairs))])[0][0]

    def closest_pair(self, q: FloatArray, t: float = 0.0) -> tuple[CollisionPair, float] | None:
        """The closest pair at ``q`` and ``t`` and its distance [m], or ``None`` with no pair."""
        distance, index = self.smallest(q, t, [np.zeros(len(self.pairs))])[0]
        return None if index < 0 else (self.pairs[index], distance)

    def normal_row(self, geometry_index: int, point_in_world: FloatArray, normal: FloatArray) -> FloatArray:
        """``n^T J_p`` of (C1), ``(nv,)``: the velocity along ``normal`` of the point
        ``point_in_world`` of a robot body per joint velocity, after :meth:`update` and
        ``pin.computeJointJacobians``. With ``J_p = J_v - [l]_x J_w`` and ``l = p - o_j``,
        ``n^T J_p = n^T J_v - (n x l)^T J_w``."""
        joint = self.geometry.geometryObjects[geometry_index].parentJoint
        if joint == 0:
            return np.zeros(self.robot.nv)
        model, data = self.robot.model, self.data
        jacobian = pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        lx, ly, lz = (point_in_world - data.oMi[joint].translation).tolist()
        nx, ny, nz = normal.tolist()
        moment = np.array([ny * lz - nz * ly, nz * lx - nx * lz, nx * ly - ny * lx])
        return normal @ jacobian[:3] - moment @ jacobian[3:]


def _bounding_radius(shape: coal.CollisionGeometry) -> float:
    """The radius [m] of a sphere about a shape's origin that holds it (``inf`` for a half-space)."""
    if isinstance(shape, coal.Halfspace | coal.Plane):
        return float("inf")
    if isinstance(shape, coal.Sphere):
        return float(shape.radius)
    if isinstance(shape, coal.Box):
        return float(np.linalg.norm(shape.halfSide))
    if isinstance(shape, coal.Capsule):
        return float(shape.halfLength + shape.radius)
    if isinstance(shape, coal.Cylinder | coal.Cone):
        return float(np.hypot(shape.halfLength, shape.radius))
    if isinstance(shape, coal.ConvexBase):
        points = np.asarray(shape.points(), dtype=float).reshape(-1, 3)
        return float(np.linalg.norm(points, axis=1).max()) + float(shape.getSweptSphereRadius())
    shape.computeLocalAABB()
    return float(np.linalg.norm(shape.aabb_center) + shape.aabb_radius)


def _transform(placement: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(placement.rotation, placement.translation)


def _srdf_disabled_links(path: Path) -> set[frozenset[str]]:
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as error:
        raise URDFError(f"cannot read the SRDF {str(path)!r}: {error}") from error
    return {
        frozenset((element.get("link1", ""), element.get("link2", ""))) for element in root.iter("disable_collisions")
    }


@dataclass(frozen=True)
class CollisionAvoidance:
    """Keep the robot's bodies ``safety_distance`` apart from each other and from the scene's
    obstacles, as a hard constraint above every task (see the module docstring).

    Attributes:
        scene: World obstacles, or ``None`` for self-collisions only.
        safety_distance: ``d_s`` [m], the distance never crossed.
        influence_distance: ``d_i`` [m], ``> d_s``: pairs closer than this are constrained.
        approach_speed: ``xi`` [m/s], the closing speed allowed at ``d_i``, falling linearly to
            zero at ``d_s`` (C2).
        self_collisions: Whether pairs of robot bodies are kept apart too.
        srdf: An SRDF of disabled self pairs; by default the robot's ``collision_srdf``.
        joint_speed: The largest joint speed [rad/s or m/s] of a step taken with the
            constraint on, where the URDF gives no velocity limit (a step is scaled down as a
            whole to the URDF's limits, or to this): (C2) is the distance's first-order term,
            so the step must stay small. A task blocked by an obstacle has a growing error,
            and its law a growing command; without a bound, the step would grow with it.
    """

    scene: Scene | None = None
    safety_distance: float = 0.02
    influence_distance: float = 0.08
    approach_speed: float = 0.5
    self_collisions: bool = True
    srdf: str | Path | None = field(default=None)
    joint_speed: float = 2.0

    def __post_init__(self) -> None:
        safety = check_real(self.safety_distance, "safety_distance", expected="a distance >= 0 [m]")
        if safety < 0.0:
            raise InvalidParameterError(f"safety_distance must be >= 0 [m], got {safety}")
        influence = check_real(self.influence_distance, "influence_distance", positive=True, expected="a distance [m]")
        if influence <= safety:
            raise InvalidParameterError(
                f"influence_distance ({influence} m) must be greater than safety_distance ({safety} m)"
            )
        check_real(self.approach_speed, "approach_speed", positive=True, expected="a speed [m/s]")
        check_real(self.joint_speed, "joint_speed", positive=True, expected="a joint speed [rad/s]")
        if self.scene is not None:
            check_instance(self.scene, Scene, "CollisionAvoidance scene")

    def bind(self, robot: Robot) -> CollisionConstraint:
        """The constraint for one robot, with its own collision model and Pinocchio data."""
        return CollisionConstraint(
            self, CollisionModel(robot, self.scene, self_collisions=self.self_collisions, srdf=self.srdf)
        )


class CollisionConstraint:
    """:class:`CollisionAvoidance` bound to a robot: the rows (C2) at a configuration.

    Attributes:
        settings: The :class:`CollisionAvoidance`.
        model: The :class:`CollisionModel`.
        active: The number of rows of the last :meth:`rows`.
    """

    def __init__(self, settings: CollisionAvoidance, model: CollisionModel) -> None:
        self.settings = settings
        self.model = model
        self.active = 0
        self._closest = 0
        self._distances = np.zeros(0)
        self._cached: tuple[FloatArray, float, FloatArray] | None = None
        # A self pair already inside the margin at home (a humanoid's thighs) may close to half
        # its home distance instead: the start would otherwise break the constraint, and a
        # pair held at its home distance would hold a row active from the first step.
        home = model.update(model.robot.home)
        inside = [
            i for i, pair in enumerate(model.pairs) if pair.obstacle is None and home[i] < settings.safety_distance
        ]
        #: Each pair's margin [m]: ``d_s``, or half the home distance of a self pair inside it.
        self.margins = np.full(len(model.pairs), settings.safety_distance)
        self.margins[inside] = 0.5 * home[inside]
        notes = list(model.notes)
        if inside:
            listed = ", ".join(
                f"{model.pairs[i].first}-{model.pairs[i].second} ({1e3 * home[i]:.1f} mm)" for i in inside[:6]
            )
            more = f" and {len(inside) - 6} more" if len(inside) > 6 else ""
            notes.append(
                f"{len(inside)} self pairs are closer than {settings.safety_distance:g} m at home and keep half their "
                f"home distance: {listed}{more}"
            )
        #: What the pair selection left out, and the margins lowered, and why.
        self.notes = tuple(notes)
        urdf = np.array(model.robot.model.velocityLimit, dtype=float)
        usable = np.isfinite(urdf) & (urdf > 0.0)
        #: The joint speeds a step is scaled to [rad/s or m/s]: the URDF's, or ``joint_speed``.
        self.joint_speeds = np.where(usable, urdf, settings.joint_speed)

    def clearance(self, q: FloatArray, t: float = 0.0) -> tuple[float, float]:
        """The smallest distance over the pairs at ``q`` and ``t`` [m], and the smallest
        ``d - margin``, negative where a pair is inside its margin; ``inf`` with no pair.

        Both are exact, by :meth:`CollisionModel.smallest`."""
        model = self.model
        if not model.pairs:
            return float("inf"), float("inf")
        (nearest, self._closest), (clearance, _) = model.smallest(q, t, [np.zeros(len(model.pairs)), self.margins])
        return nearest, clearance

    def closest_points(self) -> FloatArray:
        """The witness points of the closest pair of the last :meth:`clearance`, ``(2, 3)``
        [m, world]: on the robot's body, then on the other body (NaN with no pair at all)."""
        if not self.model.pairs:
            return np.full((2, 3), np.nan)  # no pair: no closest one
        result = self.model.geometry_data.distanceResults[self._closest]
        return np.array([result.getNearestPoint1(), result.getNearestPoint2()])

    def safe_step(self, q: FloatArray, step: FloatArray, t: float, dt: float) -> FloatArray:
        """The step to take: ``step`` itself unless it ends with a pair below ``min(d, margin)``,
        its distance now or its margin; then the largest of ``step / 2, step / 4, ...``
        (:data:`BACKTRACKS` halvings), or no step, that does not; if none does (an obstacle that
        closes in faster than the arm can leave), the one of them that leaves the most clearance.

        The rows (C2) are the distances' first-order terms. A convex body's distance is a
        minimum over its features, and where the closest feature changes within a step its
        gradient jumps, so a step can cross the margin by a first-order amount (about a
        millimetre at a metre per second and 1 kHz). This check, on the same bodies and
        distances, keeps the margin after every step."""
        if self.active == 0:
            return step
        model = self.model
        floor = np.minimum(self._distances, self.margins) - SAFE_TOLERANCE
        best, best_share = -np.inf, 1.0
        for share in [0.5**k for k in range(BACKTRACKS + 1)] + [0.0]:
            after = model.update(
                pin.integrate(model.robot.model, q, share * step), t + dt, within=self.settings.influence_distance
            )
            worst = float((after - floor).min())
            if worst >= 0.0:
                return share * step
            if worst > best:
                best, best_share = worst, share
        return best_share * step

    def near(self, q: FloatArray, t: float) -> bool:
        """Whether any pair is within ``d_i`` at ``q`` and ``t``: then the step needs the rows.
        The distances are kept for :meth:`rows` at the same ``q`` and ``t``."""
        distances = self.model.update(q, t, within=self.settings.influence_distance)
        self._cached = (q.copy(), t, distances)
        return bool(distances.size) and bool(distances.min() < self.settings.influence_distance)

    def rows(self, q: FloatArray, t: float) -> tuple[FloatArray, FloatArray] | None:
        """The rows ``A dq >= b`` (C2) of the pairs closer than ``d_i`` at ``q`` and time ``t``:
        ``A`` is ``(m, nv)`` and ``b`` [m/s] ``(m,)``; ``None`` when no pair is that close."""
        settings, model = self.settings, self.model
        cached = self._cached
        if cached is not None and cached[1] == t and np.array_equal(cached[0], q):
            distances = cached[2]
        else:
            distances = model.update(q, t, within=settings.influence_distance)
        self._cached = None
        self._distances = distances
        close = np.flatnonzero(distances < settings.influence_distance)
        self.active = int(close.size)
        if not close.size:
            return None
        robot_model = model.robot.model
        pin.computeJointJacobians(robot_model, model.data, q)
        margins = self.margins
        rows = np.empty((close.size, model.robot.nv))
        bounds = np.empty(close.size)
        results, collision_pairs = model.geometry_data.distanceResults, model.geometry.collisionPairs
        for row, index in enumerate(close.tolist()):
            result, pair = results[index], collision_pairs[index]
            first_point, second_point = result.getNearestPoint1(), result.getNearestPoint2()
            normal = np.asarray(result.normal, dtype=float)  # from body 1 to body 2
            norm = float(np.linalg.norm(normal))
            normal = normal / norm if norm > 0.0 else normal
            rows[row] = -model.normal_row(pair.first, first_point, normal)
            obstacle = model.pairs[index].obstacle
            obstacle_rate = 0.0
            if obstacle is None:
                rows[row] += model.normal_row(pair.second, second_point, normal)
            else:
                obstacle_rate = float(normal @ obstacle.velocity_at(second_point, t))
            span = settings.influence_distance - margins[index]
            # An overlap deeper than d_i (or one EPA could not measure, -DBL_MAX) asks for the
            # separation speed of an overlap of d_i, not an unbounded one.
            distance = max(distances[index], -settings.influence_distance)
            bounds[row] = -settings.approach_speed * (distance - margins[index]) / span - obstacle_rate
        return rows, bounds
