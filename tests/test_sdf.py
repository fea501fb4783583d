"""SDFormat models read as a URDF spanning tree and its loop closures (:mod:`feedback_ik.sdf`):
Cassie's SDF from example-robot-data, whose legs are closed chains, and small SDF texts."""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik._resources import example_robot_data_dir
from feedback_ik.constraints import LoopClosure
from feedback_ik.exceptions import URDFError
from feedback_ik.sdf import is_sdf
from feedback_ik.trajectories import WaypointTrajectory
from feedback_ik.urdf import read_urdf

CASSIE = example_robot_data_dir() / "robots" / "cassie_description" / "robots" / "cassie_v2.sdf"


def _pose(text: str) -> pin.SE3:
    values = [float(value) for value in text.split()]
    return pin.SE3(pin.rpy.rpyToMatrix(*values[3:]), np.array(values[:3]))


def test_cassie_is_read_as_its_spanning_tree_and_four_closures_that_hold_at_its_own_pose() -> None:
    """22 of the SDF's 26 joints make the tree; the 4 others (each leg's achilles-rod and
    plantar-rod ball joints) become ball closures. At the joints' zero, every link's mass
    and centre of mass in the world are the SDF's (its link <pose> times its inertial
    <pose>), to 1e-12, and every closure holds to round-off."""
    document = read_urdf(CASSIE)
    assert is_sdf(CASSIE.read_text()) and not is_sdf(document.xml)
    assert sorted(a.removesuffix("_parent") for a, _, _ in document.loops) == [
        "left-pitch-rod-joint", "left-plantar-foot-joint", "right-pitch-rod-joint", "right-plantar-foot-joint"
    ]  # fmt: skip
    assert {kind for _, _, kind in document.loops} == {"ball"}
    model = pin.buildModelFromXML(document.xml)
    assert model.njoints - 1 == 22
    data = model.createData()
    zero = pin.neutral(model)
    pin.forwardKinematics(model, data, zero)
    worst = 0.0
    links = ET.parse(CASSIE).getroot().find("model").findall("link")
    pelvis = _pose(next(link for link in links if link.get("name") == "pelvis").findtext("pose"))
    for link in ET.parse(CASSIE).getroot().find("model").findall("link"):
        inertial = link.find("inertial")
        # the URDF's root link is at the world's origin: the SDF's poses relative to the pelvis
        expected = (pelvis.inverse() * _pose(link.findtext("pose")) * _pose(inertial.findtext("pose"))).translation
        body = model.frames[model.getFrameId(link.get("name"))].parentJoint
        if link.get("name") == "pelvis":
            continue  # the root: fixed to the universe, where Pinocchio sums what is fixed there
        assert model.inertias[body].mass == pytest.approx(float(inertial.findtext("mass")), abs=1e-12)
        worst = max(worst, float(np.abs(data.oMi[body].act(model.inertias[body].lever) - expected).max()))
    assert worst <= 1e-12, worst
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fik.FeedbackIKWarning)
        tree = fik.load_urdf(document.xml.replace('lower="-2.4435" upper="-0.6109"', 'lower="-3.1" upper="3.1"'))
    for a, b, _ in document.loops:
        assert float(np.abs(LoopClosure(a, b).bind(tree, 1e-3).residual(zero)).max()) <= 1e-12


def test_cassies_foot_turns_its_crank_through_the_plantar_rod_with_the_loop_closed() -> None:
    """The left foot turned 1.6 rad (its limits widened past the SDF's zero pose, which they
    exclude): the crank, which no task drives, turns with it through the plantar rod (near a
    parallelogram in the SDF's rounded poses: the same angle to 5e-3 rad, measured 1.8e-3),
    and every closure holds within 1e-10 m."""
    document = read_urdf(CASSIE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fik.FeedbackIKWarning)
        robot = fik.load_urdf(
            document.xml.replace('lower="-2.4435" upper="-0.6109"', 'lower="-3.1" upper="3.1"'),
            home=pin.neutral(pin.buildModelFromXML(document.xml)),
            loops=document.loops,
        )
    model = robot.model
    foot, crank = (model.joints[model.getJointId(f"left-{name}")].idx_q for name in ("foot-op", "tarsus-crank-joint"))
    drive = fik.JointTask(joints=["left-foot-op"])
    times = np.linspace(0.0, 2.0, 21)
    targets = np.array([robot.home for _ in times])
    targets[:, foot] = -0.8 * times
    run = fik.FeedbackIK(robot, [drive], posture=None).track({drive: WaypointTrajectory(times, targets)})
    assert abs(run.q[-1, foot] + 1.6) <= 1e-5
    assert np.abs(run.q[:, crank] - run.q[:, foot]).max() <= 5e-3
    assert run.closure_error is not None and float(run.closure_error.max()) <= 1e-10


def test_cassie_by_path_says_why_its_default_home_is_open() -> None:
    """cassie_v2.sdf's right foot and crank turn opposite ways in its plantar linkage while both
    their limits are negative: no default home closes within the limits. The robot loads, and
    a warning says the home is open and what to give (never a silently open home)."""
    with pytest.warns(fik.FeedbackIKWarning, match="loops did not close .* the default home is left open: give home="):
        robot = fik.load_urdf(CASSIE, floating_base=True)
    assert len(robot.loops) == 4


def test_a_small_sdf_closes_its_four_bar_and_bad_sdf_is_refused_by_name() -> None:
    link = "<link name='{0}'><pose>{1}</pose><inertial><mass>1</mass></inertial></link>"
    joint = (
        "<joint name='{0}' type='{1}'><parent>{2}</parent><child>{3}</child><pose>{4}</pose>"
        "<axis><xyz>0 0 1</xyz></axis></joint>"
    )
    body = "".join(
        [
            link.format("ground", "0 0 0 0 0 0"),
            link.format("crank", "0 0 0 0 0 0"),
            link.format("coupler", "0 0.1 0 0 0 0"),
            link.format("rocker", "0.4 0 0 0 0 0"),
            joint.format("crank_joint", "revolute", "ground", "crank", "0 0 0 0 0 0"),
            joint.format("coupler_joint", "revolute", "crank", "coupler", "0 0 0 0 0 0"),
            joint.format("rocker_joint", "revolute", "ground", "rocker", "0 0 0 0 0 0"),
            joint.format("tip_joint", "revolute", "coupler", "rocker", "0 0.3 0 0 0 0"),
        ]
    )
    text = f"<?xml version='1.0'?><sdf version='1.6'><model name='four_bar'>{body}</model></sdf>"
    with pytest.warns(fik.FeedbackIKWarning, match="held as ball closures"):
        document = read_urdf(text)
    assert document.loops == (("tip_joint_parent", "tip_joint_child", "ball"),)
    with pytest.raises(URDFError, match="joint 'bad' is of type 'screw'"):
        read_urdf(text.replace("</model>", joint.format("bad", "screw", "ground", "crank", "0 0 0 0 0 0") + "</model>"))
    with pytest.raises(URDFError, match="names link 'nowhere'"):
        read_urdf(text.replace("<child>rocker</child><pose>0 0.3", "<child>nowhere</child><pose>0 0.3"))
    with pytest.raises(URDFError, match="expected an <sdf> document with one <model>"):
        read_urdf("<sdf version='1.6'></sdf>")
