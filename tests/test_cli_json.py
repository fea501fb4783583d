"""The command line's JSON is strict (RFC 8259: ``null``, never ``NaN``), and a closed pipe
ends quietly."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from feedback_ik.cli import main, strict_json


def strict_loads(text: str):
    def refuse(constant: str):
        raise ValueError(f"not strict JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def test_undefined_numbers_are_null() -> None:
    import numpy as np

    text = strict_json(
        {"a": math.nan, "b": [math.inf, np.float64(-math.inf), np.int64(3)], "c": np.array([1.0, np.nan])}
    )
    assert strict_loads(text) == {"a": None, "b": [None, None, 3], "c": [1.0, None]}


@pytest.mark.parametrize(
    "argv",
    [
        ["track", "--duration", "0.2", "--json"],
        ["track", "--robot", "talos", "--duration", "0.1", "--json"],
        ["robots", "--json"],
        ["bench", "--step", "--repeats", "1", "--json"],
    ],
    ids=["track", "track-stack", "robots", "bench-step"],
)
def test_json_outputs_parse_strictly(argv, capsys) -> None:
    assert main(argv) == 0
    strict_loads(capsys.readouterr().out)


def test_a_closed_pipe_ends_quietly() -> None:
    process = subprocess.Popen(
        [sys.executable, "-m", "feedback_ik.cli", "robots", "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    process.stdout.close()  # the reader is gone before anything is written
    error = process.stderr.read().decode()
    assert process.wait() == 141
    assert error == ""
