"""The default end effector of a robot file: the tip of its arm, never a finger, a wheel or a
sensor.

A URDF names no end effector, and its last frame is as often a camera, an IMU or a wheel as a
hand. :func:`suggest_end_effector` is the one rule, which :func:`~feedback_ik.loading.load_urdf`
and the command line's ``--robot PATH`` and ``inspect`` all use.
"""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin

from .robot import Robot

__all__ = ["FINGER_NAMES", "HAND_BRANCH_JOINTS", "LINKAGE_NAMES", "SENSOR_NAMES", "TOOL_NAMES", "suggest_end_effector"]

#: The most joints a finger of a hand has (Romeo's and the Allegro's have three or four).
HAND_BRANCH_JOINTS = 4


#: Frame names that are a sensor, a wheel or a light, not a tool: never the default end
#: effector while another frame exists (matched as words of the name, case-insensitively).
SENSOR_NAMES = re.compile(
    r"(^|[^a-z])(camera|cam|eye|eyes|imu|gyro|gyrometer|accelerometer|accel|lidar|radar|laser|sonar|ultrasonic|"
    r"sensor|depth|rgb|optical|kinect|realsense|xtion|wheel|caster|led|light|mic|microphone|tof|ft|range|"
    r"force_torque)([^a-z]|$)",
)


#: Words of a frame's name that make it a finger or a jaw of a gripper, not the gripper.
FINGER_NAMES = re.compile(
    r"(^|[^a-z])(finger|fingers|fingertip|jaw|knuckle|thumb|claw|motor|mover|inner|outer|phalanx|distal|proximal|pinky)([^a-z]|$)"
)
#: Words of a frame's name that make it an inner part of a linkage (a closed chain's rod, crank
#: or spring), not the tip that the linkage moves.
LINKAGE_NAMES = re.compile(r"(^|[^a-z])(rod|rods|crank|spring|coupler|rocker|achilles|plantar|pushrod)([^a-z]|$)")
#: Words of a frame's name that make it a tool frame, best first: a tool centre point or a
#: grasp target, the flange's tool frame, an end effector, a gripper, a hand, a flange.
TOOL_NAMES = (
    "tcp", "grasptarget", "grasp", "tool", "tool0", "eef", "end_effector", "endeffector", "ee",
    "gripper", "hand", "flange", "foot", "sole",
)  # fmt: skip


def _words(name: str) -> str:
    """A frame's name in lower case with its words apart: ``gripperMover`` is ``gripper_mover``."""
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name).lower()


def _tool_rank(words: str) -> int:
    """How much a frame's name says tool: ``len(TOOL_NAMES)`` for a tool centre point, down to
    a gripper, a flange and the tip of a leg, 0 for none."""
    tokens = set(re.split(r"[^a-z0-9]+", words)) | {words.replace("_", "")}
    tokens |= {token.rstrip("0123456789") for token in tokens}
    for rank, name in enumerate(TOOL_NAMES):
        if name in tokens or (name == "end_effector" and "end_effector" in words):
            return len(TOOL_NAMES) - rank
    return 0


def suggest_end_effector(robot: Robot) -> str:
    """The tip of the arm: among the body frames (and MJCF sites) that are not a sensor (:data:`SENSOR_NAMES`)
    nor a gripper's finger (by structure, or :data:`FINGER_NAMES`) nor a linkage's inner part
    (:data:`LINKAGE_NAMES`) or a loop's cut, and moved by a joint (a
    gripper alone: its fingertip, not its palm), the one with
    the most revolute joints between it and the root, then the most tool-like name
    (:data:`TOOL_NAMES`), then the most joints, then the farthest
    from the last joint that moves it (a tool centre point beyond the flange).

    A finger is moved last by a prismatic joint, or sits at most two joints past a fork of the
    tree (a gripper's jaws), or anywhere past a hand: a joint with three or more branches,
    none deeper than :data:`HAND_BRANCH_JOINTS` joints (an arm or a leg is deeper)."""
    model = robot.model
    kinds = [joint.shortname() for joint in model.joints]
    mimicked = [kind == "JointModelMimic" for kind in kinds]  # a linkage's joint: a gripper's fingers
    primaries = {name: primary for name, primary, _, _ in robot.mimic_joints}
    for index, kind in enumerate(kinds):  # a mimic joint moves as its primary does
        primary = primaries.get(model.names[index])
        if kind == "JointModelMimic" and primary is not None and model.existJointName(primary):
            kinds[index] = kinds[model.getJointId(primary)]
    revolute = [("R" in kind[10:12]) or "Revolute" in kind or "Spherical" in kind for kind in kinds]
    any_revolute = any(revolute[1:])
    children = [0] * model.njoints
    depth = [1] * model.njoints  # joints from this one down to its deepest leaf, itself included
    for joint in range(model.njoints - 1, 0, -1):  # Pinocchio numbers a parent before its children
        children[model.parents[joint]] += 1
        depth[model.parents[joint]] = max(depth[model.parents[joint]], depth[joint] + 1)
    # A hand: three or more branches, none of them more than HAND_BRANCH_JOINTS deep.
    hand = [children[joint] >= 3 and depth[joint] - 1 <= HAND_BRANCH_JOINTS for joint in range(model.njoints)]
    best, best_key = robot.end_effector, (-1, -1, -1, -1, -1, -1, -1.0)
    closures = {name for loop in robot.loops for name in loop[:2]}  # a loop's cut, never the tip
    for frame in model.frames:
        if frame.type not in (pin.FrameType.BODY, pin.FrameType.OP_FRAME):  # links, and MJCF's sites
            continue
        if frame.name in closures:
            continue
        chain = [int(joint) for joint in model.supports[frame.parentJoint]][1:]
        # A finger: moved last by a prismatic joint, at most two joints past a fork of the tree
        # (a gripper's jaws), or anywhere past a hand.
        # (a closed chain's forks are its loops, not a gripper's jaws)
        past_fork = any(
            (children[chain[i]] >= 2 and len(chain) - i - 1 <= 2 and not robot.loops) or hand[chain[i]]
            for i in range(len(chain) - 1)
        )
        finger = any_revolute and bool(chain) and ("JointModelP" in kinds[chain[-1]] or past_fork)
        reach = float(np.linalg.norm(frame.placement.translation))  # beyond the last joint that moves it
        words = _words(frame.name)
        sensor = SENSOR_NAMES.search(words) is not None
        finger = finger or FINGER_NAMES.search(words) is not None or (bool(chain) and mimicked[chain[-1]])
        finger = finger or LINKAGE_NAMES.search(words) is not None
        actuated = sum(revolute[joint] for joint in chain)
        # A frame that no joint moves (a gripper's palm) is never the tip where something moves.
        key = (
            0 if sensor else 1,
            1 if chain else 0,
            0 if finger else 1,
            actuated,
            _tool_rank(words),
            len(chain),
            reach,
        )
        if key > best_key:
            best, best_key = frame.name, key
    return best
