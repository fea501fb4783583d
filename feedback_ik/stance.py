"""A floating-base robot's default home as a stance: its feet level and on one plane.

:func:`~feedback_ik.loading.load_urdf` picks a home that conditions the end effector
(:mod:`feedback_ik.conditioning`); on a humanoid or a quadruped loaded with a floating base,
that draw leaves the legs anywhere: feet tens of degrees apart, tilted, at different heights.
:func:`stance_configuration` then takes a short solve from that home: every foot
(:func:`find_feet`) goes to the pose it has in the URDF's zero configuration (a robot
description stands upright there), at the height of the lowest of them, while the posture
holds the rest of the home.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .exceptions import FeedbackIKWarning
from .integrator import FeedbackIK
from .online import FeedbackController
from .robot import Robot
from .tasks import PoseTask

FloatArray = NDArray[np.float64]

__all__ = ["STANCE_TOLERANCE", "find_feet", "stance_configuration"]

#: How level and coplanar the feet of a stance are: rotation [rad] and height [m] apart.
STANCE_TOLERANCE = 1e-4
#: Ticks of the stance solve, and its control period [s].
_STANCE_TICKS, _STANCE_DT = 3000, 2e-3
#: Of the robot's height, the band above its lowest frame in which a leg's tip is a foot, and
#: how far below the base a foot is at least (an arm hanging beside a body is not a leg).
_FOOT_BAND, _BELOW_BASE = 0.25, 0.4
#: Words of a frame's name that make it the foot of its leg, best first.
_FOOT_NAMES = ("sole", "foot", "feet", "ankle", "toe")


def _zero_configuration(robot: Robot) -> FloatArray:
    """The URDF's zero configuration: every joint at 0 (outside its limits, if they exclude 0)
    and the base at the world's origin."""
    return np.array(pin.neutral(robot.model))


def find_feet(robot: Robot) -> tuple[str, ...]:
    """The feet of a legged robot: at the URDF's zero configuration, the lowest body frame of
    each leg whose tip is near the lowest point of the robot (with or without its floating
    base: the base at the world's origin either way).

    There are legs when the lowest frame is below the base by :data:`_BELOW_BASE` of the
    robot's height; frames are candidates when within :data:`_FOOT_BAND` of its height of the
    lowest frame, and one is kept per leg (a candidate moved by a joint on another foot's chain is
    the same leg), the lowest, then the one named ``sole``, ``foot``, ``ankle`` or ``toe``.

    Returns:
        The feet's frame names, none if the robot has fewer than two legs.
    """
    model = robot.model
    floating = model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer"
    data = model.createData()
    pin.framesForwardKinematics(model, data, _zero_configuration(robot))
    bodies = [
        (float(data.oMf[index].translation[2]), index)
        for index, frame in enumerate(model.frames)
        if frame.type == pin.FrameType.BODY and frame.parentJoint > int(floating)
    ]
    if not bodies:
        return ()
    heights = np.array([height for height, _ in bodies])
    lowest, extent = heights.min(), heights.max() - heights.min()
    if lowest > -_BELOW_BASE * extent:  # the base at the origin is not above its lowest frames: no legs
        return ()

    def preference(entry: tuple[float, int]) -> tuple[float, int]:  # the lowest, then the best-named
        height, index = entry
        name = model.frames[index].name.lower()
        return round(height, 3), next((rank for rank, word in enumerate(_FOOT_NAMES) if word in name), len(_FOOT_NAMES))

    chosen: list[int] = []
    for _, index in sorted((entry for entry in bodies if entry[0] <= lowest + _FOOT_BAND * extent), key=preference):
        joint = model.frames[index].parentJoint
        same_leg = any(
            joint in model.supports[model.frames[other].parentJoint].tolist()
            or model.frames[other].parentJoint in model.supports[joint].tolist()
            for other in chosen
        )
        if not same_leg:
            chosen.append(index)
    return tuple(model.frames[index].name for index in chosen) if len(chosen) >= 2 else ()


def stance_configuration(robot: Robot, q_start: FloatArray, feet: tuple[str, ...] | None = None) -> FloatArray:
    """``q_start`` with its feet put level and on one plane, by a short solve.

    Each foot's target is its pose at the URDF's zero configuration, lowered to the height of
    the lowest foot there: ``T_foot = (R_foot^0, (x^0, y^0, min_i z_i^0))``. The feet's pose
    tasks come first, the posture (toward ``q_start``) second, within the joint limits.

    Args:
        robot: A floating-base robot.
        q_start: The configuration to start from (the conditioned home).
        feet: The feet; :func:`find_feet` by default.

    Returns:
        The stance, or ``q_start`` itself (with a :class:`~feedback_ik.exceptions.FeedbackIKWarning`)
        when the legs cannot reach it within their limits, or the robot has no feet.
    """
    feet = find_feet(robot) if feet is None else feet
    if len(feet) < 2:
        return np.array(q_start, dtype=float)
    zero = _zero_configuration(robot)
    placements = [robot.transform_frame_to_world(zero, foot) for foot in feet]
    floor = min(float(placement.translation[2]) for placement in placements)
    targets = [pin.SE3(placement.rotation, np.r_[placement.translation[:2], floor]) for placement in placements]
    tasks = [PoseTask(foot) for foot in feet]
    solver = FeedbackIK(robot, tasks, dt=_STANCE_DT, posture="auto")
    with warnings.catch_warnings():  # the solve's own advice is not the user's to read
        warnings.simplefilter("ignore", FeedbackIKWarning)
        controller = FeedbackController(solver, q_start)
        given = {task.name: target for task, target in zip(tasks[1:], targets[1:], strict=True)}
        for _ in range(_STANCE_TICKS):
            controller.step(targets[0], targets={**given} if given else None)
    q = controller.q
    worst = max(
        max(
            float(np.linalg.norm(pin.log3(target.rotation.T @ robot.transform_frame_to_world(q, foot).rotation))),
            float(np.linalg.norm(robot.transform_frame_to_world(q, foot).translation - target.translation)),
        )
        for foot, target in zip(feet, targets, strict=True)
    )
    if worst > STANCE_TOLERANCE:
        warnings.warn(
            FeedbackIKWarning(
                f"{robot.name}: the default home is not a stance: its feet ({', '.join(feet)}) could not all be put "
                f"level and on one plane within the joint limits (off by {worst:.2g}); give home= for a stance"
            ),
            stacklevel=3,
        )
        return np.array(q_start, dtype=float)
    return q
