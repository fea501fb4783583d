"""Loading multi-limb robots: floating bases (free flyer, planar), Pinocchio mimic joints checked
against an independent URDF library (yourdfpy), locked joints, SRDF reference postures, and
the descriptors of Talos, Baxter, the Allegro hand, TIAGo and Solo-12 with their task stacks."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import feedback_ik as fik
from feedback_ik.exceptions import FeedbackIKError, FeedbackIKWarning, InvalidParameterError, URDFError
from feedback_ik.robots import _parse_descriptor, robot_descriptor

GRIPPER_URDF = Path(__file__).resolve().parent / "data" / "mimic_gripper.urdf"

#: (nq, nv) of each new stock robot, once its locked joints are removed.
SIZES = {
    "talos": (37, 36),  # free flyer 7 / 6, legs 12, torso 2, arms 14, head 2; grippers locked
    "baxter": (14, 14),  # two 7-joint arms; head pan and grippers (with their mimic fingers) locked
    "allegro": (16, 16),
    "tiago": (14, 13),  # planar base 4 / 3, torso lift 1, arm 7, head 2; wheels locked
    "solo12": (19, 18),  # free flyer 7 / 6, four 3-joint legs
}
#: nq of each one's URDF model before locking, mimic joints as independent joints: the size of
#: ``locked_configuration`` (Baxter's two mimic fingers have an entry there, not in its model).
FULL_NQ = {"talos": 39, "baxter": 19, "allegro": 16, "tiago": 18, "solo12": 19}
FLOATING = {"talos": "free-flyer", "baxter": None, "allegro": None, "tiago": "planar", "solo12": "free-flyer"}

#: The gripper's mimic rules: mimic joint -> (primary, multiplier, offset).
GRIPPER_RULES = {
    "finger_right_joint": ("finger_left_joint", -1.0, 0.0),
    "linkage_joint": ("finger_left_joint", 0.5, 0.01),
}
#: Each mimic joint's parent and child links and its axis (the joint origins have no rotation).
MIMIC_LINKS = {
    "finger_right_joint": ("palm_link", "finger_right_link", "y"),
    "linkage_joint": ("finger_left_link", "linkage_link", "x"),
}
GRIPPER_LINKS = ("link3", "palm_link", "finger_left_link", "finger_right_link", "linkage_link", "tool")


@pytest.fixture(scope="module")
def robots() -> dict[str, fik.Robot]:
    """Each new stock robot, loaded once for the module."""
    return {name: fik.load_robot(name) for name in SIZES}


@pytest.fixture(scope="module")
def gripper() -> fik.Robot:
    """The mimic test arm, fixed base, with Pinocchio mimic joints."""
    return fik.load_urdf(GRIPPER_URDF)


@pytest.fixture(scope="module")
def flying_gripper() -> fik.Robot:
    """The mimic test arm on a free flyer, with joint4 locked at 0.4 rad."""
    full = np.zeros(12)
    full[6], full[10] = 1.0, 0.4  # qw of the base; joint4
    return fik.load_urdf(GRIPPER_URDF, floating_base=True, locked_joints=["joint4"], locked_configuration=full)


@pytest.fixture(scope="module")
def gripper_urdf() -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(GRIPPER_URDF), build_scene_graph=True, load_meshes=False, load_collision_meshes=False)


def yourdfpy_transform(urdf: yourdfpy.URDF, values: dict[str, float], link: str) -> np.ndarray:
    """The pose of ``link`` in the URDF's root link, by yourdfpy, from the actuated joints alone:
    yourdfpy applies the mimic rules itself."""
    urdf.update_cfg({name: values[name] for name in urdf.actuated_joint_names})
    return urdf.get_transform(frame_to=link, frame_from=urdf.base_link)


# --- stock robots ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", SIZES)
def test_stock_robot_sizes(robots, name):
    robot = robots[name]
    assert (robot.nq, robot.nv) == SIZES[name]
    assert robot.floating_base == FLOATING[name]
    root = robot.model.joints[1].shortname()
    expected_root = {"free-flyer": "JointModelFreeFlyer", "planar": "JointModelPlanar"}.get(FLOATING[name])
    assert (root == expected_root) if expected_root else root not in ("JointModelFreeFlyer", "JointModelPlanar")


@pytest.mark.parametrize("name", SIZES)
def test_stock_robot_home_is_within_limits(robots, name):
    robot = robots[name]
    assert robot.home.shape == (robot.nq,)
    assert np.all(robot.home >= robot.lower_limits) and np.all(robot.home <= robot.upper_limits)
    np.testing.assert_array_equal(robot.check_configuration(robot.home), robot.home)
    assert robot.locked_configuration.shape == (FULL_NQ[name],)


@pytest.mark.parametrize("name", SIZES)
def test_stock_robot_stack_frames_exist(robots, name):
    robot, stack = robots[name], robot_descriptor(name).stack
    assert stack, name
    assert robot.end_effector in robot.frame_names
    for entry in stack:
        assert isinstance(entry["kind"], str) and entry["kind"]
        assert isinstance(entry["priority"], int) and entry["priority"] >= 0
        if "frame" in entry:
            assert entry["frame"] in robot.frame_names, (name, entry)


def test_talos_stack_priorities():
    by_priority: dict[int, list[tuple[str, str | None]]] = {}
    for entry in robot_descriptor("talos").stack:
        by_priority.setdefault(entry["priority"], []).append((entry["kind"], entry.get("frame")))
    assert by_priority[0] == [("pose", "left_sole_link"), ("pose", "right_sole_link"), ("center_of_mass", None)]
    assert by_priority[1] == [("pose", "gripper_left_base_link"), ("pose", "gripper_right_base_link")]
    assert by_priority[max(by_priority)] == [("joint", None)]
    hands = [entry for entry in robot_descriptor("talos").stack if entry["priority"] == 1]
    assert all(entry["path"] == "circle" and entry["radius"] == 0.05 for entry in hands)


def test_solo12_stack_has_four_feet_and_a_wobbling_body():
    stack = robot_descriptor("solo12").stack
    feet = [entry["frame"] for entry in stack if entry["priority"] == 0]
    assert feet == ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
    assert all(entry["kind"] == "position" for entry in stack if entry["priority"] == 0)
    (body,) = (entry for entry in stack if entry["priority"] == 1)
    assert (body["kind"], body["frame"], body["path"]) == ("pose", "base_link", "body-wobble")
    assert (body["amplitude"], body["angle"]) == (0.03, 0.1)


def test_talos_home_is_the_srdf_half_sitting(robots):
    talos = robots["talos"]
    np.testing.assert_array_equal(talos.home[:7], [0.0, 0.0, 1.01927, 0.0, 0.0, 0.0, 1.0])
    index = talos.model.joints[talos.model.getJointId("leg_left_4_joint")].idx_q
    assert talos.home[index] == 0.859395
    for sole in ("left_sole_link", "right_sole_link"):
        assert abs(talos.transform_frame_to_world(talos.home, sole).translation[2]) < 1e-4
    assert len(talos.joint_names) == 31  # root joint + 30 joints; the 7-joint arms included
    assert {f"arm_{side}_{i}_joint" for side in ("left", "right") for i in range(1, 8)} <= set(talos.joint_names)


def test_solo12_home_is_the_srdf_straight_standing(robots):
    solo = robots["solo12"]
    np.testing.assert_array_equal(solo.home[:7], [0.0, 0.0, 0.235, 0.0, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(solo.home[7:], [0.0, 0.8, -1.6] * 2 + [0.0, -0.8, 1.6] * 2)
    heights = [solo.transform_frame_to_world(solo.home, foot).translation[2] for foot in ("FL_FOOT", "HR_FOOT")]
    np.testing.assert_allclose(heights, 0.01205, atol=5e-5)


def test_baxter_home_is_well_conditioned(robots):
    baxter = robots["baxter"]
    for hand in ("left_gripper", "right_gripper"):
        jacobian = pin.computeFrameJacobian(baxter.model, baxter.data, baxter.home, baxter.frame_id(hand), pin.LOCAL)
        assert np.linalg.svd(jacobian, compute_uv=False)[-1] >= 0.05


def test_locked_joints_are_absent(robots):
    baxter, talos, tiago = robots["baxter"], robots["talos"], robots["tiago"]
    # Locking each gripper's left finger locked its mimic right finger with it.
    assert set(baxter.locked_joints) == {
        "head_pan",
        "l_gripper_l_finger_joint",
        "r_gripper_l_finger_joint",
        "l_gripper_r_finger_joint",
        "r_gripper_r_finger_joint",
    }
    for robot in (baxter, talos, tiago):
        assert not set(robot.locked_joints) & set(robot.model.names), robot.name
    assert baxter.mimic_joints == (
        ("l_gripper_r_finger_joint", "l_gripper_l_finger_joint", -1.0, 0.0),
        ("r_gripper_r_finger_joint", "r_gripper_l_finger_joint", -1.0, 0.0),
    )
    assert talos.mimic_joints == ()  # its <mimic> tags sit on fixed joints
    values = baxter.joint_values(baxter.home)
    assert values["head_pan"] == 0.0 and values["l_gripper_r_finger_joint"] == -values["l_gripper_l_finger_joint"]


def test_free_flyer_random_configurations_are_valid(robots):
    rng = np.random.default_rng(5)
    for name in ("talos", "solo12"):
        robot = robots[name]
        neutral = np.array(pin.neutral(robot.model))
        for _ in range(20):
            q = robot.random_configuration(rng)
            assert np.all(np.isfinite(q))
            robot.check_configuration(q)
            assert np.all(np.abs(q[:3] - neutral[:3]) <= fik.robot.FLOATING_BASE_RANGE)
            assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-12


def test_planar_random_configurations_are_valid(robots):
    tiago, rng = robots["tiago"], np.random.default_rng(6)
    for _ in range(20):
        q = tiago.random_configuration(rng)
        tiago.check_configuration(q)
        assert np.all(np.abs(q[:2]) <= 1.0) and abs(math.hypot(q[2], q[3]) - 1.0) < 1e-12


def test_non_unit_quaternion_is_refused(robots):
    talos = robots["talos"]
    q = talos.home.copy()
    q[3:7] = [0.0, 0.0, 0.0, 1.1]
    with pytest.raises(InvalidParameterError, match=r"joint 'root_joint' has a free-flyer quaternion .* norm 1\.1\b"):
        talos.check_configuration(q)
    q[3:7] = [0.5, 0.5, 0.5, 0.5]  # unit: accepted
    talos.check_configuration(q)
    q[3:7] = [0.5, 0.5, 0.5, 0.5 + 2e-6]  # |norm - 1| = 1e-6 to first order: just past the tolerance
    with pytest.raises(InvalidParameterError, match="expected a unit norm"):
        talos.check_configuration(q)


def test_non_unit_planar_heading_is_refused(robots):
    q = robots["tiago"].home.copy()
    q[2:4] = [0.6, 0.6]
    with pytest.raises(
        InvalidParameterError, match=r"joint 'root_joint' has a planar heading \(cos, sin\) of norm 0\.848"
    ):
        robots["tiago"].check_configuration(q)


# --- floating bases, locked joints and errors on the test arm --------------------------------


def test_floating_bases_add_their_coordinates():
    sizes = {base: fik.load_urdf(GRIPPER_URDF, floating_base=base) for base in (False, True, "free-flyer", "planar")}
    assert (sizes[False].nq, sizes[False].nv) == (5, 5)
    for base, (nq, nv) in {True: (12, 11), "free-flyer": (12, 11), "planar": (9, 8)}.items():
        assert (sizes[base].nq, sizes[base].nv) == (nq, nv)
    assert sizes[True].floating_base == "free-flyer" and sizes["planar"].floating_base == "planar"
    assert sizes[False].floating_base is None
    np.testing.assert_array_equal(sizes[True].home[:7], [0, 0, 0, 0, 0, 0, 1])


@pytest.mark.parametrize("value", ["spherical", "free_flyer", 1, "Planar"])
def test_bad_floating_base_is_refused(value):
    with pytest.raises(InvalidParameterError, match=rf"floating_base is {value!r}; expected False"):
        fik.load_urdf(GRIPPER_URDF, floating_base=value)


def test_unknown_locked_joint_lists_the_joints():
    with pytest.raises(InvalidParameterError) as excinfo:
        fik.load_urdf(GRIPPER_URDF, locked_joints=["joint9"])
    message = str(excinfo.value)
    assert "unknown joint 'joint9'" in message
    assert (
        "Known joints: finger_left_joint, finger_right_joint, joint1, joint2, joint3, joint4, linkage_joint" in message
    )


def test_a_mimic_joint_cannot_be_locked_without_its_primary():
    with pytest.raises(InvalidParameterError, match="'finger_right_joint', a mimic joint of 'finger_left_joint'"):
        fik.load_urdf(GRIPPER_URDF, locked_joints=["finger_right_joint"])


def test_locking_a_primary_locks_its_mimic_joints():
    robot = fik.load_urdf(GRIPPER_URDF, locked_joints=["finger_left_joint"])
    assert robot.locked_joints == ("finger_left_joint", "finger_right_joint", "linkage_joint")
    assert robot.joint_names == ("joint1", "joint2", "joint3", "joint4")
    assert robot.joint_values(robot.home)["linkage_joint"] == 0.01


def test_locked_joint_never_moves(flying_gripper, gripper_urdf):
    robot = flying_gripper
    assert (robot.nq, robot.nv) == (11, 10)
    assert "joint4" not in robot.model.names and robot.locked_joints == ("joint4",)
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = robot.random_configuration(rng)
        values = robot.joint_values(q)
        assert values["joint4"] == 0.4
        base = robot.transform_frame_to_world(q, "base_link")
        for link in ("wrist_link", "finger_right_link", "linkage_link"):
            relative = base.actInv(robot.transform_frame_to_world(q, link)).homogeneous
            np.testing.assert_allclose(relative, yourdfpy_transform(gripper_urdf, values, link), atol=1e-12)


def test_home_may_be_given_without_the_locked_joints():
    robot = fik.load_urdf(GRIPPER_URDF, home=[0.1, 0.2, 0.3, 0.4], locked_joints=["finger_left_joint"])
    np.testing.assert_array_equal(robot.home, [0.1, 0.2, 0.3, 0.4])
    assert robot.joint_values(robot.home)["finger_left_joint"] == 0.0


def test_home_of_the_wrong_size_names_the_sizes_it_accepts():
    with pytest.raises(
        FeedbackIKError, match=r"home has 3 values; expected nq = 5 .* 7 \(a configuration with its 2 mimic joints"
    ):
        fik.load_urdf(GRIPPER_URDF, home=[0.0, 0.0, 0.0])


def test_home_with_mimic_values_must_obey_the_rule():
    ok = fik.load_urdf(GRIPPER_URDF, home=[0.1, 0.2, 0.3, 0.4, 0.2, 0.11, -0.2])  # one value per URDF joint
    np.testing.assert_array_equal(ok.home, [0.1, 0.2, 0.3, 0.4, 0.2])
    with pytest.raises(InvalidParameterError, match=r"mimic joint 'finger_right_joint' is given 0\.2"):
        fik.load_urdf(GRIPPER_URDF, home=[0.1, 0.2, 0.3, 0.4, 0.2, 0.11, 0.2])


# --- mimic joints ----------------------------------------------------------------------------


def test_pinocchio_builds_mimic_joints(gripper):
    assert (gripper.nq, gripper.nv) == (5, 5)
    kinds = {gripper.model.names[i]: gripper.model.joints[i].shortname() for i in range(1, gripper.model.njoints)}
    assert kinds["finger_right_joint"] == kinds["linkage_joint"] == "JointModelMimic"
    assert gripper.joint_names == ("joint1", "joint2", "joint3", "joint4", "finger_left_joint")
    assert gripper.mimic_joints == (
        ("finger_right_joint", "finger_left_joint", -1.0, 0.0),
        ("linkage_joint", "finger_left_joint", 0.5, 0.01),
    )
    for name, (_, multiplier, offset) in GRIPPER_RULES.items():
        joint = gripper.model.joints[gripper.model.getJointId(name)].extract()
        assert (joint.scaling, joint.offset, joint.nq, joint.nv) == (multiplier, offset, 0, 0)


def test_mimic_links_match_yourdfpy(gripper, gripper_urdf):
    """yourdfpy computes the mimic joints from the actuated ones on its own: Pinocchio's
    forward kinematics of every link agree with it to 1e-12."""
    rng = np.random.default_rng(1)
    for _ in range(30):
        q = gripper.random_configuration(rng)
        values = gripper.joint_values(q)
        for link in GRIPPER_LINKS:
            expected = yourdfpy_transform(gripper_urdf, values, link)
            np.testing.assert_allclose(gripper.transform_frame_to_world(q, link).homogeneous, expected, atol=1e-12)


def test_mimic_rule_holds_for_random_configurations_and_home(gripper, gripper_urdf):
    """``q_mimic = multiplier * q_primary + offset`` to 1e-12, with each mimic joint's angle
    read back from yourdfpy's link transforms, at home and at random configurations."""
    rng = np.random.default_rng(3)
    configurations = [gripper.home] + [gripper.random_configuration(rng) for _ in range(30)]
    primary = gripper.model.joints[gripper.model.getJointId("finger_left_joint")].idx_q
    for q in configurations:
        values = gripper.joint_values(q)
        assert set(values) == set(gripper_urdf.joint_names) - {"palm_joint", "tool_joint"}
        assert values["finger_left_joint"] == q[primary]
        for name, (_, multiplier, offset) in GRIPPER_RULES.items():
            expected = multiplier * q[primary] + offset
            assert abs(values[name] - expected) <= 1e-12
            parent, child, axis = MIMIC_LINKS[name]
            relative = np.linalg.inv(yourdfpy_transform(gripper_urdf, values, parent)) @ yourdfpy_transform(
                gripper_urdf, values, child
            )
            rotation = relative[:3, :3]
            angle = (
                math.atan2(rotation[0, 2], rotation[0, 0])
                if axis == "y"
                else math.atan2(rotation[2, 1], rotation[1, 1])
            )
            assert abs(angle - expected) <= 1e-12, (name, angle, expected)


def test_mimic_false_treats_mimic_joints_as_independent():
    with pytest.warns(FeedbackIKWarning, match="treated as independent joints: finger_right_joint"):
        robot = fik.load_urdf(GRIPPER_URDF, mimic=False)
    assert (robot.nq, robot.nv) == (7, 7)
    assert robot.mimic is False and len(robot.mimic_joints) == 2
    q = robot.home.copy()
    q[robot.joint_names.index("finger_right_joint")] = 0.3  # moves on its own
    assert robot.joint_values(q)["finger_right_joint"] == 0.3


def test_mimic_of_a_mimic_is_refused_clearly():
    text = GRIPPER_URDF.read_text(encoding="utf-8").replace(
        '<mimic joint="finger_left_joint" multiplier="0.5" offset="0.01"/>',
        '<mimic joint="finger_right_joint" multiplier="0.5" offset="0.01"/>',
    )
    with pytest.raises(URDFError, match="'linkage_joint' mimics 'finger_right_joint', which itself mimics"):
        fik.load_urdf(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackIKWarning)
        assert fik.load_urdf(text, mimic=False).nq == 7


def _branching_urdf(mimic_branch: str, primary_branch: str, ancestor: bool = False) -> str:
    """Two arms off one base, each two links deep; the second link of ``mimic_branch``'s arm
    mimics that of ``primary_branch``'s (``ancestor``: the first joint of the mimic's arm
    mimics the second joint below it)."""

    def joint(name: str, parent: str, child: str, y: float, mimic: str = "") -> str:
        return (
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="0.1 {y} 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
            f"{mimic}</joint>"
        )

    rule = '<mimic joint="{}" multiplier="-0.5" offset="0.1"/>'
    links = "".join(f'<link name="{n}"/>' for n in ("base", "m1", "m2", "p1", "p2", "tip"))
    joints = [
        joint(f"{mimic_branch}_1", "base", "m1", 0.1, rule.format(f"{mimic_branch}_2") if ancestor else ""),
        joint(f"{mimic_branch}_2", "m1", "m2", 0.0, "" if ancestor else rule.format(f"{primary_branch}_2")),
        joint(f"{primary_branch}_1", "base", "p1", -0.1),
        joint(f"{primary_branch}_2", "p1", "p2", 0.0),
        '<joint name="tip_joint" type="fixed"><parent link="p2"/><child link="tip"/><origin xyz="0.1 0 0"/></joint>',
    ]
    return f'<robot name="branches">{links}{"".join(joints)}</robot>'


@pytest.mark.parametrize("mimic_branch", ["a_arm", "z_arm"])
def test_mimic_joints_are_built_whatever_the_order_of_their_branches(mimic_branch: str, tmp_path: Path) -> None:
    """Pinocchio visits a link's child joints by name and builds a mimic joint only after its
    primary: a mimic arm named before its primary's arm failed to build. Both orders build, with
    the URDF's joint names, and every link agrees with yourdfpy's own mimic rule to 1e-12."""
    primary_branch = "m_arm"
    path = tmp_path / "branches.urdf"
    path.write_text(_branching_urdf(mimic_branch, primary_branch), encoding="utf-8")
    robot = fik.load_urdf(path, end_effector="tip")
    assert robot.mimic_joints == ((f"{mimic_branch}_2", f"{primary_branch}_2", -0.5, 0.1),)
    assert set(robot.model.names) == {"universe", f"{mimic_branch}_1", f"{mimic_branch}_2", "m_arm_1", "m_arm_2"}
    assert robot.nq == 3 and not any("feedback-ik" in frame for frame in robot.frame_names)
    reference = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    rng = np.random.default_rng(4)
    for q in [robot.home] + [robot.random_configuration(rng) for _ in range(20)]:
        values = robot.joint_values(q)
        assert abs(values[f"{mimic_branch}_2"] - (-0.5 * values["m_arm_2"] + 0.1)) <= 1e-12
        reference.update_cfg({name: values[name] for name in reference.actuated_joint_names})
        for link in ("m2", "p2", "tip"):
            expected = reference.get_transform(link)
            np.testing.assert_allclose(robot.transform_frame_to_world(q, link).homogeneous, expected, atol=1e-12)


def test_a_mimic_joint_above_its_primary_is_refused_by_name() -> None:
    text = _branching_urdf("a_arm", "m_arm", ancestor=True)
    with pytest.raises(URDFError, match=r"mimic joint 'a_arm_1' is an ancestor of its primary 'a_arm_2'.*mimic=False"):
        fik.load_urdf(text, end_effector="tip")


# --- descriptor validation -------------------------------------------------------------------

DESCRIPTOR = """
name = "probe"
end_effector = "tool"
home = [0.0, 0.0, 0.0, 0.0]
{extra}
[urdf]
source = "project"
path = "scara.urdf"
{tables}
"""


@pytest.mark.parametrize(
    ("extra", "tables", "message"),
    [
        ('floating_base = "spherical"', "", "floating_base is 'spherical'"),
        ('mimic = "yes"', "", "mimic is 'yes'; expected true or false"),
        ("", '[[stack]]\nkind = ""\npriority = 0', "kind is ''; expected a non-empty string"),
        ("", '[[stack]]\nkind = "pose"\npriority = -1', r"priority is -1; expected an integer >= 0"),
        ("", '[[stack]]\nkind = "pose"\npriority = 0\nweight = "x"', "weight is 'x'; expected a positive number"),
        ("", '[[stack]]\nkind = "pose"\npriority = 0\nsub = { a = 1 }', "sub is {'a': 1}; expected a string"),
        (
            'reference_posture = { srdf = "a.srdf", name = "b" }',
            "",
            "both home and reference_posture",
        ),
    ],
)
def test_bad_descriptor_fields_are_refused(tmp_path, extra, tables, message):
    file = tmp_path / "probe.toml"
    file.write_text(DESCRIPTOR.format(extra=extra, tables=tables), encoding="utf-8")
    with pytest.raises(FeedbackIKError, match=message):
        _parse_descriptor(file)


def test_descriptor_stack_is_stored_raw(tmp_path):
    file = tmp_path / "probe.toml"
    tables = '[[stack]]\nkind = "pose"\nframe = "tool"\npriority = 0\nweight = 2.0\npath = "circle"\nradius = 0.05'
    file.write_text(DESCRIPTOR.format(extra="", tables=tables), encoding="utf-8")
    descriptor = _parse_descriptor(file)
    assert descriptor.stack == (
        {"kind": "pose", "frame": "tool", "priority": 0, "weight": 2.0, "path": "circle", "radius": 0.05},
    )
    assert descriptor.floating_base is None and descriptor.mimic is True and descriptor.reference_posture is None
