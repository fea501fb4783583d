"""The command line's JSON is strict (RFC 8259: ``null``, never ``NaN``), and a closed pipe
ends quietly."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import jsonschema
import pytest

from feedback_ik import schemas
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
    ("argv", "schema"),
    [
        (["track", "--duration", "0.2", "--json"], schemas.TRACK),
        (["track", "--robot", "talos", "--duration", "0.1", "--json"], schemas.TRACK),
        (["track", "--robot", "ur5", "--duration", "0.1", "--json"], schemas.TRACK),
        (["solve", "--robot", "ur5", "--target", "0.4", "0.2", "0.4", "0", "0", "0", "1", "--json"], schemas.SOLVE),
        (["robots", "--json"], schemas.ROBOTS),
        (["inspect", "panda", "--json"], schemas.INSPECT),
    ],
    ids=["track", "track-stack", "track-pose", "solve", "robots", "inspect"],
)
def test_json_outputs_parse_strictly_and_follow_their_schema(argv, schema, capsys) -> None:
    code = main(argv)
    assert code in (0, 1)  # solve exits 1 when a target is not met; its JSON is still printed
    jsonschema.validate(strict_loads(capsys.readouterr().out), schema)


def test_the_bench_step_json_follows_its_schema(capsys) -> None:
    from feedback_ik_bench import schemas as bench_schemas
    from feedback_ik_bench.cli import main as bench_main

    assert bench_main(["--step", "--repeats", "1", "--json"]) == 0
    jsonschema.validate(strict_loads(capsys.readouterr().out), bench_schemas.BENCH_STEP)


def test_the_schemas_are_valid_json_schemas() -> None:
    from feedback_ik_bench.schemas import BENCH_STEP

    for schema in (schemas.TRACK, schemas.SOLVE, schemas.ROBOTS, schemas.INSPECT, BENCH_STEP):
        jsonschema.Draft202012Validator.check_schema(schema)


def test_a_closed_pipe_ends_quietly() -> None:
    process = subprocess.Popen(
        [sys.executable, "-m", "feedback_ik.cli", "robots", "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    process.stdout.close()  # the reader is gone before anything is written
    error = process.stderr.read().decode()
    assert process.wait() == 141
    assert error == ""
