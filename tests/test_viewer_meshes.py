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
from feedback_ik.meshes import browser_mesh, collada_parts_agree, mesh_triangles
from feedback_ik.viewer import CAMERA_FIELD_OF_VIEW, Viewer

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("CI"),
    reason="Debian's chromium is not installed (.ci/run installs it; CI never skips this)",
)

WIDTH, HEIGHT = 800, 600  # tests/browser.py's window


def project(point_in_world: np.ndarray, camera_in_world: np.ndarray) -> tuple[float, float]:
    """Pixel (column, row) of a world point through meshcat's camera: at ``camera_in_world``,
    looking at the origin, world z up, vertical field of view CAMERA_FIELD_OF_VIEW."""
    forward = -camera_in_world / np.linalg.norm(camera_in_world)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    ray = point_in_world - camera_in_world
    depth = ray @ forward
    tangent = math.tan(math.radians(CAMERA_FIELD_OF_VIEW) / 2.0)
    x_ndc = (ray @ right) / (depth * tangent * WIDTH / HEIGHT)
    y_ndc = (ray @ up) / (depth * tangent)
    return (x_ndc + 1.0) / 2.0 * WIDTH, (1.0 - y_ndc) / 2.0 * HEIGHT


def is_robot(image: np.ndarray, column: float, row: float) -> bool:
    """The 5 x 5 patch at a pixel is mostly robot: grey, white or black, not meshcat's blue sky
    (its gradient runs from (135, 206, 250) down to (25, 25, 112), blue well above red)."""
    c, r = round(column), round(row)
    patch = image[r - 2 : r + 3, c - 2 : c + 3].reshape(-1, 3).astype(int)
    grey = np.abs(patch[:, 2] - patch[:, 0]) < 40
    return bool(grey.mean() > 0.6)


def standing_run(robot: fik.Robot, frame: str) -> fik.TrackingResult:
    """A short run that holds the home pose of ``frame``, so every frame of the animation
    shows the robot at home."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.home)
    pose = pin.SE3(data.oMf[robot.model.getFrameId(frame)])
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
    image = screenshot_file(page)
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
        column, row = project(point, camera)
        assert 3 <= column < WIDTH - 3 and 3 <= row < HEIGHT - 3, f"{label} projects off the picture"
        if not is_robot(image, column, row):
            missing.append(f"{label} at pixel ({column:.0f}, {row:.0f})")
    assert not missing, f"sky where the robot should be: {missing}"


def test_the_world_origin_projects_to_the_middle_of_the_picture() -> None:
    """meshcat's camera looks at the origin, whatever its distance and direction."""
    for camera in (np.array([1.0, 0.5, 0.8]), np.array([-2.0, 3.0, 1.0])):
        assert project(np.zeros(3), camera) == pytest.approx((WIDTH / 2, HEIGHT / 2))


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
    assert vertices.shape == (9, 3)
    # Every face has its own corners (face normals), at the file's coordinates.
    assert sorted(faces.reshape(-1).tolist()) == list(range(9))
    assert {tuple(v) for v in vertices.tolist()} == {
        (0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (0, 1, 1), (1, 1, 1)
    }  # fmt: skip
    mesh = browser_mesh(str(path))
    assert mesh is not None and mesh.faces.shape == (3, 3)


def collada(primitives: str) -> str:
    return textwrap.dedent(
        f"""\
        <?xml version="1.0"?>
        <COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
          <library_geometries>
            <geometry id="g"><mesh>
              <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
              {primitives}
            </mesh></geometry>
          </library_geometries>
        </COLLADA>
        """
    )


def test_collada_parts_agree_only_when_every_primitive_carries_the_same_attributes(tmp_path: Path) -> None:
    same = collada(
        '<triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/>'
        '<input semantic="NORMAL" source="#n" offset="1"/></triangles>'
        '<polylist count="1"><input semantic="VERTEX" source="#v" offset="0"/>'
        '<input semantic="NORMAL" source="#n" offset="1"/></polylist>'
    )
    differ = collada(
        '<triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/>'
        '<input semantic="NORMAL" source="#n" offset="1"/></triangles>'
        '<triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/>'
        '<input semantic="NORMAL" source="#n" offset="1"/>'
        '<input semantic="TEXCOORD" source="#t" offset="2" set="0"/></triangles>'
    )
    for text, expected in ((same, True), (differ, False), ("<COLLADA", False)):
        path = tmp_path / "mesh.dae"
        path.write_text(text)
        assert collada_parts_agree(path) is expected


def test_stock_collada_meshes_go_to_the_browser_with_their_own_materials() -> None:
    """example-robot-data's COLLADA meshes all agree, so they keep their colours."""
    meshes = [g.meshPath for g in fik.load_robot("ur5").visual_model().geometryObjects]
    assert meshes and all(path.endswith(".dae") for path in meshes)
    assert all(browser_mesh(path) is None for path in meshes)
