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
"""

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
    """Name the home of a class that lives in a subpackage rather than at the top level."""
    home = _HOMES.get(name)
    if home is not None:
        raise AttributeError(
            f"feedback_ik.{name} is not exported at the top level: use `from feedback_ik.{home} import {name}`"
        )
    raise AttributeError(f"module 'feedback_ik' has no attribute {name!r}")
