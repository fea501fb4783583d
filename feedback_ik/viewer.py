"""Meshcat playback of a run: live in a browser, or exported as one self-contained HTML file.

A :class:`Viewer` starts a meshcat server bound to 127.0.0.1 only, which exits with the
process that started it (:mod:`feedback_ik._meshcat_server`; meshcat picks free ports and
:meth:`Viewer.url` reports the page). It loads the robot's visual geometry through
Pinocchio's ``MeshcatVisualizer`` (example-robot-data meshes, or the SCARA's primitives; a
mesh the browser's parsers would drop goes as triangles, :mod:`feedback_ik.meshes`), and
draws the desired path and the end-effector's actual trace as lines. It plays a
:class:`~feedback_ik.results.TrackingResult` in real time (:meth:`Viewer.play`), or records
it as a meshcat animation and writes the scene as a static page that plays offline, with no
server (:meth:`Viewer.save_html`; the viewer's JavaScript is inside the page).

The server is a subprocess: :meth:`Viewer.close` (or a ``with`` block) stops it.
"""

from __future__ import annotations

import contextlib
import io
import itertools
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import TracebackType
from typing import Any

import meshcat
import meshcat.animation
import meshcat.geometry as geometry
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from pinocchio.visualize import MeshcatVisualizer

from .exceptions import FeedbackIKError, InvalidParameterError, ShapeMismatchError
from .files import write_atomically
from .meshes import browser_mesh, mesh_triangles
from .results import TrackingResult
from .robot import Robot
from .scene import Obstacle, Scene

FloatArray = NDArray[np.float64]

#: Seconds to wait for a new meshcat server to report its addresses.
SERVER_START_TIMEOUT = 30.0

#: meshcat's default camera: its vertical field of view [deg].
CAMERA_FIELD_OF_VIEW = 75.0

#: Obstacles are drawn see-through, and the closest pair's witness points as small spheres.
OBSTACLE_OPACITY = 0.55
CLOSEST_PAIR_COLOR = 0xD020D0  # magenta
CLOSEST_POINT_RADIUS = 0.008  # [m]
#: A half-space is drawn as a square of its boundary plane, this wide [m].
HALFSPACE_SIDE = 3.0

DESIRED_PATH_COLOR = 0x22AA44  # green
ACTUAL_TRACE_COLOR = 0xDD2222  # red


def _start_server() -> tuple[subprocess.Popen[bytes], str]:
    """Start :mod:`feedback_ik._meshcat_server` (loopback only, tied to this process) and
    return it with its ZMQ address."""
    # A file, not a pipe, for the server's logs: they never fill it up and block the server.
    errors = tempfile.TemporaryFile()  # noqa: SIM115 (closed below, on both paths)
    process = subprocess.Popen(
        [sys.executable, "-u", "-m", "feedback_ik._meshcat_server", str(os.getpid())],
        stdout=subprocess.PIPE,
        stderr=errors,
    )
    deadline = time.monotonic() + SERVER_START_TIMEOUT
    line = ""
    while not line.startswith("zmq_url="):
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            process.wait()
            errors.seek(0)
            error = errors.read().decode(errors="replace").strip()[-400:]
            errors.close()
            raise FeedbackIKError(f"the meshcat server did not start: {error or 'no output'}")
        line = process.stdout.readline().decode(errors="replace").strip() if process.stdout is not None else ""
    errors.close()  # the server keeps its own handle
    return process, line.removeprefix("zmq_url=")


class _MeshcatVisualizer(MeshcatVisualizer):
    """Pinocchio's meshcat visualizer, sending the browser the meshes it can draw
    (:func:`feedback_ik.meshes.browser_mesh`)."""

    def loadMeshFromFile(self, geometry_object: pin.GeometryObject) -> Any:
        mesh = browser_mesh(geometry_object.meshPath) if geometry_object.meshPath else None
        return mesh if mesh is not None else super().loadMeshFromFile(geometry_object)


class Viewer:
    """A meshcat scene of one robot.

    Args:
        robot: The robot to show.
        zmq_url: Connect to a running ``meshcat-server`` instead of starting one.
    """

    def __init__(self, robot: Robot, zmq_url: str | None = None) -> None:
        self.robot = robot
        self._server: subprocess.Popen[bytes] | None = None
        self.visualizer = None
        #: Where :meth:`set_camera` put the camera, and the point it looks at, in the world frame [m].
        self.camera_position_in_world: FloatArray | None = None
        self.camera_target_in_world: FloatArray = np.zeros(3)
        if zmq_url is None:
            self._server, zmq_url = _start_server()
        try:
            # meshcat announces its URL on standard output: say nothing, the caller prints url().
            with contextlib.redirect_stdout(io.StringIO()):
                self.visualizer = meshcat.Visualizer(zmq_url=zmq_url)
        except Exception as error:  # meshcat raises plain exceptions from zmq
            self.close()
            raise FeedbackIKError(f"could not reach the meshcat server at {zmq_url}: {error}") from error
        try:
            self._load(robot)
        except BaseException:
            self.close()
            raise

    def _load(self, robot: Robot) -> None:
        self.visual_model = robot.visual_model()
        self._pinocchio_viewer = _MeshcatVisualizer(robot.model, None, self.visual_model)
        self._pinocchio_viewer.initViewer(viewer=self.visualizer)
        self._pinocchio_viewer.loadViewerModel(rootNodeName=robot.name)
        self.visual_data = self._pinocchio_viewer.visual_data
        self._data = robot.model.createData()
        self.display(robot.home)
        pin.framesForwardKinematics(robot.model, self._data, robot.home)
        self._framed = np.array([frame.translation for frame in self._data.oMf], dtype=float)
        #: The floor's height: the world's z = 0, or the robot's lowest frame at home below it [m].
        self.floor_height = min(0.0, float(self._framed[:, 2].min()))
        self._framed = np.vstack([self._framed, self._visual_corners(robot)])  # what is drawn, not only its frames
        self.frame_camera()

    def _visual_corners(self, robot: Robot) -> FloatArray:
        """The corners of every visual geometry's bounding box at home, in the world [m]."""
        geometry_data = self.visual_model.createData()
        pin.updateGeometryPlacements(robot.model, self._data, self.visual_model, geometry_data, robot.home)
        corners = [np.zeros((0, 3))]
        signs = np.array(list(itertools.product((0, 1), repeat=3)), dtype=float)
        for item, placement in zip(self.visual_model.geometryObjects, geometry_data.oMg, strict=True):
            try:
                item.geometry.computeLocalAABB()
                box = item.geometry.aabb_local
            except (AttributeError, RuntimeError):  # a shape coal gives no box
                continue
            low, high = np.asarray(box.min_) * item.meshScale, np.asarray(box.max_) * item.meshScale
            if not (np.isfinite(low).all() and np.isfinite(high).all()):
                continue
            local = low + signs * (high - low)
            corners.append(local @ placement.rotation.T + placement.translation)
        return np.vstack(corners)

    def frame_camera(self, points: FloatArray | None = None) -> None:
        """Aim the default camera at the middle of the robot at home and of everything framed so
        far (``points``: a path, ``(N, 3)`` [m]; a scene's obstacles), from above the floor, so
        that they fill the view.

        The target ``c`` is the middle of their bounding box, and the camera's distance from it
        1.8 times the farthest of them from ``c`` (at least 0.2 m): a sphere of that radius fills
        meshcat's 75-degree field of view, :data:`CAMERA_FIELD_OF_VIEW` (1 / sin 37.5 deg = 1.64).
        meshcat's camera orbits the origin of its scene, so the drawing (the robot, the paths,
        the floor grid and the world axes) is shifted by ``-c`` there; the world's coordinates
        of everything drawn are unchanged.
        """
        if points is not None and len(points):
            self._framed = np.vstack([self._framed, np.asarray(points, dtype=float).reshape(-1, 3)])
        target = 0.5 * (self._framed.min(axis=0) + self._framed.max(axis=0))
        radius = max(0.2, float(np.linalg.norm(self._framed - target, axis=1).max()))
        self.camera_target_in_world = target
        shift = pin.SE3(np.eye(3), -target).homogeneous
        self.visualizer.set_transform(shift)  # the drawing, under /meshcat
        self.visualizer["/Axes"].set_transform(shift)
        floor = shift.copy()
        floor[2, 3] += self.floor_height
        self.visualizer["/Grid"].set_transform(floor)
        self.set_camera(distance=1.8 * radius)

    @property
    def server_process(self) -> subprocess.Popen[bytes] | None:
        """The meshcat server process this viewer started, or ``None`` when it connected to one."""
        return self._server

    def jupyter_cell(self, height: int = 400) -> Any:
        """The live scene inline in a Jupyter cell (make it the cell's last expression): an
        ``IPython.display.HTML`` iframe of :meth:`url`. The kernel must run on the machine of
        the browser, since the server listens on 127.0.0.1 only.

        Args:
            height: The cell's height [px].
        """
        if isinstance(height, bool) or not isinstance(height, int) or height < 1:
            raise InvalidParameterError(f"height must be a positive number of pixels, got {height!r}")
        return self.visualizer.jupyter_cell(height=height)

    def url(self) -> str:
        """The page to open in a browser."""
        return str(self.visualizer.url())

    def __enter__(self) -> Viewer:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()

    def close(self) -> None:
        """Stop the meshcat server this viewer started (idempotent)."""
        window = getattr(self.visualizer, "window", None)
        process = self._server
        if process is not None and process.poll() is None:
            process.terminate()
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=5)
        if process is not None and process.stdout is not None:
            process.stdout.close()
        if window is not None:
            for socket_name in ("zmq_socket",):
                socket = getattr(window, socket_name, None)
                if socket is not None:
                    socket.close(linger=0)

    def set_camera(self, distance: float, azimuth: float = 0.6, elevation: float = 0.5) -> None:
        """Place the default camera ``distance`` [m] from :attr:`camera_target_in_world`, at
        ``azimuth`` about world z from +x and ``elevation`` above the horizontal [rad]. It looks
        at the target, world z up, with a vertical field of view of :data:`CAMERA_FIELD_OF_VIEW`;
        :attr:`camera_position_in_world` keeps where it is [m]."""
        if not np.isfinite(distance) or distance <= 0.0:
            raise InvalidParameterError(f"camera distance must be positive, got {distance}")
        direction = np.array(
            [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)]
        )
        offset = distance * direction
        self.camera_position_in_world = self.camera_target_in_world + offset
        x, y, z = offset.tolist()
        # meshcat's camera sits in a y-up frame, "rotated" under /Cameras/default, around the scene's origin.
        self.visualizer["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])

    def _placements(self, q: FloatArray) -> list[tuple[str, FloatArray]]:
        """The viewer node and 4 x 4 transform of each visual geometry at ``q``."""
        pin.forwardKinematics(self.robot.model, self._data, q)
        pin.updateGeometryPlacements(self.robot.model, self._data, self.visual_model, self.visual_data)
        nodes = []
        for index, visual in enumerate(self.visual_model.geometryObjects):
            transform = np.array(self.visual_data.oMg[index].homogeneous)
            scale = np.asarray(visual.meshScale, dtype=float)
            transform[:3, :3] = transform[:3, :3] * scale[None, :]
            nodes.append((self._pinocchio_viewer.getViewerNodeName(visual, pin.GeometryType.VISUAL), transform))
        return nodes

    def display(self, q: ArrayLike) -> None:
        """Show the robot at configuration ``q``."""
        q_array = self.robot.check_configuration(q)
        for node, transform in self._placements(q_array):
            self.visualizer[node].set_transform(transform)

    def draw_path(self, name: str, points_in_world: ArrayLike, color: int) -> None:
        """Draw a polyline through ``(N, 3)`` world points [m] under ``paths/<name>``."""
        points = np.asarray(points_in_world, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 2:
            raise ShapeMismatchError(f"a path needs an (N >= 2, 3) array of points, got shape {points.shape}")
        self.visualizer["paths"][name].set_object(
            geometry.Line(geometry.PointsGeometry(points.T.copy()), geometry.LineBasicMaterial(color=color))
        )

    def draw_scene(self, scene: Scene, t: float = 0.0) -> None:
        """Draw a scene's obstacles under ``scene/``, see-through, where they are at time ``t`` [s]."""
        for obstacle in scene:
            if obstacle.shape != "halfspace":  # a plane has no middle to frame
                self._framed = np.vstack([self._framed, obstacle.transform_obstacle_to_world(t).translation])
            node = self.visualizer["scene"][obstacle.name]
            material = geometry.MeshLambertMaterial(color=obstacle.color, opacity=OBSTACLE_OPACITY, transparent=True)
            for part, (shape, offset) in enumerate(_obstacle_parts(obstacle)):
                node[f"part{part}"].set_object(shape, material)
                node[f"part{part}"].set_transform(offset)
            node.set_transform(_obstacle_transform(obstacle, t))
        self.frame_camera()

    def draw_reach_map(self, reach_map: Any, minimum: float = 1e-9) -> None:
        """Draw a reachability map (:class:`~feedback_ik.reach.ReachabilityMap`) under
        ``reach/``: each voxel whose reachability index is at least ``minimum`` as a point of
        the voxel's size, coloured from blue (few orientations solved) through green to yellow
        (all), and the robot at home."""
        index = np.asarray(reach_map.reachability_index, dtype=float)
        kept = index >= minimum
        shown = np.clip(index[kept], 0.0, 1.0)
        # viridis' ends and middle, interpolated: dark blue (0), teal-green (0.5), yellow (1)
        stops = np.array([[0.267, 0.005, 0.329], [0.128, 0.567, 0.551], [0.993, 0.906, 0.144]])
        lower = np.where(shown < 0.5, 0, 1)
        share = np.where(shown < 0.5, shown / 0.5, (shown - 0.5) / 0.5)[:, None]
        colours = (1.0 - share) * stops[lower] + share * stops[lower + 1]
        points = np.asarray(reach_map.centres, dtype=float)[kept]
        self.visualizer["reach"].set_object(
            geometry.PointsGeometry(points.T.copy(), color=colours.T.copy()),
            geometry.PointsMaterial(size=float(reach_map.settings.resolution)),
        )
        self.display(self.robot.home)

    def save_reach_html(self, reach_map: Any, path: str | Path, minimum: float = 1e-9) -> Path:
        """Write one self-contained HTML page of :meth:`draw_reach_map`, with no server."""
        if reach_map.robot != self.robot.name:
            raise InvalidParameterError(f"the map is of {reach_map.robot!r}, the viewer shows {self.robot.name!r}")
        self.draw_reach_map(reach_map, minimum)
        page = self.visualizer.static_html()
        return write_atomically(Path(path), lambda partial: partial.write_text(page, encoding="utf-8"), "HTML page")

    def show_result(self, result: TrackingResult) -> None:
        """Draw a run's desired path and actual trace (and, for a run that avoided collisions,
        its obstacles and the witness points of its closest pair), and show its first
        configuration."""
        self._check_result(result)
        self.draw_path("desired", result.position_d, DESIRED_PATH_COLOR)
        self.draw_path("actual", result.position, ACTUAL_TRACE_COLOR)
        if result.scene is not None:
            self.draw_scene(result.scene)
        if result.closest_points is not None:
            marker = geometry.MeshLambertMaterial(color=CLOSEST_PAIR_COLOR)
            for side in ("robot", "other"):
                self.visualizer["closest"][side].set_object(geometry.Sphere(CLOSEST_POINT_RADIUS), marker)
            self._show_closest(self.visualizer, result, 0)
        self.frame_camera(np.vstack([result.position_d, result.position]))
        self.display(result.q[0])

    @staticmethod
    def _show_closest(visualizer: Any, result: TrackingResult, index: int) -> None:
        """Place the closest pair's markers, and move the obstacles, to sample ``index``."""
        if result.closest_points is not None:
            for side, point in zip(("robot", "other"), result.closest_points[index], strict=True):
                visualizer["closest"][side].set_transform(pin.SE3(np.eye(3), point).homogeneous)
        if result.scene is not None:
            for obstacle in result.scene:
                if obstacle.moving:
                    visualizer["scene"][obstacle.name].set_transform(
                        _obstacle_transform(obstacle, float(result.t[index]))
                    )

    def play(self, result: TrackingResult, loop: bool = False, speed: float = 1.0, fps: float = 30.0) -> None:
        """Play a run in real time (scaled by ``speed``); ``loop`` replays it until interrupted."""
        if not np.isfinite(speed) or speed <= 0.0 or not np.isfinite(fps) or fps <= 0.0:
            raise InvalidParameterError(f"speed and fps must be positive, got {speed} and {fps}")
        self.show_result(result)
        frames = _frame_indices(result.t, fps)
        while True:
            start = time.perf_counter()
            for index in frames:
                delay = result.t[index] / speed - (time.perf_counter() - start)
                if delay > 0.0:
                    time.sleep(delay)
                for node, transform in self._placements(result.q[index]):
                    self.visualizer[node].set_transform(transform)
                self._show_closest(self.visualizer, result, index)
            if not loop:
                return

    def record(self, result: TrackingResult, fps: float = 30.0) -> meshcat.animation.Animation:
        """Record a run as a meshcat animation at ``fps`` frames per second of run time."""
        if not np.isfinite(fps) or fps <= 0.0:
            raise InvalidParameterError(f"fps must be positive, got {fps}")
        self.show_result(result)
        animation = meshcat.animation.Animation(default_framerate=fps)
        for frame, index in enumerate(_frame_indices(result.t, fps)):
            with animation.at_frame(self.visualizer, frame) as frame_visualizer:
                for node, transform in self._placements(result.q[index]):
                    frame_visualizer[node].set_transform(transform)
                self._show_closest(frame_visualizer, result, index)
        return animation

    def save_html(self, result: TrackingResult, path: str | Path, fps: float = 30.0) -> Path:
        """Write one self-contained HTML page that plays the run offline, with no server."""
        path = Path(path)
        animation = self.record(result, fps)
        self.visualizer.set_animation(animation, play=True, repetitions=10_000)
        page = self.visualizer.static_html()
        return write_atomically(path, lambda partial: partial.write_text(page, encoding="utf-8"), "HTML page")

    def _check_result(self, result: TrackingResult) -> None:
        if result.q.shape[1] != self.robot.nq:
            raise ShapeMismatchError(
                f"the result has configurations of size {result.q.shape[1]}, the viewer's robot "
                f"{self.robot.name!r} has nq = {self.robot.nq}"
            )


def _obstacle_transform(obstacle: Obstacle, t: float) -> FloatArray:
    """The 4 x 4 placement of an obstacle's node at time ``t`` (a half-space's node sits at
    the identity: its parts carry its plane)."""
    return np.array(obstacle.transform_obstacle_to_world(t).homogeneous)


def _obstacle_parts(obstacle: Obstacle) -> list[tuple[Any, FloatArray]]:
    """The meshcat shapes that draw an obstacle, each with its 4 x 4 placement in the
    obstacle's frame. meshcat's cylinder runs along y, so cylinders turn onto z; a capsule is
    a cylinder and two spheres; a half-space is a thin square of its boundary plane."""
    along_z = pin.SE3(pin.utils.rotate("x", np.pi / 2), np.zeros(3)).homogeneous
    shape, size = obstacle.shape, obstacle.dimensions
    if shape == "sphere":
        return [(geometry.Sphere(size[0]), np.eye(4))]
    if shape == "box":
        return [(geometry.Box(list(size)), np.eye(4))]
    if shape == "cylinder":
        return [(geometry.Cylinder(size[1], size[0]), along_z)]
    if shape == "capsule":
        radius, length = size
        ends = [pin.SE3(np.eye(3), np.array([0.0, 0.0, z])).homogeneous for z in (-length / 2, length / 2)]
        return [(geometry.Cylinder(length, radius), along_z)] + [(geometry.Sphere(radius), end) for end in ends]
    if shape == "mesh":
        assert obstacle.mesh_path is not None
        vertices, faces = mesh_triangles(obstacle.mesh_path)
        return [(geometry.TriangularMeshGeometry(vertices * size[0], faces), np.eye(4))]
    normal, offset = np.array(size[:3]), size[3]
    # A frame whose z is the normal, at the plane's point nearest the origin, the square's top on it.
    rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), normal).toRotationMatrix()
    centre = normal * offset - normal * 0.0005
    return [(geometry.Box([HALFSPACE_SIDE, HALFSPACE_SIDE, 0.001]), pin.SE3(rotation, centre).homogeneous)]


def _frame_indices(t: FloatArray, fps: float) -> list[int]:
    """Indices of the samples nearest to ``0, 1/fps, 2/fps, ...`` up to the end of ``t``."""
    times = np.arange(0.0, t[-1] + 0.5 / fps, 1.0 / fps)
    return [int(i) for i in np.clip(np.searchsorted(t, times), 0, t.size - 1)]


def _robot_of(result: TrackingResult) -> Robot:
    """The robot that produced ``result`` (``TrackingResult.source_robot``)."""
    if result.source_robot is None:
        raise InvalidParameterError("this result has no robot attached (source_robot is None): it cannot be played")
    return result.source_robot


def show(result: TrackingResult, loop: bool = False, speed: float = 1.0) -> Viewer:
    """Play a run in a meshcat viewer (server on loopback) and return the open viewer.

    The viewer's URL is printed on standard error; the desired path and the actual trace are
    drawn as lines. Close the viewer (or use it in a ``with`` block) to stop its server.

    Args:
        result: A run of :meth:`~feedback_ik.FeedbackIK.track`, with its robot attached.
        loop: Replay the run until interrupted (Ctrl-C), then stop the server.
        speed: Playback speed, 1 for real time.
    """
    viewer = Viewer(_robot_of(result))
    try:
        print(f"meshcat viewer: {viewer.url()}", file=sys.stderr, flush=True)
        viewer.play(result, loop=loop, speed=speed)
    except BaseException:
        viewer.close()
        raise
    return viewer


def save_html(result: TrackingResult, path: str | Path, fps: float = 30.0) -> Path:
    """Export a run as one self-contained HTML page that plays offline, with no server (the
    viewer's JavaScript and the animation are inside; a server is started and stopped for the
    export).

    Args:
        result: A run of :meth:`~feedback_ik.FeedbackIK.track`, with its robot attached.
        path: The page to write (``.html``).
        fps: Frames per second of run time.

    Returns:
        The page's path.
    """
    with Viewer(_robot_of(result)) as viewer:
        return viewer.save_html(result, path, fps)
