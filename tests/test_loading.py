"""Loading robots: from a URDF path, from URDF text, by stock name; and the errors of each."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik import FeedbackIKError, list_robots, load_robot, load_urdf
from feedback_ik.cli import main
from feedback_ik.exceptions import FrameNotFoundError, RobotNotFoundError, URDFError
from feedback_ik.robots import robot_descriptor

SCARA_URDF = Path(__file__).resolve().parents[1] / "urdf" / "scara.urdf"


@pytest.fixture(scope="module")
def scara_xml() -> str:
    return SCARA_URDF.read_text(encoding="utf-8")


def test_load_by_path(scara_xml):
    robot = load_urdf(SCARA_URDF)
    assert robot.name == "scara"
    assert robot.nq == 4
    assert robot.urdf_path == SCARA_URDF
    assert robot.urdf_xml == scara_xml


def test_load_by_path_given_as_string():
    robot = load_urdf(str(SCARA_URDF))
    assert robot.nq == 4
    assert robot.urdf_path == SCARA_URDF


def test_load_by_xml_string(scara_xml):
    robot = load_urdf(scara_xml)
    assert robot.name == "scara"
    assert robot.joint_names == ("theta1", "theta2", "d3", "theta4")
    assert robot.urdf_path is None
    assert robot.urdf_xml == scara_xml


def test_default_end_effector_is_the_tip_link():
    assert load_urdf(SCARA_URDF).end_effector == "tool"


def test_default_home_is_within_limits():
    robot = load_urdf(SCARA_URDF)
    assert np.all(robot.home >= robot.lower_limits)
    assert np.all(robot.home <= robot.upper_limits)


def test_models_from_string_and_path_agree_on_fk(scara_xml, rng):
    from_path, from_string = load_urdf(SCARA_URDF), load_urdf(scara_xml)
    for _ in range(50):
        q = from_path.random_configuration(rng)
        for frame in ("tool", "link2", "link4"):
            a = from_path.transform_frame_to_world(q, frame)
            b = from_string.transform_frame_to_world(q, frame)
            np.testing.assert_array_equal(a.homogeneous, b.homogeneous)


def test_stock_scara_matches_its_urdf(scara, rng):
    direct = load_urdf(SCARA_URDF)
    for _ in range(20):
        q = scara.random_configuration(rng)
        np.testing.assert_allclose(
            scara.transform_frame_to_world(q).homogeneous,
            direct.transform_frame_to_world(q, "tool").homogeneous,
            atol=1e-15,
        )


@pytest.mark.parametrize(
    ("name", "dof", "end_effector"),
    [("scara", 4, "tool"), ("ur5", 6, "tool0"), ("panda", 7, "panda_hand_tcp")],
)
def test_load_by_name(name, dof, end_effector):
    robot = load_robot(name)
    assert robot.name == name
    assert robot.nq == robot.nv == dof
    assert robot.end_effector == end_effector
    assert robot.end_effector in robot.frame_names
    assert robot.home.shape == (dof,)


def test_each_load_gets_its_own_data_buffer():
    first, second = load_robot("scara"), load_robot("scara")
    assert first.data is not second.data


def test_panda_fingers_are_locked(panda):
    assert panda.nq == panda.nv == 7
    assert not any("finger" in joint for joint in panda.joint_names)
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))


def test_robot_list_contains_the_stock_robots():
    names = [descriptor.name for descriptor in list_robots()]
    assert {"scara", "ur5", "panda"} <= set(names)
    assert names == sorted(names)


def test_descriptors_point_at_existing_urdfs():
    for descriptor in list_robots():
        assert descriptor.urdf_path.is_file(), descriptor


def test_unknown_robot_name_lists_known_robots():
    with pytest.raises(RobotNotFoundError) as excinfo:
        load_robot("nope")
    message = str(excinfo.value)
    assert "'nope'" in message
    for name in ("scara", "ur5", "panda"):
        assert name in message
    assert isinstance(excinfo.value, FeedbackIKError)
    assert isinstance(excinfo.value, KeyError)


def test_unknown_robot_name_suggests_a_close_match():
    with pytest.raises(RobotNotFoundError, match=r"did you mean 'scara'\?"):
        load_robot("scar")


def test_unknown_frame_suggests_close_match_and_lists_frames(scara):
    with pytest.raises(FrameNotFoundError) as excinfo:
        scara.frame_id("tol")
    message = str(excinfo.value)
    assert "unknown frame 'tol'" in message
    assert "did you mean 'tool'?" in message
    assert "Known frames:" in message
    for frame in ("base_link", "link1", "link4", "tool"):
        assert frame in message
    assert isinstance(excinfo.value, FeedbackIKError)


def test_unknown_end_effector_at_load_raises_frame_not_found():
    with pytest.raises(FrameNotFoundError, match="did you mean 'tool'"):
        load_urdf(SCARA_URDF, end_effector="tol")


def test_missing_file_raises_urdf_error(tmp_path):
    missing = tmp_path / "missing.urdf"
    with pytest.raises(URDFError, match="not found") as excinfo:
        load_urdf(missing)
    assert str(missing) in str(excinfo.value)


@pytest.mark.parametrize("text", ["", "   \n\t"])
def test_empty_string_raises_urdf_error(text):
    with pytest.raises(URDFError, match="empty URDF"):
        load_urdf(text)


def test_empty_file_raises_urdf_error(tmp_path):
    path = tmp_path / "empty.urdf"
    path.write_text("   \n", encoding="utf-8")
    with pytest.raises(URDFError, match="empty URDF file") as excinfo:
        load_urdf(path)
    assert "empty.urdf" in str(excinfo.value)


def test_malformed_xml_string_raises_urdf_error():
    with pytest.raises(URDFError, match="not valid XML"):
        load_urdf('<robot name="r"><link name="a"></robot>')


def test_non_xml_file_raises_urdf_error(tmp_path):
    path = tmp_path / "notes.urdf"
    path.write_text("hello, this is not XML\n", encoding="utf-8")
    with pytest.raises(URDFError, match="not valid XML") as excinfo:
        load_urdf(path)
    assert "notes.urdf" in str(excinfo.value)


def test_wrong_root_element_raises_urdf_error():
    with pytest.raises(URDFError, match=r"root element is <model>, expected <robot>"):
        load_urdf('<model name="r"><link name="a"/></model>')


def test_robot_without_links_raises_urdf_error():
    with pytest.raises(URDFError, match="no <link>"):
        load_urdf('<robot name="r"/>')


def test_broken_kinematic_tree_raises_urdf_error():
    xml = (
        '<robot name="r"><link name="a"/>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="missing"/>'
        '<axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    with pytest.raises(URDFError, match="joint 'j' names child link 'missing', which does not exist; links: a"):
        load_urdf(xml)


def test_a_floating_base_on_a_urdf_whose_base_already_floats_is_refused(tmp_path) -> None:
    """A URDF with its own floating joint from a world link, loaded with floating_base=True,
    stacked two free-flyers (12 base velocities): refused, naming the joint."""

    text = """<robot name="floater">
  <link name="world"/>
  <link name="base"><inertial><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"><inertial><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="free" type="floating"><parent link="world"/><child link="base"/></joint>
  <joint name="j1" type="revolute"><parent link="base"/><child link="tip"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""
    path = tmp_path / "floater.urdf"
    path.write_text(text)
    robot = load_urdf(path, end_effector="tip")
    assert robot.nv == 7  # its own free flyer and the joint
    with pytest.raises(URDFError, match=r"already has the joint 'free' of type floating or planar"):
        load_urdf(path, end_effector="tip", floating_base=True)


_ARM_XACRO = """<?xml version="1.0"?>
<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="length" default="0.3"/>
  <xacro:property name="L" value="$(arg length)"/>
  <xacro:include filename="segment.xacro"/>
  <link name="base"/>
  <xacro:segment name="l1" parent="base" z="0.1"/>
  <xacro:segment name="l2" parent="l1" z="${L}"/>
  <xacro:segment name="tool" parent="l2" z="${L}"/>
</robot>
"""
_SEGMENT_XACRO = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="segment" params="name parent z">
    <link name="${name}"><inertial><mass value="1"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <joint name="${name}_joint" type="revolute"><parent link="${parent}"/><child link="${name}"/>
      <origin xyz="0 0 ${z}"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  </xacro:macro>
</robot>
"""


def test_a_xacro_file_loads_with_its_includes_and_arguments(tmp_path, capsys) -> None:
    """A .xacro file was refused as "<robot> has no <link>" with no word of xacro."""
    (tmp_path / "segment.xacro").write_text(_SEGMENT_XACRO)
    path = tmp_path / "arm.xacro"
    path.write_text(_ARM_XACRO)
    robot = load_urdf(path)
    assert robot.nq == 3 and robot.end_effector == "tool"
    assert robot.transform_frame_to_world(np.zeros(3)).translation[2] == pytest.approx(0.7)
    longer = load_urdf(path, xacro_args={"length": "0.5"})
    assert longer.transform_frame_to_world(np.zeros(3)).translation[2] == pytest.approx(1.1)
    assert main(["inspect", str(path)]) == 0 and "tool" in capsys.readouterr().out
    # On the command line, --xacro-arg NAME:=VALUE sets them, as xacro's own NAME:=VALUE does.
    saved = tmp_path / "run.npz"
    argv = ["track", "--robot", str(path), "--xacro-arg", "length:=0.5", "--duration", "0.2", "--save", str(saved)]
    assert main([*argv, "--json"]) == 0 and json.loads(capsys.readouterr().out)["frame"] == "tool"
    run = np.load(saved)
    reached = longer.transform_frame_to_world(run["q"][0], "tool").translation
    assert np.linalg.norm(run["x"][0][:3] - reached) <= 1e-6  # the 0.5 m links, not the default 0.3 m
    assert np.linalg.norm(robot.transform_frame_to_world(run["q"][0], "tool").translation - reached) > 0.1
    assert main(["inspect", str(path), "--xacro-arg", "length=0.5"]) == 2
    assert "expected NAME:=VALUE" in capsys.readouterr().err
    assert main(["inspect", "ur5", "--xacro-arg", "length:=0.5"]) == 2
    assert "--xacro-arg applies to a .xacro path" in capsys.readouterr().err
    (tmp_path / "broken.xacro").write_text(_ARM_XACRO.replace("${L}", "${nothing}"))
    with pytest.raises(URDFError, match=r"broken.xacro: xacro could not expand it: name 'nothing' is not"):
        load_urdf(tmp_path / "broken.xacro")


def test_a_namespaced_attribute_loads_as_pinocchio_reads_it() -> None:
    """A drake: attribute whose prefix the file never declares was refused as "not valid XML:
    unbound prefix", though urdfdom (and so Pinocchio) reads the file."""
    xml = (
        '<?xml version="1.0"?><robot name="r"><link name="base"/><link name="tip" drake:compliance="1">'
        '<drake:collision_filter_group name="g"/></link><joint name="j" type="revolute" drake:damping="0.1">'
        '<parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    assert load_urdf(xml).nq == 1
    declared = xml.replace('<robot name="r">', '<robot name="r" xmlns:drake="http://drake.mit.edu">')
    assert load_urdf(declared).nq == 1
    with pytest.raises(URDFError, match="not valid XML: mismatched tag"):
        load_urdf(xml.replace("</link><joint", "<joint", 1))


@pytest.mark.parametrize("urdf_name", ["main", "robot", ""])
def test_a_robot_with_a_generic_urdf_name_is_named_after_its_file(urdf_name: str, tmp_path) -> None:
    """Two exported robots both loaded as "main", the URDF's name."""
    xml = (
        f'<robot name="{urdf_name}"><link name="base"/><link name="tip"/><joint name="j" type="revolute">'
        '<parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    (tmp_path / "gripper_left.urdf").write_text(xml)
    assert load_urdf(tmp_path / "gripper_left.urdf").name == "gripper_left"
    assert load_urdf(tmp_path / "gripper_left.urdf", name="mine").name == "mine"
    (tmp_path / "named.urdf").write_text(xml.replace(f'name="{urdf_name}"', 'name="arm7"', 1))
    assert load_urdf(tmp_path / "named.urdf").name == "arm7"


def test_a_urdf_with_a_stray_xacro_element_loads_as_a_urdf(monkeypatch) -> None:
    """Talos's URDFs keep a stray <xacro:property> from their expansion: they are URDFs, loaded
    as they are, with or without the xacro package (here made unimportable)."""
    monkeypatch.setitem(sys.modules, "xacro", None)
    talos = robot_descriptor("talos").urdf_path
    assert "<xacro:property" in talos.read_text()
    assert load_urdf(talos, end_effector="gripper_left_base_link").nq > 30
    macros_only = _SEGMENT_XACRO.replace("<robot ", '<robot name="m" ')
    with pytest.raises(URDFError, match=r"has no <link>.*it holds xacro macros: load it as a \.xacro file"):
        load_urdf(macros_only)
    with pytest.raises(URDFError, match=r"expanding it needs xacro \(pip install 'feedback-ik\[xacro\]'\)"):
        load_urdf(macros_only, xacro_args={})


def _arm_with(*extras: str) -> str:
    """A 3-joint arm ending in a flange and a tool frame, with extra fixed links on the wrist."""
    links = "".join(f'<link name="{name}"/>' for name in ("base", "l1", "l2", "wrist", "flange", "tool0", *extras))
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="{p}"/><child link="{c}"/><origin xyz="0 0 0.3"/>'
        '<axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>'
        for i, (p, c) in enumerate([("base", "l1"), ("l1", "l2"), ("l2", "wrist")])
    )
    fixed = "".join(
        f'<joint name="f_{c}" type="fixed"><parent link="{p}"/><child link="{c}"/><origin xyz="0.1 0 {z}"/></joint>'
        for p, c, z in [("wrist", "flange", 0.05), ("flange", "tool0", 0.0)] + [("wrist", e, 0.4) for e in extras]
    )
    return f'<robot name="arm">{links}{joints}{fixed}</robot>'


@pytest.mark.parametrize("extra", ["camera_link", "wrist_imu", "left_eye", "front_wheel", "ft_sensor", "rgbCamera"])
def test_the_default_end_effector_is_never_a_sensor_or_a_wheel(extra: str) -> None:
    """load_urdf's default was the model's last frame: a camera, a gyrometer, an eye or a wheel
    on 5 of 8 third-party robots. It is now the tip of the arm, as inspect suggests."""
    robot = load_urdf(_arm_with(extra))
    assert robot.end_effector == "tool0"


def test_every_stock_robots_urdf_defaults_to_its_descriptors_end_effector() -> None:
    """For every robot of ``feedback-ik robots``, the URDF loaded by path picks the frame its
    descriptor names (a hand picks one of its fingertips), and never a sensor."""
    from feedback_ik.end_effector import SENSOR_NAMES

    for descriptor in list_robots():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", fik.FeedbackIKWarning)
            robot = load_urdf(descriptor.urdf_path)
        assert SENSOR_NAMES.search(robot.end_effector.lower()) is None
        if descriptor.name == "allegro":  # a hand: every fingertip is a tip
            assert robot.end_effector.endswith("_tip")
        else:
            assert robot.end_effector == descriptor.end_effector, descriptor.name
