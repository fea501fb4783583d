"""The viewer draws every link of a mesh robot where Pinocchio places it.

The exported HTML page is rendered by a real headless Chromium, and the test looks at the
pixels where the hand and the link that carries it project, through meshcat's camera: robot
there, not sky. pybullet's Panda used to lose its forearm, its link 7 and part of its hand,
since three.js cannot merge mesh files whose parts carry different vertex attributes.
"""

from __future__ import annotations

import math
import os
import textwrap
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from browser import CHROMIUM, screenshot_file

import feedback_ik as fik
from feedback_ik.meshes import browser_mesh, mesh_triangles
from feedback_ik.results import TrackingResult
from feedback_ik.viewer import CAMERA_FIELD_OF_VIEW, Viewer

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("CI"),
    reason="Debian's chromium is not installed (.ci/run installs it; CI never skips this)",
)

WIDTH, HEIGHT = 800, 600  # tests/browser.py's window


def project(
    point_in_world: np.ndarray, camera_in_world: np.ndarray, target_in_world: np.ndarray
) -> tuple[float, float]:
    """Pixel (column, row) of a world point through meshcat's camera: at ``camera_in_world``,
    looking at ``target_in_world``, world z up, vertical field of view CAMERA_FIELD_OF_VIEW."""
    forward = (target_in_world - camera_in_world) / np.linalg.norm(target_in_world - camera_in_world)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    ray = point_in_world - camera_in_world
    depth = ray @ forward
    tangent = math.tan(math.radians(CAMERA_FIELD_OF_VIEW) / 2.0)
    x_ndc = (ray @ right) / (depth * tangent * WIDTH / HEIGHT)
    y_ndc = (ray @ up) / (depth * tangent)
    return (x_ndc + 1.0) / 2.0 * WIDTH, (1.0 - y_ndc) / 2.0 * HEIGHT


SKY_TOP, SKY_BOTTOM = np.array([135.0, 206.0, 250.0]), np.array([25.0, 25.0, 112.0])  # meshcat's background


def is_robot(image: np.ndarray, column: float, row: float) -> bool:
    """The 5 x 5 patch at a pixel is mostly not meshcat's sky: the background is a vertical
    gradient from (135, 206, 250) at the top to (25, 25, 112) at the bottom, and a pixel more
    than 40 away from it at its row is something drawn (whatever the robot's colours)."""
    c, r = round(column), round(row)
    patch = image[r - 2 : r + 3, c - 2 : c + 3].astype(float)
    rows = np.arange(r - 2, r + 3, dtype=float)[:, None, None] / (image.shape[0] - 1)
    sky = SKY_TOP + (SKY_BOTTOM - SKY_TOP) * rows
    drawn = np.linalg.norm(patch - sky, axis=2) > 40.0
    return bool(drawn.mean() > 0.6)


def standing_run(robot: fik.Robot, frame: str) -> TrackingResult:
    """A short run that holds the home pose of ``frame``, so every frame of the animation
    shows the robot at home."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.home)
    pose = pin.SE3(data.oMf[robot.frame_id(frame)])
    return fik.FeedbackIK(robot, fik.PoseTask(frame)).track(fik.PoseFunctionTrajectory(lambda t: pose, 0.2))


def pybullet_panda() -> fik.Robot:
    pybullet_data = pytest.importorskip("pybullet_data", reason="the sim extra (pybullet) ships this URDF")
    return fik.load_urdf(Path(pybullet_data.getDataPath()) / "franka_panda/panda.urdf")


ROBOTS = {
    "pybullet_panda": (pybullet_panda, "panda_hand", "panda_link7"),
    "stock_panda": (lambda: fik.load_robot("panda"), "panda_hand", "panda_link7"),
}


@needs_chromium
@pytest.mark.parametrize("name", ROBOTS)
def test_the_hand_is_drawn_attached_to_the_arm(name: str, tmp_path: Path) -> None:
    load, hand, flange = ROBOTS[name]
    robot = load()
    run = standing_run(robot, hand)
    with Viewer(robot) as viewer:
        page = viewer.save_html(run, tmp_path / f"{name}.html")
        camera = viewer.camera_position_in_world
        target = viewer.camera_target_in_world
        assert camera[2] > viewer.floor_height + 0.2  # from above the floor
    image = screenshot_file(page)
    if name == "stock_panda":
        assert_framed_in_the_middle(image)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.home)
    hand_pose = data.oMf[robot.model.getFrameId(hand)]
    flange_pose = data.oMf[robot.model.getFrameId(flange)]
    # The hand's body, 3 cm out along its z, and the link that carries it, from its joint to the hand.
    points = {"hand": hand_pose.act(np.array([0.0, 0.0, 0.03]))}
    for share in (0.25, 0.5, 0.75):
        points[f"flange {share}"] = (1.0 - share) * flange_pose.translation + share * hand_pose.translation
    missing = []
    for label, point in points.items():
        column, row = project(point, camera, target)
        assert 3 <= column < WIDTH - 3 and 3 <= row < HEIGHT - 3, f"{label} projects off the picture"
        if not is_robot(image, column, row):
            missing.append(f"{label} at pixel ({column:.0f}, {row:.0f})")
    assert not missing, f"sky where the robot should be: {missing}"


@needs_chromium
@pytest.mark.parametrize("name", ["pybullet_panda", "ur5"])
def test_every_mesh_is_drawn_where_pinocchio_places_it(name: str, tmp_path: Path) -> None:
    """The centre of each visual mesh, placed by Pinocchio, projects onto robot pixels. Through
    the browser's own parsers, pybullet's Panda lost links 5 and 6 and the UR5 its shoulder
    shell (and, by the same check, the UR10 a wrist shell and the SO-101 15 of its 17 STL
    meshes; its 10 MB page takes 15-40 s to render in software here, too long for the suite)."""
    robot = pybullet_panda() if name == "pybullet_panda" else fik.load_robot(name)
    with Viewer(robot) as viewer:
        page = viewer.save_html(standing_run(robot, robot.end_effector), tmp_path / f"{name}.html")
        camera = viewer.camera_position_in_world
        target = viewer.camera_target_in_world
        visual_model, visual_data, data = viewer.visual_model, viewer.visual_data, viewer._data
        pin.forwardKinematics(robot.model, data, robot.home)
        pin.updateGeometryPlacements(robot.model, data, visual_model, visual_data)
        centres = {
            visual.name: visual_data.oMg[index].act(
                mesh_triangles(visual.meshPath)[0].mean(axis=0).astype(float) * np.asarray(visual.meshScale)
            )
            for index, visual in enumerate(visual_model.geometryObjects)
            if Path(visual.meshPath).suffix.lower() in (".obj", ".stl", ".dae")
        }
    image = screenshot_file(page)
    assert len(centres) >= 7
    missing = [label for label, centre in centres.items() if not is_robot(image, *project(centre, camera, target))]
    assert not missing, f"no robot where these meshes should be: {missing}"


def test_the_cameras_target_projects_to_the_middle_of_the_picture() -> None:
    """The camera looks at its target, whatever its distance and direction."""
    for camera, target in ((np.array([1.0, 0.5, 0.8]), np.zeros(3)), (np.array([-2.0, 3.0, 1.0]), np.ones(3))):
        assert project(target, camera, target) == pytest.approx((WIDTH / 2, HEIGHT / 2))


OBJ_MIXED = textwrap.dedent(
    """\
    o textured
    v 0 0 0
    v 1 0 0
    v 0 1 0
    vt 0 0
    vt 1 0
    vt 0 1
    f 1/1 2/2 3/3
    o plain
    v  0 0 1
    v  1 0 1
    v  0 1 1
    v  1 1 1
    f  4 5 6
    f  5 7 6
    """
)


def test_an_obj_whose_parts_differ_is_sent_as_all_of_its_triangles(tmp_path: Path) -> None:
    path = tmp_path / "mixed.obj"
    path.write_text(OBJ_MIXED)
    vertices, faces = mesh_triangles(str(path))
    assert faces.shape == (3, 3)
    corners = {tuple(v) for v in vertices[faces.reshape(-1)].tolist()}
    assert corners == {(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (0, 1, 1), (1, 1, 1)}
    mesh = browser_mesh(str(path))
    assert mesh is not None and mesh.faces.shape == (3, 3)
    assert browser_mesh(str(tmp_path / "missing.obj")) is None  # then Pinocchio's own route tries


@needs_chromium
def test_obstacles_of_a_collision_run_are_drawn_where_they_are(tmp_path: Path) -> None:
    """A run with collision avoidance exports its obstacles: a green ball beside the UR5 shows
    green at its projected centre; the plot gains the minimum-distance panel against d_s."""
    robot = fik.load_robot("ur5")
    centre = np.array([0.3, -0.45, 0.3])
    scene = fik.Scene()
    scene.add_sphere("ball", 0.06, centre, color=0x20C040)
    solver = fik.FeedbackIK(robot, fik.PoseTask("tool0"), collisions=fik.CollisionAvoidance(scene))
    run = solver.track(fik.se3_test_path(robot, duration=0.3), progress=False)
    assert [o.name for o in run.scene] == ["ball"] and run.closest_points.shape == (run.t.size, 2, 3)
    with Viewer(robot) as viewer:
        page = viewer.save_html(run, tmp_path / "ball.html")
        camera = viewer.camera_position_in_world
        target = viewer.camera_target_in_world
    image = screenshot_file(page)
    column, row = project(centre, camera, target)
    c, r = round(column), round(row)
    patch = image[r - 3 : r + 4, c - 3 : c + 4].astype(int)
    green = (patch[..., 1] > patch[..., 0] + 40) & (patch[..., 1] > patch[..., 2] + 20)  # see-through green
    assert is_robot(image, column, row) and green.mean() > 0.5, f"no green ball at its pixel ({c}, {r})"
    pytest.importorskip("matplotlib", reason="the plot extra draws the figure")
    from feedback_ik.plots import draw_result

    figure = draw_result(run)
    distance = figure.axes[-1]
    assert len(figure.axes) == 4 and distance.get_title() == "collision margin"
    assert any(np.allclose(line.get_ydata(), 20.0) for line in distance.get_lines())


def assert_framed_in_the_middle(image: np.ndarray) -> None:
    """The exported page looked at the Panda's base from its floor: the robot filled the top
    half and the bottom half was empty. The camera aims at the middle of the robot: the middle
    of its grey body (grey pixels whose 5 x 5 neighbourhood is all grey, without the thin axes
    and grid lines) is within 12 % of the picture's middle."""
    image = image.astype(float)
    grey = (image.max(axis=2) - image.min(axis=2) < 30.0) & (image.mean(axis=2) > 110.0)
    body = grey.copy()
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            body &= np.roll(np.roll(grey, dy, axis=0), dx, axis=1)
    ys, xs = np.nonzero(body)
    assert body.mean() > 0.03, "hardly any robot drawn"
    middle_x, middle_y = (xs.min() + xs.max()) / 2 / WIDTH, (ys.min() + ys.max()) / 2 / HEIGHT
    assert abs(middle_x - 0.5) < 0.12 and abs(middle_y - 0.5) < 0.12, (middle_x, middle_y)
