"""Visual geometry: package:// mesh URIs resolve to real files, primitives need none."""

from __future__ import annotations

from pathlib import Path

import pytest

import feedback_ik as fik
from feedback_ik.exceptions import URDFError
from feedback_ik.urdf import resolve_mesh_uri


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_stock_arm_meshes_resolve(name: str, request: pytest.FixtureRequest) -> None:
    robot: fik.Robot = request.getfixturevalue(name)
    geometry = robot.visual_model()
    assert geometry.ngeoms > robot.nv
    for geometry_object in geometry.geometryObjects:
        assert Path(geometry_object.meshPath).is_file(), geometry_object.meshPath
        assert geometry_object.parentJoint < robot.model.njoints


def test_scara_is_primitive_geometry(scara: fik.Robot) -> None:
    geometry = scara.visual_model()
    assert {o.meshPath for o in geometry.geometryObjects} <= {"BOX", "CYLINDER"}
    assert geometry.ngeoms == 6


def test_missing_mesh_names_the_uri(scara: fik.Robot) -> None:
    xml = scara.urdf_xml.replace(
        '<geometry><box size="0.08 0.03 0.03"/></geometry>',
        '<geometry><mesh filename="package://nowhere/meshes/tool.stl"/></geometry>',
    )
    with pytest.warns(fik.FeedbackIKWarning, match=r"mesh 'package://nowhere/meshes/tool\.stl' not found"):
        robot = fik.load_urdf(xml, end_effector="tool", home=scara.home)
    with pytest.raises(URDFError, match=r"mesh 'package://nowhere/meshes/tool.stl' not found"):
        robot.visual_model()


def test_package_uri_resolution(tmp_path: Path) -> None:
    mesh = tmp_path / "my_pkg" / "meshes" / "link.stl"
    mesh.parent.mkdir(parents=True)
    mesh.write_text("solid empty\nendsolid empty\n")
    assert resolve_mesh_uri("package://my_pkg/meshes/link.stl", [tmp_path]) == mesh
    assert resolve_mesh_uri("package://other_pkg/meshes/link.stl", [tmp_path]) is None
    assert resolve_mesh_uri("meshes/link.stl", [], base=tmp_path / "my_pkg") == mesh
    assert resolve_mesh_uri(f"file://{mesh}", []) == mesh
