"""Reference trajectories: the paper's eq. (20)-(22), splines, callables and SE3 circles."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from feedback_ik import (
    CirclePoseTrajectory,
    FunctionTrajectory,
    PaperTrajectory,
    PoseFunctionTrajectory,
    SampledPoseTrajectory,
    WaypointTrajectory,
)
from feedback_ik.exceptions import InvalidParameterError, ShapeMismatchError
from feedback_ik.trajectories import CubicSpline, PoseCoordinatesTrajectory

STEP = 1e-6


def central_difference(positions, t: np.ndarray, h: float = STEP) -> np.ndarray:
    return (positions(t + h) - positions(t - h)) / (2.0 * h)


# -- the paper's trajectory ---------------------------------------------------------------------


def paper_equations(t: np.ndarray, offset: float) -> np.ndarray:
    """Eq. (20)-(22), written out independently."""
    x = np.cos(np.pi / 3 + 0.1 * np.sin(7 * t)) + np.cos(np.pi / 2 + 0.1 * np.sin(7 * t)) + offset * np.cos(t)
    y = np.sin(np.pi / 3 + 0.1 * np.sin(7 * t)) + np.sin(np.pi / 2 + 0.1 * np.sin(7 * t)) + offset * np.cos(t)
    z = 1 + 0.1 * t
    return np.column_stack([x, y, z])


@pytest.fixture
def times() -> np.ndarray:
    return np.linspace(0.0, 10.0, 2001)


@pytest.mark.parametrize(("reachable", "offset"), [(False, 0.1), (True, 0.0)])
def test_paper_positions_match_eq_20_to_22(reachable, offset, times):
    trajectory = PaperTrajectory(reachable=reachable)
    positions = trajectory.positions(times)
    assert positions.shape == (times.size, 4)
    np.testing.assert_allclose(positions[:, :3], paper_equations(times, offset), rtol=0.0, atol=1e-15)
    np.testing.assert_array_equal(positions[:, 3], 0.0)


@pytest.mark.parametrize("reachable", [False, True])
@pytest.mark.parametrize("yaw", [None, 0.0, 0.4])
def test_paper_velocities_match_finite_differences(reachable, yaw, times):
    trajectory = PaperTrajectory(reachable=reachable, yaw=yaw)
    velocities = trajectory.velocities(times)
    assert velocities.shape == (times.size, trajectory.dim)
    np.testing.assert_allclose(velocities, central_difference(trajectory.positions, times), rtol=0.0, atol=1e-8)


def test_paper_yaw_is_held_constant(times):
    trajectory = PaperTrajectory(yaw=0.4)
    assert trajectory.dim == 4
    np.testing.assert_array_equal(trajectory.positions(times)[:, 3], 0.4)
    np.testing.assert_array_equal(trajectory.velocities(times)[:, 3], 0.0)


def test_paper_without_yaw_is_three_dimensional(times):
    trajectory = PaperTrajectory(yaw=None)
    assert trajectory.dim == 3
    assert trajectory.positions(times).shape == (times.size, 3)


def test_paper_names_and_duration():
    assert PaperTrajectory().name == "paper"
    assert PaperTrajectory(reachable=True).name == "paper-reachable"
    assert PaperTrajectory().duration == 10.0
    assert PaperTrajectory(duration=2.5).duration == 2.5


def test_reachable_paper_trajectory_stays_within_reach():
    t = np.linspace(0.0, 10.0, 100_001)
    radius = np.linalg.norm(PaperTrajectory(reachable=True).positions(t)[:, :2], axis=1)
    assert radius.max() <= 2.0 + 1e-12


def test_literal_paper_trajectory_leaves_reach():
    t = np.linspace(0.0, 10.0, 100_001)
    radius = np.linalg.norm(PaperTrajectory().positions(t)[:, :2], axis=1)
    assert radius.max() == pytest.approx(2.059, abs=1e-3)
    # About 29 % of the run is out of reach (class docstring).
    assert np.mean(radius > 2.0) == pytest.approx(0.29, abs=0.01)


@pytest.mark.parametrize("duration", [0.0, -1.0, float("nan"), float("inf")])
def test_paper_rejects_invalid_duration(duration):
    with pytest.raises(InvalidParameterError, match="duration must be a positive number of seconds"):
        PaperTrajectory(duration=duration)


def test_paper_rejects_non_finite_yaw():
    with pytest.raises(InvalidParameterError, match="yaw reference must be finite"):
        PaperTrajectory(yaw=float("nan"))


# -- waypoints and splines -----------------------------------------------------------------------


@pytest.fixture
def waypoints() -> tuple[np.ndarray, np.ndarray]:
    times = np.array([0.0, 0.4, 1.0, 1.7, 2.0, 3.1])
    points = np.array(
        [
            [0.0, 1.0, 0.5],
            [0.3, 1.2, 0.4],
            [0.1, 0.9, 0.8],
            [-0.4, 0.7, 0.6],
            [-0.2, 1.1, 0.2],
            [0.0, 1.0, 0.5],
        ]
    )
    return times, points


@pytest.mark.parametrize("boundary", ["natural", "clamped"])
def test_waypoint_trajectory_passes_through_its_waypoints(waypoints, boundary):
    times, points = waypoints
    trajectory = WaypointTrajectory(times, points, boundary=boundary)
    assert trajectory.dim == 3
    assert trajectory.duration == pytest.approx(3.1)
    np.testing.assert_allclose(trajectory.positions(times), points, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("boundary", ["natural", "clamped"])
def test_waypoint_velocity_is_the_derivative_of_position(waypoints, boundary):
    times, points = waypoints
    trajectory = WaypointTrajectory(times, points, boundary=boundary)
    # Interior points, off the knots, where the spline is smooth.
    t = np.linspace(0.01, 3.09, 617)
    t = t[np.min(np.abs(t[:, None] - times[None, :]), axis=1) > 1e-4]
    np.testing.assert_allclose(
        trajectory.velocities(t), central_difference(trajectory.positions, t), rtol=0.0, atol=1e-7
    )


def test_waypoint_velocity_is_continuous_at_the_knots(waypoints):
    """The spline is C2: left and right derivatives agree at every interior knot."""
    times, points = waypoints
    trajectory = WaypointTrajectory(times, points)
    h = 1e-7
    interior = times[1:-1]
    np.testing.assert_allclose(trajectory.velocities(interior - h), trajectory.velocities(interior + h), atol=1e-5)


def test_clamped_waypoints_start_and_stop_at_rest(waypoints):
    times, points = waypoints
    trajectory = WaypointTrajectory(times, points, boundary="clamped")
    np.testing.assert_allclose(trajectory.velocities(np.array([0.0, times[-1]])), 0.0, atol=1e-12)


def test_natural_waypoints_have_zero_curvature_at_the_ends(waypoints):
    times, points = waypoints
    trajectory = WaypointTrajectory(times, points, boundary="natural")
    h = 1e-5
    for end, direction in ((0.0, 1.0), (times[-1], -1.0)):
        acceleration = trajectory.velocities(np.array([end + direction * h])) - trajectory.velocities(np.array([end]))
        np.testing.assert_allclose(acceleration / h, 0.0, atol=1e-3)
    # And a clamped spline does not: the boundary condition changes something.
    clamped = WaypointTrajectory(times, points, boundary="clamped")
    assert not np.allclose(clamped.positions(np.array([0.2])), trajectory.positions(np.array([0.2])))


def test_waypoint_times_are_shifted_to_start_at_zero(waypoints):
    times, points = waypoints
    shifted = WaypointTrajectory(times + 5.0, points)
    original = WaypointTrajectory(times, points)
    assert shifted.duration == pytest.approx(original.duration)
    t = np.linspace(0.0, original.duration, 50)
    np.testing.assert_allclose(shifted.positions(t), original.positions(t), atol=1e-12)


def test_two_waypoints_give_a_straight_line():
    trajectory = WaypointTrajectory([0.0, 2.0], [[0.0, 0.0, 0.0], [2.0, -4.0, 1.0]])
    t = np.linspace(0.0, 2.0, 11)
    np.testing.assert_allclose(trajectory.positions(t), np.outer(t, [1.0, -2.0, 0.5]), atol=1e-12)
    np.testing.assert_allclose(trajectory.velocities(t), np.tile([1.0, -2.0, 0.5], (11, 1)), atol=1e-12)


def test_angle_columns_are_unwrapped():
    """A yaw from 3.0 to -3.0 rad turns the short way, through pi, not back through 0."""
    points = [[0.0, 0.0, 0.0, 3.0], [0.0, 0.0, 0.0, -3.0]]
    trajectory = WaypointTrajectory([0.0, 1.0], points, angle_columns=[3])
    middle = trajectory.positions(np.array([0.5]))[0, 3]
    assert abs(middle) > 3.0
    assert math.cos(middle) == pytest.approx(-1.0, abs=1e-3)


@pytest.mark.parametrize(
    ("times", "bad_index"),
    [([0.0, 1.0, 1.0, 2.0], 1), ([0.0, 1.0, 0.5, 2.0], 1), ([0.0, -1.0, 1.0, 2.0], 0)],
)
def test_waypoints_reject_non_increasing_times(times, bad_index):
    points = np.zeros((4, 3))
    with pytest.raises(InvalidParameterError, match="strictly increasing") as excinfo:
        WaypointTrajectory(times, points)
    assert f"times[{bad_index}]" in str(excinfo.value)
    assert type(excinfo.value) is InvalidParameterError


def test_waypoints_reject_nan_points():
    points = np.zeros((4, 3))
    points[2, 1] = np.nan
    with pytest.raises(InvalidParameterError, match="waypoints has a non-finite value") as excinfo:
        WaypointTrajectory([0.0, 1.0, 2.0, 3.0], points)
    assert "t = 2 s" in str(excinfo.value)
    assert type(excinfo.value) is InvalidParameterError


def test_waypoints_reject_nan_times():
    with pytest.raises(InvalidParameterError, match="non-finite"):
        WaypointTrajectory([0.0, np.nan, 2.0], np.zeros((3, 3)))


def test_waypoints_reject_mismatched_counts():
    with pytest.raises(ShapeMismatchError, match=r"waypoints have shape \(2, 3\); expected \(3, dim\)"):
        WaypointTrajectory([0.0, 1.0, 2.0], np.zeros((2, 3)))


def test_waypoints_reject_a_single_time():
    with pytest.raises(ShapeMismatchError, match="at least 2 times"):
        WaypointTrajectory([0.0], np.zeros((1, 3)))


def test_waypoints_reject_unknown_boundary(waypoints):
    with pytest.raises(InvalidParameterError, match="boundary must be 'natural' or 'clamped'"):
        WaypointTrajectory(*waypoints, boundary="periodic")


def test_cubic_spline_rejects_second_derivative(waypoints):
    spline = CubicSpline(*waypoints)
    with pytest.raises(InvalidParameterError, match="derivative must be 0 or 1"):
        spline(0.5, derivative=2)


# -- callables ---------------------------------------------------------------------------------


def wave(t: float) -> np.ndarray:
    return np.array([math.sin(3.0 * t), math.cos(2.0 * t), t * t, math.exp(-t)])


def wave_rate(t: float) -> np.ndarray:
    return np.array([3.0 * math.cos(3.0 * t), -2.0 * math.sin(2.0 * t), 2.0 * t, -math.exp(-t)])


def test_function_trajectory_finite_difference_velocity_matches_analytic():
    trajectory = FunctionTrajectory(wave, duration=2.0)
    assert trajectory.dim == 4
    t = np.linspace(0.0, 2.0, 41)
    np.testing.assert_allclose(trajectory.positions(t), np.array([wave(v) for v in t]), atol=1e-15)
    np.testing.assert_allclose(trajectory.velocities(t), np.array([wave_rate(v) for v in t]), rtol=0.0, atol=1e-8)


def test_function_trajectory_uses_the_given_velocity():
    trajectory = FunctionTrajectory(wave, duration=2.0, velocity=lambda t: 2.0 * wave_rate(t))
    t = np.linspace(0.0, 2.0, 5)
    np.testing.assert_allclose(trajectory.velocities(t), 2.0 * np.array([wave_rate(v) for v in t]), atol=1e-15)


def test_function_trajectory_rejects_wrong_shape_at_a_later_time():
    trajectory = FunctionTrajectory(lambda t: np.zeros(3) if t < 0.5 else np.zeros(4), duration=1.0)
    with pytest.raises(ShapeMismatchError, match=r"returned shape \(4,\) at t = 0.5 s, expected \(3,\)"):
        trajectory.positions(np.array([0.0, 0.5]))


def test_function_trajectory_rejects_non_vector_output():
    with pytest.raises(ShapeMismatchError, match="must return a 1-D array"):
        FunctionTrajectory(lambda t: 1.0, duration=1.0)


def test_function_trajectory_rejects_non_callable():
    with pytest.raises(InvalidParameterError, match="needs callables"):
        FunctionTrajectory([0.0, 1.0, 2.0], duration=1.0)


def test_function_trajectory_names_the_time_of_a_nan():
    trajectory = FunctionTrajectory(lambda t: np.array([0.0, math.nan if t >= 0.75 else 1.0, 0.0]), duration=1.0)
    with pytest.raises(InvalidParameterError, match=r"position has a non-finite value \(sample 3 at t = 0.75 s\)"):
        trajectory.positions(np.array([0.0, 0.25, 0.5, 0.75, 1.0]))


# -- SE3 trajectories --------------------------------------------------------------------------


@pytest.fixture
def start() -> pin.SE3:
    rotation = pin.exp3(np.array([0.3, -0.5, 1.1]))
    return pin.SE3(rotation, np.array([0.4, -0.2, 0.6]))


@pytest.mark.parametrize("plane_axes", [(1, 2), (0, 1), (2, 0)])
def test_circle_starts_at_the_start_pose(start, plane_axes):
    trajectory = CirclePoseTrajectory(start, radius=0.1, plane_axes=plane_axes)
    np.testing.assert_allclose(trajectory.poses(np.array([0.0]))[0].homogeneous, start.homogeneous, atol=1e-15)


@pytest.mark.parametrize("plane_axes", [(1, 2), (0, 1)])
def test_circle_twists_match_a_central_difference_of_log6(start, plane_axes):
    trajectory = CirclePoseTrajectory(start, radius=0.1, period=2.0, wobble=0.3, plane_axes=plane_axes)
    t = np.linspace(0.0, 4.0, 37)
    h = 1e-5
    before, after = trajectory.poses(t - h), trajectory.poses(t + h)
    difference = np.array([pin.log6(a.actInv(b)).vector / (2.0 * h) for a, b in zip(before, after, strict=True)])
    twists = trajectory.twists(t)
    assert twists.shape == (t.size, 6)
    np.testing.assert_allclose(twists, difference, rtol=0.0, atol=1e-8)


def test_circle_is_a_circle_in_the_start_frame(start):
    trajectory = CirclePoseTrajectory(start, radius=0.1, period=5.0, plane_axes=(1, 2))
    t = np.linspace(0.0, 5.0, 51)
    local = np.array([start.actInv(pose).translation for pose in trajectory.poses(t)])
    np.testing.assert_allclose(local[:, 0], 0.0, atol=1e-14)
    centre = np.array([-0.1, 0.0])
    np.testing.assert_allclose(np.linalg.norm(local[:, 1:] - centre, axis=1), 0.1, atol=1e-14)
    # One full turn per period.
    np.testing.assert_allclose(trajectory.poses(np.array([5.0]))[0].homogeneous, start.homogeneous, atol=1e-12)


@pytest.mark.parametrize(
    "kwargs",
    [{"radius": -0.1}, {"radius": float("nan")}, {"period": 0.0}, {"wobble": -1.0}, {"plane_axes": (1, 1)}],
)
def test_circle_rejects_invalid_parameters(start, kwargs):
    with pytest.raises(InvalidParameterError):
        CirclePoseTrajectory(start, **kwargs)


def test_circle_rejects_a_non_se3_start():
    with pytest.raises(InvalidParameterError, match=r"start must be a pinocchio\.SE3"):
        CirclePoseTrajectory(np.eye(4))


def test_pose_function_twists_of_a_constant_body_twist(start):
    twist = np.array([0.1, -0.2, 0.05, 0.3, 0.0, -0.4])
    trajectory = PoseFunctionTrajectory(lambda t: start * pin.exp6(twist * t), duration=2.0)
    t = np.linspace(0.0, 2.0, 9)
    np.testing.assert_allclose(trajectory.twists(t), np.tile(twist, (t.size, 1)), rtol=0.0, atol=1e-8)
    np.testing.assert_allclose(trajectory.poses(np.array([0.0]))[0].homogeneous, start.homogeneous, atol=1e-15)


def test_pose_function_rejects_non_se3_output():
    with pytest.raises(InvalidParameterError, match=r"must return pinocchio\.SE3"):
        PoseFunctionTrajectory(lambda t: np.eye(4), duration=1.0)


# -- the coordinates of a pose trajectory --------------------------------------------------------


def spinning_pose(t: float) -> pin.SE3:
    """A pose whose x axis is tilted out of the horizontal plane and spins about world z
    past +-pi, while its origin moves on a helix."""
    rotation = pin.exp3(np.array([0.0, 0.0, 2.5 * t])) @ pin.exp3(np.array([0.4, 0.3, 0.0]))
    return pin.SE3(rotation, np.array([0.3 * math.cos(t), 0.2 * math.sin(2.0 * t), 0.1 * t]))


@pytest.mark.parametrize("yaw", [False, True], ids=["position", "position-yaw"])
def test_pose_coordinates_are_the_pose_translation_and_heading(yaw):
    poses = PoseFunctionTrajectory(spinning_pose, duration=3.0)
    coordinates = PoseCoordinatesTrajectory(poses, yaw=yaw)
    t = np.linspace(0.0, 3.0, 301)
    x = coordinates.positions(t)
    assert coordinates.dim == x.shape[1] == (4 if yaw else 3)
    assert (coordinates.duration, coordinates.name) == (3.0, poses.name)
    np.testing.assert_allclose(x[:, :3], [spinning_pose(time).translation for time in t], rtol=0.0, atol=1e-15)
    if yaw:
        heading = [math.atan2(spinning_pose(time).rotation[1, 0], spinning_pose(time).rotation[0, 0]) for time in t]
        np.testing.assert_allclose(np.angle(np.exp(1j * (x[:, 3] - heading))), 0.0, atol=1e-12)
        assert np.abs(np.diff(x[:, 3])).max() < 0.1  # unwrapped: no 2 pi jump as it passes pi
        assert x[-1, 3] - x[0, 3] > 2.0 * math.pi


@pytest.mark.parametrize("yaw", [False, True], ids=["position", "position-yaw"])
def test_pose_coordinates_velocities_are_the_derivative_of_positions(yaw):
    coordinates = PoseCoordinatesTrajectory(PoseFunctionTrajectory(spinning_pose, duration=3.0), yaw=yaw)
    t = np.linspace(0.1, 2.9, 57)
    h = 1e-5
    difference = np.array(
        [np.diff(coordinates.positions(np.array([time - h, time + h])), axis=0)[0] / (2.0 * h) for time in t]
    )
    np.testing.assert_allclose(coordinates.velocities(t), difference, rtol=0.0, atol=1e-6)


def test_pose_coordinates_reject_a_vector_trajectory():
    with pytest.raises(InvalidParameterError, match=r"needs a PoseTrajectory, got PaperTrajectory"):
        PoseCoordinatesTrajectory(PaperTrajectory())


# -- sampling ----------------------------------------------------------------------------------


def test_sample_times():
    t = PaperTrajectory(duration=1.0).sample_times(0.1)
    assert t.size == 11
    assert t[0] == 0.0
    assert t[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(np.diff(t), 0.1)
    assert PaperTrajectory(duration=10.0).sample_times(1e-3).size == 10_001


@pytest.mark.parametrize(
    ("duration", "dt", "size"), [(1.0005, 1e-3, 1002), (1.0, 0.3, 5), (0.25, 0.1, 4), (2.0, 1.5, 3)]
)
def test_sample_times_end_on_the_trajectorys_end(duration, dt, size):
    """The end of a trajectory whose duration is not a multiple of dt was dropped (the grid
    was floored): 1.0005 s at 1 ms ended at 1.0 s. The last interval is now the remainder."""
    t = PaperTrajectory(duration=duration).sample_times(dt)
    assert t.size == size
    assert t[-1] == duration
    np.testing.assert_allclose(np.diff(t)[:-1], dt)
    assert 0.0 < t[-1] - t[-2] <= dt


@pytest.mark.parametrize("dt", [0.0, -1e-3, float("nan"), float("inf")])
def test_sample_times_rejects_invalid_dt(dt):
    with pytest.raises(InvalidParameterError, match="dt must be a positive number of seconds"):
        PaperTrajectory(duration=1.0).sample_times(dt)


def test_sample_times_rejects_dt_longer_than_the_trajectory():
    with pytest.raises(InvalidParameterError, match="longer than the trajectory"):
        PaperTrajectory(duration=1.0).sample_times(2.0)


def test_each_sampled_pose_is_checked_and_named_by_its_index_and_time() -> None:
    """A sheared pose was replaced by its neighbour without a word (a run of max_error 0), and a
    NaN pose was blamed on the sample before it; a NaN pose's message is one line."""
    good = pin.SE3.Identity()
    sheared = pin.SE3.Identity()
    sheared.rotation = np.diag([1.0, 1.0, 2.0])
    missing = pin.SE3.Identity()
    missing.translation = np.array([np.nan, 0.0, 0.0])
    with pytest.raises(InvalidParameterError, match=r"pose 1 \(t = 0\.5 s\) of SampledPoseTrajectory .* not a rigid"):
        SampledPoseTrajectory([0.0, 0.5, 1.0], [good, sheared, good])
    with pytest.raises(
        InvalidParameterError, match=r"pose 2 \(t = 1 s\) of SampledPoseTrajectory .* not finite"
    ) as error:
        SampledPoseTrajectory([0.0, 0.5, 1.0], [good, good, missing])
    assert "\n" not in str(error.value)


def test_the_command_lines_test_circle_is_the_apis_default_circle() -> None:
    """One circle under one name: ``feedback-ik track``'s (``se3_test_path``, in the tool's x-y
    plane) and ``CirclePoseTrajectory``'s default were in different planes."""
    from feedback_ik import load_urdf
    from feedback_ik.robots import robot_descriptor
    from feedback_ik.standard_paths import se3_test_path

    robot = load_urdf(robot_descriptor("panda").urdf_path)  # a URDF by path: no descriptor's [test_path]
    start = robot.transform_frame_to_world(robot.home)
    times = np.linspace(0.0, 10.0, 41)
    ours = se3_test_path(robot).poses(times)
    default = CirclePoseTrajectory(start).poses(times)
    for a, b in zip(ours, default, strict=True):
        np.testing.assert_allclose(a.homogeneous, b.homogeneous, atol=1e-15)
    offsets = np.array([start.actInv(pose).translation for pose in default])
    assert np.abs(offsets[:, 2]).max() <= 1e-15 and np.abs(offsets[:, :2]).max() > 0.04  # the tool's x-y plane
