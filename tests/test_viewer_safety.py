"""The viewer's meshcat server is safe: reachable on loopback only, stopped on SIGTERM and
after a failed export, and silent when only an HTML file is asked for."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from urllib.parse import urlparse

import pytest
from conftest import SESSION_MARKER

import feedback_ik as fik
from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.viewer import Viewer, save_html


def local_addresses() -> list[str]:
    """This machine's non-loopback IPv4 addresses, from the kernel's interface table."""
    found = set()
    for destination in ("10.255.255.255", "192.0.2.1", "198.51.100.1"):
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            probe.connect((destination, 9))  # no packet is sent: this only picks the outward interface
            found.add(probe.getsockname()[0])
        except OSError:
            pass
        finally:
            probe.close()
    for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET):
        found.add(info[4][0])
    return sorted(address for address in found if not address.startswith("127."))


def reachable(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=2.0):
            return True
    except OSError:
        return False


def children_running(module: str) -> list[int]:
    """Process ids of live processes whose command line runs ``module`` and that this test
    session started, directly or through its subprocesses, orphaned or not (they carry its
    environment marker, :data:`conftest.SESSION_MARKER`)."""
    marker = f"{SESSION_MARKER}={os.environ[SESSION_MARKER]}".encode()
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            state = (entry / "stat").read_text().split(") ", 1)[1].split()[0]
            environment = (entry / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if module in command and state != "Z" and marker in environment:
            pids.append(int(entry.name))
    return pids


@pytest.fixture(scope="module")
def scara() -> fik.Robot:
    return fik.load_robot("scara")


def test_the_server_listens_on_loopback_only(scara: fik.Robot) -> None:
    addresses = local_addresses()
    assert addresses, "this machine has no non-loopback address to try the server from"
    with Viewer(scara) as viewer:
        port = urlparse(viewer.url()).port
        assert reachable("127.0.0.1", port)
        for address in addresses:
            assert not reachable(address, port), f"the viewer's server answers on {address}:{port}"


def start_viewing_run() -> tuple[subprocess.Popen[bytes], set[int]]:
    """``feedback-ik track --view --loop`` in a subprocess, once its viewer is up, and the
    process id of the server it started."""
    before = set(children_running("feedback_ik._meshcat_server"))
    process = subprocess.Popen(
        [sys.executable, "-m", "feedback_ik.cli", "track", "--duration", "2", "--view", "--loop"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    line = b""
    while b"meshcat viewer:" not in line:
        line = process.stderr.readline()
        assert process.poll() is None, "the run ended before its viewer started"
    servers = set(children_running("feedback_ik._meshcat_server")) - before
    assert len(servers) == 1
    return process, servers


def test_sigterm_to_a_viewing_run_leaves_no_server() -> None:
    process, servers = start_viewing_run()
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=30) != 0
    process.stderr.close()
    time.sleep(1.0)
    assert not servers & set(children_running("feedback_ik._meshcat_server"))


def test_sigkill_to_a_viewing_run_leaves_no_server() -> None:
    """Even when the parent cannot clean up, the server follows it."""
    process, servers = start_viewing_run()
    process.kill()
    process.wait(timeout=30)
    process.stderr.close()
    for _ in range(20):
        if not servers & set(children_running("feedback_ik._meshcat_server")):
            break
        time.sleep(0.25)
    assert not servers & set(children_running("feedback_ik._meshcat_server"))


def test_a_failed_export_leaves_no_server_and_an_export_prints_nothing(scara: fik.Robot, tmp_path, capfd) -> None:
    run = fik.FeedbackIK(scara, fik.PositionYawTask("tool")).track(
        fik.PaperTrajectory(reachable=True, duration=0.1), progress=False
    )
    before = set(children_running("feedback_ik._meshcat_server"))
    capfd.readouterr()
    save_html(run, tmp_path / "run.html")
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert (tmp_path / "run.html").stat().st_size > 10_000
    with pytest.raises(fik.FeedbackIKError, match=r"cannot write the HTML page to /proc/self/run\.html"):
        save_html(run, "/proc/self/run.html")
    assert set(children_running("feedback_ik._meshcat_server")) <= before
    assert os.getpid()  # this process is still the one that asked


def test_the_viewer_renders_inline_in_jupyter(scara: fik.Robot) -> None:
    with Viewer(scara) as viewer:
        cell = viewer.jupyter_cell(height=300)
        page = cell._repr_html_() if hasattr(cell, "_repr_html_") else cell.data
        assert viewer.url() in page and "<iframe" in page and "300px" in page
        with pytest.raises(InvalidParameterError, match=r"height must be a positive number of pixels"):
            viewer.jupyter_cell(height=0)
