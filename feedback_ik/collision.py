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

**Free space over many steps.** A pair's distance falls no faster than its bodies move, and
a body moves no faster than its joints turn it about their axes: for any two configurations
within the limits,

    |d_k(q') - d_k(q)| <= sum_i W_ki |q'_i - q_i|,                                     (C3)

with ``W_ki`` bounded from the chain's lengths (:meth:`CollisionModel.travel_weights` has the
proof). Where every pair is outside ``d_i`` by a slack ``d_k - d_i``, the compiled run takes
steps while ``sum_i W_ki sum_steps |dq_i|`` stays below every slack (one check of a few
flops a step), then the distances are measured again: free space costs one measurement per
many steps, not one per step. (C3) also proves that some pairs never come within their
margin at all (two links of one wrist): :meth:`CollisionModel.proven_lower_bound` searches
their joints' whole ranges by branch and bound, and such a pair holds no row.
"""

from __future__ import annotations

import copy
import heapq
import itertools
import threading
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ._compiled_kinematics import joint_axis
from .checks import check_instance, check_real
from .constraints.base import Constraint
from .exceptions import FeedbackIKWarning, InvalidParameterError, URDFError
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

#: :meth:`CollisionModel.proven_lower_bound` searches pairs moved by at most this many joints,
#: with at most this many distances.
CERTIFY_JOINTS, CERTIFY_EVALUATIONS = 3, 20_000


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
                body.geometry = convex_hull(body.geometry, f"the collision mesh of {body.name!r}")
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
        self._radius = radius
        self._first = np.array([pair.first for pair in geometry.collisionPairs], dtype=int)
        self._second = np.array([pair.second for pair in geometry.collisionPairs], dtype=int)
        self._reach = radius[self._first] + radius[self._second]
        # Pairs of a robot body and a half-space: the sphere's distance to the plane bounds theirs.
        self._planes = [
            (index, self._first[index], geometry.geometryObjects[second].geometry)
            for index, second in enumerate(self._second.tolist())
            if isinstance(geometry.geometryObjects[second].geometry, coal.Halfspace)
        ]

    def fork(self) -> CollisionModel:
        """The same bodies and pairs with Pinocchio and coal data of their own, for measuring
        in parallel with the model's own use (the geometry is shared and only read)."""
        twin = copy.copy(self)
        twin.data = self.robot.model.createData()
        twin.geometry_data = pin.GeometryData(self.geometry)
        for request in twin.geometry_data.distanceRequests:
            request.gjk_tolerance = GJK_TOLERANCE
            request.epa_tolerance = GJK_TOLERANCE
            request.enable_signed_distance = True
        return twin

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
        self.place(q, t)
        if within is None or not self.pairs:
            pin.computeDistances(geometry, geometry_data)
            return np.array([result.min_distance for result in geometry_data.distanceResults])
        distances = self._lower_bounds()
        compute = pin.computeDistance
        for index in np.flatnonzero(distances < within).tolist():
            distances[index] = compute(geometry, geometry_data, index).min_distance
        return distances

    def place(self, q: FloatArray, t: float) -> None:
        """Place every body at configuration ``q`` and every obstacle at time ``t`` [s]."""
        pin.updateGeometryPlacements(self.robot.model, self.data, self.geometry, self.geometry_data, q)
        for index, obstacle in self._moving:
            self.geometry_data.oMg[index] = obstacle.transform_obstacle_to_world(t)

    def exact_distance(self, index: int) -> float:
        """Pair ``index``'s distance at the last :meth:`place` [m], by coal (its witness points
        in ``geometry_data.distanceResults``)."""
        return float(pin.computeDistance(self.geometry, self.geometry_data, index).min_distance)

    def _lower_bounds(self) -> FloatArray:
        """Each pair's bounding-sphere distance at the placements of the last update [m], a
        lower bound of its distance: between the two spheres, or from a body's sphere to a
        half-space's plane."""
        placements = self.geometry_data.oMg
        origins = np.array([placement.translation for placement in placements])
        apart = np.linalg.norm(origins[self._first] - origins[self._second], axis=1) - self._reach
        apart = np.where(np.isfinite(apart), apart, -np.inf)
        for index, body, plane in self._planes:
            # The half-space {x : n.x <= d} in its own frame, placed by (R, t): n_w = R n, d_w = d + n_w.t.
            placement = placements[int(self._second[index])]
            normal = placement.rotation @ np.asarray(plane.n, dtype=float)
            offset = float(plane.d) + float(normal @ placement.translation)
            apart[index] = float(normal @ origins[body]) - offset - self._radius[body]
        return apart

    def travel_weights(self) -> FloatArray | None:
        """How fast each pair's distance can fall with each joint's motion: ``W`` of shape
        ``(pairs, nv)`` [m/rad or m/m], with

            |d(q') - d(q)| <= sum_i W[k, i] |q'_i - q_i|                                   (C3)

        for pair ``k`` and any ``q, q'`` within the limits. ``None`` when a joint is neither
        revolute nor prismatic, a prismatic joint's travel is unbounded, or an obstacle moves.

        Proof: move the joints one at a time from ``q`` to ``q'``. A joint that carries both
        bodies moves them rigidly together and leaves their distance unchanged. A revolute
        joint ``i`` that carries one body turns it about an axis through the joint's origin
        ``o_i``, which moves each of its points ``p`` by at most ``|p - o_i| |dq_i|``; a
        prismatic joint moves every point by ``|dq_i|``. A distance changes by at most the
        displacement of either body. The turn moves ``p`` by at most ``r_i(p) |dq_i|``, with
        ``r_i(p)`` its distance to the axis: in joint ``i``'s frame the body's points lie within
        ``s`` of the child joint's origin ``c`` (or of the body's origin, on its own joint),
        which the frame holds fixed, so ``r_i <= |c - (c.a) a| + s`` for the unit axis ``a``;
        ``s`` is the body's bounding radius, grown up the chain by each joint placement's
        length and prismatic travel (the triangle inequality). That bound is ``W[k, i]``."""
        if self._moving:
            return None
        model = self.robot.model
        kinds: list[str] = []
        for joint in model.joints[1:]:
            name = joint.shortname()
            if joint.nq != joint.nv or not (name.startswith("JointModelR") or name.startswith("JointModelP")):
                return None
            if name.startswith("JointModelPlanar"):
                return None
            kinds.append("prismatic" if name.startswith("JointModelP") else "revolute")
        lower, upper = self.robot.lower_limits, self.robot.upper_limits
        travel = np.zeros(model.njoints)  # how far a prismatic joint's origin moves along its axis
        axes = np.zeros((model.njoints, 3))  # a revolute joint's axis in its own frame
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if kinds[j - 1] == "prismatic":
                travel[j] = max(abs(float(lower[joint.idx_q])), abs(float(upper[joint.idx_q])))
                if not np.isfinite(travel[j]):
                    return None
            else:
                axes[j] = joint_axis(joint)

        def chain(joint: int) -> list[int]:
            path = []
            while joint != 0:
                path.append(joint)
                joint = model.parents[joint]
            return path

        bodies = self.geometry.geometryObjects
        weights = np.zeros((len(self.pairs), model.nv))
        for k, (first, second) in enumerate(zip(self._first.tolist(), self._second.tolist(), strict=True)):
            sides = [first] if second >= self.robot_bodies else [first, second]
            paths = {body: chain(bodies[body].parentJoint) for body in sides}
            for body in sides:
                others = set().union(*(paths[other] for other in sides if other != body))
                # The body's points lie within `spread` of `point`, in the frame of the joint at hand.
                point = np.array(bodies[body].placement.translation, dtype=float)
                spread = float(self._radius[body])
                for joint in paths[body]:  # from the body's own joint up to the root
                    if joint not in others:
                        index = model.joints[joint].idx_v
                        if kinds[joint - 1] == "revolute":
                            axis = axes[joint]
                            weights[k, index] = float(np.linalg.norm(point - (point @ axis) * axis)) + spread
                        else:
                            weights[k, index] = 1.0
                    spread += float(np.linalg.norm(point)) + travel[joint]
                    point = np.array(model.jointPlacements[joint].translation, dtype=float)
        return weights

    def proven_lower_bound(
        self, index: int, weights: FloatArray, floor: float, evaluations: int = CERTIFY_EVALUATIONS
    ) -> float | None:
        """A proven lower bound [m] of pair ``index``'s distance over every configuration
        within the limits, if one of at least ``floor`` is found; else ``None``.

        Branch and bound over the joints that move the pair (the nonzero ``weights``, its row
        of :meth:`travel_weights`; at most :data:`CERTIFY_JOINTS` of them): over a box of
        those joints' ranges with half-widths ``h`` about a centre ``c``, (C3) gives
        ``d >= d(c) - sum_i W_i h_i``. The box of least bound is split in two along its
        widest ``W_i h_i``, until every bound is at least ``floor`` (proven), a centre is
        closer than ``floor`` (no such bound), or ``evaluations`` distances are spent. A
        revolute joint whose range spans a turn is searched over one turn, its distance being
        periodic."""
        moving = np.flatnonzero(weights > 0.0)
        if moving.size > CERTIFY_JOINTS or moving.size == 0:
            return None
        model, robot = self.robot.model, self.robot
        column_to_q = {model.joints[j].idx_v: model.joints[j].idx_q for j in range(1, model.njoints)}
        indices = [column_to_q[int(column)] for column in moving]
        low = np.array([float(robot.lower_limits[i]) for i in indices])
        high = np.array([float(robot.upper_limits[i]) for i in indices])
        turn = 2.0 * np.pi
        revolute = weights[moving] != 1.0  # a prismatic joint's weight is 1 (C3)
        low = np.where(revolute & ~np.isfinite(low), -np.pi, low)
        high = np.where(revolute & (~np.isfinite(high) | (high - low >= turn)), low + turn, high)
        if not (np.isfinite(low).all() and np.isfinite(high).all()):
            return None
        rate = weights[moving]
        q = np.array(robot.home, dtype=float)

        def distance_at(centre: FloatArray) -> float:
            q[indices] = centre
            return self.pair_distance(index, q)

        centre, half = 0.5 * (low + high), 0.5 * (high - low)
        found = distance_at(centre)
        boxes = [(found - float(rate @ half), found, 0, centre, half)]
        spent, order = 1, 1
        while True:
            bound, at_centre, _, centre, half = heapq.heappop(boxes)
            if bound >= floor:
                return bound
            if at_centre < floor or spent + 2 > evaluations:
                return None
            axis = int(np.argmax(rate * half))
            half = half.copy()
            half[axis] *= 0.5
            for sign in (-1.0, 1.0):
                child = centre.copy()
                child[axis] += sign * half[axis]
                value = distance_at(child)
                spent += 1
                order += 1
                heapq.heappush(boxes, (value - float(rate @ half), value, order, child, half))

    def pair_distance(self, index: int, q: FloatArray) -> float:
        """The distance of pair ``index`` at configuration ``q`` [m] (a static obstacle at its
        placement at time 0), placing only its two bodies."""
        model, data, bodies = self.robot.model, self.data, self.geometry.geometryObjects
        pin.forwardKinematics(model, data, q)
        placements = []
        for body in (int(self._first[index]), int(self._second[index])):
            joint = bodies[body].parentJoint
            placement = bodies[body].placement
            placements.append(data.oMi[joint] * placement if joint != 0 else placement)
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        request.gjk_tolerance = GJK_TOLERANCE
        return float(
            coal.distance(
                bodies[int(self._first[index])].geometry,
                _transform(placements[0]),
                bodies[int(self._second[index])].geometry,
                _transform(placements[1]),
                request,
                result,
            )
        )

    def smallest(self, q: FloatArray, t: float, offsets: Sequence[FloatArray]) -> list[tuple[float, int]]:
        """For each array of per-pair ``offsets``, the exact smallest ``d - offset`` over the
        pairs at ``q`` and ``t`` [m] and its pair, computing exact distances only in the order
        of their lower bounds until the next bound cannot beat the best (branch and bound:
        one or two GJK calls, most often, where :meth:`update` makes one per pair)."""
        geometry, geometry_data = self.geometry, self.geometry_data
        self.place(q, t)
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
class CollisionAvoidance(Constraint):
    """Keep the robot's bodies ``safety_distance`` apart from each other and from the scene's
    obstacles, as a hard constraint above every task (see the module docstring).

    Given as ``collisions=`` (to :class:`~feedback_ik.FeedbackIK`) or ``avoid_collisions=``
    (to :func:`~feedback_ik.solve`), or in ``constraints=[...]`` as any constraint: the same run.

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

    def bind(self, robot: Robot, dt: float | None = None) -> CollisionConstraint:
        """The constraint for one robot, with its own collision model and Pinocchio data (its
        rows do not depend on the control period ``dt``)."""
        return CollisionConstraint(
            self, CollisionModel(robot, self.scene, self_collisions=self.self_collisions, srdf=self.srdf)
        )


class CollisionConstraint:
    """:class:`CollisionAvoidance` bound to a robot: the rows (C2) at a configuration.

    Its rows bound the joint velocity, not the increment, and a compiled run may go as far as
    its travel bound (C3) proves free: a stepper gives it a place of its own, the one that
    :attr:`guards_collisions` asks for.

    Attributes:
        settings: The :class:`CollisionAvoidance`.
        model: The :class:`CollisionModel`.
        active: The number of rows of the last :meth:`rows`.
    """

    #: A stepper keeps this constraint as its collision guard (dispatch on it, not on the class).
    guards_collisions = True

    def __init__(self, settings: CollisionAvoidance, model: CollisionModel) -> None:
        self.settings = settings
        self.model = model
        self.active = 0
        self._closest = 0
        self._distances = np.zeros(0)
        self._cached: tuple[FloatArray, float, FloatArray] | None = None
        #: The runs' steps ``[first, last)`` at whose configurations every watched pair was
        #: shown outside ``d_i`` (so inside no margin), by (C3) or by its distance, since
        #: :meth:`start_run`.
        self.free_steps: list[tuple[int, int]] = []
        #: Whether :meth:`mark_free` records (a run of ``track``; not the online controller's ticks).
        self.recording = False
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
            lowered = (
                f"{len(inside)} self pairs are closer than {settings.safety_distance:g} m at home and keep half their "
                f"home distance: {listed}{more}"
            )
            notes.append(lowered)
            warnings.warn(
                f"collision margins lowered: {lowered}; give these pairs room at home, or leave them out with an SRDF "
                "(collision_srdf=)",
                FeedbackIKWarning,
                stacklevel=4,
            )
        # A self pair within d_i at home would hold rows in free space: where a proof (C3) shows
        # it never comes within its margin (two links of one wrist), no row of it is needed.
        weights = model.travel_weights()
        #: Whether each pair can come within its margin, as far as a proof shows: only these
        #: have rows, and their distances alone decide free space.
        self.watched = np.ones(len(model.pairs), dtype=bool)
        proven = []
        for i, pair in enumerate(model.pairs):
            if weights is not None and pair.obstacle is None and home[i] < settings.influence_distance:
                bound = model.proven_lower_bound(i, weights[i], float(self.margins[i]))
                if bound is not None:
                    self.watched[i] = False
                    proven.append(f"{pair.first}-{pair.second} ({1e3 * bound:.1f} mm)")
        if proven:
            notes.append(
                f"{len(proven)} self pairs proven never to come within their margin over their joints' whole ranges "
                f"need no row: {', '.join(proven[:6])}{' and more' if len(proven) > 6 else ''}"
            )
        # Free space over several steps (C3): the watched pairs that the joints move, one row
        # each, below a first row W_i = max_k W_ki that bounds them all.
        #: ``(1 + m, nv)`` rows of (C3) for :meth:`free_travel`, or ``None`` with no proof.
        self.travel_weights: FloatArray | None = None
        self._travelled = np.zeros(0, dtype=int)
        self._shares = np.zeros(0)
        # Each watched pair's last exact distance or bound [m], and where it was taken: (C3)
        # carries them to later configurations without placing the bodies again.
        self._pair_weights = weights
        self._anchor_q: FloatArray | None = None
        self._anchor_d = np.zeros(0)
        self._exact_below = np.zeros(0)
        self._watched_index = np.zeros(0, dtype=int)
        self._sharing, self._inverse_shares = np.zeros(0, dtype=int), np.zeros(0)
        if weights is not None:
            travelled = np.flatnonzero(self.watched & (weights.max(axis=1, initial=0.0) > 0.0))
            rows = weights[travelled]
            largest = rows.max(axis=0, initial=0.0)
            shares = np.divide(rows, largest, out=np.zeros_like(rows), where=largest > 0.0).max(axis=1, initial=0.0)
            self.travel_weights = np.vstack([largest, rows])
            self._travelled, self._shares = travelled, shares
        #: What the pair selection left out, and the margins lowered, and why.
        self.notes = tuple(notes)
        urdf = np.array(model.robot.model.velocityLimit, dtype=float)
        usable = np.isfinite(urdf) & (urdf > 0.0)
        #: The joint speeds a step is scaled to [rad/s or m/s]: the URDF's, or ``joint_speed``.
        self.joint_speeds = np.where(usable, urdf, settings.joint_speed)

    def start_run(self) -> None:
        """Forget the steps shown free (:attr:`free_steps`): a run starts."""
        self.free_steps = []
        self._cached = None

    def mark_free(self, first: int, last: int) -> None:
        """Record that steps ``first .. last - 1`` of the run started in free space (while
        :attr:`recording`)."""
        if last <= first or not self.recording:
            return
        steps = self.free_steps
        if steps and steps[-1][1] == first:
            steps[-1] = (steps[-1][0], last)
        else:
            steps.append((first, last))

    def fork(self) -> CollisionConstraint:
        """The same constraint measuring with data of its own (:meth:`CollisionModel.fork`)."""
        twin = copy.copy(self)
        twin.model = self.model.fork()
        twin._cached = None
        twin._anchor_q = None  # the twin's own anchors, from its own first proof
        twin.free_steps = list(self.free_steps)
        return twin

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
            worst = float((after - floor)[self.watched].min())
            if worst >= 0.0:
                return share * step
            if worst > best:
                best, best_share = worst, share
        return best_share * step

    def near(self, q: FloatArray, t: float) -> bool:
        """Whether any watched pair is within ``d_i`` at ``q`` and ``t``: then the step needs
        the rows. The distances are kept for :meth:`rows` and :meth:`free_travel` at the same
        ``q`` and ``t``."""
        cached = self._cached
        if cached is not None and cached[1] == t and np.array_equal(cached[0], q):
            distances = cached[2]
        else:
            distances = self.model.update(q, t, within=self.settings.influence_distance)
            self._cached = (q.copy(), t, distances)
        return bool((distances[self.watched] < self.settings.influence_distance).any())

    def free_travel(self, q: FloatArray, t: float) -> FloatArray | None:
        """Free space at ``q`` and ``t``, and how far it extends: ``None`` when a watched pair
        is within ``d_i`` (the step needs the rows), else the slack ``d_k - d_i`` [m] of each
        row of :attr:`travel_weights`, so that joint motions ``moved`` (``|dq|`` summed over
        steps) with ``travel_weights[p] @ moved < slack[p]`` for every row keep every watched
        pair outside ``d_i`` (C3). The first row's slack, ``min_k (d_k - d_i) / c_k`` with
        ``c_k = max_i W_ki / W_i``, bounds the others'. Distances within ``2 d_i`` are
        computed exactly (a bounding sphere's bound would leave little slack), and are kept for
        :meth:`rows` at the same ``q`` and ``t``; the others are bounded by (C3) from where each
        was last computed, without placing the bodies."""
        if self.travel_weights is None:
            raise RuntimeError("free_travel needs a proof: travel_weights is None for this robot or scene")
        influence, model = self.settings.influence_distance, self.model
        if self._anchor_q is None:
            distances = model.update(q, t, within=2.0 * influence)
            self._anchor_q, self._anchor_d = np.tile(q, (len(model.pairs), 1)), distances.copy()
            self._exact_below = np.where(self.watched, 2.0 * influence, -np.inf)
            self._watched_index = np.flatnonzero(self.watched)
            shares = self._shares
            self._sharing, self._inverse_shares = np.flatnonzero(shares > 0.0), 1.0 / shares[shares > 0.0]
        else:
            # (C3) from each pair's anchor; the watched pairs it leaves within 2 d_i are computed exactly.
            assert self._pair_weights is not None
            distances = self._anchor_d - (self._pair_weights * np.abs(q - self._anchor_q)).sum(axis=1)
            close = np.flatnonzero(distances < self._exact_below).tolist()
            if close:
                model.place(q, t)
                for index in close:
                    distances[index] = self._anchor_d[index] = model.exact_distance(index)
                    self._anchor_q[index] = q
        self._cached = (q.copy(), t, distances)
        if distances[self._watched_index].min(initial=np.inf) < influence:
            return None
        slack = np.empty(1 + self._travelled.size)
        slack[1:] = distances[self._travelled] - influence
        slack[0] = (slack[1:][self._sharing] * self._inverse_shares).min(initial=np.inf)
        return slack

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
        close = np.flatnonzero((distances < settings.influence_distance) & self.watched)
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


class DistanceRecord:
    """The smallest distance over the pairs, and the closest pair's witness points, at each
    sample of a run, measured exactly by coal when first read (one or two GJK calls a
    sample, by :meth:`CollisionModel.smallest`), with data of its own.

    Args:
        constraint: The run's constraint (forked: the record does not touch its data).
        q: The samples' configurations, ``(N, nq)``.
        t: Their times [s], ``(N,)``.
    """

    def __init__(self, constraint: CollisionConstraint, q: FloatArray, t: FloatArray) -> None:
        self._constraint = constraint.fork()
        self._q, self._t = q, t
        self._measured: tuple[FloatArray, FloatArray] | None = None
        self._lock = threading.Lock()

    def _measure(self) -> tuple[FloatArray, FloatArray]:
        with self._lock:
            if self._measured is None:
                constraint = self._constraint
                distances, points = np.empty(self._t.size), np.empty((self._t.size, 2, 3))
                for index, (q, t) in enumerate(zip(self._q, self._t, strict=True)):
                    distances[index] = constraint.clearance(q, float(t))[0]
                    points[index] = constraint.closest_points()
                self._measured = (distances, points)
            return self._measured

    @property
    def min_distance(self) -> FloatArray:
        """The smallest distance over the pairs at each sample [m], ``(N,)``."""
        return self._measure()[0]

    @property
    def closest_points(self) -> FloatArray:
        """The closest pair's witness points at each sample, ``(N, 2, 3)`` [m, world]."""
        return self._measure()[1]

    def __getstate__(self) -> dict[str, object]:
        distances, points = self._measure()  # coal's objects do not pickle: the figures do
        return {"distances": distances, "points": points}

    def __setstate__(self, state: dict[str, object]) -> None:
        self._measured = (np.asarray(state["distances"]), np.asarray(state["points"]))
        self._lock = threading.Lock()
