"""Drag a task's target in the browser and watch the online controller follow it.

A :class:`LiveSession` runs a :class:`~feedback_ik.online.FeedbackController` in real time, one
tick per control period ``dt`` of the wall clock, in a thread of its own. Its page (served on
127.0.0.1) draws the robot with meshcat's viewer and an orange ball at the dragged task's
target: drag the ball and the target follows the pointer, in the plane through the ball that
faces the camera; the controller reads it at its next tick. A pose task keeps the orientation
it had at the start, and every other task of a stack holds what it met at the start.

The page talks to one server, this session's: it serves meshcat's viewer script, relays the
scene from the :class:`~feedback_ik.viewer.Viewer`'s meshcat server (which accepts its own
origin only) and takes the targets over a websocket. ``feedback-ik live`` opens one::

    session = fik.LiveSession(fik.FeedbackIK(robot, fik.PoseTask("tool0")))
    with session:
        print(session.url)  # open it, drag the ball
        session.wait(60.0)

Every tick is kept for the last :data:`HISTORY_TICKS` ticks: the configuration and the target
in force, so that how the loop followed is read after the fact, in loop time (ticks times
``dt``), whatever the machine's load (:meth:`LiveSession.history`, :meth:`LiveSession.follow_error`).
"""

from __future__ import annotations

import asyncio
import json
import math
import threading
import time
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import pinocchio as pin
import tornado.httpserver
import tornado.netutil
import tornado.web
import tornado.websocket
from numpy.typing import ArrayLike, NDArray

from .exceptions import FeedbackIKError, InvalidParameterError
from .integrator import FeedbackIK
from .kinematics import KinematicsContext
from .online import FeedbackController
from .tasks.base import PoseTargetTask, Task
from .viewer import Viewer

FloatArray = NDArray[np.float64]

__all__ = ["HISTORY_TICKS", "LiveSession", "draggable_tasks"]

#: Ticks of history kept: a minute at 1 kHz.
HISTORY_TICKS = 60_000
#: How often the robot is redrawn [Hz].
DRAW_RATE = 30.0
#: A loop that falls this far behind the wall clock [s] starts again from now, rather than
#: running the missed ticks in a burst.
MAX_LAG = 0.1
#: How long the page's server and the viewer may take to start [s].
START_TIMEOUT = 30.0


def draggable_tasks(tasks: list[Task] | tuple[Task, ...]) -> list[Task]:
    """The tasks whose target is a point to drag: those whose coordinates start with a world
    position (``position_in_coordinates``: a pose, a position, a centre of mass...)."""
    return [task for task in tasks if task.position_in_coordinates]


class LiveSession:
    """The online controller in real time, with its target dragged in a browser page.

    Args:
        solver: The robot, tasks, laws, maps and ``dt`` [s] to run.
        task: The task whose target is dragged, as a task of the solver or by name; by default
            the first task whose target is a point (:func:`draggable_tasks`).
        q0: The start configuration; the robot's home by default.
        port: The page's port on 127.0.0.1; 0 picks a free one.

    Attributes:
        solver: The solver.
        task: The dragged task.
        controller: The controller the loop steps.
        viewer: The meshcat viewer that draws the robot.

    Raises:
        InvalidParameterError: if ``task`` is no task of the solver, or its target is not a
            point to drag; or ``port`` is not a port number.
    """

    def __init__(
        self, solver: FeedbackIK, task: Task | str | None = None, q0: ArrayLike | None = None, port: int = 0
    ) -> None:
        if not isinstance(solver, FeedbackIK):
            raise InvalidParameterError(f"LiveSession needs a FeedbackIK solver, got {type(solver).__name__}")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise InvalidParameterError(f"port must be a port number in 0..65535 (0: any free one), got {port!r}")
        tasks = list(solver.tasks)
        draggable = draggable_tasks(tasks)
        names = ", ".join(t.name for t in draggable) or "none"
        if task is None:
            if not draggable:
                raise InvalidParameterError(
                    f"no task of this solver has a point to drag ({', '.join(t.name for t in tasks)}); expected "
                    "a pose, position or centre-of-mass task"
                )
            task = draggable[0]
        chosen = next((t for t in tasks if t is task or (isinstance(task, str) and t.name == task)), None)
        if chosen is None:
            raise InvalidParameterError(f"task {task!r:.80} is not a task of this solver; the draggable ones: {names}")
        if chosen not in draggable:
            raise InvalidParameterError(
                f"the target of task {chosen.name!r} is not a point to drag; the draggable tasks: {names}"
            )
        self.solver = solver
        self.task = chosen
        self._index = tasks.index(chosen)
        self.controller = FeedbackController(solver, q0)
        self._start_target = self.controller.start_targets[chosen.name]
        self._context = KinematicsContext(solver.robot, chosen.frames, center_of_mass=chosen.needs_center_of_mass)
        self._point = self.point_at(self.controller.q)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._port = port
        self._q_history = np.zeros((HISTORY_TICKS, solver.robot.nq))
        self._target_history = np.zeros((HISTORY_TICKS, 3))
        self.ticks = 0
        self.received = 0
        self.viewer: Viewer | None = None
        self._server_thread: threading.Thread | None = None
        self._loop_thread: threading.Thread | None = None
        self._event_loop: asyncio.AbstractEventLoop | None = None
        self._failure: BaseException | None = None

    # --- the target ---------------------------------------------------------------------

    def point_at(self, q: ArrayLike) -> FloatArray:
        """The dragged task's point at configuration ``q`` (its coordinates' position) [m]."""
        self._context.update(np.asarray(q, dtype=float))
        return np.array(self.task.coordinates(self._context)[:3], dtype=float)

    @property
    def target_point(self) -> FloatArray:
        """The dragged point the loop tracks now, in the world frame [m]."""
        with self._lock:
            return self._point.copy()

    def set_target_point(self, point_in_world: ArrayLike) -> None:
        """Move the dragged target to ``point_in_world`` [m], as the page does.

        Raises:
            InvalidParameterError: if it is not three finite numbers.
        """
        point = np.asarray(point_in_world, dtype=float).reshape(-1) if _is_numeric(point_in_world) else None
        if point is None or point.shape != (3,) or not np.all(np.isfinite(point)):
            raise InvalidParameterError(f"a target point is three finite numbers [m], got {point_in_world!r:.80}")
        with self._lock:
            self._point = point
            self.received += 1

    def _target(self, point: FloatArray) -> Any:
        start = self._start_target
        if isinstance(self.task, PoseTargetTask):
            return pin.SE3(start.rotation, point)
        target = np.array(start, dtype=float)
        target[:3] = point
        return target

    # --- the loop -------------------------------------------------------------------------

    def _run_loop(self) -> None:
        controller, dt, viewer = self.controller, self.solver.dt, self.viewer
        draw_every = max(1, round(1.0 / (DRAW_RATE * dt)))
        primary = self._index == 0
        name = self.task.name
        deadline = time.perf_counter()
        try:
            while not self._stop.is_set():
                point = self.target_point
                target = self._target(point)
                q = controller.step(target) if primary else controller.step(targets={name: target})
                slot = self.ticks % HISTORY_TICKS
                self._q_history[slot] = q
                self._target_history[slot] = point
                self.ticks += 1
                if viewer is not None and self.ticks % draw_every == 0:
                    viewer.display(q)
                deadline += dt
                lag = time.perf_counter() - deadline
                if lag > MAX_LAG:
                    deadline = time.perf_counter()
                elif lag < 0.0:
                    time.sleep(-lag)
        except BaseException as error:  # kept for wait() and close() to raise in the caller's thread
            self._failure = error

    def history(self, last: int | None = None) -> tuple[np.ndarray, FloatArray, FloatArray]:
        """The ticks kept (at most :data:`HISTORY_TICKS`, the latest ``last`` if given): their
        indices, the configuration after each and the target point in force [m]."""
        count = min(self.ticks, HISTORY_TICKS) if last is None else min(last, self.ticks, HISTORY_TICKS)
        indices = np.arange(self.ticks - count, self.ticks)
        slots = indices % HISTORY_TICKS
        return indices, self._q_history[slots].copy(), self._target_history[slots].copy()

    def follow_error(self, tick: int) -> float:
        """How far the dragged point was from its target after tick ``tick`` [m].

        Raises:
            InvalidParameterError: if that tick is not kept.
        """
        if not self.ticks - min(self.ticks, HISTORY_TICKS) <= tick < self.ticks:
            raise InvalidParameterError(
                f"tick {tick} is not kept; the history holds ticks {max(0, self.ticks - HISTORY_TICKS)} to "
                f"{self.ticks - 1}"
            )
        slot = tick % HISTORY_TICKS
        return float(np.linalg.norm(self.point_at(self._q_history[slot]) - self._target_history[slot]))

    # --- the page -----------------------------------------------------------------------

    @property
    def url(self) -> str:
        """The page to open (after :meth:`start`)."""
        if self._server_thread is None:
            raise FeedbackIKError("the live session has not started: call start() (or use it in a with block)")
        return f"http://127.0.0.1:{self._port}/"

    def start(self) -> LiveSession:
        """Start the viewer, the page's server and the control loop; returns the session."""
        if self._server_thread is not None:
            return self
        self.viewer = Viewer(self.solver.robot)
        self.viewer.display(self.controller.q)
        ready = threading.Event()
        self._server_thread = threading.Thread(target=self._serve, args=(ready,), name="feedback-ik-live", daemon=True)
        self._server_thread.start()
        if not ready.wait(START_TIMEOUT) or self._failure is not None:
            failure = self._failure
            self.close()
            raise FeedbackIKError(f"the live page's server did not start: {failure or 'no answer'}") from failure
        self._loop_thread = threading.Thread(target=self._run_loop, name="feedback-ik-live-loop", daemon=True)
        self._loop_thread.start()
        return self

    def wait(self, seconds: float | None = None) -> None:
        """Let the loop run for ``seconds`` [s] (for ever with ``None``), or until it fails.

        Raises:
            The loop's own error, if it stopped on one.
        """
        end = math.inf if seconds is None else time.monotonic() + seconds
        while time.monotonic() < end and self._loop_thread is not None and self._loop_thread.is_alive():
            time.sleep(min(0.05, max(0.0, end - time.monotonic())))
        if self._failure is not None:
            raise self._failure

    def close(self) -> None:
        """Stop the loop, the page's server and the viewer (idempotent)."""
        self._stop.set()
        if self._loop_thread is not None:
            self._loop_thread.join(timeout=10)
        loop = self._event_loop
        if loop is not None and loop.is_running():
            loop.call_soon_threadsafe(loop.stop)
        if self._server_thread is not None:
            self._server_thread.join(timeout=10)
        if self.viewer is not None:
            self.viewer.close()

    def __enter__(self) -> LiveSession:
        return self.start()

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()

    def _serve(self, ready: threading.Event) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        self._event_loop = loop
        try:
            scene_url = self.viewer.url().split("/static")[0].replace("http://", "ws://") + "/"  # type: ignore[union-attr]
            application = tornado.web.Application(
                [
                    (r"/", _PageHandler, {"session": self}),
                    (r"/static/(.*)", tornado.web.StaticFileHandler, {"path": str(_meshcat_static())}),
                    (r"/scene", _SceneRelay, {"upstream": scene_url}),
                    (r"/target", _TargetSocket, {"session": self}),
                ]
            )
            sockets = tornado.netutil.bind_sockets(self._port, address="127.0.0.1")
            server = tornado.httpserver.HTTPServer(application)
            server.add_sockets(sockets)
            self._port = int(sockets[0].getsockname()[1])
        except BaseException as error:
            self._failure = error
            ready.set()
            return
        ready.set()
        try:
            loop.run_forever()
        finally:
            server.stop()
            loop.close()

    def _start_message(self) -> str:
        robot = self.solver.robot
        reach = max(0.2, float(np.linalg.norm(self._point)))
        return json.dumps(
            {
                "type": "start",
                "robot": robot.name,
                "task": self.task.name,
                "position": self.target_point.tolist(),
                "radius": 0.02 * max(1.0, reach),
            }
        )


def _is_numeric(value: Any) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def _meshcat_static() -> Path:
    import meshcat

    return Path(meshcat.__file__).parent / "viewer" / "dist"


class _PageHandler(tornado.web.RequestHandler):
    def initialize(self, session: LiveSession) -> None:
        self.session = session

    def get(self) -> None:
        self.set_header("Content-Type", "text/html; charset=utf-8")
        self.set_header("Cache-Control", "no-store")
        page = _PAGE.replace("{{TITLE}}", f"feedback-ik live: {self.session.solver.robot.name}")
        self.write(page.replace("{{TASK}}", self.session.task.name))


class _TargetSocket(tornado.websocket.WebSocketHandler):
    """The page's targets in, one JSON message ``{"type": "target", "position": [x, y, z]}`` each."""

    def initialize(self, session: LiveSession) -> None:
        self.session = session

    def open(self) -> None:
        self.write_message(self.session._start_message())

    def on_message(self, message: str | bytes) -> None:
        try:
            decoded = json.loads(message)
            if decoded.get("type") == "target":
                self.session.set_target_point(decoded.get("position"))
        except (ValueError, AttributeError, InvalidParameterError) as error:
            self.write_message(json.dumps({"type": "error", "message": str(error)[:200]}))


class _SceneRelay(tornado.websocket.WebSocketHandler):
    """The meshcat server's scene, relayed to the page (which meshcat's server, checking the
    origin, would refuse)."""

    def initialize(self, upstream: str) -> None:
        self.upstream_url = upstream
        self.upstream: Any = None
        self.relaying: asyncio.Future[None] | None = None

    async def open(self) -> None:
        from tornado.httpclient import HTTPRequest
        from tornado.websocket import websocket_connect

        origin = self.upstream_url.replace("ws://", "http://").rstrip("/")
        request = HTTPRequest(self.upstream_url, headers={"Origin": origin})
        self.upstream = await websocket_connect(request, max_message_size=256 << 20)
        self.relaying = asyncio.ensure_future(self._relay())

    async def _relay(self) -> None:
        while True:
            message = await self.upstream.read_message()
            if message is None:
                break
            try:
                await self.write_message(message, binary=isinstance(message, bytes))
            except tornado.websocket.WebSocketClosedError:
                break
        self.close()

    def on_message(self, message: str | bytes) -> None:
        if self.upstream is not None:
            self.upstream.write_message(message, binary=isinstance(message, bytes))

    def on_close(self) -> None:
        if self.upstream is not None:
            self.upstream.close()


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{{TITLE}}</title>
<style>
  body { margin: 0; }
  #pane { width: 100vw; height: 100vh; overflow: hidden; }
  #info { position: absolute; left: 8px; top: 8px; padding: 4px 8px; font: 13px sans-serif;
          color: #fff; background: rgba(0, 0, 0, 0.55); border-radius: 3px; }
</style>
</head>
<body>
<div id="pane"></div>
<div id="info">Drag the orange ball: the target of <b>{{TASK}}</b>.</div>
<script src="static/main.min.js"></script>
<script>
"use strict";
const viewer = new MeshCat.Viewer(document.getElementById("pane"));
viewer.connect(`ws://${location.host}/scene`);
const THREE = MeshCat.THREE;
const socket = new WebSocket(`ws://${location.host}/target`);
const plane = new THREE.Plane();
const hit = new THREE.Vector3();
let handle = null;
let dragging = false;
window.feedbackIK = { ready: false, sent: 0, errors: [] };

// The world frame (z up) is meshcat's /meshcat node, which its scene turns into three.js's
// frame (y up) and the viewer shifts to put the robot in the middle of the picture. The ball
// is drawn in it, and everything below is in it; the camera is in three.js's frame.
function world() {
  return viewer.scene_tree.find(["meshcat"]).object;
}
// The camera as it was drawn: its view matrix, inverted (the picture is what the user drags in).
function cameraToWorld() {
  world().updateMatrixWorld();
  return world().matrixWorld.clone().invert().multiply(viewer.camera.matrixWorldInverse.clone().invert());
}
function rayAt(event) {
  const rect = viewer.renderer.domElement.getBoundingClientRect();
  const ndc = new THREE.Vector3(((event.clientX - rect.left) / rect.width) * 2 - 1,
                                -((event.clientY - rect.top) / rect.height) * 2 + 1, 0.5);
  const toWorld = cameraToWorld();
  const origin = new THREE.Vector3().setFromMatrixPosition(toWorld);
  const through = ndc.applyMatrix4(viewer.camera.projectionMatrix.clone().invert()).applyMatrix4(toWorld);
  return new THREE.Ray(origin, through.sub(origin).normalize());
}
function send() {
  socket.send(JSON.stringify({ type: "target", position: handle.position.toArray() }));
  window.feedbackIK.sent += 1;
}
socket.onmessage = (event) => {
  const message = JSON.parse(event.data);
  if (message.type === "start") {
    handle = new THREE.Mesh(new THREE.SphereGeometry(message.radius, 24, 16),
                            new THREE.MeshLambertMaterial({ color: 0xff8800 }));
    handle.position.fromArray(message.position);
    world().add(handle);
    viewer.set_dirty();
    window.feedbackIK.ready = true;
  } else if (message.type === "error") {
    window.feedbackIK.errors.push(message.message);
  }
};
window.addEventListener("pointerdown", (event) => {
  if (handle === null) return;
  const ray = rayAt(event);
  if (ray.distanceToPoint(handle.position) > 1.5 * handle.geometry.parameters.radius) return;
  const forward = new THREE.Vector3().setFromMatrixColumn(cameraToWorld(), 2);
  plane.setFromNormalAndCoplanarPoint(forward, handle.position);
  dragging = true;
  viewer.controls.enabled = false;
  event.stopPropagation();
}, true);
window.addEventListener("pointermove", (event) => {
  if (!dragging) return;
  if (rayAt(event).intersectPlane(plane, hit) !== null) {
    handle.position.copy(hit);
    viewer.set_dirty();
    send();
  }
  event.stopPropagation();
}, true);
window.addEventListener("pointerup", (event) => {
  if (!dragging) return;
  dragging = false;
  viewer.controls.enabled = true;
  event.stopPropagation();
}, true);
// Where a world point [m] is on the page [px]: for a user's script, and the tests.
window.feedbackIK.screenOf = (point) => {
  const projected = new THREE.Vector3(...point).applyMatrix4(cameraToWorld().invert())
    .applyMatrix4(viewer.camera.projectionMatrix);
  const rect = viewer.renderer.domElement.getBoundingClientRect();
  return [rect.left + (projected.x + 1) / 2 * rect.width, rect.top + (1 - projected.y) / 2 * rect.height];
};
// The camera's right and up in the world frame: the directions a drag moves the ball in.
window.feedbackIK.cameraAxes = () =>
  [0, 1].map((k) => new THREE.Vector3().setFromMatrixColumn(cameraToWorld(), k).toArray());
window.feedbackIK.handle = () => (handle === null ? null : handle.position.toArray());
</script>
</body>
</html>
"""
