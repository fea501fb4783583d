"""The LAAS group's ``toolbox-parallel-robots`` (closed-loop IK on Pinocchio) on the targets of
feedback-ik's closed-chain solve benchmark, side by side in one process.

The toolbox solves closed-loop IK as an optimisation: ``closedLoopInverseKinematicsScipy``
minimises ``|p_tool(q) - p*|^2`` under the closures' residuals as equality constraints, with
SciPy's SLSQP at its default settings, from a seed (here the robot's home, the same seed as
ours). Its CasADi/IPOPT variant needs ``pinocchio.casadi``, which the PyPI ``pin`` wheels do not
build; the toolbox's package ``__init__`` imports it unconditionally, so its ``constraints`` and
``inverse_kinematics`` modules are loaded without the package ``__init__``
(:func:`toolbox_inverse_kinematics`), and their own fallback, SciPy, runs. The closures are given
to it as Pinocchio ``RigidConstraintModel`` objects (``CONTACT_3D`` for a ball, ``CONTACT_6D``
for a weld) between the same frames as the robot's loops.

SLSQP prints a summary of each call; it is sent to a string buffer. Every answer, the toolbox's and
ours, is checked by feedback-ik's own forward kinematics: the
tool's position error and the loops' residual (:func:`feedback_ik.assembly.loop_residual`).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import statistics
import sys
import time
import types
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from feedback_ik.assembly import loop_residual
from feedback_ik.exceptions import FeedbackIKError
from feedback_ik.integrator import FeedbackIK
from feedback_ik.loading import load_urdf
from feedback_ik.online import FeedbackController
from feedback_ik.robot import Robot
from feedback_ik.robots import load_robot, robot_descriptor
from feedback_ik.solve import solve
from feedback_ik.tasks import JointTask, PositionTask

#: The success thresholds, both judged by our FK: (position error [m], loop residual [m]).
MATCHED = (1e-3, 1e-6)  # the toolbox's SLSQP defaults reach about 1 mm
STRICT = (1e-8, 1e-10)  # what issue 27 asks of closed chains


def toolbox_inverse_kinematics() -> Any:
    """The toolbox's ``inverse_kinematics`` module, loaded without the package ``__init__``
    (which imports ``pinocchio.casadi``, absent from the PyPI wheels)."""
    name = "toolbox_parallel_robots"
    spec = importlib.util.find_spec(name)
    if spec is None or spec.submodule_search_locations is None:
        raise FeedbackIKError("toolbox-parallel-robots is not installed: pip install -e './bench[peers]'")
    if name not in sys.modules or not hasattr(sys.modules[name], "__path__"):
        package = types.ModuleType(name)
        package.__path__ = list(spec.submodule_search_locations)
        sys.modules[name] = package
    return importlib.import_module(f"{name}.inverse_kinematics")


def toolbox_solver(robot: Robot, frame: str) -> Callable[[np.ndarray], np.ndarray]:
    """The toolbox's closed-loop IK of ``frame``'s position on ``robot``, from its home."""
    module = toolbox_inverse_kinematics()
    model = robot.model
    data = model.createData()
    constraints = []
    for frame_a, frame_b, kind in robot.loops:
        a, b = model.frames[robot.frame_id(frame_a)], model.frames[robot.frame_id(frame_b)]
        contact = pin.ContactType.CONTACT_6D if kind == "weld" else pin.ContactType.CONTACT_3D
        constraints.append(
            pin.RigidConstraintModel(
                contact, model, a.parentJoint, a.placement, b.parentJoint, b.placement, pin.ReferenceFrame.LOCAL
            )
        )
    datas = [constraint.createData() for constraint in constraints]
    home = robot.home.copy()

    def run(target: np.ndarray) -> np.ndarray:
        goal = pin.SE3(np.eye(3), np.asarray(target, dtype=float))
        with contextlib.redirect_stdout(io.StringIO()):  # SLSQP prints a summary of every call
            q = module.closedLoopInverseKinematicsScipy(
                model, data, constraints, datas, goal, q_prec=home, name_eff=frame, onlytranslation=True
            )
        return np.asarray(q)

    return run


def closed_targets(robot: Robot, frame: str, samples: int, seed: int = 0, ticks: int = 40) -> list[np.ndarray]:
    """``frame``'s positions at random closed configurations of the robot's working mode (the
    assembly of its home): a random walk of the actuated joints from home, each move drawn
    within 0.4 rad of the last target and inside the limits, and followed for ``ticks``
    control periods with the loops held closed; the configuration reached is sampled. A draw
    made whole would close the loops in another assembly mode (a Delta's platform above its
    base) where no continuous motion from home goes."""
    rng = np.random.default_rng(seed)
    actuated = robot.actuated_indices()
    lower, upper = robot.lower_limits[actuated], robot.upper_limits[actuated]
    joints = list(robot.actuated_joints) or list(robot.joint_names)
    controller = FeedbackController(FeedbackIK(robot, [JointTask(joints=joints)], posture=None), robot.home)
    goal = robot.home.copy()  # a joint task's target is a whole configuration; its joints are read
    targets: list[np.ndarray] = []
    while len(targets) < samples:
        moved = goal[actuated] + rng.uniform(-0.4, 0.4, actuated.size)
        goal[actuated] = np.clip(moved, lower + 0.05, upper - 0.05)
        for _ in range(ticks):
            q = controller.step(goal)
        if loop_residual(robot, q) <= 1e-10:
            targets.append(robot.transform_frame_to_world(q, frame).translation.copy())
    return targets


def _figures(
    robot: Robot, frame: str, targets: list[np.ndarray], run: Callable[[np.ndarray], np.ndarray]
) -> dict[str, Any]:
    """``run`` on every target, each call timed by the wall clock; its answers checked by our FK."""
    seconds, errors, residuals = [], [], []
    for target in targets:
        start = time.perf_counter()
        q = run(target)
        seconds.append(time.perf_counter() - start)
        errors.append(float(np.linalg.norm(robot.transform_frame_to_world(q, frame).translation - target)))
        residuals.append(loop_residual(robot, q))
    error, residual = np.array(errors), np.array(residuals)

    def rate(thresholds: tuple[float, float]) -> float:
        return 100.0 * float(np.mean((error <= thresholds[0]) & (residual <= thresholds[1])))

    return {
        "mean_ms": 1e3 * statistics.fmean(seconds),
        "p99_ms": 1e3 * float(np.percentile(seconds, 99)),
        "median_error": float(np.median(error)),
        "max_error": float(error.max()),
        "max_loop_residual": float(residual.max()),
        "success_matched": rate(MATCHED),
        "success_strict": rate(STRICT),
    }


def bench_robot(name: str) -> Robot:
    """The stock robot ``name``; for ``"cassie"``, Cassie's legs on a fixed pelvis (its
    descriptor's SDF, loops, locked springs, limits and home, without the free-flyer), so that
    the solve is the leg's, not the floating base's."""
    robot = load_robot(name)
    if name != "cassie":
        return robot
    descriptor = robot_descriptor(name)
    return load_urdf(
        descriptor.urdf_path,
        end_effector="left-foot",
        home=robot.home[7:],
        locked_joints=descriptor.locked_joints,
        joint_limits=descriptor.joint_limits,
        actuated_joints=descriptor.actuated_joints,
        name="cassie-legs",
    )


def bench_closed_chains(name: str = "delta", samples: int = 1000, seed: int = 0) -> dict[str, Any]:
    """feedback-ik's :func:`~feedback_ik.solve` and the toolbox on the same ``samples``
    targets of the robot's end effector (position), one after the other in one process."""
    robot = bench_robot(name)
    frame = robot.end_effector
    targets = closed_targets(robot, frame, samples, seed)
    task = PositionTask(frame)
    start = time.perf_counter()
    peer = toolbox_solver(robot, frame)
    peer_setup = time.perf_counter() - start
    rows = {
        "feedback-ik (tolerance 1e-9)": _figures(
            robot, frame, targets, lambda target: solve(robot, target, task=task, tolerance=1e-9).q
        ),
        "feedback-ik (tolerance 1e-3)": _figures(
            robot, frame, targets, lambda target: solve(robot, target, task=task, tolerance=1e-3).q
        ),
        "toolbox-parallel-robots (SciPy SLSQP)": _figures(robot, frame, targets, peer),
    }
    return {"robot": name, "frame": frame, "samples": samples, "peer_setup_ms": 1e3 * peer_setup, "rows": rows}


def format_closed_chains(figures: dict[str, Any]) -> str:
    """The side-by-side table, with each row's speed against the toolbox's."""
    peer = figures["rows"]["toolbox-parallel-robots (SciPy SLSQP)"]["mean_ms"]
    lines = [
        f"Closed-loop IK of {figures['robot']}'s {figures['frame']} position, {figures['samples']} targets from "
        "random closed configurations; every answer checked by feedback-ik's FK. Success: matched = position "
        f"<= {MATCHED[0]:g} m and loops <= {MATCHED[1]:g} m; strict = {STRICT[0]:g} m and {STRICT[1]:g} m.",
        f"{'method':40}{'mean [ms]':>11}{'p99 [ms]':>10}{'median err':>12}{'max loop':>11}"
        f"{'matched %':>11}{'strict %':>10}{'speed':>9}",
    ]
    for label, row in figures["rows"].items():
        lines.append(
            f"{label:40}{row['mean_ms']:>11.2f}{row['p99_ms']:>10.2f}{row['median_error']:>12.1e}"
            f"{row['max_loop_residual']:>11.1e}{row['success_matched']:>11.1f}{row['success_strict']:>10.1f}"
            f"{peer / row['mean_ms']:>8.1f}x"
        )
    return "\n".join(lines)
