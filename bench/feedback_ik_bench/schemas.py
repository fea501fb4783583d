"""JSON Schemas of ``feedback-ik-bench``'s ``--json`` outputs, which the tests validate."""

from __future__ import annotations

from typing import Any

_NUMBER = {"type": "number"}


BENCH_STEP: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "feedback-ik-bench --step --json",
    "type": "object",
    "required": [
        "robot",
        "trajectory",
        "steps",
        "compiled",
        "wall_us_per_step",
        "wall_ratio",
        "us_per_step",
        "us_per_bare_pair",
        "ratio",
        "repeats",
    ],
    "properties": {
        "robot": {"type": "string"},
        "trajectory": {"type": "string"},
        "steps": {"type": "integer"},
        "compiled": {"type": "boolean"},
        "wall_us_per_step": _NUMBER,
        "wall_ratio": _NUMBER,
        "us_per_step": _NUMBER,
        "us_per_bare_pair": _NUMBER,
        "ratio": _NUMBER,
        "repeats": {"type": "integer"},
    },
}
