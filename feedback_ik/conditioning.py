"""How far a configuration is from a singularity, and a well-conditioned home for a URDF
that comes without one.

The measure is the smallest singular value of the frame's Jacobian, made dimensionless: the
position rows are divided by the arm's length ``L`` (the radius of its proven reach ball,
:func:`~feedback_ik.robot.reach_ball`), so that a rotation of 1 rad and a displacement of
``L`` weigh the same,

    ``sigma(q) = sigma_k( S diag(I / L, I) J(q) )``,   ``J`` the 6 x nv world-aligned Jacobian,

where ``S`` keeps the rows the task drives (all six for a pose, the linear three for a
position, those and the yaw rate for position + yaw) and ``sigma_k`` is the ``k``-th largest
singular value, ``k`` the number of those rows or of the joints that move the frame, if
fewer. It is 0 at a singularity and of order 0.1 to 1 for a well-conditioned arm (measured:
the UR5 at its descriptor's home 0.18, pybullet's iiwa at its all-zero pose, stretched straight
up, 9e-17, and at the home chosen below 0.22).

The default home of :func:`~feedback_ik.loading.load_urdf` maximises ``sigma`` over a
deterministic sample set: the middle of the joint limits and 256 configurations drawn from a
fixed-seed generator within them (a floating base kept at its neutral pose), each scored
``sigma(q)`` times a margin factor that falls from 1 to 0 over the last 10 % of any joint's
range, so that the home is not against a limit.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from . import _compiled, _compiled_kinematics
from .exceptions import FeedbackIKWarning
from .limits import nominal_configuration
from .robot import Robot

__all__ = [
    "MISSED",
    "SINGULAR",
    "TASK_ROWS",
    "conditioning",
    "task_for_rank",
    "warn_if_missed_while_held",
    "warn_if_singular",
    "well_conditioned_configuration",
]

FloatArray = NDArray[np.float64]

#: Below this ``sigma`` a configuration counts as singular: a run that starts there, or passes
#: there, is warned about.
SINGULAR = 1e-2

_SAMPLES = 256
_MARGIN = 0.1  # the share of a joint's range, at each end, over which the margin factor falls


def _length(robot: Robot, frame: str) -> float:
    ball, _ = robot.proven_reach_ball(frame)
    return 1.0 if ball is None else max(ball.radius, 1e-3)  # a moving base has no proven length: 1 m then


#: The rows of the world-aligned frame Jacobian (linear, then angular) that a task kind drives.
TASK_ROWS = {
    "position": (0, 1, 2),
    "position_yaw": (0, 1, 2, 5),
    "pose": (0, 1, 2, 3, 4, 5),
    "orientation": (3, 4, 5),
}


def _scaled_jacobian(
    robot: Robot, q: FloatArray, frame_id: int, length: float, data: pin.Data, rows: tuple[int, ...]
) -> FloatArray:
    model = robot.model
    jacobian = np.array(pin.computeFrameJacobian(model, data, q, frame_id, pin.LOCAL_WORLD_ALIGNED))
    jacobian = jacobian.reshape(6, model.nv)
    jacobian[:3] /= length
    return jacobian[list(rows)]


def _directions(robot: Robot, frame_id: int, rows: tuple[int, ...]) -> int:
    """How many directions the frame can move in: the task's rows, or fewer when fewer joints
    move the frame (a forearm has three)."""
    model = robot.model
    chain = [int(joint) for joint in model.supports[model.frames[frame_id].parentJoint]][1:]
    return max(1, min(len(rows), sum(model.joints[joint].nv for joint in chain)))


def _chain(robot: Robot, frame_id: int) -> _compiled_kinematics.KinematicChain | None:
    """The frame's compiled chain, built once per robot and frame (the robot's cache)."""
    build = _compiled_kinematics.KinematicChain.build
    return robot._cached_for_limits(f"kinematic chain {frame_id}", lambda: build(robot.model, frame_id))


def _sigmas(
    robot: Robot,
    configurations: FloatArray,
    frame: str,
    task: str,
    data: pin.Data,
    held: NDArray[np.bool_] | None = None,
) -> FloatArray:
    """``sigma(q)`` of each configuration (rows), in one batch of singular values; the
    Jacobians in one compiled call where the frame's chain has a compiled twin
    (:class:`~feedback_ik._compiled_kinematics.KinematicChain`, held to Pinocchio's). With
    ``held`` (``(N, nv)``), the columns of the joints held on a limit in each configuration are
    zeroed: what the free joints can still do."""
    frame_id, length, rows = robot.frame_id(frame), _length(robot, frame), TASK_ROWS[task]
    chain = _chain(robot, frame_id) if _compiled.AVAILABLE else None
    if chain is not None and len(configurations) > 1:
        jacobians = chain.jacobians(configurations)
        jacobians[:, :3] /= length
        jacobians = jacobians[:, list(rows)]
    else:
        jacobians = np.array([_scaled_jacobian(robot, q, frame_id, length, data, rows) for q in configurations])
    if held is not None:
        jacobians = np.where(held[:, None, :], 0.0, jacobians)
    return np.linalg.svd(jacobians, compute_uv=False)[:, _directions(robot, frame_id, rows) - 1]


def conditioning(
    robot: Robot, q: FloatArray, frame: str | None = None, data: pin.Data | None = None, task: str = "pose"
) -> float:
    """``sigma(q)`` of the module docstring for ``frame`` (the end effector by default), over
    the rows a ``task`` kind drives (:data:`TASK_ROWS`)."""
    frame = robot.end_effector if frame is None else frame
    if robot.nv == 0:
        return 0.0
    return float(_sigmas(robot, np.array([q]), frame, task, robot.thread_data() if data is None else data)[0])


def _margins(robot: Robot, candidates: FloatArray) -> FloatArray:
    """The margin factor of each candidate (rows): 1 away from the limits, falling to 0 at one."""
    low, high = robot.lower_limits, robot.upper_limits
    bounded = (np.abs(low) < 1e100) & (np.abs(high) < 1e100)  # Pinocchio's "no limit" is +-max double
    bounded[bounded] = high[bounded] > low[bounded]
    if not bounded.any():
        return np.ones(len(candidates))
    span = high[bounded] - low[bounded]
    distance = np.minimum(candidates[:, bounded] - low[bounded], high[bounded] - candidates[:, bounded])
    return np.clip(distance / (_MARGIN * span), 0.0, 1.0).min(axis=1)


def well_conditioned_configuration(robot: Robot, frame: str | None = None, seed: int = 0) -> FloatArray:
    """The best-scored configuration of the sample set of the module docstring.

    Args:
        robot: The robot.
        frame: The frame to condition; the end effector by default.
        seed: The seed of the sample set.

    Returns:
        A configuration within the joint limits.
    """
    frame = robot.end_effector if frame is None else frame
    if robot.nv == 0:
        return np.array(robot.home)
    model = robot.model
    data = model.createData()
    rng = np.random.default_rng(seed)
    if all(joint.nq == joint.nv for joint in model.joints[1:]):  # revolute and prismatic joints: one draw
        low, high = robot.lower_limits, robot.upper_limits
        low = np.where(np.isfinite(low) & (np.abs(low) < 1e100), low, -np.pi)
        high = np.where(np.isfinite(high) & (np.abs(high) < 1e100), high, np.pi)
        drawn = rng.uniform(low, high, (_SAMPLES, model.nq))
    else:
        drawn = np.array([robot.random_configuration(rng) for _ in range(_SAMPLES)])
    candidates = np.vstack([nominal_configuration(robot), drawn])
    neutral = np.array(pin.neutral(model))
    for joint in model.joints[1:]:
        if joint.shortname() in ("JointModelFreeFlyer", "JointModelPlanar"):  # the base stays where it is
            candidates[:, joint.idx_q : joint.idx_q + joint.nq] = neutral[joint.idx_q : joint.idx_q + joint.nq]
    sigma = _sigmas(robot, candidates, frame, "pose", data)
    return np.array(candidates[int(np.argmax(sigma * _margins(robot, candidates)))])


def warn_if_singular(
    robot: Robot,
    frame: str,
    task: str,
    q_log: FloatArray,
    t: FloatArray,
    samples: int = 100,
    stacklevel: int = 2,
) -> None:
    """Warn (:class:`~feedback_ik.exceptions.FeedbackIKWarning`) when a run starts at, or
    passes close to, a singular configuration of ``frame``: ``sigma < SINGULAR`` at its first
    sample, or at one of ``samples`` samples spread evenly over the run."""
    if robot.nv == 0 or task not in TASK_ROWS:
        return
    picks = np.unique(np.linspace(0, len(q_log) - 1, min(samples, len(q_log))).astype(int))
    held = robot.joint_limits.limited.held(q_log[picks])  # the free joints are what can move the frame
    values = _sigmas(robot, q_log[picks], frame, task, robot.thread_data(), held)  # picks[0] is the start
    start = float(values[0])
    if start < SINGULAR:
        warnings.warn(
            FeedbackIKWarning(
                f"the run starts at a singular configuration of {frame!r}: sigma = {start:.3g} < {SINGULAR:g} "
                "(feedback_ik.conditioning); the loop cannot move the frame along the lost directions there. "
                f"Start elsewhere (q0=...); if every start is singular, the frame's joints cannot move it in all of "
                f"a {task} task's directions: give it a task of fewer (feedback_ik.conditioning.task_for_rank says "
                f"{task_for_rank(robot, frame)!r})"
            ),
            stacklevel=stacklevel,
        )
        return
    worst = int(np.argmin(values))
    if values[worst] < SINGULAR:
        joint_names = _velocity_joint_names(robot)
        names = list(dict.fromkeys(joint_names[v] for v in np.flatnonzero(held[worst])))
        because = (
            f", with {', '.join(names)} held on {'its limit' if len(names) == 1 else 'their limits'}" if names else ""
        )
        warnings.warn(
            FeedbackIKWarning(
                f"the run passes close to a singular configuration of {frame!r} at t = {t[picks[worst]]:.4g} s"
                f"{because}: sigma = {values[worst]:.3g} < {SINGULAR:g} (feedback_ik.conditioning); errors and "
                "joint rates grow there"
            ),
            stacklevel=stacklevel,
        )


def _velocity_joint_names(robot: Robot) -> list[str]:
    """The name of the joint of each velocity index (``nv`` names)."""
    model = robot.model
    names = [""] * model.nv
    for index in range(1, model.njoints):
        joint = model.joints[index]
        names[joint.idx_v : joint.idx_v + joint.nv] = [model.names[index]] * joint.nv
    return names


#: A task counts as missed where its error's norm exceeds this (its own units: m, rad).
MISSED = 1e-3
#: Joints on a limit over less than this share of the missed samples are not named.
_HELD_SHARE = 0.05


def warn_if_missed_while_held(
    robot: Robot, task: str, errors: FloatArray, q_log: FloatArray, stacklevel: int = 2
) -> None:
    """Warn (:class:`~feedback_ik.exceptions.FeedbackIKWarning`) when a task misses (its
    error above :data:`MISSED`) while joints sit on their limits, naming those joints and the
    share of the run each is held."""
    missed = np.linalg.norm(errors, axis=1) > MISSED
    if not missed.any():
        return
    held = robot.joint_limits.limited.held(q_log)
    during = held[missed].mean(axis=0)
    named = np.flatnonzero(during >= _HELD_SHARE)
    if named.size == 0:
        return
    shares, joint_names = held.mean(axis=0), _velocity_joint_names(robot)
    parts = [f"{joint_names[v]} ({shares[v]:.0%} of the run)" for v in named]
    warnings.warn(
        FeedbackIKWarning(
            f"task {task!r} missed by up to {float(np.linalg.norm(errors, axis=1).max()):.3g} while joints were held "
            f"on their limits: {', '.join(parts)}; the path asks more of them than their range gives (move the path "
            "or the base, or start elsewhere)"
        ),
        stacklevel=stacklevel,
    )


def task_for_rank(robot: Robot, frame: str | None = None, samples: int = 8, seed: int = 0) -> str:
    """The task kind a frame's rank allows: ``"pose"`` where its joints move it in all six
    directions, ``"position_yaw"`` where they move exactly its position and its heading and
    never tilt it (a SCARA's four), else ``"position"`` (a 5-DOF arm: no 6-D pose to track).
    The rank is the largest over the home and ``samples`` fixed-seed random configurations (a home may sit on
    a singularity), each to ``1e-6`` of its largest singular value; positions are scaled by the
    reach, as in :func:`conditioning`."""
    frame = robot.end_effector if frame is None else frame
    if robot.nv == 0:
        return "position"
    rng = np.random.default_rng(seed)
    configurations = np.array([robot.home, *(robot.random_configuration(rng) for _ in range(samples))])
    frame_id, length, data = robot.frame_id(frame), _length(robot, frame), robot.thread_data()
    # Each configuration's 6 x nv Jacobian once (rows vx, vy, vz scaled by the reach; wx, wy, wz).
    jacobians = np.array(
        [_scaled_jacobian(robot, q, frame_id, length, data, TASK_ROWS["pose"]) for q in configurations]
    )

    def rank(rows: tuple[int, ...]) -> int:
        sigmas = np.linalg.svd(jacobians[:, list(rows)], compute_uv=False)
        return int((sigmas > 1e-6 * np.maximum(sigmas[:, :1], 1e-300)).sum(axis=1).max(initial=0))

    full = rank(TASK_ROWS["pose"])
    if full == 6:
        return "pose"
    # Position and heading alone (a SCARA: every joint turns the frame about the world's z, if
    # at all; its wx, wy rows vanish). Where the frame tilts too, its heading is ill-defined near
    # vertical: position.
    tilt_free = float(np.abs(jacobians[:, 3:5]).max(initial=0.0)) <= 1e-9
    return "position_yaw" if full == 4 and rank(TASK_ROWS["position_yaw"]) == 4 and tilt_free else "position"
