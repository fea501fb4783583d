"""Any URDF as a :class:`~feedback_ik.robot.Robot`, with a well-conditioned home.

The robot is built by :func:`feedback_ik.robot.build_robot`; without a given home, its home
is the best-conditioned configuration of :mod:`feedback_ik.conditioning`, which reads the
robot: this module sits above both.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

from numpy.typing import ArrayLike

from .assembly import assembled_configuration
from .conditioning import task_for_rank, well_conditioned_configuration
from .end_effector import suggest_end_effector
from .exceptions import FeedbackIKError, FeedbackIKWarning, InvalidParameterError
from .mjcf import mjcf_defaults
from .robot import Robot, build_robot
from .stance import find_feet, stance_configuration
from .urdf import UrdfSource, default_package_dirs, read_urdf, warn_missing_meshes


def load_urdf(
    source: UrdfSource,
    end_effector: str | None = None,
    home: ArrayLike | None = None,
    name: str | None = None,
    *,
    floating_base: bool | str | None = False,
    locked_joints: Sequence[str] = (),
    locked_configuration: ArrayLike | None = None,
    mimic: bool = True,
    collision_srdf: str | Path | None = None,
    xacro_args: Mapping[str, str] | None = None,
    loops: Sequence[tuple[str, str] | tuple[str, str, str]] = (),
    actuated_joints: Sequence[str] = (),
    joint_limits: Mapping[str, Sequence[float]] | None = None,
) -> Robot:
    """Load any URDF (or MuJoCo MJCF), from a file path or an XML string, as a
    :class:`~feedback_ik.robot.Robot`.

    Args:
        source: A path to a ``.urdf`` or ``.xacro`` file, or the URDF text itself. A xacro
            file is expanded first (the ``xacro`` extra; see :func:`feedback_ik.urdf.read_urdf`).
            An MJCF file or text (root element ``<mujoco>``) is read by Pinocchio's MJCF
            parser (:mod:`feedback_ik.mjcf`); its ``<key name="home">`` is the default home.
        end_effector: The end-effector frame; by default the tip of the arm
            (:func:`~feedback_ik.end_effector.suggest_end_effector`: never a finger, a wheel or
            a sensor), which ``feedback-ik inspect`` suggests too.
        home: The start configuration; by default a well-conditioned one for the end effector,
            the best of the middle of the joint limits and 256 fixed-seed samples within them
            (:mod:`feedback_ik.conditioning`), or with ``locked_joints`` Pinocchio's neutral
            configuration moved inside the limits. A configuration of the URDF's model or of
            the model without its locked joints (see :func:`~feedback_ik.robot.build_robot` for the sizes accepted).
            On a floating base with feet, the default home is a stance: the feet level and on one plane
            (:mod:`feedback_ik.stance`).
        name: A short name; by default the URDF's ``<robot name>``.
        floating_base: ``False`` for a fixed base; ``True`` or ``"free-flyer"`` for a 6-DOF
            free-flyer root joint (``pin.JointModelFreeFlyer``: nq 7, nv 6, configuration
            ``(x, y, z, qx, qy, qz, qw)``); ``"planar"`` for a mobile base (``pin.JointModelPlanar``:
            nq 4, nv 3, ``(x, y, cos, sin)``). The root joint is named ``root_joint``.
        locked_joints: Joints to remove from the model (``pin.buildReducedModel``), fixed at
            their value in ``locked_configuration``. With ``mimic``, locking a joint locks its
            mimic joints too.
        locked_configuration: A configuration of the URDF's model (before locking) that the
            locked joints are fixed at; by default the home (or neutral, moved inside the limits).
        mimic: ``True`` builds the URDF's mimic joints as Pinocchio mimic joints
            (``JointModelMimic``, with nq = nv = 0), so that ``q_mimic = multiplier * q_primary
            + offset`` holds by construction; ``False`` treats them as independent joints, as
            before, and warns (:class:`~feedback_ik.exceptions.FeedbackIKWarning`).
        collision_srdf: An SRDF whose ``<disable_collisions>`` pairs the self-collision check
            leaves out (:class:`~feedback_ik.collision.CollisionModel`); without one, the check
            leaves out adjacent links and the pairs in contact at home, and says so.
        xacro_args: The values of a xacro file's ``<xacro:arg>`` directives, by name.
        loops: The closures of a closed chain, ``(frame_a, frame_b)`` or ``(frame_a, frame_b,
            kind)`` with ``kind`` ``"ball"`` (the default) or ``"weld"``: the URDF is its
            spanning tree, and every run holds ``frame_a`` on ``frame_b``
            (:class:`~feedback_ik.constraints.LoopClosure`). The default home is then assembled:
            the conditioned draw with its loops closed (:mod:`feedback_ik.assembly`).
        actuated_joints: The joints that motors drive (a closed chain's; the others are passive),
            by name; runs report their trajectory. By default every joint.
        joint_limits: Position limits that replace the file's, ``{joint: (lower, upper)}`` [rad
            or m], for joints with one coordinate: a file whose limits are wrong, fixed without
            editing it.

    Returns:
        The robot.

    Raises:
        URDFError: if the URDF cannot be read or built.
        MemoryBudgetError: if Pinocchio's data for the model would not fit in memory (a
            model with more than about 500 DOF on 24 GiB; see :mod:`feedback_ik.memory`).
        InvalidParameterError: for a ``floating_base`` that is not one of those above, or an
            unknown locked joint (the message lists the joints that exist).
        FrameNotFoundError: if ``end_effector`` is not a frame of the model.
    """
    document = read_urdf(source, xacro_args)
    if document.is_mjcf:  # the file's own home (as a stock robot's SRDF posture) and loops
        file_home, file_loops = mjcf_defaults(document)
        home = file_home if home is None and not floating_base else home
        loops = loops or file_loops
    loops = loops or document.loops  # an SDF model's cut joints
    robot = build_robot(
        document,
        end_effector=end_effector,
        home=home,
        name=name,
        floating_base=floating_base,
        locked_joints=locked_joints,
        locked_configuration=locked_configuration,
        mimic=mimic,
        joint_limits=joint_limits,
    )
    if loops:
        robot = replace(robot, loops=_loops(loops))
    if actuated_joints:
        if isinstance(actuated_joints, str) or not isinstance(actuated_joints, Sequence):
            raise InvalidParameterError(
                f"actuated_joints must be a sequence of joint names, got {actuated_joints!r:.80}"
            )
        robot = replace(robot, actuated_joints=tuple(actuated_joints))
    if collision_srdf is not None:
        srdf = Path(collision_srdf).expanduser()
        if not srdf.is_file():
            raise InvalidParameterError(f"collision_srdf {str(srdf)!r}: no such file (expected an SRDF)")
        robot = replace(robot, collision_srdf=srdf)
    warn_missing_meshes(document, default_package_dirs(document))
    if end_effector is None:  # the tip of the arm, not whatever frame the file lists last
        robot = replace(robot, end_effector=suggest_end_effector(robot))
    if home is None and not robot.locked_joints:
        robot = replace(robot, home=well_conditioned_configuration(robot))
        closed = True
        if robot.loops:  # a closed chain's home: the draw, assembled
            try:
                robot = replace(robot, home=assembled_configuration(robot, robot.home))
            except FeedbackIKError as error:  # a robot still, its first ticks close what they can
                closed = False
                warnings.warn(
                    FeedbackIKWarning(f"{error}; the default home is left open: give home= a closed configuration"),
                    stacklevel=2,
                )
        feet = find_feet(robot) if robot.floating_base == "free-flyer" and closed else ()
        if feet:  # a humanoid or a quadruped on a floating base: stand it on its feet
            robot = replace(robot, home=stance_configuration(robot, robot.home, feet))
    return replace(robot, default_task=task_for_rank(robot))  # what the CLI runs: a task the frame can do


def _loops(loops: Sequence[tuple[str, ...]]) -> tuple[tuple[str, str, str], ...]:
    """``loops=`` as ``(frame_a, frame_b, kind)`` triples."""
    if isinstance(loops, str) or not isinstance(loops, Sequence):
        raise InvalidParameterError(f"loops must be a sequence of (frame_a, frame_b[, kind]), got {loops!r:.80}")
    triples = []
    for loop in loops:
        if not isinstance(loop, tuple | list) or len(loop) not in (2, 3) or not all(isinstance(x, str) for x in loop):
            raise InvalidParameterError(f"loop {loop!r:.80}: expected (frame_a, frame_b) or (frame_a, frame_b, kind)")
        triples.append((loop[0], loop[1], loop[2] if len(loop) == 3 else "ball"))
    return tuple(triples)
