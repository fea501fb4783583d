"""Collision avoidance as a hard constraint: the rows against finite differences, the pairs
chosen, the margin kept (measured afterwards by coal on the meshes themselves, not by the
constraint's own hulls), free space left exactly as it was, and bad input refused."""

from __future__ import annotations

import itertools
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.collision import CollisionAvoidance, CollisionModel
from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.robots import robot_descriptor
from feedback_ik.scene import Scene, load_scene
from feedback_ik_bench.tables import shelf_scene, shelf_targets

SAFETY = 0.02  # d_s [m]


def mesh_distance_to(robot: fik.Robot, q: np.ndarray, shape: coal.CollisionGeometry, placement: pin.SE3) -> float:
    """The smallest distance [m] between the robot's own collision meshes (not their hulls)
    and a shape, by coal: independent of the constraint's bookkeeping."""
    geometry = robot.collision_model()
    data, geometry_data = robot.model.createData(), None
    geometry_data = pin.GeometryData(geometry)
    pin.updateGeometryPlacements(robot.model, data, geometry, geometry_data, q)
    where = coal.Transform3s(placement.rotation, placement.translation)
    best = np.inf
    for index, body in enumerate(geometry.geometryObjects):
        placed = geometry_data.oMg[index]
        result = coal.DistanceResult()
        distance = coal.distance(
            body.geometry,
            coal.Transform3s(placed.rotation, placed.translation),
            shape,
            where,
            coal.DistanceRequest(),
            result,
        )
        best = min(best, distance)
    return float(best)


@pytest.fixture(scope="module")
def panda() -> fik.Robot:
    return fik.load_robot("panda")


def test_each_row_is_the_distance_rate_by_central_differences(panda: fik.Robot) -> None:
    """(C1): n^T (J_p2 - J_p1) v equals d/ds d(q + s v) at s = 0, for self and world pairs, at a
    generic configuration (where two faces are parallel, as at home, the distance has no
    derivative: several witness points tie)."""
    scene = Scene()
    scene.add_box("box", (0.1, 0.1, 0.1), (0.45, 0.1, 0.45), quaternion=(0.2, 0.3, 0.1, 0.9273618495495703))
    constraint = CollisionAvoidance(scene, influence_distance=0.4).bind(panda)
    q = pin.integrate(panda.model, panda.home, np.random.default_rng(7).normal(scale=0.15, size=panda.nv))
    rows, _ = constraint.rows(q, 0.0)
    close = np.flatnonzero(constraint.model.update(q) < 0.4)
    kinds = {constraint.model.pairs[i].obstacle is None for i in close}
    assert kinds == {True, False}  # both self and world pairs are checked here
    rng = np.random.default_rng(3)
    for _ in range(3):
        v = rng.normal(size=panda.nv)
        h = 1e-5
        plus = constraint.model.update(pin.integrate(panda.model, q, h * v))[close]
        minus = constraint.model.update(pin.integrate(panda.model, q, -h * v))[close]
        np.testing.assert_allclose(rows @ v, (plus - minus) / (2 * h), atol=2e-6, rtol=1e-5)


def test_a_moving_obstacle_adds_its_own_velocity_to_the_row(panda: fik.Robot) -> None:
    """The bound of (C2) holds -n^T v_obstacle: d/dt d at fixed q, by central differences."""
    scene = Scene()
    scene.add_sphere("ball", 0.05, lambda t: (0.5 - 0.3 * t, 0.2 + 0.1 * t, 0.5))
    settings = CollisionAvoidance(scene, influence_distance=1.0, self_collisions=False)
    constraint = settings.bind(panda)
    t, h = 0.4, 1e-5
    _, bounds = constraint.rows(panda.home, t)
    distances = constraint.model.update(panda.home, t)
    close = np.flatnonzero(distances < 1.0)
    rate = (constraint.model.update(panda.home, t + h) - constraint.model.update(panda.home, t - h)) / (2 * h)
    damper = -settings.approach_speed * (distances[close] - settings.safety_distance) / (1.0 - settings.safety_distance)
    np.testing.assert_allclose(bounds, damper - rate[close], atol=1e-6)


def test_pairs_come_from_the_srdf_or_else_leave_out_adjacent_links(panda: fik.Robot) -> None:
    with_srdf = CollisionModel(panda)
    assert any("SRDF panda.srdf" in note for note in with_srdf.notes)
    # The same URDF by path has no descriptor, so no SRDF: adjacent links are left out.
    bare = fik.load_urdf(robot_descriptor("panda").urdf_path, locked_joints=panda.locked_joints)
    without = CollisionModel(bare)
    assert any("adjacent links" in note for note in without.notes)
    model = bare.model
    for pair in without.pairs:
        geometry = without.geometry
        joints = [geometry.geometryObjects[geometry.getGeometryId(n)].parentJoint for n in (pair.first, pair.second)]
        assert joints[0] != joints[1]
        assert model.parents[joints[0]] != joints[1] and model.parents[joints[1]] != joints[0]
    # No pair checked is in contact at home.
    assert min(without.update(bare.home)) > 0.0 and min(with_srdf.update(panda.home)) > 0.0


def test_the_panda_keeps_its_margin_from_a_box_on_its_path(panda: fik.Robot) -> None:
    """The SE3 test circle runs through a 10 cm box. Every logged configuration keeps d_s - 1 mm
    from it, measured on the meshes by coal; once the arm at the target would clear the box,
    the pose error is back below 1e-4 within 0.3 s."""
    path = fik.se3_test_path(panda, duration=5.0)
    centre = path.poses(np.array([2.5]))[0].translation
    scene = Scene()
    scene.add_box("box", (0.1, 0.1, 0.1), centre)
    solver = fik.FeedbackIK(panda, fik.PoseTask(panda.end_effector), collisions=CollisionAvoidance(scene))
    result = solver.track(path, progress=False)
    box = coal.Box(0.1, 0.1, 0.1)
    placement = pin.SE3(np.eye(3), centre)
    measured = np.array([mesh_distance_to(panda, q, box, placement) for q in result.q[::20]])
    assert measured.min() >= SAFETY - 1e-3, measured.min()
    assert result.min_distance.min() >= SAFETY - 1e-3
    error = np.linalg.norm(result.e, axis=1)
    assert error.max() > 0.05  # the box really was in the way
    # When the free run's arm clears the box by d_s, the constrained run catches up.
    free = fik.FeedbackIK(panda, fik.PoseTask(panda.end_effector)).track(path, progress=False)
    clear = np.array([mesh_distance_to(panda, q, box, placement) >= SAFETY for q in free.q[::20]])
    cleared = np.flatnonzero(~clear[:-1] & clear[1:])
    assert cleared.size, "the free run never leaves the box"
    k = (cleared[0] + 1) * 20
    catch_up = np.flatnonzero(error[k:] < 1e-4)
    assert catch_up.size and result.t[k + catch_up[0]] - result.t[k] <= 0.3


def test_free_space_steps_are_the_steps_without_the_constraint() -> None:
    """UR5 on its circle with a box far away: the run is the unconstrained run, to round-off."""
    robot = fik.load_robot("ur5")
    scene = Scene()
    scene.add_box("far", (0.1, 0.1, 0.1), (3.0, 3.0, 3.0))
    path = fik.se3_test_path(robot, duration=0.5)
    plain = fik.FeedbackIK(robot, fik.PoseTask("tool0"), compiled=False).track(path, progress=False)
    guarded = fik.FeedbackIK(robot, fik.PoseTask("tool0"), collisions=CollisionAvoidance(scene)).track(
        path, progress=False
    )
    np.testing.assert_allclose(guarded.q, plain.q, atol=1e-12)
    assert guarded.min_distance.shape == (guarded.t.size,) and guarded.min_distance.min() > 0.0


@pytest.mark.parametrize("name", ["ur5", "panda", "baxter"])
def test_a_pairs_distance_falls_no_faster_than_its_travel_weights(name: str) -> None:
    """(C3): between two configurations within the limits, each pair's distance changes by at
    most W |q' - q|, by coal's exact distances (overlaps left out: EPA's depths are not
    distances); with a box and a floor, so that world pairs count too."""
    robot = fik.load_robot(name)
    scene = Scene()
    scene.add_box("box", (0.1, 0.1, 0.1), (0.5, 0.2, 0.3))
    scene.add_halfspace("floor", (0.0, 0.0, 1.0), -0.5)
    model = CollisionModel(robot, scene)
    weights = model.travel_weights()
    assert weights is not None and weights.shape == (len(model.pairs), robot.nv)
    rng = np.random.default_rng(3)
    lower, upper = robot.lower_limits, robot.upper_limits
    tightest = 0.0
    for scale in (0.02, 0.3, 3.0):
        for _ in range(40):
            q = robot.random_configuration(rng)
            moved = np.clip(q + scale * rng.normal(size=robot.nv), lower, upper)
            before, after = model.update(q), model.update(moved)
            apart = (before > 0.0) & (after > 0.0)
            bound = weights @ np.abs(moved - q)
            assert (np.abs(after - before)[apart] <= bound[apart] + 1e-9).all()
            tightest = max(tightest, float((np.abs(after - before)[apart] / np.maximum(bound[apart], 1e-12)).max()))
    assert tightest > 0.3  # the bound is not vacuous


def test_sphere_and_plane_bounds_never_exceed_the_distance(panda: fik.Robot) -> None:
    """The broad phase's lower bounds, half-spaces included, at random configurations."""
    scene = Scene()
    scene.add_halfspace("table", (0.0, 0.3, 1.0), 0.1)
    scene.add_sphere("ball", 0.05, (0.4, 0.0, 0.5))
    model = CollisionModel(panda, scene)
    rng = np.random.default_rng(4)
    planes = [index for index, pair in enumerate(model.pairs) if pair.second == "table"]
    assert planes
    for _ in range(60):
        exact = model.update(panda.random_configuration(rng))
        bounds = model._lower_bounds()
        apart = exact > 0.0
        assert (bounds[apart] <= exact[apart] + 1e-9).all()
        assert np.isfinite(bounds[planes]).all()


def test_pairs_proven_never_to_close_are_truly_never_within_their_margin() -> None:
    """The UR5's wrist pairs inside d_i at home are proven (C3 and branch and bound) never to
    come within their margin, so they hold no row; sampling their joints' whole ranges finds
    no configuration within their margin."""
    robot = fik.load_robot("ur5")
    constraint = CollisionAvoidance().bind(robot)
    model = constraint.model
    unwatched = np.flatnonzero(~constraint.watched)
    names = {(model.pairs[i].first, model.pairs[i].second) for i in unwatched}
    assert ("wrist_2_link_0", "ee_link_0") in names
    assert any("proven never to come within" in note for note in constraint.notes)
    rng = np.random.default_rng(5)
    samples = np.array([model.update(robot.random_configuration(rng))[unwatched] for _ in range(400)])
    assert (samples.min(axis=0) >= constraint.margins[unwatched] - 1e-9).all()
    # and the search gives up, with no claim, on a pair that can close (forearm and flange)
    weights = model.travel_weights()
    closing = [i for i, pair in enumerate(model.pairs) if (pair.first, pair.second) == ("forearm_link_0", "ee_link_0")]
    assert closing and model.proven_lower_bound(closing[0], weights[closing[0]], SAFETY) is None


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_free_space_runs_in_a_few_proofs_and_is_the_unconstrained_compiled_run(name: str) -> None:
    """With a box far away, the run is the compiled run without the constraint, bit for bit,
    in far fewer proofs of free space than steps; every step is recorded free."""
    robot = fik.load_robot(name)
    scene = Scene()
    scene.add_box("far", (0.1, 0.1, 0.1), (3.0, 3.0, 3.0))
    path = fik.se3_test_path(robot, duration=1.0)
    plain = fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector)).track(path, progress=False)
    solver = fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector), collisions=CollisionAvoidance(scene))
    constraint = solver.stepper.collisions
    proofs = []
    original = constraint.free_travel

    def counted(q: np.ndarray, t: float) -> np.ndarray | None:
        proofs.append(t)
        return original(q, t)

    constraint.free_travel = counted
    guarded = solver.track(path, progress=False)
    np.testing.assert_array_equal(guarded.q, plain.q)
    steps = guarded.t.size - 1
    assert constraint.free_steps == [(0, steps)]
    assert len(proofs) < steps / 10
    # the record, measured when read, is every pair's exact smallest distance
    some = np.arange(0, guarded.t.size, 97)
    exact = [constraint.model.update(guarded.q[i], float(guarded.t[i])).min() for i in some]
    np.testing.assert_allclose(guarded.min_distance[some], exact, atol=1e-9)


def test_a_scene_file_reads_every_shape(tmp_path: Path) -> None:
    mesh = Path(robot_descriptor("ur5").urdf_path).parents[1] / "meshes/ur5/collision/forearm.stl"
    file = tmp_path / "scene.toml"
    file.write_text(
        textwrap.dedent(
            f"""\
            [[obstacle]]
            name = "table"
            shape = "halfspace"
            normal = [0, 0, 1]
            offset = -0.1
            [[obstacle]]
            name = "box"
            shape = "box"
            size = [0.1, 0.2, 0.3]
            position = [0.5, 0, 0.4]
            quaternion = [0, 0, 0.7071067811865476, 0.7071067811865476]
            [[obstacle]]
            name = "ball"
            shape = "sphere"
            size = 0.05
            position = [0.4, 0.3, 0.2]
            [[obstacle]]
            name = "post"
            shape = "cylinder"
            size = [0.03, 0.5]
            position = [0.0, 0.6, 0.25]
            [[obstacle]]
            name = "bar"
            shape = "capsule"
            size = [0.02, 0.4]
            position = [0.0, -0.6, 0.25]
            [[obstacle]]
            name = "part"
            shape = "mesh"
            file = "{mesh}"
            position = [0.6, 0.6, 0.0]
            """
        )
    )
    scene = load_scene(file)
    assert [o.shape for o in scene] == ["halfspace", "box", "sphere", "cylinder", "capsule", "mesh"]
    model = CollisionModel(fik.load_robot("ur5"), scene)
    assert len(model.obstacles) == 6 and np.isfinite(model.update(fik.load_robot("ur5").home)).all()


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: CollisionAvoidance(safety_distance=0.05, influence_distance=0.05), "greater than safety_distance"),
        (lambda: CollisionAvoidance(safety_distance=-0.01), "safety_distance must be >= 0"),
        (lambda: CollisionAvoidance(approach_speed=0.0), "approach_speed"),
        (lambda: CollisionAvoidance(scene="table"), "scene"),
        (lambda: Scene().add_box("b", (0.1, -0.1, 0.1), (0, 0, 0)), "three positive lengths"),
        (lambda: Scene().add_sphere("s", float("nan"), (0, 0, 0)), "radius"),
        (lambda: Scene().add_halfspace("h", (0, 0, 0)), "non-zero vector"),
        (lambda: Scene().add_box("b", (0.1, 0.1, 0.1), (0, 0, 0), quaternion=(0, 0, 0, 2)), "unit quaternion"),
        (lambda: Scene().add_mesh("m", "no/such.stl", (0, 0, 0)), "no such file"),
        (lambda: Scene().add_sphere("s", 0.1, lambda t: (0, 0)), r"at t = 0 s: .* expected \(3,\)"),
    ],
)
def test_bad_collision_input_is_refused_by_name(build, message) -> None:
    with pytest.raises(fik.FeedbackIKError, match=message):
        build()


def test_two_obstacles_of_one_name_are_refused() -> None:
    scene = Scene()
    scene.add_sphere("ball", 0.1, (0, 0, 0))
    with pytest.raises(InvalidParameterError, match="already has an obstacle named 'ball'"):
        scene.add_box("ball", (0.1, 0.1, 0.1), (1, 0, 0))


@pytest.mark.parametrize("name", ["panda", "talos", "ur5"])
def test_hull_distances_never_exceed_the_meshes_and_do_not_depend_on_the_last_query(name: str) -> None:
    """A hull contains its mesh, so the margin kept between hulls is kept between meshes. The
    distances are also the same whatever was queried before (GJK's warm start)."""
    robot = fik.load_robot(name)
    hulls = CollisionModel(robot)
    meshes = robot.collision_model()
    rng = np.random.default_rng(11)
    chosen = rng.choice(len(hulls.pairs), size=min(60, len(hulls.pairs)), replace=False)
    for pair in (hulls.pairs[i] for i in chosen):
        meshes.addCollisionPair(pin.CollisionPair(meshes.getGeometryId(pair.first), meshes.getGeometryId(pair.second)))
    mesh_data, data = pin.GeometryData(meshes), robot.model.createData()
    configurations = [pin.integrate(robot.model, robot.home, rng.normal(scale=0.4, size=robot.nv)) for _ in range(4)]
    first = [hulls.update(q).copy() for q in configurations]
    for q, before in zip(configurations, first, strict=True):
        again = hulls.update(q)
        np.testing.assert_allclose(again, before, atol=1e-7)
        pin.updateGeometryPlacements(robot.model, data, meshes, mesh_data, q)
        pin.computeDistances(meshes, mesh_data)
        mesh_distances = np.array([result.min_distance for result in mesh_data.distanceResults])
        assert (again[chosen] <= mesh_distances + 1e-7).all()


def mesh_clearance(robot: fik.Robot, constraint, configurations: np.ndarray, keep) -> float:
    """The smallest ``d - margin`` over the constraint's self pairs that ``keep`` selects, on
    the robot's own meshes by coal, at the given configurations."""
    model = constraint.model
    meshes = robot.collision_model()
    chosen = [i for i, pair in enumerate(model.pairs) if pair.obstacle is None and keep(pair.first, pair.second)]
    assert chosen
    for i in chosen:
        pair = model.pairs[i]
        meshes.addCollisionPair(pin.CollisionPair(meshes.getGeometryId(pair.first), meshes.getGeometryId(pair.second)))
    mesh_data, data = pin.GeometryData(meshes), robot.model.createData()
    for request in mesh_data.distanceRequests:
        request.enable_signed_distance = True
    margins = constraint.margins[chosen]
    worst = np.inf
    for q in configurations:
        pin.updateGeometryPlacements(robot.model, data, meshes, mesh_data, q)
        pin.computeDistances(meshes, mesh_data)
        distances = np.array([result.min_distance for result in mesh_data.distanceResults])
        worst = min(worst, float((distances - margins).min()))
    return worst


def ease(t: float, duration: float) -> float:
    return 0.5 - 0.5 * np.cos(np.pi * min(t, duration) / duration)


def test_baxters_hands_on_crossing_paths_keep_their_margin() -> None:
    """Each hand is sent to where the other starts, 3 cm above or below its path: unguarded
    they collide; guarded, no pair of the arms' bodies comes within d_s - 1 mm (on the meshes)."""
    robot = fik.load_robot("baxter")
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.home)
    left, right = (data.oMf[robot.model.getFrameId(f)].translation.copy() for f in ("left_gripper", "right_gripper"))
    duration, lift = 2.0, np.array([0.0, 0.0, 0.03])
    tasks = [fik.PositionTask("left_gripper"), fik.PositionTask("right_gripper")]
    paths = [
        fik.FunctionTrajectory(lambda t: left + ease(t, duration) * (right - left) + lift, duration),
        fik.FunctionTrajectory(lambda t: right + ease(t, duration) * (left - right) - lift, duration),
    ]
    settings = CollisionAvoidance(safety_distance=SAFETY)
    guarded = fik.FeedbackIK(robot, tasks, collisions=settings).track(paths, progress=False)
    free = fik.FeedbackIK(robot, tasks).track(paths, progress=False)
    constraint = settings.bind(robot)
    between_arms = lambda a, b: {a[0], b[0]} == {"l", "r"}  # noqa: E731 (left and right bodies)
    assert mesh_clearance(robot, constraint, free.q[::50], between_arms) < 0.0  # unguarded, they collide
    assert mesh_clearance(robot, constraint, guarded.q[::10], between_arms) >= -1e-3
    assert guarded.min_distance.min() >= SAFETY - 1e-3


def test_talos_left_arm_sent_across_its_torso_keeps_its_margin() -> None:
    """Talos on its feet (both soles and the centre of mass held) sends its left hand to the
    mirror of its start across the torso: unguarded the arm goes through the body; guarded,
    no arm body comes within its margin of the torso or the base (- 1 mm, on the meshes)."""
    robot = fik.load_robot("talos")
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.home)
    start = data.oMf[robot.model.getFrameId("gripper_left_base_link")].translation.copy()
    goal = np.array([0.0, -start[1], start[2]])
    duration = 1.0
    hand = fik.PositionTask("gripper_left_base_link", priority=1)
    tasks = [fik.PoseTask("left_sole_link"), fik.PoseTask("right_sole_link"), fik.CenterOfMassTask(), hand]
    path = {hand: fik.FunctionTrajectory(lambda t: start + ease(t, duration) * (goal - start), duration)}
    settings = CollisionAvoidance(safety_distance=SAFETY)
    guarded = fik.FeedbackIK(robot, tasks, collisions=settings).track(path, progress=False)
    free = fik.FeedbackIK(robot, tasks).track(path, progress=False)
    constraint = settings.bind(robot)

    def arm_and_body(a: str, b: str) -> bool:
        arm = ("arm_", "gripper_", "wrist_")
        body = ("torso_", "base_link")
        return (a.startswith(arm) and b.startswith(body)) or (b.startswith(arm) and a.startswith(body))

    assert mesh_clearance(robot, constraint, free.q[::50], arm_and_body) < 0.0
    assert mesh_clearance(robot, constraint, guarded.q[::10], arm_and_body) >= -1e-3
    feet = np.hstack([guarded.task_errors["pose:left_sole_link"], guarded.task_errors["pose:right_sole_link"]])
    assert np.abs(feet).max() < 0.02  # the feet give way only as much as the margin needs


def ur5_forearm_and_pose() -> tuple[fik.Robot, np.ndarray, pin.SE3]:
    robot = fik.load_robot("ur5")
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.home)
    ends = [data.oMf[robot.model.getFrameId(f)].translation for f in ("forearm_link", "wrist_1_link")]
    return robot, (ends[0] + ends[1]) / 2.0, pin.SE3(data.oMf[robot.model.getFrameId("tool0")])


def test_a_ball_thrown_at_the_ur5s_forearm_is_avoided_with_the_margin() -> None:
    """A 5 cm ball flies at 0.5 m/s through where the forearm is, then stops: the arm gets out
    of its way and keeps d_s - 1 mm (unguarded, the ball goes through the forearm)."""
    robot, forearm, tool = ur5_forearm_and_pose()
    start = forearm + np.array([0.0, 0.4, 0.0])
    scene = Scene()
    scene.add_sphere("ball", 0.05, lambda t: start - np.array([0.0, 0.5 * min(t, 1.0), 0.0]))
    hold = fik.PoseFunctionTrajectory(lambda t: tool, 2.0)
    guarded = fik.FeedbackIK(robot, fik.PoseTask("tool0"), collisions=CollisionAvoidance(scene)).track(
        hold, progress=False
    )
    assert guarded.min_distance.min() >= SAFETY - 1e-3
    ball = coal.Sphere(0.05)
    for q, t in zip(guarded.q[::20], guarded.t[::20], strict=True):
        centre = start - np.array([0.0, 0.5 * min(t, 1.0), 0.0])
        assert mesh_distance_to(robot, q, ball, pin.SE3(np.eye(3), centre)) >= SAFETY - 1e-3
    free = fik.FeedbackIK(robot, fik.PoseTask("tool0")).track(hold, progress=False)
    model = CollisionModel(robot, scene, self_collisions=False)
    assert min(model.min_distance(q, t) for q, t in zip(free.q[::20], free.t[::20], strict=True)) < 0.0


def test_a_margin_the_arm_cannot_keep_is_reported_with_when_and_how_much() -> None:
    """A ball falls onto the forearm from above and keeps falling: the arm retreats down until
    it can go no farther, and the run warns when the margin broke and by how much."""
    robot, forearm, tool = ur5_forearm_and_pose()
    start = forearm + np.array([0.0, 0.0, 0.6])
    scene = Scene()
    scene.add_sphere("ball", 0.05, lambda t: start - np.array([0.0, 0.0, 0.5 * t]))
    solver = fik.FeedbackIK(robot, fik.PoseTask("tool0"), collisions=CollisionAvoidance(scene))
    with pytest.warns(fik.FeedbackIKWarning, match=r"margin \(0\.02 m\) was broken at \d+ samples, first at t = "):
        result = solver.track(fik.PoseFunctionTrajectory(lambda t: tool, 2.0), progress=False)
    assert result.min_distance.min() < SAFETY - 1e-3  # the warning is about a real break


def test_the_collision_free_solve_reaches_into_a_shelf_and_coal_confirms_it(panda: fik.Robot) -> None:
    """Targets are the tool poses of random configurations that reach into the shelf and are
    free of collision with the margin; every one is solved (the issue asks >= 99 %), and each
    solution is free on the meshes themselves, by coal."""
    scene, _ = shelf_scene()
    settings = CollisionAvoidance(scene)
    constraint = settings.bind(panda)
    targets = shelf_targets(panda, constraint, 12)
    boxes = [(coal.Box(*o.dimensions), o.transform_obstacle_to_world()) for o in scene]
    for target in targets:
        result = fik.solve(panda, target, avoid_collisions=settings)
        assert result.success and result.error <= 1e-5 and result.clearance >= -1e-9
        nearest = min(mesh_distance_to(panda, result.q, box, placement) for box, placement in boxes)
        assert nearest >= SAFETY - 1e-6
    # The unguarded solve, from the same seed, puts the arm through the shelf for some targets.
    plain = [fik.solve(panda, target) for target in targets]
    assert any(constraint.clearance(result.q)[1] < 0.0 for result in plain)


def test_a_target_inside_an_obstacle_is_reported_unsolved(panda: fik.Robot) -> None:
    scene = Scene()
    tool = panda.transform_frame_to_world(panda.home)
    scene.add_box("block", (0.3, 0.3, 0.3), tool.translation)
    with pytest.warns(fik.FeedbackIKWarning, match="no configuration free of collision"):
        result = fik.solve(panda, tool, avoid_collisions=CollisionAvoidance(scene), max_seeds=4)
    assert not result.success and result.clearance is not None


def test_track_takes_a_scene_file_from_the_command_line(tmp_path: Path, capsys) -> None:
    import json

    from feedback_ik.cli import main

    jsonschema = pytest.importorskip("jsonschema", reason="the test extra ships jsonschema")
    from feedback_ik.schemas import TRACK

    path = fik.se3_test_path(fik.load_robot("panda"), duration=5.0)
    x, y, z = path.poses(np.array([2.5]))[0].translation
    scene = tmp_path / "scene.toml"
    scene.write_text(f'[[obstacle]]\nname = "box"\nshape = "box"\nsize = [0.1, 0.1, 0.1]\nposition = [{x}, {y}, {z}]\n')
    assert main(["track", "--robot", "panda", "--duration", "3", "--scene", str(scene), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    jsonschema.validate(summary, TRACK)
    assert summary["min_distance"] >= SAFETY - 1e-3 and summary["safety_distance"] == SAFETY
    assert main(["track", "--robot", "panda", "--safety-distance", "0.01"]) == 2
    assert "applies with --scene or --avoid-collisions" in capsys.readouterr().err
    scene.write_text('[[obstacle]]\nname = "box"\nshape = "cube"\n')
    assert main(["track", "--robot", "panda", "--scene", str(scene)]) == 2
    assert "shape is 'cube'; expected one of sphere, box" in capsys.readouterr().err


TWO_LINKS = """<robot name="two">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="arm"><collision><origin xyz="0.2 0 0"/><geometry><box size="0.3 0.05 0.05"/></geometry></collision>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.35 0 0"/></joint>
</robot>"""


def test_a_robot_left_with_no_pair_runs_and_says_so() -> None:
    """Its only pair is adjacent: nothing to keep apart, no error, and no made-up distance."""
    robot = fik.load_urdf(TWO_LINKS, end_effector="tip")
    solver = fik.FeedbackIK(robot, fik.PositionTask("tip"), collisions=CollisionAvoidance())
    assert not solver.stepper.collisions.model.pairs
    assert any("adjacent" in note for note in solver.stepper.collisions.notes)
    start = robot.transform_frame_to_world(robot.home).translation
    run = solver.track(fik.FunctionTrajectory(lambda t: start + np.array([0.0, 0.05 * t, 0.0]), 0.2), progress=False)
    assert np.isinf(run.min_distance).all() and np.isnan(run.closest_points).all()


def test_the_solve_refuses_moving_obstacles_and_a_pose_with_a_quaternion() -> None:
    scene = Scene()
    scene.add_sphere("ball", 0.05, lambda t: (0.5, 0.0, 0.4 + t))
    robot = fik.load_robot("ur5")
    with pytest.raises(InvalidParameterError, match="moving obstacles \\(ball\\)"):
        fik.solve(robot, robot.transform_frame_to_world(robot.home), avoid_collisions=CollisionAvoidance(scene))
    with pytest.raises(InvalidParameterError, match="a pose and a quaternion"):
        Scene().add_box("b", (0.1, 0.1, 0.1), pin.SE3.Identity(), quaternion=(0, 0, 0, 1))


def test_a_blocked_level_projects_out_nothing() -> None:
    """When the rows above take every direction, a level's projected Jacobian is round-off:
    its truncated row space is empty, so the levels below stay inside the rows."""
    from feedback_ik.stack import _row_space

    rng = np.random.default_rng(0)
    rows = rng.normal(size=(6, 6))
    top = np.eye(6) - np.linalg.pinv(rows) @ rows  # ~0: six independent rows take all
    jacobian = rng.normal(size=(3, 6))
    assert np.abs(_row_space(jacobian @ top, float(np.linalg.norm(jacobian, 2)))).max() == 0.0


def test_the_online_controller_dodges_the_ball_tick_by_tick() -> None:
    """The same ball, the set point streamed one tick at a time: the controller's ticks run
    the same constrained step, obstacles at the tick's time, and keep the margin."""
    robot, forearm, tool = ur5_forearm_and_pose()
    start = forearm + np.array([0.0, 0.4, 0.0])
    scene = Scene()
    scene.add_sphere("ball", 0.05, lambda t: start - np.array([0.0, 0.5 * min(t, 1.0), 0.0]))
    solver = fik.FeedbackIK(robot, fik.PoseTask("tool0"), collisions=CollisionAvoidance(scene))
    controller = fik.FeedbackController(solver)
    model = CollisionModel(robot, scene, self_collisions=False)
    closest = np.inf
    for tick in range(1500):
        q = controller.step(tool)
        if tick % 10 == 0:
            closest = min(closest, model.min_distance(q, (tick + 1) * solver.dt))
    assert closest >= SAFETY - 1e-3


def test_the_benchs_spheres_sit_where_it_says(panda: fik.Robot) -> None:
    """bench --collisions places its spheres 4 cm from the Panda's bodies by bisection."""
    from feedback_ik_bench.tables import _at_distance

    bodies = CollisionModel(panda, self_collisions=False)
    bodies.update(panda.home)
    direction = np.array([1.0, 0.0, 0.3]) / np.linalg.norm([1.0, 0.0, 0.3])
    centre = _at_distance(bodies, bodies.geometry_data.oMg[3].translation.copy(), direction, 0.04)
    scene = Scene()
    scene.add_sphere("probe", 0.01, centre)
    assert CollisionModel(panda, scene, self_collisions=False).min_distance(panda.home) == pytest.approx(0.04, abs=1e-6)


def test_collision_avoidance_is_a_constraint() -> None:
    """``CollisionAvoidance`` in ``constraints=[...]`` is ``collisions=`` (``track`` and the
    controller, with its distance record) and ``avoid_collisions=`` (``solve``): the same runs,
    bit for bit, beside another constraint; given twice, it is refused by name."""
    robot, forearm, tool = ur5_forearm_and_pose()
    scene = Scene()
    scene.add_sphere("ball", 0.05, forearm + np.array([0.0, 0.15, 0.0]))  # within d_i of the forearm
    avoidance, speed = CollisionAvoidance(scene), fik.JointVelocityLimits(2.0)
    hold = fik.PoseFunctionTrajectory(lambda t: tool * pin.SE3(np.eye(3), np.array([0.0, 0.05 * t, 0.0])), 0.3)
    task = fik.PoseTask("tool0")
    shorthand = fik.FeedbackIK(robot, task, collisions=avoidance, constraints=[speed])
    spelled = fik.FeedbackIK(robot, task, constraints=[avoidance, speed])
    runs = [solver.track(hold, progress=False) for solver in (shorthand, spelled)]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    np.testing.assert_array_equal(runs[0].min_distance, runs[1].min_distance)
    assert SAFETY - 1e-3 <= runs[0].min_distance.min() < avoidance.influence_distance  # the rows were on
    poses = hold.poses(hold.sample_times(spelled.dt))
    controller = fik.FeedbackController(spelled)
    ticks = np.array([controller.q] + [controller.step(a, b) for a, b in itertools.pairwise(poses)])
    np.testing.assert_array_equal(ticks, runs[0].q)
    target = robot.transform_frame_to_world(runs[0].q[-1])
    answers = [
        fik.solve(robot, target, avoid_collisions=avoidance, rng=np.random.default_rng(1)),
        fik.solve(robot, target, constraints=[avoidance], rng=np.random.default_rng(1)),
    ]
    np.testing.assert_array_equal(answers[0].q, answers[1].q)
    assert answers[0].success and answers[0].clearance is not None
    with pytest.raises(InvalidParameterError, match="collision avoidance was given 2 times"):
        fik.FeedbackIK(robot, task, collisions=avoidance, constraints=[avoidance])
    with pytest.raises(InvalidParameterError, match="collision avoidance was given more than once"):
        fik.solve(robot, target, avoid_collisions=avoidance, constraints=[avoidance])


FLAT_OBJ = "v 0 0 0\nv 0.2 0 0\nv 0.2 0.1 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 4\n"


def test_a_flat_mesh_gets_a_hull_that_contains_it_not_a_crash(tmp_path: Path) -> None:
    """A plate (every vertex in one plane) crashed the process in qhull (exit -11, no message).
    Checked in a child process, so that a crash fails this test rather than the suite: the
    hull is grown by 1 mm about the plane, with a warning naming the mesh, and distances to it
    are the plate's less that millimetre."""
    (tmp_path / "plate.obj").write_text(FLAT_OBJ)
    (tmp_path / "segment.obj").write_text("v 0 0 0\nv 0.1 0 0\nv 0.2 0 0\nf 1 2 3\n")
    code = f"""
import warnings, numpy as np, pinocchio as pin, coal
import feedback_ik as fik
from feedback_ik.collision import CollisionModel
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    scene = fik.Scene()
    scene.add_mesh("plate", {str(tmp_path / "plate.obj")!r}, position=(0.5, 0.0, 0.3))
    scene.add_mesh("segment", {str(tmp_path / "segment.obj")!r}, position=(0.0, 0.5, 0.3))
messages = [str(w.message) for w in caught]
assert any("'plate'" in m and "flat" in m and "a plane" in m for m in messages), messages
assert any("'segment'" in m and "a line" in m for m in messages), messages
plate = scene["plate"] if hasattr(scene, "__getitem__") else [o for o in scene if o.name == "plate"][0]
ball = coal.Sphere(0.01)
request, result = coal.DistanceRequest(), coal.DistanceResult()
above = coal.Transform3s(np.eye(3), np.array([0.6, 0.05, 0.4]))
d = coal.distance(plate.geometry, coal.Transform3s(np.eye(3), np.array([0.5, 0.0, 0.3])), ball, above, request, result)
assert abs(d - (0.1 - 0.001 - 0.01)) < 1e-6, d
print("ok")
"""
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert completed.returncode == 0, (completed.returncode, completed.stderr[-2000:])
    assert completed.stdout.strip().endswith("ok")


def test_a_mesh_without_vertices_or_with_a_non_finite_one_is_refused_by_name(tmp_path: Path) -> None:
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n")
    with pytest.raises(InvalidParameterError, match=r"mesh obstacle 'bad' .*(non-finite|no triangles)"):
        fik.Scene().add_mesh("bad", tmp_path / "bad.obj", position=(0.0, 0.0, 0.0))


def test_a_lowered_margin_is_a_warning_that_names_the_pairs() -> None:
    """A self pair closer than d_s at home keeps half its home distance: said only in
    ``notes``, which nobody reads. It is now a warning listing the pairs and their distances."""
    z1 = fik.load_robot("z1")
    with pytest.warns(fik.FeedbackIKWarning, match=r"collision margins lowered: 3 self pairs .* link00_0-link02_0"):
        fik.FeedbackIK(z1, fik.PoseTask(z1.end_effector), collisions=fik.CollisionAvoidance(safety_distance=0.03))
    with warnings.catch_warnings():
        warnings.simplefilter("error", fik.FeedbackIKWarning)
        fik.FeedbackIK(z1, fik.PoseTask(z1.end_effector), collisions=fik.CollisionAvoidance(safety_distance=0.005))


def test_a_flat_meshs_hull_is_grown_along_its_flat_direction_alone() -> None:
    """A square's hull is the square moved 1 mm both ways along its normal (8 points, its
    thickness 2 mm, its extent in the plane 1 m), with a warning that names it; a cube's hull is
    its own 8 corners, with no warning."""
    import coal

    from feedback_ik.scene import FLAT_THICKNESS, convex_hull

    def mesh(points: list[list[float]], triangles: list[list[int]]) -> coal.BVHModelOBBRSS:
        model = coal.BVHModelOBBRSS()
        model.beginModel(len(triangles), len(points))
        model.addVertices(np.array(points, dtype=float))
        model.addTriangles(np.array(triangles))
        model.endModel()
        return model

    square = mesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]])
    with pytest.warns(fik.FeedbackIKWarning, match="a square is flat .*lie on a plane"):
        hull = convex_hull(square, "a square")
    points = (
        np.array([hull.points(i) for i in range(hull.num_points)]) if callable(getattr(hull, "points", None)) else None
    )
    assert hull.num_points == 8
    if points is not None:
        assert np.ptp(points[:, 2]) == pytest.approx(2 * FLAT_THICKNESS) and np.ptp(points[:, 0]) == pytest.approx(1.0)
    cube = mesh([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], [[0, 1, 2], [1, 2, 3]])
    with warnings.catch_warnings():
        warnings.simplefilter("error", fik.FeedbackIKWarning)
        assert convex_hull(cube, "a cube").num_points == 8
