"""Seeing a run: meshcat playback in a real headless Chromium, HTML export, plots, progress."""

from __future__ import annotations

import io
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from browser import CHROMIUM, colour_mask, screenshot_file, screenshot_live

import feedback_ik as fik
from feedback_ik.cli import main
from feedback_ik.exceptions import ShapeMismatchError
from feedback_ik.plots import plot_result
from feedback_ik.progress import ProgressBar
from feedback_ik.results import TrackingResult
from feedback_ik.viewer import Viewer, save_html

LINK1_ORANGE = (242, 115, 25)  # urdf/scara.urdf, material link_orange
QUILL_GREEN = (51, 178, 77)  # urdf/scara.urdf, material quill_green

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("CI"),
    reason="Debian's chromium is not installed (.ci/run installs it; CI never skips this)",
)


@pytest.fixture(scope="module")
def scara_run(scara: fik.Robot) -> TrackingResult:
    return fik.FeedbackIK(scara, fik.PositionYawTask("tool")).track(fik.PaperTrajectory(reachable=True, duration=2.0))


def assert_scara_visible(image: np.ndarray) -> None:
    """The canvas is not blank, and the SCARA's orange link and green quill are on it,
    in the middle of the picture (the camera frames the robot), not in the sky above it."""
    height, width, _ = image.shape
    assert image.std() > 20.0, "blank canvas"
    for colour, minimum in ((LINK1_ORANGE, 200), (QUILL_GREEN, 200)):
        mask = colour_mask(image, colour)
        assert mask.sum() >= minimum, f"{mask.sum()} pixels of {colour}"
        ys, xs = np.nonzero(mask)
        assert 0.2 * width < xs.mean() < 0.8 * width
        assert 0.2 * height < ys.mean() < 0.8 * height
        assert not mask[: height // 10].any(), f"{colour} in the sky"


@needs_chromium
def test_exported_html_shows_the_robot_in_chromium(scara_run: TrackingResult, tmp_path: Path) -> None:
    page = save_html(scara_run, tmp_path / "scara.html")
    html = page.read_text(encoding="utf-8")
    # Self-contained: no script or stylesheet is fetched from anywhere.
    assert not re.search(r"<script[^>]+src=", html)
    assert not re.search(r"<link[^>]+href=\"?https?:", html)
    assert_scara_visible(screenshot_file(page))


@needs_chromium
def test_live_server_page_shows_the_robot_in_chromium(scara: fik.Robot, scara_run: TrackingResult) -> None:
    viewer = Viewer(scara)
    try:
        viewer.show_result(scara_run)
        url = viewer.url()
        assert url.startswith("http://127.0.0.1:")
        assert_scara_visible(screenshot_live(url))
    finally:
        viewer.close()
    assert viewer.server_process.poll() is not None


def test_viewer_close_stops_its_server(scara: fik.Robot) -> None:
    with Viewer(scara) as viewer:
        process = viewer.server_process
        assert process.poll() is None
    assert process.poll() is not None


def test_play_runs_in_real_time(scara: fik.Robot, scara_run: TrackingResult) -> None:
    """Playback at 10x speed of a 2 s run lasts about 0.2 s of wall time."""
    import time

    with Viewer(scara) as viewer:
        start = time.perf_counter()
        viewer.play(scara_run, speed=10.0)
        assert time.perf_counter() - start >= 0.19


def test_viewer_rejects_a_result_of_another_robot(ur5: fik.Robot, scara_run: TrackingResult) -> None:
    with Viewer(ur5) as viewer, pytest.raises(ShapeMismatchError, match="nq = 6"):
        viewer.show_result(scara_run)


def test_plot_draws_the_three_figures(scara_run: TrackingResult, tmp_path: Path) -> None:
    from PIL import Image

    path = plot_result(scara_run, tmp_path / "figures.png")
    image = np.array(Image.open(path).convert("RGB"))
    assert image.shape[1] > 2 * image.shape[0]  # three panels side by side
    assert image.std() > 10.0


def test_cli_writes_html_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    html, plot = tmp_path / "run.html", tmp_path / "run.png"
    code = main(
        [
            "track",
            "--trajectory",
            "paper-reachable",
            "--duration",
            "1",
            "--html",
            str(html),
            "--plot",
            str(plot),
            "--json",
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["html"]["bytes"] == html.stat().st_size > 100_000
    assert plot.stat().st_size > 10_000


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_draws_on_a_terminal_only() -> None:
    terminal, pipe = _Terminal(), io.StringIO()
    for stream in (terminal, pipe):
        bar = ProgressBar(100, stream=stream, delay=0.0)
        bar.update(50)
        bar.close()
    assert "50.0 %" in terminal.getvalue() and terminal.getvalue().endswith("\n")
    assert pipe.getvalue() == ""


def test_progress_bar_waits_for_its_delay() -> None:
    terminal = _Terminal()
    bar = ProgressBar(100, stream=terminal, delay=60.0)
    bar.update(50)
    bar.close()
    assert terminal.getvalue() == ""


def test_track_drives_a_progress_bar(scara: fik.Robot) -> None:
    terminal = _Terminal()
    bar = ProgressBar(10_000, stream=terminal, delay=0.0)
    fik.FeedbackIK(scara, fik.PositionYawTask("tool")).track(fik.PaperTrajectory(reachable=True), progress=bar)
    assert "100.0 %" in terminal.getvalue()
