"""A real headless Chromium for the viewer tests: screenshots of a file or a live page.

Chromium runs in its own process group with a fresh profile and the flags this offline
machine needs; :func:`chromium` stops the whole group on exit, even when a test fails.
A live meshcat page receives its scene over a websocket after it loads, so it is driven
through the DevTools protocol: open, wait, then capture.
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import io
import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from PIL import Image

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--window-size=800,600",
]


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@contextlib.contextmanager
def chromium(*arguments: str) -> Iterator[subprocess.Popen[bytes]]:
    """Run Chromium with the offline flags and a fresh profile; kill its process group after."""
    assert CHROMIUM is not None, "chromium is not installed"
    profile = tempfile.mkdtemp(prefix="feedback-ik-chromium-")
    process = subprocess.Popen(
        [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *arguments],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        yield process
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=10)
        shutil.rmtree(profile, ignore_errors=True)


def screenshot_file(page: Path, budget_ms: int = 3000) -> np.ndarray:
    """Screenshot of a local HTML file, as an ``(H, W, 3)`` uint8 array."""
    with tempfile.TemporaryDirectory() as folder:
        output = Path(folder) / "shot.png"
        with chromium(
            f"--virtual-time-budget={budget_ms}", f"--screenshot={output}", page.resolve().as_uri()
        ) as process:
            process.wait(timeout=120)
        return np.array(Image.open(output).convert("RGB"))


def screenshot_live(url: str, wait_s: float = 4.0) -> np.ndarray:
    """Screenshot of a live page, through the DevTools protocol, after ``wait_s`` seconds."""
    from tornado.websocket import websocket_connect  # meshcat depends on tornado

    port = _free_port()
    with chromium(f"--remote-debugging-port={port}", url):
        deadline = time.monotonic() + 30.0
        targets: list[dict[str, str]] = []
        while time.monotonic() < deadline:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/json", timeout=2) as response:
                    targets = [t for t in json.load(response) if t.get("type") == "page"]
                if targets:
                    break
            except OSError:
                pass
            time.sleep(0.2)
        assert targets, "Chromium's DevTools endpoint did not list the page"

        async def capture() -> bytes:
            connection = await websocket_connect(targets[0]["webSocketDebuggerUrl"], max_message_size=64 << 20)
            await asyncio.sleep(wait_s)
            connection.write_message(
                json.dumps({"id": 1, "method": "Page.captureScreenshot", "params": {"format": "png"}})
            )
            while True:
                message = await asyncio.wait_for(connection.read_message(), timeout=30)
                assert message is not None, "DevTools closed the connection"
                reply = json.loads(message)
                if reply.get("id") == 1:
                    connection.close()
                    return base64.b64decode(reply["result"]["data"])

        png = asyncio.run(capture())
    return np.array(Image.open(io.BytesIO(png)).convert("RGB"))


def colour_mask(image: np.ndarray, rgb: tuple[int, int, int], tolerance: float = 0.22) -> np.ndarray:
    """Pixels whose colour is close to ``rgb`` in chromaticity, shading allowed.

    Lighting scales a surface's colour, so pixels are compared by their normalised colour
    (r, g, b) / (r + g + b), and must not be near-black.
    """
    pixels = image.astype(float)
    total = pixels.sum(axis=2, keepdims=True)
    reference = np.asarray(rgb, dtype=float)
    chroma = pixels / np.maximum(total, 1.0)
    distance = np.linalg.norm(chroma - reference / reference.sum(), axis=2)
    return (distance < tolerance * 0.5) & (total[..., 0] > 120)


class DevToolsPage:
    """A live page in Chromium, driven through the DevTools protocol: evaluate JavaScript and
    dispatch real mouse events (which Chromium turns into the pointer events a user's make).

    Use :func:`open_page`; every call waits for its reply."""

    def __init__(self, websocket_url: str) -> None:
        from tornado.websocket import websocket_connect  # meshcat depends on tornado

        self._loop = asyncio.new_event_loop()
        asyncio.set_event_loop(self._loop)  # tornado's client binds to the current loop

        async def connect():
            return await websocket_connect(websocket_url, max_message_size=64 << 20)

        self._connection = self._loop.run_until_complete(connect())
        self._next = 0

    def call(self, method: str, **params: object) -> dict:
        self._next += 1
        ident = self._next

        async def exchange() -> dict:
            self._connection.write_message(json.dumps({"id": ident, "method": method, "params": params}))
            while True:
                message = await asyncio.wait_for(self._connection.read_message(), timeout=60)
                assert message is not None, "DevTools closed the connection"
                reply = json.loads(message)
                if reply.get("id") == ident:
                    assert "error" not in reply, reply["error"]
                    return reply.get("result", {})

        return self._loop.run_until_complete(exchange())

    def evaluate(self, expression: str) -> object:
        """The value of a JavaScript expression in the page (JSON-serialisable values)."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        assert "exceptionDetails" not in result, result["exceptionDetails"]
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout_s: float = 120.0) -> object:
        """Poll ``expression`` until it is truthy; its value. Bounded generously: a loaded
        machine only makes it slower, never changes the outcome."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(0.1)
        raise AssertionError(f"the page never had {expression} within {timeout_s} s")

    def mouse(self, kind: str, x: float, y: float) -> None:
        """One mouse event (``mousePressed``, ``mouseMoved``, ``mouseReleased``) with the left button."""
        buttons = 0 if kind == "mouseReleased" else 1
        self.call("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left", buttons=buttons, clickCount=1)

    def drag(self, start: tuple[float, float], end: tuple[float, float], steps: int = 12) -> None:
        """Press at ``start``, move in ``steps`` steps to ``end`` and release there [px]."""
        self.mouse("mousePressed", *start)
        for k in range(1, steps + 1):
            f = k / steps
            self.mouse("mouseMoved", start[0] + f * (end[0] - start[0]), start[1] + f * (end[1] - start[1]))
        self.mouse("mouseReleased", *end)

    def close(self) -> None:
        self._connection.close()
        self._loop.close()
        asyncio.set_event_loop(None)


@contextlib.contextmanager
def open_page(url: str) -> Iterator[DevToolsPage]:
    """``url`` in a headless Chromium, as a :class:`DevToolsPage`; Chromium is stopped after."""
    port = _free_port()
    with chromium(f"--remote-debugging-port={port}", url):
        deadline = time.monotonic() + 60.0
        targets: list[dict[str, str]] = []
        while time.monotonic() < deadline and not targets:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/json", timeout=2) as response:
                    targets = [t for t in json.load(response) if t.get("type") == "page"]
            except OSError:
                time.sleep(0.2)
        assert targets, "Chromium's DevTools endpoint did not list the page"
        page = DevToolsPage(targets[0]["webSocketDebuggerUrl"])
        try:
            yield page
        finally:
            page.close()
