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
from .batch import BatchSolveResult, solve_many
from .collision import CollisionAvoidance, CollisionModel
from .constraints import Constraint, JointAccelerationLimits, JointVelocityLimits
from .exceptions import (
    FeedbackIKError,
    FeedbackIKWarning,
    FrameNotFoundError,
    InvalidParameterError,
    JointLimitError,
    MemoryBudgetError,
    NonFiniteStateError,
    RobotNotFoundError,
    ShapeMismatchError,
    SolverError,
    URDFError,
)
from .integrator import FeedbackIK, track
from .kinematics import KinematicsContext
from .laws import FeedbackLaw, PDLaw, PDSMCLaw, ProportionalLaw
from .loading import load_urdf
from .maps import DampedLeastSquares, JacobianTranspose, JointMap, LevenbergMarquardt
from .online import FeedbackController
from .posture import Posture
from .results import TrackingResult
from .robot import Robot
from .robots import RobotDescriptor, list_robots, load_robot, se3_test_path
from .scene import Obstacle, Scene, load_scene
from .solve import SolveResult, solve
from .stepper import Stepper
from .tasks import (
    AxisTask,
    CenterOfMassTask,
    JointTask,
    OrientationTask,
    PoseTask,
    PositionTask,
    PositionYawTask,
    RelativePoseTask,
    Task,
)
from .trajectories import (
    CirclePoseTrajectory,
    FunctionTrajectory,
    PaperTrajectory,
    PoseCoordinatesTrajectory,
    PoseFunctionTrajectory,
    PoseTrajectory,
    SampledPoseTrajectory,
    Trajectory,
    VectorTrajectory,
    WaypointTrajectory,
)
from .workspace import Ball, CylindricalShell, Workspace

__version__ = "0.1.0"

__all__ = [
    "AnalyticIK",
    "AxisTask",
    "Ball",
    "BatchSolveResult",
    "CenterOfMassTask",
    "CirclePoseTrajectory",
    "CollisionAvoidance",
    "CollisionModel",
    "Constraint",
    "CylindricalShell",
    "DampedLeastSquares",
    "FeedbackController",
    "FeedbackIK",
    "FeedbackIKError",
    "FeedbackIKWarning",
    "FeedbackLaw",
    "FrameNotFoundError",
    "FunctionTrajectory",
    "InvalidParameterError",
    "JacobianTranspose",
    "JointAccelerationLimits",
    "JointLimitError",
    "JointMap",
    "JointTask",
    "JointVelocityLimits",
    "KinematicsContext",
    "LevenbergMarquardt",
    "MemoryBudgetError",
    "NonFiniteStateError",
    "Obstacle",
    "OrientationTask",
    "PDLaw",
    "PDSMCLaw",
    "PaperTrajectory",
    "PoseCoordinatesTrajectory",
    "PoseFunctionTrajectory",
    "PoseTask",
    "PoseTrajectory",
    "PositionTask",
    "PositionYawTask",
    "Posture",
    "ProportionalLaw",
    "RelativePoseTask",
    "Robot",
    "RobotDescriptor",
    "RobotNotFoundError",
    "SampledPoseTrajectory",
    "Scene",
    "ShapeMismatchError",
    "SolveResult",
    "SolverError",
    "Stepper",
    "Task",
    "TrackingResult",
    "Trajectory",
    "URDFError",
    "VectorTrajectory",
    "WaypointTrajectory",
    "Workspace",
    "list_robots",
    "load_robot",
    "load_scene",
    "load_urdf",
    "se3_test_path",
    "solve",
    "solve_many",
    "track",
]
