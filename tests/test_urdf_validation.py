"""Broken URDFs: each mistake gets its own URDFError, naming the element and the value."""

from __future__ import annotations

import warnings

import pytest

import feedback_ik as fik
from feedback_ik.exceptions import URDFError

LINKS = '<link name="base"/><link name="arm"/><link name="tip"/>'


def joint(name: str = "j1", parent: str = "base", child: str = "arm", kind: str = "revolute", extra: str = "") -> str:
    body = f'<parent link="{parent}"/><child link="{child}"/>'
    if kind in ("revolute", "prismatic"):
        body += '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
    return f'<joint name="{name}" type="{kind}">{body}{extra}</joint>'


def robot(*parts: str) -> str:
    return f'<robot name="r">{"".join(parts)}</robot>'


VALID = robot(LINKS, joint(), joint("j2", "arm", "tip", "fixed"))


def test_the_reference_urdf_is_valid() -> None:
    assert fik.load_urdf(VALID, end_effector="tip").nq == 1


@pytest.mark.parametrize(
    ("xml", "message"),
    [
        ("", "empty URDF"),
        ("   \n", "empty URDF"),
        ("<robot name='r'><link name='a'>", "is not valid XML"),
        (
            "<sdf><link name='a'/></sdf>",
            r"expected an <sdf> document with one <model>, got 0 models",
        ),  # SDF: feedback_ik.sdf
        ("<robot name='r'/>", r"<robot> has no <link>"),
        (robot('<link name="a"/><link/>'), r"<link> number 2 has no name"),
        (robot('<link name="a"/><link name="a"/>'), r"two links are named 'a'"),
        (
            robot(LINKS, joint(parent="nowhere")),
            r"joint 'j1' names parent link 'nowhere', which does not exist; links: base, arm, tip",
        ),
        (robot(LINKS, joint(child="nowhere")), r"joint 'j1' names child link 'nowhere', which does not exist"),
        (
            robot(LINKS, '<joint name="j1" type="fixed"><child link="arm"/></joint>'),
            r"joint 'j1' has no <parent link=...>",
        ),
        (robot(LINKS, joint(), joint("j1", "arm", "tip")), r"two joints are named 'j1'"),
        (robot(LINKS, joint(kind="hinge")), r"joint 'j1' has type 'hinge'; expected one of"),
        (
            robot(LINKS, joint(), joint("j2", "base", "arm", "fixed")),
            r"link 'arm' is already the child of joint 'j1'; a link has one parent",
        ),
        (robot(LINKS, joint(child="base")), r"joint 'j1' connects link 'base' to itself"),
        (
            robot(
                LINKS,
                joint("j1", "base", "arm", "fixed"),
                joint("j2", "arm", "tip", "fixed"),
                joint("j3", "tip", "base", "fixed"),
            ),
            r"the joints form a cycle",
        ),
        (robot(LINKS, joint()), r"the links form 2 separate trees \(roots: base, tip\)"),
        (
            robot(LINKS, joint(extra='<origin xyz="0 nan 0" rpy="0 0 0"/>'), joint("j2", "arm", "tip", "fixed")),
            r"joint 'j1' <origin>: xyz='0 nan 0' has a NaN or an infinity",
        ),
        (
            robot(LINKS, joint(extra='<origin xyz="0 0 0" rpy="0 inf 0"/>'), joint("j2", "arm", "tip", "fixed")),
            r"joint 'j1' <origin>: rpy='0 inf 0' has a NaN or an infinity",
        ),
        (
            robot(LINKS, joint(extra='<origin xyz="0 0"/>'), joint("j2", "arm", "tip", "fixed")),
            r"xyz='0 0' has 2 values, expected 3",
        ),
        (
            robot(
                LINKS,
                '<joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 0"/>'
                '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>',
                joint("j2", "arm", "tip", "fixed"),
            ),
            r"joint 'j1' <axis> xyz=\[0.0, 0.0, 0.0\] has zero norm",
        ),
        (
            robot(
                LINKS,
                '<joint name="j1" type="prismatic"><parent link="base"/><child link="arm"/><axis xyz="nan 0 1"/>'
                '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>',
                joint("j2", "arm", "tip", "fixed"),
            ),
            r"joint 'j1' <axis>: xyz='nan 0 1' has a NaN or an infinity",
        ),
        (
            robot(
                LINKS,
                '<joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>'
                '<limit lower="1" upper="0" effort="1" velocity="1"/></joint>',
                joint("j2", "arm", "tip", "fixed"),
            ),
            r"joint 'j1' <limit> has lower=1.0 > upper=0.0",
        ),
        (
            robot(
                LINKS,
                '<joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>',
                joint("j2", "arm", "tip", "fixed"),
            ),
            r"joint 'j1' is revolute but has no <limit>",
        ),
        (
            robot(LINKS, joint(), joint("j2", "arm", "tip", extra='<mimic joint="nope" multiplier="1"/>')),
            r"joint 'j2' mimics joint 'nope', which does not exist; joints: j1, j2",
        ),
    ],
    ids=lambda value: value[:40] if isinstance(value, str) else None,
)
def test_broken_urdf_gets_a_specific_error(xml: str, message: str) -> None:
    with pytest.raises(URDFError, match=message) as raised:
        fik.load_urdf(xml)
    assert type(raised.value) is URDFError
    assert isinstance(raised.value, fik.FeedbackIKError)


def test_a_file_error_names_the_file(tmp_path) -> None:
    path = tmp_path / "broken.urdf"
    path.write_text(robot(LINKS, joint(parent="nowhere")))
    with pytest.raises(URDFError, match=rf"{path}: joint 'j1' names parent link 'nowhere'"):
        fik.load_urdf(path)


def test_missing_mesh_still_loads_the_kinematics_with_a_warning() -> None:
    xml = robot(
        '<link name="base"><visual><geometry><mesh filename="package://gone/base.stl"/></geometry></visual></link>'
        '<link name="arm"/><link name="tip"/>',
        joint(),
        joint("j2", "arm", "tip", "fixed"),
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        loaded = fik.load_urdf(xml, end_effector="tip")
    assert loaded.nq == 1
    messages = [str(w.message) for w in caught if issubclass(w.category, fik.FeedbackIKWarning)]
    assert any("mesh 'package://gone/base.stl' not found" in m for m in messages), messages
    with pytest.raises(URDFError, match=r"package://gone/base\.stl"):
        loaded.visual_model()


ONE_LINK = (
    '<robot name="r"><link name="base"/><link name="l1">{}</link><joint name="j1" type="revolute">'
    '<parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
    '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
)
INERTIA = '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>'


@pytest.mark.parametrize(
    ("element", "message"),
    [
        (f'<inertial><mass value="abc"/>{INERTIA}</inertial>', r"mass \[abc\] is not a float"),
        ('<inertial><mass value="1"/></inertial>', r"Inertial element must have inertia element"),
        ('<visual><geometry><box size="1 2"/></geometry></visual>', r"found 2 elements but 3 expected"),
        ('<collision><geometry><cylinder radius="x" length="1"/></geometry></collision>', r"radius \[x\] is not"),
    ],
    ids=["mass", "inertia", "box", "cylinder"],
)
def test_what_urdfdom_cannot_parse_is_refused_in_one_line(element: str, message: str, capfd) -> None:
    """urdfdom printed 4 lines on standard error (out of Python's reach) and went on without
    the element: a mass of "abc" loaded a link of zero mass. Its words are now one URDFError
    line, and nothing is left on standard error."""
    with pytest.raises(URDFError, match=r"^<URDF string>: urdfdom could not parse it: .*" + message) as refused:
        fik.load_urdf(ONE_LINK.format(element), end_effector="l1")
    assert "\n" not in str(refused.value) and "link.cpp" not in str(refused.value)
    assert capfd.readouterr().err == ""


def test_a_mesh_that_assimp_cannot_read_is_one_line(tmp_path) -> None:
    """coal's loader raised five lines (source file, function, line, message, hint)."""
    (tmp_path / "broken.dae").write_bytes(b"not a mesh\x00\x01")
    path = tmp_path / "r.urdf"
    path.write_text(ONE_LINK.format('<collision><geometry><mesh filename="broken.dae"/></geometry></collision>'))
    robot = fik.load_urdf(path, end_effector="l1")
    with pytest.raises(URDFError, match=r"collision model of .*r.urdf: Could not load resource .*broken.dae; ") as bad:
        robot.collision_model()
    assert "\n" not in str(bad.value) and "assimp.cpp" not in str(bad.value)
