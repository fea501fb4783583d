"""A bounded-time fuzz of the public API with wrong-typed and out-of-range arguments.

Hypothesis calls the entry points of :mod:`feedback_ik` with arguments drawn, one by one,
from a mix of valid values and wrong ones. Every call is built with all its arguments valid
except one or two chosen at random, so that it gets past the first check and reaches the
code behind it. The wrong values are the same for every argument: ``None``, ``True``,
``False``, ``0``, ``-1``, ``1``, ``2**70``, ``0.0``, ``-0.0``, ``1e-300``, ``1e308``, ``nan``,
``inf``, ``-inf``, ``1+2j``, ``""``, ``"abc"``, ``"tool0"``, ``"nan"``, ``b"x"``, ``[]``, ``[1, 2]``,
``[[1, 2], [3]]``, a dict, a set, ``object()``, ``np.float32(1e-3)``, ``np.int64(3)``,
``np.zeros(0)``, ``np.zeros(100)``, ``np.full(6, nan)``, ``np.eye(4)`` with a NaN, a sheared
3 x 3 matrix, a ``pinocchio.SE3``, a string array and float arrays of random shape and
values, plus, per argument, values of the right type but out of range or of the wrong size
(a configuration outside the joint limits or one entry short, a frame of another robot, a
pose with a sheared rotation, a trajectory of the wrong dimension, a gain matrix with
off-diagonal terms...).

The entry points: :func:`~feedback_ik.load_robot`, :func:`~feedback_ik.load_urdf`,
:func:`~feedback_ik.solve`, :class:`~feedback_ik.FeedbackIK` and its ``track``,
:func:`~feedback_ik.track`, :class:`~feedback_ik.FeedbackController` and its ``step``, the
task constructors (position, position + yaw, pose, orientation, axis, relative pose, centre
of mass, joint), the laws (PD+SMC, PD, P), the maps (Jacobian transpose, damped least
squares, Levenberg-Marquardt), the trajectories (waypoints, circle, sampled poses, function,
pose function, pose coordinates, the paper's, ``se3_test_path``), the robot's
``check_configuration``, ``transform_frame_to_world``, ``frame_id``, ``joint_values``,
``reach_model`` and ``random_configuration``, and ``TrackingResult.save``. Objects that
the package constructs (a task, a law, a map, a trajectory) are built with wrong arguments
too, then run in a short track, so that whatever a constructor accepts is used.

The contract, checked on every call:

* a call either succeeds or raises a :class:`~feedback_ik.FeedbackIKError` (any class of the
  family). Any other exception (``TypeError``, ``ValueError``, ``AttributeError``,
  ``IndexError``, ``ZeroDivisionError``, a numba error, a Boost.Python ``ArgumentError``...)
  fails the test with its own traceback;
* the only warning allowed is a :class:`~feedback_ik.FeedbackIKWarning`: every other
  warning (a NumPy ``RuntimeWarning`` for an overflow, a ``ComplexWarning``...) is raised as
  an error and fails the test;
* what a successful call returns is finite: the ``q`` and ``error`` of a solve, the ``t``,
  ``q``, ``x``, ``x_d`` and ``e`` of a tracking run, the configuration a controller step
  returns and its error, a validated configuration, a forward-kinematics pose.

The minimal calls that exposed defects (found by normal and long runs) are pinned at the end
of the file as explicit cases of ``test_pinned_failure``, each under the same contract, so
that every one of them is checked whatever hypothesis happens to draw first.

The stock robots (``scara``, ``ur5``, ``panda``) are loaded once, and every run is short
(0.01 to 0.05 s at ``dt >= 1e-3`` s, unless a wrong argument asks for more, which the memory
budget or the duration checks refuse), so the file takes about 15 to 20 s on two cores (about
1200 examples; a long run about 2 minutes).

Hypothesis runs derandomized (a fixed seed), without an example database, with a bounded
number of examples and without shrinking, so that a failure is reported at once. Set
``FEEDBACK_IK_LONG_TESTS=1`` for a long run: ten times the examples, and failing examples
shrunk::

    FEEDBACK_IK_LONG_TESTS=1 python -m pytest tests/test_api_fuzz.py
"""

from __future__ import annotations

import functools
import math
import os
import tempfile
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import feedback_ik
from feedback_ik import (
    AxisTask,
    CenterOfMassTask,
    CirclePoseTrajectory,
    DampedLeastSquares,
    FeedbackController,
    FeedbackIK,
    FeedbackIKError,
    FeedbackIKWarning,
    FunctionTrajectory,
    JacobianTranspose,
    JointTask,
    LevenbergMarquardt,
    OrientationTask,
    PaperTrajectory,
    PDLaw,
    PDSMCLaw,
    PoseFunctionTrajectory,
    PoseTask,
    PositionTask,
    PositionYawTask,
    Posture,
    ProportionalLaw,
    RelativePoseTask,
    Robot,
    SampledPoseTrajectory,
    WaypointTrajectory,
)
from feedback_ik.kinematics import KinematicsContext
from feedback_ik.results import TrackingResult
from feedback_ik.solve import SolveResult
from feedback_ik.tasks import Task
from feedback_ik.trajectories import PoseCoordinatesTrajectory, PoseTrajectory, Trajectory, VectorTrajectory

LONG_TESTS = os.environ.get("FEEDBACK_IK_LONG_TESTS") == "1"


def examples(count: int) -> int:
    """The number of hypothesis examples: ``count``, or ten times it for a long run."""
    return 10 * count if LONG_TESTS else count


def fuzz_settings(count: int) -> settings:
    """Reproducible, bounded hypothesis settings; shrinking only in a long run."""
    phases = (Phase.explicit, Phase.generate, Phase.shrink) if LONG_TESTS else (Phase.explicit, Phase.generate)
    return settings(
        max_examples=examples(count),
        derandomize=True,
        database=None,
        deadline=None,
        phases=phases,
        print_blob=False,
        suppress_health_check=[HealthCheck.too_slow],
    )


# -- the contract ---------------------------------------------------------------------------


def attempt(function: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[bool, Any]:
    """Call ``function``: ``(True, its value)``, or ``(False, the error)`` for a FeedbackIKError.

    Any other exception propagates, and so does any warning but a FeedbackIKWarning (raised
    as an error): both fail the test with their own type and traceback.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", FeedbackIKWarning)
        try:
            return True, function(*args, **kwargs)
        except FeedbackIKError as error:
            return False, error


def assert_finite(what: str, values: Any) -> None:
    """What a successful call returned is made of finite numbers."""
    array = np.asarray(values, dtype=float)
    assert np.isfinite(array).all(), f"{what} is not finite: {array}"


def check_tracking(result: Any) -> None:
    """A tracking run's result: finite samples."""
    assert isinstance(result, TrackingResult), f"track returned a {type(result).__name__}"
    for name in ("t", "q", "x", "x_d", "e"):
        assert_finite(f"result.{name}", getattr(result, name))


def check_solve(result: Any, robot: Robot) -> None:
    """A solve's result: a finite configuration of the robot and a finite error."""
    assert isinstance(result, SolveResult), f"solve returned a {type(result).__name__}"
    assert np.shape(result.q) == (robot.nq,), f"solve returned q of shape {np.shape(result.q)}"
    assert_finite("result.q", result.q)
    assert_finite("result.error", result.error)


# -- values ----------------------------------------------------------------------------------


def _eye_with_nan() -> np.ndarray:
    matrix = np.eye(4)
    matrix[1, 2] = math.nan
    return matrix


def _sheared() -> np.ndarray:
    return np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])


#: A pose that is a valid rigid motion, but of no particular frame.
SOME_POSE = pin.SE3(pin.exp3(np.array([0.3, -0.2, 0.5])), np.array([0.3, 0.1, 0.4]))

#: The wrong values every argument may get, each made afresh (some are mutable).
WEIRD_VALUES: tuple[Callable[[], Any], ...] = (
    lambda: None,
    lambda: True,
    lambda: False,
    lambda: 0,
    lambda: -1,
    lambda: 1,
    lambda: 2**70,
    lambda: 0.0,
    lambda: -0.0,
    lambda: 1e-300,
    lambda: 1e308,
    lambda: math.nan,
    lambda: math.inf,
    lambda: -math.inf,
    lambda: 1 + 2j,
    lambda: "",
    lambda: "abc",
    lambda: "tool0",
    lambda: "nan",
    lambda: b"x",
    lambda: [],
    lambda: [1, 2],
    lambda: [[1, 2], [3]],
    lambda: {"a": 1},
    lambda: {1, 2},
    lambda: object(),
    lambda: np.float32(1e-3),
    lambda: np.int64(3),
    lambda: np.zeros(0),
    lambda: np.zeros(100),
    lambda: np.full(6, math.nan),
    _eye_with_nan,
    _sheared,
    lambda: SOME_POSE.copy(),
    lambda: np.array(["a", "b", "c"]),
)

FLOATS = st.floats(-10.0, 10.0) | st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-300, -0.0, 0.0])
FLOAT_ARRAYS = hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=8), elements=FLOATS)
WEIRD = st.sampled_from(WEIRD_VALUES).map(lambda make: make()) | FLOAT_ARRAYS


def wrong(*specific: Any) -> st.SearchStrategy[Any]:
    """The common wrong values, or one of ``specific`` (values, or strategies of them)."""
    options = [value if isinstance(value, st.SearchStrategy) else st.just(value) for value in specific]
    return st.one_of(WEIRD, *options) if options else WEIRD


@dataclass(frozen=True)
class Make:
    """An object the package builds, from arguments that may be wrong: built by :func:`build`
    inside :func:`attempt`, so that its constructor is under the contract too."""

    factory: Callable[..., Any]
    args: tuple[Any, ...] = ()
    kwargs: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        arguments = [repr(a) for a in self.args] + [f"{k}={v!r}" for k, v in self.kwargs.items()]
        return f"{getattr(self.factory, '__name__', self.factory)}({', '.join(arguments)})"


def build(value: Any) -> Any:
    """A value, with every :class:`Make` in it (also in a list, tuple or dict) built."""
    if isinstance(value, Make):
        return value.factory(*(build(a) for a in value.args), **{k: build(v) for k, v in value.kwargs.items()})
    if isinstance(value, list):
        return [build(v) for v in value]
    if isinstance(value, tuple):
        return tuple(build(v) for v in value)
    if isinstance(value, dict):
        return {k: build(v) for k, v in value.items()}
    return value


def choose_wrong(data: st.DataObject, names: list[str], low: int = 1, high: int = 2) -> set[str]:
    """Which arguments of a call get a wrong value: ``low`` to ``high`` of ``names``."""
    chosen = st.lists(st.sampled_from(names), min_size=low, max_size=high, unique=True)
    return set(data.draw(chosen, label="wrong arguments"))


def draw_arguments(
    data: st.DataObject, valid: dict[str, Any], bad: dict[str, st.SearchStrategy[Any]], wrong_names: set[str]
) -> dict[str, Any]:
    """The call's arguments: each valid one (a value or a strategy), or a wrong one."""
    arguments = {}
    for name, value in valid.items():
        if name in wrong_names:
            arguments[name] = data.draw(bad[name], label=name)
        elif isinstance(value, st.SearchStrategy):
            arguments[name] = data.draw(value, label=name)
        else:
            arguments[name] = value
    return arguments


# -- robots, tasks and references -------------------------------------------------------------

ROBOT_NAMES = ("scara", "ur5", "panda")
BASE_FRAMES = {"scara": "base_link", "ur5": "base_link", "panda": "panda_link0"}


@functools.cache
def robot(name: str) -> Robot:
    """A stock robot, loaded once per module."""
    return feedback_ik.load_robot(name)


ROBOTS = st.sampled_from(ROBOT_NAMES).map(robot)


def task_factories(arm: Robot) -> dict[str, Callable[[], Task]]:
    """A valid task of each kind on ``arm``, made afresh (a joint task binds to its robot)."""
    tip, base = arm.end_effector, BASE_FRAMES[arm.name]
    return {
        "position": lambda: PositionTask(tip),
        "position_yaw": lambda: PositionYawTask(tip),
        "pose": lambda: PoseTask(tip),
        "orientation": lambda: OrientationTask(tip),
        "axis": lambda: AxisTask(tip),
        "relative_pose": lambda: RelativePoseTask(tip, base),
        "center_of_mass": lambda: CenterOfMassTask(),
        "joint": lambda: JointTask(),
    }


def current_target(arm: Robot, task: Task, q: np.ndarray) -> Any:
    """The target that ``task`` meets at ``q``."""
    context = KinematicsContext(arm, task.frames, center_of_mass=isinstance(task, CenterOfMassTask))
    context.update(np.asarray(q, dtype=float))
    return task.current_target(context)


def nudged(task: Task, target: Any, amount: float = 2e-3) -> Any:
    """A target close to ``target``: moved by ``amount`` [m] for a task that holds a position."""
    if isinstance(target, pin.SE3):
        return target * pin.SE3(pin.exp3(np.array([amount, 0.0, 0.0])), np.array([0.0, amount, 0.0]))
    moved = np.array(target, dtype=float)
    if task.kind in ("position", "position_yaw", "center_of_mass"):
        moved[:3] += amount
    return moved


def reference(arm: Robot, task: Task, q: np.ndarray, duration: float) -> Trajectory:
    """A short, valid reference for ``task`` that starts where the robot is at ``q``."""
    start = current_target(arm, task, q)
    if isinstance(start, pin.SE3):
        return CirclePoseTrajectory(start, radius=0.005, period=1.0, wobble=0.01, duration=duration)
    return WaypointTrajectory([0.0, duration], [np.asarray(start, dtype=float), nudged(task, start)])


def wrong_configurations(arm: Robot) -> st.SearchStrategy[Any]:
    """Configurations of the wrong size, type or value for ``arm``, and the common wrong values."""
    home, low, high = arm.home, arm.lower_limits, arm.upper_limits

    def replaced(index: int, value: float) -> np.ndarray:
        q = home.copy()
        q[index % arm.nq] = value
        return q

    entries = st.sampled_from([math.nan, math.inf, -math.inf, 1e3, -1e3, 1e308, 1e-300])
    return wrong(
        st.builds(replaced, st.integers(0, arm.nq - 1), entries),
        st.builds(lambda i: replaced(i, low[i % arm.nq] - 1e-3), st.integers(0, arm.nq - 1)),
        st.builds(lambda i: replaced(i, high[i % arm.nq] + 1e-3), st.integers(0, arm.nq - 1)),
        home[:-1],
        np.append(home, 0.0),
        home.reshape(1, -1),
        home.astype(complex),
        home.astype(np.float32),
        home.round().astype(int),
        np.array([str(v) for v in home]),
        [*home.tolist()[:-1], "abc"],
        [*home.tolist()[:-1], None],
        tuple(home.tolist()),
        np.zeros(arm.nq),
        np.full(arm.nq, 1e308),
    )


def valid_configurations(arm: Robot) -> st.SearchStrategy[Any]:
    """The home, a list of it, or a random configuration within the limits."""
    random = st.integers(0, 2**32 - 1).map(lambda seed: arm.random_configuration(np.random.default_rng(seed)))
    return st.sampled_from([arm.home.copy(), arm.home.tolist(), None]) | random


def wrong_frames(arm: Robot) -> st.SearchStrategy[Any]:
    """Frames that are not on ``arm``, of other types, and the common wrong values."""
    return wrong("tool", "panda_hand_tcp", arm.end_effector.upper(), arm.end_effector + " ", "universe", 3, ("tool0",))


def wrong_poses(arm: Robot) -> st.SearchStrategy[Any]:
    """Poses that are not rigid, not finite or not poses, and the common wrong values."""
    home_pose = arm.transform_frame_to_world(arm.home)
    matrix = home_pose.homogeneous
    sheared = home_pose.copy()
    sheared.rotation = _sheared()
    scaled = home_pose.copy()
    scaled.rotation = 2.0 * home_pose.rotation
    nan_pose = home_pose.copy()
    nan_pose.translation = np.array([math.nan, 0.0, 0.0])
    huge = home_pose.copy()
    huge.translation = np.array([1e308, -1e308, 1e308])
    bottom = matrix.copy()
    bottom[3, 0] = 1.0
    return wrong(
        sheared,
        scaled,
        nan_pose,
        huge,
        matrix[:3],
        bottom,
        matrix.astype(complex),
        matrix.tolist(),
        matrix.round().astype(int),
        np.full((4, 4), math.inf),
        home_pose.translation,
        pin.SE3(np.eye(3), np.array([100.0, 0.0, 0.0])),
    )


def gains(dim: int) -> st.SearchStrategy[Any]:
    """Gains of the wrong shape, sign or size for a task of dimension ``dim``."""
    off_diagonal = np.eye(dim) + 0.1
    return wrong(
        0.0,
        -1.0,
        1e308,
        1e-300,
        [1.0] * (dim + 1),
        [1.0] * dim,
        np.diag(np.arange(1.0, dim + 1.0)),
        off_diagonal,
        np.ones((dim, dim + 1)),
        [1.0, math.nan] + [1.0] * (dim - 2),
        np.full(dim, -1.0),
    )


LAW_PARAMETERS = {
    PDSMCLaw: ("kp", "kd", "H", "phi", "beta", "feedforward", "name"),
    PDLaw: ("kp", "kd", "feedforward", "name"),
    ProportionalLaw: ("kp", "feedforward", "midpoint", "name"),
}
MAP_PARAMETERS = {
    JacobianTranspose: ("name",),
    DampedLeastSquares: ("max_damping", "threshold", "min_damping", "name"),
    LevenbergMarquardt: ("damping", "floor", "name"),
}


def wrong_laws(dim: int) -> st.SearchStrategy[Any]:
    """A law with one wrong parameter, a law class, a law's name, or a common wrong value."""

    @st.composite
    def one_wrong(draw: Any) -> Make:
        cls = draw(st.sampled_from(sorted(LAW_PARAMETERS, key=lambda c: c.__name__)))
        name = draw(st.sampled_from(LAW_PARAMETERS[cls]))
        return Make(cls, kwargs={name: draw(gains(dim))})

    return wrong(one_wrong(), PDSMCLaw, "pd-smc", JacobianTranspose())


def wrong_maps() -> st.SearchStrategy[Any]:
    """A map with one wrong parameter, a map class, a map's name, or a common wrong value."""

    @st.composite
    def one_wrong(draw: Any) -> Make:
        cls = draw(st.sampled_from(sorted(MAP_PARAMETERS, key=lambda c: c.__name__)))
        name = draw(st.sampled_from(MAP_PARAMETERS[cls]))
        return Make(cls, kwargs={name: draw(wrong(-1e-3, 1e-300, 1e308, 0.0))})

    return wrong(one_wrong(), JacobianTranspose, "jt", PDSMCLaw())


LAWS = st.sampled_from([PDSMCLaw(), PDLaw(), ProportionalLaw(), PDSMCLaw(kp=400.0, H=300.0, feedforward=True)])
MAPS = st.sampled_from([JacobianTranspose(), DampedLeastSquares(), LevenbergMarquardt()])
DTS = st.sampled_from([1e-3, 2e-3, 5e-3])
DURATIONS = st.sampled_from([0.01, 0.02, 0.05])
WRONG_DTS = wrong(-1e-3, 1e-5, 0.04, 0.05, 1.0, "0.001", Fraction(1, 1000), np.float64(1e-3), np.array([1e-3]))


# -- load_robot and load_urdf ---------------------------------------------------------------


@fuzz_settings(40)
@given(
    name=wrong("UR5", " ur5", "ur5\x00", "scara.toml", "../robots/ur5", "robots/ur5.toml", ("ur5",))
    | st.sampled_from(ROBOT_NAMES)
)
def test_load_robot(name):
    ok, loaded = attempt(feedback_ik.load_robot, name)
    if ok:
        assert isinstance(loaded, Robot)
        assert_finite("home", loaded.home)


SCARA_URDF = Path(feedback_ik.robots.robot_descriptor("scara").urdf_path)


@fuzz_settings(80)
@given(data=st.data())
def test_load_urdf(data):
    text = SCARA_URDF.read_text(encoding="utf-8")
    scara = robot("scara")
    full_configurations = wrong_configurations(scara)
    valid = {
        "source": st.sampled_from([text, str(SCARA_URDF), SCARA_URDF]),
        "end_effector": st.sampled_from([None, "tool", "link2"]),
        "home": st.sampled_from([None, scara.home.copy(), scara.home.tolist()]),
        "name": st.sampled_from([None, "my-scara"]),
        "floating_base": st.sampled_from([False, None, True, "planar", "free-flyer"]),
        "locked_joints": st.sampled_from([(), ("d3",), ["theta4"]]),
        "locked_configuration": st.sampled_from([None, scara.home.copy()]),
        "mimic": st.sampled_from([True, False]),
    }
    bad = {
        "source": wrong(
            "<robot/>",
            "<",
            "not xml <",
            '<robot name="r"><link name="a"/><joint name="j" type="revolute"><parent link="a"/></joint></robot>',
            text.encode(),
            text[: len(text) // 2],
            "/",
            "/nonexistent.urdf",
            "x\x00.urdf",
            Path("x\x00"),
            "\ufeff",
            "a" * 5000,
        ),
        "end_effector": wrong_frames(scara),
        "home": full_configurations,
        "name": WEIRD,
        "floating_base": wrong("FREE-FLYER", "fixed", "floating", 1, 0),
        "locked_joints": wrong(
            ("nope",), "d3", [1], ("d3", "d3"), ["universe"], ("theta1", "theta2", "d3", "theta4"), [None]
        ),
        "locked_configuration": full_configurations,
        "mimic": WEIRD,
    }
    arguments = draw_arguments(data, valid, bad, choose_wrong(data, list(valid)))
    source = arguments.pop("source")
    ok, loaded = attempt(feedback_ik.load_urdf, source, **arguments)
    if ok:
        assert isinstance(loaded, Robot)
        assert_finite("home", loaded.home)
        assert_finite("home pose", loaded.transform_frame_to_world(loaded.home).homogeneous)


# -- solve ----------------------------------------------------------------------------------


@fuzz_settings(120)
@given(data=st.data())
def test_solve(data):
    arm = data.draw(ROBOTS, label="robot")
    names = [
        "robot",
        "target",
        "q0",
        "frame",
        "tolerance",
        "iterations_per_seed",
        "max_seeds",
        "timeout",
        "damping",
        "rng",
        "compiled",
        "task",
    ]
    wrong_names = choose_wrong(data, names)
    if {"max_seeds", "timeout"} <= wrong_names:
        wrong_names.discard("timeout")  # the timeout bounds a run of many seeds
    frames = st.sampled_from([None, arm.end_effector, *data.draw(st.permutations(arm.frame_names))[:2]])
    valid = {
        "robot": arm,
        "target": None,  # below, from the frame
        "q0": valid_configurations(arm),
        "frame": frames,
        "tolerance": st.sampled_from([1e-5, 1e-3]),
        "iterations_per_seed": st.sampled_from([30, 5]),
        "max_seeds": st.sampled_from([1, 3]),
        "timeout": 0.2 if "max_seeds" in wrong_names else st.sampled_from([None, 0.2]),
        "damping": st.sampled_from([0.1, 1.0]),
        "rng": st.sampled_from([None, np.random.default_rng(1)]),
        "compiled": st.booleans(),
        "task": None,
    }
    tip = arm.end_effector
    bad = {
        "robot": wrong(arm.model, "ur5"),
        "target": wrong_poses(arm),
        "q0": wrong_configurations(arm),
        "frame": wrong_frames(arm),
        "tolerance": wrong(-1e-5, 1e-300, 1e308),
        "iterations_per_seed": wrong(0, -5, 2.5, 2**70),
        "max_seeds": wrong(0, -5, 2.5, 2**70, np.int64(2)),
        "timeout": wrong(-1.0, 0.0, 1e-9),
        "damping": wrong(-0.1, 1e-300, 1e308),
        "rng": wrong(42, np.random.RandomState(0), np.random.default_rng),
        "compiled": WEIRD,
        "task": wrong(
            Make(PositionTask, (tip,)),
            Make(PoseTask, (tip,)),
            Make(OrientationTask, (tip,)),
            Make(JointTask),
            Make(PoseTask, ("nope",)),
            PoseTask,
        ),
    }
    arguments = draw_arguments(data, valid, bad, wrong_names)
    if "target" not in wrong_names:
        frame = (
            arguments["frame"] if isinstance(arguments["frame"], str) and arguments["frame"] in arm.frame_names else tip
        )
        seed = data.draw(st.integers(0, 2**32 - 1), label="target seed")
        pose = arm.transform_frame_to_world(arm.random_configuration(np.random.default_rng(seed)), frame)
        arguments["target"] = data.draw(st.sampled_from([pose, pose.homogeneous]), label="target")
    ok, result = attempt(lambda: feedback_ik.solve(**build(arguments)))
    if ok:
        check_solve(result, arm)


# -- FeedbackIK, its track, and track() --------------------------------------------------------


def wrong_tasks(arm: Robot) -> st.SearchStrategy[Any]:
    """Tasks on frames the robot lacks, task lists that are not lists of tasks..."""
    tip = arm.end_effector
    return wrong(
        Make(PoseTask, ("nope",)),
        Make(PositionTask, (None,)),
        Make(PositionTask, (3,)),
        Make(PositionTask, (np.zeros(3),)),
        Make(PositionTask, ([tip],)),
        [Make(PositionTask, (tip,)), "abc"],
        [Make(PoseTask, (tip,)), Make(PoseTask, (tip,))],
        [Make(PositionTask, (tip,)), Make(JointTask, kwargs={"priority": 1})],
        (Make(PositionTask, (tip,)),),
        Make(JointTask, kwargs={"configuration": np.zeros(arm.nq + 1)}),
        Make(JointTask, kwargs={"joints": ["nope"]}),
        Make(JointTask, kwargs={"joints": "abc"}),
        PositionTask,
        "position",
    )


def wrong_postures(arm: Robot) -> st.SearchStrategy[Any]:
    """Postures with a wrong parameter, wrong names, and the common wrong values."""
    posture = st.builds(
        lambda name, value: Make(Posture, kwargs={name: value}),
        st.sampled_from(["gain", "configuration", "regularization"]),
        wrong_configurations(arm),
    )
    return wrong(posture, "AUTO", "none", Posture)


def wrong_trajectories(arm: Robot, task: Any, duration: float) -> st.SearchStrategy[Any]:
    """References that do not fit the task, mappings and lists of them, and the common wrong values."""
    paper3 = PaperTrajectory(reachable=True, yaw=None, duration=duration)
    paper4 = PaperTrajectory(reachable=True, duration=duration)
    circle = CirclePoseTrajectory(SOME_POSE, duration=duration)
    longer = PaperTrajectory(reachable=True, duration=2 * duration)
    name = getattr(task, "name", "position:tool")
    return wrong(
        paper3,
        paper4,
        circle,
        {"nope": paper3},
        {name: None},
        {name: "abc"},
        {},
        [None],
        [paper3, paper3, paper3],
        [paper4, longer],
        (paper3,),
        "abc",
        Make(FunctionTrajectory, (lambda t: np.full(3, math.nan if t > 0.005 else 0.0),), {"duration": duration}),
        Make(FunctionTrajectory, (lambda t: np.full(3, 1e308 * (1.0 + t)),), {"duration": duration}),
        Make(WaypointTrajectory, ([0.0, duration], [[1e308] * 3, [-1e308] * 3])),
        Make(WaypointTrajectory, ([0.0, duration], [[100.0] * 4, [-100.0] * 4])),
    )


LOG_EVERY = wrong(0, -1, 2, 3, 1000, 2**70, np.int64(2), 1.0, 2.5, True)


def solver_arguments(data: st.DataObject, arm: Robot, wrong_names: set[str]) -> dict[str, Any]:
    """The arguments of a FeedbackIK on ``arm``, the wrong ones drawn."""
    kinds = task_factories(arm)
    kind = data.draw(st.sampled_from(sorted(kinds)), label="task kind")
    valid = {
        "robot": arm,
        "task": kinds[kind](),
        "law": LAWS,
        "joint_map": MAPS,
        "dt": DTS,
        "compiled": st.booleans(),
        "posture": st.sampled_from(["auto", None, Posture(), Posture(gain=10.0)]),
        "velocity_limits": st.booleans(),
    }
    bad = {
        "robot": wrong(arm.model, arm.name),
        "task": wrong_tasks(arm),
        "law": wrong_laws(6),
        "joint_map": wrong_maps(),
        "dt": WRONG_DTS,
        "compiled": WEIRD,
        "posture": wrong_postures(arm),
        "velocity_limits": WEIRD,
    }
    return draw_arguments(data, valid, bad, wrong_names & set(valid))


def track_arguments(data: st.DataObject, arm: Robot, solver: Any, wrong_names: set[str]) -> dict[str, Any]:
    """The arguments of a track of ``solver``, the wrong ones drawn."""
    duration = data.draw(DURATIONS, label="duration")
    task = getattr(solver, "primary_task", None)
    q0 = data.draw(valid_configurations(arm), label="q0")
    arguments = {"q0": q0, "log_every": data.draw(st.sampled_from([1, 1, 2, 7]), label="log_every")}
    if "trajectory" in wrong_names:
        arguments["trajectory"] = data.draw(wrong_trajectories(arm, task, duration), label="trajectory")
    elif not isinstance(task, Task):
        arguments["trajectory"] = PaperTrajectory(reachable=True, duration=duration)
    else:
        ok, trajectory = attempt(reference, arm, task, arm.home if q0 is None else q0, duration)
        arguments["trajectory"] = trajectory if ok else PaperTrajectory(reachable=True, duration=duration)
    if "q0" in wrong_names:
        arguments["q0"] = data.draw(wrong_configurations(arm), label="q0")
    if "log_every" in wrong_names:
        arguments["log_every"] = data.draw(LOG_EVERY, label="log_every")
    return arguments


SOLVER_NAMES = ["robot", "task", "law", "joint_map", "dt", "compiled", "posture", "velocity_limits"]
TRACK_NAMES = ["trajectory", "q0", "log_every"]


@fuzz_settings(150)
@given(data=st.data())
def test_feedback_ik_and_its_track(data):
    arm = data.draw(ROBOTS, label="robot")
    wrong_names = choose_wrong(data, SOLVER_NAMES + TRACK_NAMES)
    arguments = solver_arguments(data, arm, wrong_names)
    ok, solver = attempt(lambda: FeedbackIK(**build(arguments)))
    if not ok:
        return
    assert isinstance(solver, FeedbackIK)
    run = track_arguments(data, arm, solver, wrong_names)
    ok, result = attempt(
        lambda: solver.track(build(run["trajectory"]), q0=run["q0"], log_every=run["log_every"], progress=False)
    )
    if ok:
        check_tracking(result)


@fuzz_settings(60)
@given(data=st.data())
def test_track_function(data):
    arm = data.draw(ROBOTS, label="robot")
    names = ["robot", "task", "law", "joint_map", "dt", "trajectory", "q0"]
    wrong_names = choose_wrong(data, names)
    arguments = solver_arguments(data, arm, wrong_names)
    for unused in ("compiled", "posture", "velocity_limits"):
        arguments.pop(unused)
    if data.draw(st.booleans(), label="default law and map") and not {"law", "joint_map"} & wrong_names:
        arguments["law"] = arguments["joint_map"] = None
    run = track_arguments(
        data, arm, arguments["task"] if "task" in wrong_names else _Primary(arguments["task"]), wrong_names
    )
    ok, result = attempt(
        lambda: feedback_ik.track(trajectory=build(run["trajectory"]), q0=run["q0"], **build(arguments))
    )
    if ok:
        check_tracking(result)


@dataclass
class _Primary:
    """A stand-in for a solver, for :func:`track_arguments`: it has the task to track."""

    primary_task: Any


# -- FeedbackController -----------------------------------------------------------------------


@fuzz_settings(100)
@given(data=st.data())
def test_feedback_controller(data):
    arm = data.draw(ROBOTS, label="robot")
    kinds = task_factories(arm)
    kind = data.draw(st.sampled_from(sorted(kinds)), label="task kind")
    task = kinds[kind]()
    ok, solver = attempt(FeedbackIK, arm, task, data.draw(LAWS, label="law"), data.draw(MAPS, label="map"), dt=1e-3)
    assert ok, f"a valid solver was refused: {solver}"
    names = ["solver", "q0", "target", "target_next", "targets"]
    wrong_names = choose_wrong(data, names)
    q0 = (
        data.draw(valid_configurations(arm), label="q0")
        if "q0" not in wrong_names
        else data.draw(wrong_configurations(arm), label="q0")
    )
    controller_solver = (
        solver if "solver" not in wrong_names else data.draw(wrong(arm, task, solver.stepper), label="solver")
    )
    ok, controller = attempt(FeedbackController, controller_solver, q0)
    if not ok:
        return
    start = controller.q
    held = current_target(arm, task, start)
    if isinstance(held, pin.SE3):
        wrong_targets = wrong_poses(arm) | wrong(held.translation, held.homogeneous)
    else:
        wrong_targets = wrong(
            np.append(held, 0.0),
            held[:-1],
            np.full_like(held, math.nan),
            held.astype(complex),
            [*held.tolist()[:-1], "abc"],
            np.full_like(held, 1e308),
            np.zeros_like(held),
            SOME_POSE,
        )
    others = {"posture": arm.home} if controller.solver.active_posture is not None else {}
    for tick in range(data.draw(st.integers(1, 3), label="ticks")):
        target = nudged(task, held, 1e-3 * (tick + 1))
        target_next = nudged(task, held, 1e-3 * (tick + 2))
        arguments = {
            "target": data.draw(st.sampled_from([target, None]), label="target"),
            "target_next": data.draw(st.sampled_from([target_next, None]), label="target_next"),
            "targets": data.draw(
                st.sampled_from([None, {}, {task.name: target}, {task: (target, target_next)}, others]), label="targets"
            ),
        }
        for name in ("target", "target_next"):
            if name in wrong_names:
                arguments[name] = data.draw(wrong_targets, label=name)
        if "targets" in wrong_names:
            arguments["targets"] = data.draw(
                wrong(
                    {"nope": target},
                    st.builds(lambda value: {task.name: value}, wrong_targets),
                    st.builds(lambda value, now=target: {task.name: (value, now)}, wrong_targets),
                    {task.name: (target, target_next, target)},
                    {task.name: (target,)},
                    {"posture": np.zeros(arm.nq + 1)},
                    [(task.name, target)],
                ),
                label="targets",
            )
        ok, q = attempt(controller.step, **arguments)
        if not ok:
            return
        assert np.shape(q) == (arm.nq,), f"step returned q of shape {np.shape(q)}"
        assert_finite("step's q", q)
        assert_finite("controller.error", controller.error)


# -- tasks, laws and maps, each run in a short track -------------------------------------------


def short_run(arm: Robot, task: Any, law: Any = None, joint_map: Any = None, posture: Any = "auto") -> None:
    """Build a solver of ``task`` (built from wrong arguments, maybe) and track a short
    reference with it; refusals are allowed, results must be finite."""
    ok, solver = attempt(
        lambda: FeedbackIK(
            arm,
            build(task),
            law=build(law) if law is not None else PDSMCLaw(),
            joint_map=build(joint_map) if joint_map is not None else JacobianTranspose(),
            dt=1e-3,
            posture=posture,
        )
    )
    if not ok:
        return
    ok, trajectory = attempt(reference, arm, solver.primary_task, arm.home, 0.02)
    if not ok:
        return
    ok, result = attempt(solver.track, trajectory, progress=False)
    if ok:
        check_tracking(result)


TASK_OPTIONS = ("weight", "priority", "law", "joint_map", "name")


@fuzz_settings(100)
@given(data=st.data())
def test_task_constructors(data):
    arm = data.draw(ROBOTS, label="robot")
    tip, base = arm.end_effector, BASE_FRAMES[arm.name]
    classes = {
        PositionTask: ("frame",),
        PositionYawTask: ("frame",),
        PoseTask: ("frame",),
        OrientationTask: ("frame",),
        AxisTask: ("frame", "axis"),
        RelativePoseTask: ("frame", "reference_frame"),
        CenterOfMassTask: (),
        JointTask: ("configuration", "joints"),
    }
    cls = data.draw(st.sampled_from(sorted(classes, key=lambda c: c.__name__)), label="task class")
    names = [*classes[cls], *TASK_OPTIONS]
    valid = {
        "frame": tip,
        "axis": st.sampled_from([(0.0, 0.0, 1.0), [1.0, 0.0, 0.0], np.array([0.0, 2.0, 0.0])]),
        "reference_frame": base,
        "configuration": st.sampled_from([None, arm.home.copy()]),
        "joints": st.sampled_from([None, [arm.joint_names[0]], tuple(arm.joint_names)]),
        "weight": st.sampled_from([1.0, 2, 0.5]),
        "priority": st.sampled_from([0, np.int64(0)]),
        "law": st.sampled_from([None, PDLaw()]),
        "joint_map": st.sampled_from([None, DampedLeastSquares()]),
        "name": st.sampled_from([None, "my task"]),
    }
    bad = {
        "frame": wrong_frames(arm),
        "axis": wrong((0.0, 0.0, 0.0), (1e-12, 0.0, 0.0), (1e308, 1e308, 0.0), (0.0, 0.0, 1.0, 0.0), (1 + 2j, 0, 0)),
        "reference_frame": wrong_frames(arm) | st.just(tip),
        "configuration": wrong_configurations(arm),
        "joints": wrong(["nope"], "abc", [1], [arm.joint_names[0]] * 2, ["universe"], [None]),
        "weight": wrong(-1.0, 1e-300, 1e308, np.float64(2.0)),
        "priority": wrong(-1, 2**70, 1.5, np.int8(-1), 10**6),
        "law": wrong_laws(6),
        "joint_map": wrong_maps(),
        "name": WEIRD,
    }
    valid = {name: valid[name] for name in names}
    arguments = draw_arguments(data, valid, bad, choose_wrong(data, names))
    args = (arguments.pop("frame"),) if "frame" in arguments else ()
    if cls is RelativePoseTask:
        args += (arguments.pop("reference_frame"),)
    posture = data.draw(st.sampled_from(["auto", None]), label="posture")
    short_run(arm, Make(cls, args, arguments), posture=posture)


def draw_case(data: st.DataObject, parameters: dict[type, Any], label: str) -> tuple[Robot, Task, type, set[str]]:
    """A robot, one of its tasks, a class among ``parameters`` and which of its arguments are wrong."""
    arm = data.draw(ROBOTS, label="robot")
    kinds = task_factories(arm)
    task = kinds[data.draw(st.sampled_from(sorted(kinds)), label="task kind")]()
    cls = data.draw(st.sampled_from(sorted(parameters, key=lambda c: c.__name__)), label=label)
    return arm, task, cls, choose_wrong(data, list(parameters[cls]))


@fuzz_settings(100)
@given(data=st.data())
def test_laws(data):
    arm, task, cls, wrong_names = draw_case(data, LAW_PARAMETERS, "law class")
    dim = task.dim if not isinstance(task, JointTask) else arm.nv
    kwargs = {}
    for name in sorted(wrong_names):
        if name in ("feedforward", "midpoint", "name"):
            kwargs[name] = data.draw(WEIRD, label=name)
        else:
            kwargs[name] = data.draw(gains(dim), label=name)
    joint_map = data.draw(MAPS, label="map")
    short_run(arm, task, law=Make(cls, kwargs=kwargs), joint_map=joint_map)


@fuzz_settings(80)
@given(data=st.data())
def test_maps(data):
    arm, task, cls, wrong_names = draw_case(data, MAP_PARAMETERS, "map class")
    values = wrong(-1e-3, 1e-300, 1e308, 0.0, 1e3, np.float64(0.05), Fraction(1, 20))
    kwargs = {name: data.draw(values, label=name) for name in sorted(wrong_names)}
    law = data.draw(LAWS, label="law")
    short_run(arm, task, law=law, joint_map=Make(cls, kwargs=kwargs))


# -- trajectories, each tracked -----------------------------------------------------------------


def _pose_steps(start: pin.SE3, count: int) -> list[pin.SE3]:
    return [
        start * pin.SE3(pin.exp3(np.array([0.0, 0.0, 0.01 * i])), np.array([0.002 * i, 0.0, 0.0])) for i in range(count)
    ]


@st.composite
def trajectory_recipes(draw: Any) -> tuple[Make, str]:
    """A trajectory constructor with its arguments, one or two of them wrong, and which
    robot and task to track it with (``"scara"``: position + yaw, ``"ur5"``: position or pose)."""
    scara, ur5 = robot("scara"), robot("ur5")
    yaw_start = current_target(scara, PositionYawTask("tool"), scara.home)
    position_start = current_target(ur5, PositionTask("tool0"), ur5.home)
    pose_start = ur5.transform_frame_to_world(ur5.home)
    kind = draw(
        st.sampled_from(
            [
                "waypoints",
                "circle",
                "sampled",
                "function",
                "pose-function",
                "pose-coordinates",
                "paper",
                "se3-test-path",
            ]
        )
    )
    duration_values = wrong(0.0, -0.02, 1e-300, 1e308, "0.02", np.float64(0.02))
    times_values = wrong(
        [0.0, 0.0],
        [0.02, 0.0],
        [0.0, 1e-12],
        [0.0],
        [[0.0, 0.02]],
        [0.0, math.nan],
        [0.0, 1e308],
        [-1.0, -0.98],
        [0.0, 0.01, 0.01],
        np.array([0.0, 0.02], dtype=object),
    )
    if kind == "waypoints":
        dim_start = draw(st.sampled_from([yaw_start, position_start]))
        points = [dim_start, dim_start + 1e-3, dim_start + 2e-3]
        valid = {
            "times": st.sampled_from([[0.0, 0.01, 0.02], np.linspace(0.0, 0.03, 3), [1.0, 1.01, 1.02]]),
            "points": points,
            "boundary": st.sampled_from(["natural", "clamped"]),
            "angle_columns": st.sampled_from([(), [len(dim_start) - 1]]),
            "name": "waypoints",
        }
        bad = {
            "times": times_values,
            "points": wrong(
                points[:2],
                [p[:-1] for p in points],
                [dim_start, np.full_like(dim_start, math.nan), dim_start],
                [dim_start, np.full_like(dim_start, 1e308), dim_start],
                [dim_start, dim_start.astype(complex), dim_start],
                [dim_start.tolist(), dim_start.tolist()[:-1], dim_start.tolist()],
                np.array(points)[:, :, None],
            ),
            "boundary": wrong("NATURAL", "periodic"),
            "angle_columns": wrong([10], [-1], ["a"], [1.5], 3, [0, 0]),
            "name": WEIRD,
        }
        factory = WaypointTrajectory
        task = "scara" if len(dim_start) == 4 else "ur5-position"
    elif kind == "circle":
        valid = {
            "start": pose_start,
            "radius": st.sampled_from([0.005, 0.0]),
            "period": 1.0,
            "wobble": st.sampled_from([0.01, 0.0]),
            "duration": DURATIONS,
            "plane_axes": st.sampled_from([(1, 2), (0, 1), [2, 0]]),
            "name": "circle",
        }
        bad = {
            "start": wrong_poses(ur5),
            "radius": wrong(-1.0, 1e308),
            "period": wrong(0.0, -1.0, 1e-300, 1e308),
            "wobble": wrong(-0.1, 1e308, 1e3),
            "duration": duration_values,
            "plane_axes": wrong(
                (0, 0), (0, 3), (1,), (0, 1, 2), (0.0, 1.0), ("a", "b"), (np.int64(0), np.int64(1)), (-1, 0)
            ),
            "name": WEIRD,
        }
        factory, task = CirclePoseTrajectory, "ur5-pose"
    elif kind == "sampled":
        poses = _pose_steps(pose_start, 3)
        nan_pose = pose_start.copy()
        nan_pose.translation = np.array([math.nan, 0.0, 0.0])
        sheared = pose_start.copy()
        sheared.rotation = _sheared()
        valid = {"times": st.sampled_from([[0.0, 0.01, 0.02], [5.0, 5.02, 5.04]]), "poses": poses, "name": "sampled"}
        bad = {
            "times": times_values,
            "poses": wrong(
                poses[:1],
                [poses[0], "x", poses[2]],
                [poses[0], sheared, poses[2]],
                [poses[0], nan_pose, poses[2]],
                [p.homogeneous for p in poses],
                tuple(poses),
                iter(poses),
            ),
            "name": WEIRD,
        }
        factory, task = SampledPoseTrajectory, "ur5-pose"
    elif kind == "function":
        start = position_start

        def bad_function(value: Any) -> Callable[[float], Any]:
            return lambda t: value

        functions = wrong(
            bad_function("abc"),
            bad_function(None),
            bad_function([[1, 2], [3]]),
            bad_function(np.full(3, math.nan)),
            bad_function(start[:2]),
            bad_function(1 + 2j),
            bad_function(start.astype(complex)),
            bad_function(np.zeros((2, 2))),
            lambda t: start if t < 0.01 else start[:2],
            lambda t: start * 1e308 * (1.0 + t),
            lambda t: np.full(3, math.nan) if t > 0.01 else start,
            bad_function(SOME_POSE),
        )
        valid = {
            "position": st.sampled_from([lambda t: start + 0.05 * t, lambda t: (start + 0.05 * t).tolist()]),
            "duration": DURATIONS,
            "velocity": st.sampled_from([None, lambda t: np.full(3, 0.05)]),
            "step": st.sampled_from([1e-6, 1e-4]),
            "name": "function",
        }
        bad = {
            "position": functions,
            "duration": duration_values,
            "velocity": functions,
            "step": wrong(0.0, -1e-6, 1e308, 1e-300),
            "name": WEIRD,
        }
        factory, task = FunctionTrajectory, "ur5-position"
    elif kind == "pose-function":
        nan_pose = pose_start.copy()
        nan_pose.translation = np.array([math.nan, 0.0, 0.0])
        sheared = pose_start.copy()
        sheared.rotation = _sheared()
        valid = {
            "pose": lambda t: pose_start * pin.SE3(np.eye(3), np.array([0.05 * t, 0.0, 0.0])),
            "duration": DURATIONS,
            "step": st.sampled_from([1e-6, 1e-4]),
            "name": "pose-function",
        }
        bad = {
            "pose": wrong(
                lambda t: pose_start.homogeneous,
                lambda t: sheared,
                lambda t: nan_pose if t > 0.01 else pose_start,
                lambda t: "abc",
                lambda t: pin.SE3(np.eye(3), np.array([1e308 * (1.0 + t), 0.0, 0.0])),
            ),
            "duration": duration_values,
            "step": wrong(0.0, -1e-6, 1e308, 1e-300),
            "name": WEIRD,
        }
        factory, task = PoseFunctionTrajectory, "ur5-pose"
    elif kind == "pose-coordinates":
        circle = CirclePoseTrajectory(pose_start, radius=0.005, duration=0.02)
        valid = {"trajectory": circle, "yaw": st.booleans(), "name": st.sampled_from([None, "coordinates"])}
        bad = {
            "trajectory": wrong(
                PaperTrajectory(duration=0.02),
                CirclePoseTrajectory,
                Make(CirclePoseTrajectory, (SOME_POSE,), {"duration": math.nan}),
            ),
            "yaw": WEIRD,
            "name": WEIRD,
        }
        factory, task = PoseCoordinatesTrajectory, "ur5-position"
    elif kind == "paper":
        valid = {"reachable": True, "yaw": st.sampled_from([0.0, None, 1.0]), "duration": DURATIONS}
        bad = {"reachable": WEIRD, "yaw": wrong(1e308, -1e308, "0.0"), "duration": duration_values}
        factory, task = PaperTrajectory, "scara"
    else:
        valid = {"robot": st.sampled_from([scara, ur5]), "duration": DURATIONS}
        bad = {"robot": wrong(ur5.model, "ur5"), "duration": duration_values}
        factory, task = feedback_ik.se3_test_path, "ur5-pose"
    names = sorted(valid)
    wrong_names = set(draw(st.lists(st.sampled_from(names), min_size=1, max_size=2, unique=True)))
    arguments = {}
    for name in names:
        source = bad[name] if name in wrong_names else valid[name]
        arguments[name] = draw(source) if isinstance(source, st.SearchStrategy) else source
    return Make(factory, kwargs=arguments), task


TRACKERS = {
    "scara": lambda: (robot("scara"), PositionYawTask("tool")),
    "ur5-position": lambda: (robot("ur5"), PositionTask("tool0")),
    "ur5-pose": lambda: (robot("ur5"), PoseTask("tool0")),
}


@fuzz_settings(150)
@given(recipe=trajectory_recipes())
def test_trajectories(recipe):
    make, tracker = recipe
    ok, trajectory = attempt(build, make)
    if not ok:
        return
    assert isinstance(trajectory, Trajectory), f"{make!r} built a {type(trajectory).__name__}"
    arm, task = TRACKERS[tracker]()
    if isinstance(trajectory, VectorTrajectory) and trajectory.dim == 4:
        arm, task = TRACKERS["scara"]()
    elif isinstance(trajectory, PoseTrajectory):
        arm, task = TRACKERS["ur5-pose"]()
    ok, solver = attempt(FeedbackIK, arm, task, dt=1e-3)
    assert ok, f"a valid solver was refused: {solver}"
    ok, result = attempt(solver.track, trajectory, progress=False)
    if ok:
        check_tracking(result)


# -- the robot's own methods -----------------------------------------------------------------


@fuzz_settings(150)
@given(data=st.data())
def test_robot_methods(data):
    arm = data.draw(ROBOTS, label="robot")
    method = data.draw(
        st.sampled_from(
            [
                "check_configuration",
                "transform_frame_to_world",
                "frame_id",
                "joint_values",
                "reach_model",
                "random_configuration",
            ]
        ),
        label="method",
    )
    valid = {
        "check_configuration": {
            "q": valid_configurations(arm).filter(lambda q: q is not None),
            "what": "configuration",
        },
        "transform_frame_to_world": {
            "q": valid_configurations(arm).filter(lambda q: q is not None),
            "frame": st.sampled_from([None, *arm.frame_names]),
        },
        "frame_id": {"frame": st.sampled_from(arm.frame_names)},
        "joint_values": {"q": valid_configurations(arm).filter(lambda q: q is not None)},
        "reach_model": {"frame": st.sampled_from([None, *arm.frame_names])},
        "random_configuration": {"rng": st.sampled_from([None, np.random.default_rng(3)])},
    }[method]
    bad = {
        "q": wrong_configurations(arm),
        "what": WEIRD,
        "frame": wrong_frames(arm),
        "rng": wrong(42, np.random.RandomState(0), np.random.default_rng),
    }
    arguments = draw_arguments(data, valid, bad, choose_wrong(data, list(valid), high=min(2, len(valid))))
    ok, value = attempt(getattr(arm, method), **arguments)
    if not ok:
        return
    if method in ("check_configuration", "random_configuration"):
        assert np.shape(value) == (arm.nq,), f"{method} returned shape {np.shape(value)}"
        assert_finite(method, value)
    elif method == "transform_frame_to_world":
        assert isinstance(value, pin.SE3)
        assert_finite("the frame's pose", value.homogeneous)
    elif method == "frame_id":
        assert isinstance(value, int) and 0 <= value < len(arm.frame_names), f"frame_id returned {value!r}"
    elif method == "joint_values":
        assert_finite("joint values", list(value.values()))


# -- TrackingResult.save -------------------------------------------------------------------------


@functools.cache
def a_result() -> TrackingResult:
    """A short run of the SCARA, computed once."""
    arm = robot("scara")
    solver = FeedbackIK(arm, PositionYawTask("tool"), dt=1e-3)
    return solver.track(PaperTrajectory(reachable=True, duration=0.01), progress=False)


@fuzz_settings(40)
@given(data=st.data())
def test_tracking_result_save(data):
    result = a_result()
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        (root / "folder.npz").mkdir()
        valid = st.sampled_from(
            [
                root / "run.npz",
                root / "run.csv",
                str(root / "run.npz"),
                str(root / "run.csv"),
                (root / "run.npz").as_posix(),
            ]
        )
        bad = wrong(
            root / "missing" / "run.npz",
            root / "folder.npz",
            root / "run.txt",
            root / "run.NPZ",
            str(root / "run\x00.npz"),
            str(root / ("a" * 300 + ".npz")),
            root,
            ".npz",
            Path(""),
            (root / "run.npz").as_posix().encode(),
        )
        path = data.draw(valid | bad, label="path")
        ok, saved = attempt(result.save, path)
        if ok:
            assert Path(saved).is_file(), f"save returned {saved!r}, which is not a file"


# -- failures found by the fuzz, pinned -----------------------------------------------------------
#
# One minimal call per distinct defect that the tests above found (normal and long runs), so
# that each is checked on its own, whatever hypothesis draws first. Each must keep the same
# contract: refuse with a FeedbackIKError, or succeed with finite numbers.


def _scara_solver(**options: Any) -> FeedbackIK:
    return FeedbackIK(robot("scara"), PositionTask("tool"), dt=1e-3, **options)


def _paper(duration: float = 0.02) -> PaperTrajectory:
    return PaperTrajectory(reachable=True, yaw=None, duration=duration)


def _ur5_pose() -> pin.SE3:
    return robot("ur5").transform_frame_to_world(robot("ur5").home)


def _scara_urdf() -> str:
    return str(SCARA_URDF)


def _save(path: Callable[[Path], Any]) -> Any:
    with tempfile.TemporaryDirectory() as folder:
        return a_result().save(path(Path(folder)))


_POINTS = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]

PINNED: dict[str, Callable[[], Any]] = {
    # Robot: configurations and frames of the wrong type or value.
    "check_configuration-string": lambda: robot("scara").check_configuration("abc"),
    "check_configuration-object-entry": lambda: robot("scara").check_configuration([1.0, 0.5, 1.9, object()]),
    "check_configuration-complex": lambda: robot("scara").check_configuration(robot("scara").home.astype(complex)),
    "track-q0-string": lambda: _scara_solver().track(_paper(), q0="abc", progress=False),
    "transform_frame_to_world-none": lambda: robot("scara").transform_frame_to_world(None),
    "transform_frame_to_world-wrong-size": lambda: robot("scara").transform_frame_to_world(np.zeros(5)),
    "transform_frame_to_world-nan": lambda: robot("scara").transform_frame_to_world(np.full(4, math.nan)),
    "transform_frame_to_world-array-frame": lambda: robot("scara").transform_frame_to_world(
        robot("scara").home, np.zeros(3)
    ),
    "joint_values-nan": lambda: robot("scara").joint_values(np.full(4, math.nan)),
    "joint_values-string": lambda: robot("scara").joint_values([1.0, 0.5, 1.9, "abc"]),
    "frame_id-array": lambda: robot("scara").frame_id(np.zeros(100)),
    "reach_model-list": lambda: robot("scara").reach_model([]),
    "random_configuration-array": lambda: robot("scara").random_configuration(np.zeros(3)),
    "random_configuration-int": lambda: robot("scara").random_configuration(42),
    # load_robot and load_urdf.
    "load_robot-none": lambda: feedback_ik.load_robot(None),
    "load_robot-list": lambda: feedback_ik.load_robot([]),
    "load_urdf-none": lambda: feedback_ik.load_urdf(None),
    "load_urdf-floating-base-default-home": lambda: feedback_ik.load_urdf(_scara_urdf(), floating_base=True),
    "load_urdf-planar-base-default-home": lambda: feedback_ik.load_urdf(_scara_urdf(), floating_base="planar"),
    "load_urdf-bytes": lambda: feedback_ik.load_urdf(SCARA_URDF.read_bytes()),
    "load_urdf-locked_joints-none": lambda: feedback_ik.load_urdf(_scara_urdf(), locked_joints=None),
    "load_urdf-home-string": lambda: feedback_ik.load_urdf(_scara_urdf(), home="abc"),
    "load_urdf-locked_configuration-complex": lambda: feedback_ik.load_urdf(
        _scara_urdf(), locked_joints=["d3"], locked_configuration=robot("scara").home.astype(complex)
    ),
    "load_urdf-name-array": lambda: feedback_ik.load_urdf(_scara_urdf(), name=np.zeros(3)),
    "load_urdf-end_effector-array": lambda: feedback_ik.load_urdf(
        _scara_urdf(), end_effector=np.zeros(3), locked_joints=["d3"]
    ),
    # solve.
    "solve-robot-none": lambda: feedback_ik.solve(None, _ur5_pose()),
    "solve-frame-array": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), frame=np.zeros(3)),
    "solve-frame-dict": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), frame={"a": 1}),
    "solve-tolerance-none": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), tolerance=None),
    "solve-damping-string": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), damping="abc"),
    "solve-max_seeds-none": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), max_seeds=None),
    "solve-max_seeds-float": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), max_seeds=2.5),
    "solve-iterations_per_seed-float": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), iterations_per_seed=2.5),
    "solve-timeout-string": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), timeout="abc"),
    "solve-timeout-empty-array": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), timeout=np.zeros(0)),
    "solve-rng-array": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), rng=np.zeros(3)),
    "solve-rng-int-restart": lambda: feedback_ik.solve(
        robot("ur5"), _ur5_pose() * pin.SE3(np.eye(3), np.array([5.0, 0.0, 0.0])), max_seeds=2, rng=42
    ),
    "solve-compiled-array": lambda: feedback_ik.solve(robot("ur5"), _ur5_pose(), compiled=np.zeros(3)),
    "solve-huge-target": lambda: feedback_ik.solve(robot("ur5"), pin.SE3(np.eye(3), np.array([1e308, -1e308, 1e308]))),
    # FeedbackIK, track and track().
    "FeedbackIK-robot-none": lambda: FeedbackIK(None, PositionTask("tool")),
    "FeedbackIK-robot-name": lambda: FeedbackIK("scara", PositionTask("tool")),
    "FeedbackIK-task-class": lambda: FeedbackIK(robot("scara"), PositionTask),
    "FeedbackIK-posture-array": lambda: _scara_solver(posture=np.zeros(3)),
    "FeedbackIK-law-class": lambda: _scara_solver(law=PDSMCLaw),
    "FeedbackIK-law-string": lambda: _scara_solver(law="pd-smc"),
    "FeedbackIK-law-array": lambda: _scara_solver(law=np.zeros(3)),
    "FeedbackIK-law-none-track": lambda: _scara_solver(law=None).track(_paper(), progress=False),
    "FeedbackIK-joint_map-string": lambda: _scara_solver(joint_map="jt"),
    "FeedbackIK-joint_map-true-numpy": lambda: _scara_solver(joint_map=True, compiled=False).track(
        _paper(), progress=False
    ),
    "FeedbackIK-compiled-array": lambda: _scara_solver(compiled=np.zeros(3)),
    "FeedbackIK-velocity_limits-array": lambda: _scara_solver(velocity_limits=np.zeros(3)),
    "task-law-true": lambda: FeedbackIK(robot("scara"), PositionTask("tool", law=True)),
    "task-joint_map-class": lambda: FeedbackIK(
        robot("scara"), PositionTask("tool", joint_map=JacobianTranspose), compiled=False
    ).track(_paper(), progress=False),
    "task-joint_map-array": lambda: FeedbackIK(robot("scara"), PositionTask("tool", joint_map=np.zeros(3))),
    "task-name-array": lambda: FeedbackIK(robot("scara"), PositionTask("tool", name=np.zeros(2))).track(
        _paper(), progress=False
    ),
    "track-log_every-huge": lambda: _scara_solver().track(_paper(), log_every=2**70, progress=False),
    "track-mapping-value-string": lambda: _scara_solver().track({"position:tool": "abc"}, progress=False),
    "track-huge-duration": lambda: _scara_solver().track(_paper(1e308), progress=False),
    "track-function-law-class": lambda: feedback_ik.track(robot("scara"), PositionTask("tool"), _paper(), law=PDSMCLaw),
    # FeedbackController.
    "controller-targets-list": lambda: FeedbackController(_scara_solver()).step(
        targets=[("position:tool", np.array([0.5, 1.8, 1.0]))]
    ),
    "controller-targets-array": lambda: FeedbackController(_scara_solver()).step(targets=np.zeros(3)),
    "controller-targets-triple": lambda: FeedbackController(_scara_solver()).step(
        targets={"position:tool": (np.zeros(3), np.zeros(3), np.zeros(3))}
    ),
    "controller-huge-target": lambda: FeedbackController(_scara_solver(compiled=False)).step(np.full(3, 1e308)),
    "controller-huge-target_next": lambda: FeedbackController(_scara_solver()).step(np.zeros(3), np.full(3, 1e308)),
    # Tasks, laws and maps.
    "JointTask-configuration-string": lambda: JointTask(configuration=""),
    "AxisTask-axis-ragged": lambda: AxisTask("tool", axis=[[1, 2], [3]]),
    "AxisTask-axis-huge": lambda: AxisTask("tool", axis=(1e308, 1e308, 0.0)),
    "gain-string": lambda: _scara_solver(law=PDLaw(kp="a")),
    "gain-complex": lambda: _scara_solver(law=PDLaw(kp=1 + 2j)),
    "PDLaw-feedforward-wrong-shape": lambda: _scara_solver(law=PDLaw(feedforward=np.ones(6))),
    "ProportionalLaw-feedforward-matrix": lambda: _scara_solver(law=ProportionalLaw(feedforward=np.ones((2, 2)))),
    "PDSMCLaw-feedforward-matrix": lambda: _scara_solver(law=PDSMCLaw(feedforward=np.ones((2, 2)))),
    "ProportionalLaw-midpoint-array": lambda: _scara_solver(law=ProportionalLaw(midpoint=np.zeros(0))),
    "PDSMCLaw-huge-H": lambda: _scara_solver(law=PDSMCLaw(H=1e308)),
    "DampedLeastSquares-string": lambda: DampedLeastSquares(max_damping="abc"),
    "DampedLeastSquares-array-threshold": lambda: DampedLeastSquares(threshold=np.zeros(3)),
    "DampedLeastSquares-one-element-array": lambda: _scara_solver(
        joint_map=DampedLeastSquares(max_damping=np.array([0.05]))
    ),
    "DampedLeastSquares-huge-min_damping": lambda: FeedbackIK(
        robot("ur5"), PoseTask("tool0"), joint_map=DampedLeastSquares(min_damping=1e308)
    ).track(CirclePoseTrajectory(_ur5_pose(), duration=0.02), progress=False),
    "LevenbergMarquardt-huge-int": lambda: LevenbergMarquardt(damping=2**70),
    # Trajectories.
    "duration-none": lambda: PaperTrajectory(duration=None),
    "duration-string": lambda: PaperTrajectory(duration="abc"),
    "PaperTrajectory-yaw-string": lambda: PaperTrajectory(yaw="abc"),
    "PaperTrajectory-reachable-array": lambda: PaperTrajectory(reachable=np.zeros(3)),
    "FunctionTrajectory-ragged": lambda: FunctionTrajectory(lambda t: [[1, 2], [3]], 0.02),
    "FunctionTrajectory-step-none": lambda: FunctionTrajectory(lambda t: np.zeros(3), 0.02, step=None),
    "FunctionTrajectory-step-zero": lambda: FunctionTrajectory(lambda t: np.zeros(3), 0.02, step=0.0).velocities(
        np.array([0.01])
    ),
    "WaypointTrajectory-points-dict": lambda: WaypointTrajectory([0.0, 0.02], {"a": 1}),
    "WaypointTrajectory-angle_columns-none": lambda: WaypointTrajectory([0.0, 0.02], _POINTS, angle_columns=None),
    "WaypointTrajectory-angle_columns-out-of-range": lambda: WaypointTrajectory(
        [0.0, 0.02], _POINTS, angle_columns=[10]
    ),
    "WaypointTrajectory-angle_columns-string": lambda: WaypointTrajectory([0.0, 0.02], _POINTS, angle_columns=["a"]),
    "WaypointTrajectory-boundary-array": lambda: WaypointTrajectory([0.0, 0.02], _POINTS, boundary=np.zeros(3)),
    "WaypointTrajectory-huge-points": lambda: WaypointTrajectory([0.0, 0.02], [[1e308] * 3, [-1e308] * 3]),
    "CirclePoseTrajectory-radius-none": lambda: CirclePoseTrajectory(_ur5_pose(), radius=None),
    "CirclePoseTrajectory-plane_axes-none": lambda: CirclePoseTrajectory(_ur5_pose(), plane_axes=None),
    "CirclePoseTrajectory-plane_axes-float": lambda: FeedbackIK(robot("ur5"), PoseTask("tool0")).track(
        CirclePoseTrajectory(_ur5_pose(), plane_axes=(0.0, 1.0), duration=0.02), progress=False
    ),
    "CirclePoseTrajectory-huge-wobble": lambda: FeedbackIK(robot("ur5"), PoseTask("tool0")).track(
        CirclePoseTrajectory(_ur5_pose(), wobble=1e308, duration=0.02), progress=False
    ),
    "SampledPoseTrajectory-poses-bool": lambda: SampledPoseTrajectory([0.0, 0.01, 0.02], False),
    "SampledPoseTrajectory-times-bytes": lambda: SampledPoseTrajectory(b"x", [_ur5_pose(), _ur5_pose()]),
    "SampledPoseTrajectory-times-none": lambda: SampledPoseTrajectory(None, [_ur5_pose(), _ur5_pose()]),
    "PoseFunctionTrajectory-step-list": lambda: PoseFunctionTrajectory(lambda t: _ur5_pose(), 0.02, step=[]),
    "PoseCoordinatesTrajectory-yaw-array": lambda: PoseCoordinatesTrajectory(
        CirclePoseTrajectory(_ur5_pose(), duration=0.02), yaw=np.zeros(3)
    ),
    "se3_test_path-int": lambda: feedback_ik.se3_test_path(-1),
    # TrackingResult.save.
    "save-none": lambda: a_result().save(None),
    "save-bytes": lambda: _save(lambda folder: str(folder / "run.npz").encode()),
    "save-name-too-long": lambda: _save(lambda folder: folder / ("a" * 300 + ".npz")),
    "save-nul-byte": lambda: _save(lambda folder: str(folder / "run\x00.npz")),
}


def check_value(value: Any) -> None:
    """What a successful pinned call returned is finite, whatever its kind."""
    if isinstance(value, TrackingResult):
        check_tracking(value)
    elif isinstance(value, SolveResult):
        assert_finite("result.q", value.q)
        assert_finite("result.error", value.error)
    elif isinstance(value, pin.SE3):
        assert_finite("the pose", value.homogeneous)
    elif isinstance(value, dict):
        assert_finite("the values", [v for v in value.values() if isinstance(v, int | float)])
    elif isinstance(value, np.ndarray) and value.dtype.kind in "fc":
        assert_finite("the array", value)


@pytest.mark.parametrize("name", sorted(PINNED))
def test_pinned_failure(name):
    ok, value = attempt(PINNED[name])
    if ok:
        check_value(value)
