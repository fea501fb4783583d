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
