"""``feedback-ik precompile``: every workload runs, and a bad job count is refused by name."""

from __future__ import annotations

import pytest

from feedback_ik import _compiled
from feedback_ik.cli import main
from feedback_ik.precompile import WORKLOADS, precompile


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="numba (the fast extra) is not installed: nothing to compile")
def test_precompile_runs_every_workload() -> None:
    seconds = precompile(jobs=1)
    assert set(seconds) == set(WORKLOADS)
    assert all(value >= 0.0 for value in seconds.values())


def test_a_job_count_below_one_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["precompile", "--jobs", "0"]) == 2
    assert "jobs" in capsys.readouterr().err
