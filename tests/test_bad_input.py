"""Bad input to the solver: each mistake raises its own exception class with a clear message."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik
from feedback_ik import (
    CirclePoseTrajectory,
    FeedbackIK,
    FeedbackIKError,
    FunctionTrajectory,
    PaperTrajectory,
    PDSMCLaw,
    PoseTask,
    PositionTask,
    PositionYawTask,
)
from feedback_ik.exceptions import FrameNotFoundError, InvalidParameterError, JointLimitError, ShapeMismatchError

ERROR_CLASSES = (
    "FrameNotFoundError",
    "InvalidParameterError",
    "JointLimitError",
    "MemoryBudgetError",
    "NonFiniteStateError",
    "RobotNotFoundError",
    "ShapeMismatchError",
    "SolverError",
    "URDFError",
)


def raised(excinfo: pytest.ExceptionInfo, cls: type[Exception]) -> str:
    """Check the exact class and the family of a raised error; return its message."""
    assert type(excinfo.value) is cls, f"raised {type(excinfo.value).__name__}, expected {cls.__name__}"
    assert isinstance(excinfo.value, FeedbackIKError)
    return str(excinfo.value)


@pytest.mark.parametrize("name", ERROR_CLASSES)
def test_every_error_is_a_feedback_ik_error(name):
    assert issubclass(getattr(feedback_ik.exceptions, name), FeedbackIKError)


def test_the_family_lives_in_exceptions_and_its_root_at_the_top():
    exceptions = {
        name
        for name, obj in vars(feedback_ik.exceptions).items()
        if isinstance(obj, type) and issubclass(obj, FeedbackIKError)
    }
    assert exceptions == {*ERROR_CLASSES, "FeedbackIKError"}
    exported = [getattr(feedback_ik, n) for n in feedback_ik.__all__]
    assert [obj for obj in exported if isinstance(obj, type) and issubclass(obj, BaseException)] == [
        FeedbackIKError,
        feedback_ik.FeedbackIKWarning,
    ]
    # The one warning class: usable but incomplete input (missing meshes).
    assert issubclass(feedback_ik.FeedbackIKWarning, UserWarning)


@pytest.mark.parametrize("name", ERROR_CLASSES)
def test_a_class_that_moved_names_its_home(name):
    with pytest.raises(AttributeError, match=rf"use `from feedback_ik\.exceptions import {name}`"):
        getattr(feedback_ik, name)


@pytest.mark.parametrize("dt", [0.0, -1.0, math.nan, math.inf, "0.001"])
def test_invalid_dt(scara, dt):
    with pytest.raises(InvalidParameterError) as excinfo:
        FeedbackIK(scara, PositionYawTask("tool"), dt=dt)
    assert "dt must be a positive number of seconds" in raised(excinfo, InvalidParameterError)


def test_nan_in_the_reference_names_its_time(scara):
    def position(t: float) -> np.ndarray:
        yaw = math.nan if t >= 0.25 else 0.0
        return np.array([1.0, 1.0, 1.0, yaw])

    solver = FeedbackIK(scara, PositionYawTask("tool"), dt=1e-3)
    with pytest.raises(InvalidParameterError) as excinfo:
        solver.track(FunctionTrajectory(position, duration=0.5))
    message = raised(excinfo, InvalidParameterError)
    assert "non-finite" in message
    assert "t = 0.25 s" in message


def test_position_task_with_a_four_dimensional_trajectory(scara):
    solver = FeedbackIK(scara, PositionTask("tool"), dt=1e-3)
    with pytest.raises(ShapeMismatchError) as excinfo:
        solver.track(PaperTrajectory(yaw=0.0, duration=0.1))
    message = raised(excinfo, ShapeMismatchError)
    assert "has 4 coordinates" in message
    assert "position task needs 3" in message


def test_position_yaw_task_with_a_three_dimensional_trajectory(scara):
    solver = FeedbackIK(scara, PositionYawTask("tool"), dt=1e-3)
    with pytest.raises(ShapeMismatchError) as excinfo:
        solver.track(PaperTrajectory(yaw=None, duration=0.1))
    assert "position_yaw task needs 4" in raised(excinfo, ShapeMismatchError)


def test_pose_task_with_a_vector_trajectory(ur5):
    solver = FeedbackIK(ur5, PoseTask("tool0"), dt=1e-3)
    with pytest.raises(ShapeMismatchError) as excinfo:
        solver.track(PaperTrajectory(duration=0.1))
    assert "a pose task needs a PoseTrajectory" in raised(excinfo, ShapeMismatchError)


def test_vector_task_with_a_pose_trajectory(ur5):
    solver = FeedbackIK(ur5, PositionTask("tool0"), dt=1e-3)
    with pytest.raises(ShapeMismatchError) as excinfo:
        solver.track(CirclePoseTrajectory(pin.SE3.Identity(), duration=0.1))
    assert "needs a VectorTrajectory" in raised(excinfo, ShapeMismatchError)


def test_gains_of_the_wrong_shape_fail_at_construction(scara):
    with pytest.raises(ShapeMismatchError) as excinfo:
        FeedbackIK(scara, PositionYawTask("tool"), PDSMCLaw(kp=[1.0, 2.0]), dt=1e-3)
    message = raised(excinfo, ShapeMismatchError)
    assert "gain kp has shape (2,)" in message
    assert "dimension 4" in message


def test_negative_gain_fails_at_construction(scara):
    with pytest.raises(InvalidParameterError) as excinfo:
        FeedbackIK(scara, PositionYawTask("tool"), PDSMCLaw(H=-1.0), dt=1e-3)
    assert "gain H must be >= 0" in raised(excinfo, InvalidParameterError)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gain": -1.0}, r"Posture\.gain must be a finite number >= 0, got -1\.0"),
        ({"gain": math.nan}, r"Posture\.gain must be a finite number >= 0, got nan"),
        ({"regularization": -1e-9}, r"Posture\.regularization must be a finite number > 0, got -1e-09"),
        (
            {"regularization": 0.0},
            r"Posture\.regularization must be a finite number > 0, got 0\.0: it keeps J J\^T \+ eps I invertible",
        ),
        ({"regularization": "1"}, r"Posture\.regularization must be a finite number > 0, got '1'"),
    ],
)
def test_bad_posture_parameters(kwargs, message):
    with pytest.raises(InvalidParameterError, match=message):
        feedback_ik.Posture(**kwargs)


@pytest.mark.parametrize("q0", [np.zeros(3), np.zeros(5), np.zeros((2, 2))])
def test_start_configuration_of_the_wrong_size(scara, q0):
    solver = FeedbackIK(scara, PositionYawTask("tool"), dt=1e-3)
    with pytest.raises(ShapeMismatchError) as excinfo:
        solver.track(PaperTrajectory(reachable=True, duration=0.1), q0=q0)
    message = raised(excinfo, ShapeMismatchError)
    assert f"start configuration q0 has shape {q0.shape}, expected (4,)" in message
    assert "theta1, theta2, d3, theta4" in message


def test_start_configuration_outside_the_limits(scara):
    solver = FeedbackIK(scara, PositionYawTask("tool"), dt=1e-3)
    q0 = scara.home.copy()
    q0[2] = 3.5  # d3 is limited to [0, 3] m
    with pytest.raises(JointLimitError) as excinfo:
        solver.track(PaperTrajectory(reachable=True, duration=0.1), q0=q0)
    message = raised(excinfo, JointLimitError)
    assert "outside the joint limits of 'scara'" in message
    assert "q[2] = 3.5 not in [0, 3]" in message


def test_start_configuration_with_nan(scara):
    solver = FeedbackIK(scara, PositionYawTask("tool"), dt=1e-3)
    q0 = scara.home.copy()
    q0[0] = math.nan
    with pytest.raises(InvalidParameterError) as excinfo:
        solver.track(PaperTrajectory(reachable=True, duration=0.1), q0=q0)
    assert "non-finite" in raised(excinfo, InvalidParameterError)


def test_unknown_frame_in_the_task(scara):
    with pytest.raises(FrameNotFoundError) as excinfo:
        FeedbackIK(scara, PositionYawTask("tol"), dt=1e-3)
    message = raised(excinfo, FrameNotFoundError)
    assert "unknown frame 'tol'" in message
    assert "did you mean 'tool'?" in message


def test_track_function_validates_like_the_class(scara):
    with pytest.raises(InvalidParameterError) as excinfo:
        feedback_ik.track(scara, PositionYawTask("tool"), PaperTrajectory(duration=0.1), dt=-1.0)
    raised(excinfo, InvalidParameterError)


def test_valid_input_still_runs(scara):
    """The checks above reject bad input only: the same calls with good input succeed."""
    solver = FeedbackIK(scara, PositionYawTask("tool"), PDSMCLaw(kp=[500.0] * 4), dt=1e-3)
    result = solver.track(PaperTrajectory(reachable=True, duration=0.05), q0=scara.home)
    assert result.steps == 51
    assert np.all(np.isfinite(result.e))
