"""feedback-ik: inverse kinematics solved online, as a feedback control loop.

The desired end-effector trajectory is the set point; a task-space feedback law (the
paper's PD + sliding mode by default) acts on the error, and the joint trajectory is what
the integrated loop produces. No Jacobian inverse is needed. This is the method of Kara &
Mary, "Feedback-based IKP solution with SMC for robotic manipulators: the SCARA example".

Compose a robot, a task, a law and a map, then track a trajectory::

    import feedback_ik as fik

    robot = fik.load_robot("scara")
    solver = fik.FeedbackIK(robot, fik.PositionYawTask("tool"), fik.PDSMCLaw(), fik.JacobianTranspose(), dt=1e-3)
    result = solver.track(fik.PaperTrajectory(reachable=True))
    print(result.iae)

or solve for one pose in one call::

    q = fik.solve(fik.load_robot("ur5"), target_pose).q

The names below load on first use (PEP 562): ``import feedback_ik`` itself imports none of
the numerical stack, so a command line answers Ctrl-C or ``--help`` from its first moment.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .analytic import AnalyticIK
    from .batch import solve_many
    from .collision import CollisionAvoidance
    from .constraints import JointAccelerationLimits, JointVelocityLimits
    from .exceptions import FeedbackIKError, FeedbackIKWarning
    from .integrator import FeedbackIK, track
    from .laws import PDLaw, PDSMCLaw, ProportionalLaw
    from .loading import load_urdf
    from .maps import DampedLeastSquares, JacobianTranspose, LevenbergMarquardt
    from .online import FeedbackController
    from .posture import Posture
    from .robot import Robot
    from .robots import list_robots, load_robot
    from .scene import Scene, load_scene
    from .solve import solve
    from .standard_paths import se3_test_path
    from .tasks import (
        AxisTask,
        CenterOfMassTask,
        JointTask,
        OrientationTask,
        PoseTask,
        PositionTask,
        PositionYawTask,
        RelativePoseTask,
    )
    from .trajectories import (
        CirclePoseTrajectory,
        FunctionTrajectory,
        PaperTrajectory,
        PoseFunctionTrajectory,
        SampledPoseTrajectory,
        WaypointTrajectory,
    )

#: Each exported name and the module it lives in, imported on first use.
_EXPORTS = {
    "AnalyticIK": "analytic",
    "AxisTask": "tasks",
    "CenterOfMassTask": "tasks",
    "CirclePoseTrajectory": "trajectories",
    "CollisionAvoidance": "collision",
    "DampedLeastSquares": "maps",
    "FeedbackController": "online",
    "FeedbackIK": "integrator",
    "FeedbackIKError": "exceptions",
    "FeedbackIKWarning": "exceptions",
    "FunctionTrajectory": "trajectories",
    "JacobianTranspose": "maps",
    "JointAccelerationLimits": "constraints",
    "JointTask": "tasks",
    "JointVelocityLimits": "constraints",
    "LevenbergMarquardt": "maps",
    "OrientationTask": "tasks",
    "PDLaw": "laws",
    "PDSMCLaw": "laws",
    "PaperTrajectory": "trajectories",
    "PoseFunctionTrajectory": "trajectories",
    "PoseTask": "tasks",
    "PositionTask": "tasks",
    "PositionYawTask": "tasks",
    "Posture": "posture",
    "ProportionalLaw": "laws",
    "RelativePoseTask": "tasks",
    "Robot": "robot",
    "SampledPoseTrajectory": "trajectories",
    "Scene": "scene",
    "WaypointTrajectory": "trajectories",
    "list_robots": "robots",
    "load_robot": "robots",
    "load_scene": "scene",
    "load_urdf": "loading",
    "se3_test_path": "standard_paths",
    "solve": "solve",
    "solve_many": "batch",
    "track": "integrator",
}

__version__ = "0.1.0"

__all__ = [
    "AnalyticIK",
    "AxisTask",
    "CenterOfMassTask",
    "CirclePoseTrajectory",
    "CollisionAvoidance",
    "DampedLeastSquares",
    "FeedbackController",
    "FeedbackIK",
    "FeedbackIKError",
    "FeedbackIKWarning",
    "FunctionTrajectory",
    "JacobianTranspose",
    "JointAccelerationLimits",
    "JointTask",
    "JointVelocityLimits",
    "LevenbergMarquardt",
    "OrientationTask",
    "PDLaw",
    "PDSMCLaw",
    "PaperTrajectory",
    "PoseFunctionTrajectory",
    "PoseTask",
    "PositionTask",
    "PositionYawTask",
    "Posture",
    "ProportionalLaw",
    "RelativePoseTask",
    "Robot",
    "SampledPoseTrajectory",
    "Scene",
    "WaypointTrajectory",
    "list_robots",
    "load_robot",
    "load_scene",
    "load_urdf",
    "se3_test_path",
    "solve",
    "solve_many",
    "track",
]

#: Where each name that is not exported at the top level lives: ``feedback_ik.<module>``.
_HOMES = {
    "Ball": "workspace",
    "BatchSolveResult": "batch",
    "CollisionModel": "collision",
    "Constraint": "constraints",
    "CylindricalShell": "workspace",
    "FeedbackLaw": "laws",
    "FrameNotFoundError": "exceptions",
    "InvalidParameterError": "exceptions",
    "JointLimitError": "exceptions",
    "JointMap": "maps",
    "KinematicsContext": "kinematics",
    "MemoryBudgetError": "exceptions",
    "NonFiniteStateError": "exceptions",
    "Obstacle": "scene",
    "PoseCoordinatesTrajectory": "trajectories",
    "PoseTrajectory": "trajectories",
    "RobotDescriptor": "robots",
    "RobotNotFoundError": "exceptions",
    "ShapeMismatchError": "exceptions",
    "SolveResult": "solve",
    "SolverError": "exceptions",
    "Stepper": "stepper",
    "Task": "tasks",
    "TrackingResult": "results",
    "Trajectory": "trajectories",
    "URDFError": "exceptions",
    "VectorTrajectory": "trajectories",
    "Workspace": "workspace",
}


def __getattr__(name: str) -> object:
    """An exported name, imported on first use; a submodule (``feedback_ik.tasks``); or, for a
    class that lives in a subpackage, an error naming its home."""
    module = _EXPORTS.get(name)
    if module is not None:
        value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
        globals()[name] = value
        return value
    home = _HOMES.get(name)
    if home is not None:
        raise AttributeError(
            f"feedback_ik.{name} is not exported at the top level: use `from feedback_ik.{home} import {name}`"
        )
    if name.isidentifier() and not name.startswith("__") and importlib.util.find_spec(f"{__name__}.{name}") is not None:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'feedback_ik' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


class _Package(types.ModuleType):
    """This package's module type: importing the submodule ``feedback_ik.solve`` binds it as an
    attribute of the package, which would hide the exported function ``solve``; the export
    keeps its name."""

    def __setattr__(self, name: str, value: object) -> None:
        if name in _EXPORTS and isinstance(value, types.ModuleType) and value.__name__ == f"{__name__}.{name}":
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
