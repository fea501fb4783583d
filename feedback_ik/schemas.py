"""JSON Schemas (draft 2020-12) of the command line's ``--json`` outputs.

Every output is strict JSON (RFC 8259): an undefined number is ``null``, never ``NaN``.
``tests/test_cli_json.py`` validates each command's output against its schema here.

* :data:`TRACK`: ``feedback-ik track --json``, one run's summary
  (:meth:`~feedback_ik.results.TrackingResult.summary`); the SCARA's paper run adds
  ``reachable_variant`` (the same summary) and ``paper_table_2``, a stack run adds ``tasks``
  and ``priorities``, an output flag adds ``saved``, ``html`` or ``plot``.
* :data:`SOLVE`: ``feedback-ik solve --json``, one solution per target.
* :data:`ROBOTS`: ``feedback-ik robots --json``, the stock robots.
* :data:`INSPECT`: ``feedback-ik inspect --json``, a robot's joints and frames.
"""

from __future__ import annotations

from typing import Any

__all__ = ["INSPECT", "ROBOTS", "SOLVE", "TRACK"]

_NUMBER = {"type": "number"}
_MAYBE_NUMBER = {"type": ["number", "null"]}
_PER_AXIS = {"type": "object", "additionalProperties": _MAYBE_NUMBER}
_INTERVALS = {
    "type": ["array", "null"],
    "items": {"type": "array", "items": _NUMBER, "minItems": 2, "maxItems": 2},
}

_RUN: dict[str, Any] = {
    "type": "object",
    "required": [
        "robot",
        "trajectory",
        "task",
        "law",
        "map",
        "dt",
        "steps",
        "log_every",
        "axes",
        "iae",
        "rms",
        "max",
        "out_of_reach",
        "reach_lower_bound",
        "reach_model",
        "position_iae",
        "us_per_step",
        "wall_us_per_step",
    ],
    "properties": {
        "robot": {"type": "string"},
        "trajectory": {"type": "string"},
        "task": {"type": "string"},
        "law": {"type": "string"},
        "map": {"type": "string"},
        "dt": {"type": "number", "exclusiveMinimum": 0},
        "steps": {"type": "integer", "minimum": 2},
        "log_every": {"type": "integer", "minimum": 1},
        "axes": {"type": "array", "items": {"type": "string"}},
        "iae": _PER_AXIS,
        "rms": _PER_AXIS,
        "max": _PER_AXIS,
        "out_of_reach": _INTERVALS,
        "reach_lower_bound": _MAYBE_NUMBER,
        "reach_model": {"type": "string"},
        "max_projected_error": _MAYBE_NUMBER,
        "position_iae": _PER_AXIS,
        "orientation_iae": {"type": ["object", "null"], "additionalProperties": _MAYBE_NUMBER},
        "us_per_step": _NUMBER,
        "wall_us_per_step": _MAYBE_NUMBER,
        "solver_iterations_per_step": _NUMBER,
        "tasks": {
            "type": ["object", "null"],
            "additionalProperties": {
                "type": "object",
                "required": ["residual", "max", "out_of_reach_seconds"],
                "properties": {"residual": _NUMBER, "max": _MAYBE_NUMBER, "out_of_reach_seconds": _NUMBER},
            },
        },
        "priorities": {"type": "object", "additionalProperties": {"type": "integer"}},
        "saved": {"type": "string"},
        "html": {"type": "object", "properties": {"file": {"type": "string"}, "bytes": {"type": "integer"}}},
        "plot": {"type": "string"},
        "frame": {"type": "string"},
        "min_distance": _MAYBE_NUMBER,
        "safety_distance": _NUMBER,
    },
}

TRACK: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "feedback-ik track --json",
    **_RUN,
    "properties": {
        **_RUN["properties"],
        "reachable_variant": _RUN,
        "paper_table_2": {"type": "object"},
    },
}

SOLVE: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "feedback-ik solve --json",
    "type": "object",
    "required": ["robot", "frame", "tolerance", "solutions"],
    "properties": {
        "robot": {"type": "string"},
        "frame": {"type": "string"},
        "tolerance": _NUMBER,
        "solutions": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "required": ["target", "q", "error", "success", "iterations", "seeds", "seconds"],
                "properties": {
                    "target": {"type": "array", "items": _NUMBER, "minItems": 7, "maxItems": 7},
                    "q": {"type": "array", "items": _NUMBER},
                    "error": _NUMBER,
                    "success": {"type": "boolean"},
                    "iterations": {"type": "integer"},
                    "seeds": {"type": "integer"},
                    "seconds": _NUMBER,
                },
            },
        },
    },
}

ROBOTS: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "feedback-ik robots --json",
    "type": "array",
    "items": {
        "type": "object",
        "required": ["name", "dof", "end_effector", "task", "description"],
        "properties": {
            "name": {"type": "string"},
            "dof": {"type": "integer", "minimum": 1},
            "end_effector": {"type": "string"},
            "task": {"type": "string"},
            "description": {"type": "string"},
        },
    },
}

INSPECT: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "feedback-ik inspect --json",
    "type": "object",
    "required": [
        "robot",
        "nq",
        "nv",
        "floating_base",
        "joints",
        "frames",
        "end_effector",
        "home",
        "feet",
        "starter_stack",
    ],
    "properties": {
        "robot": {"type": "string"},
        "nq": {"type": "integer"},
        "nv": {"type": "integer"},
        "floating_base": {"type": ["string", "null"]},
        "joints": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["name", "type"],
                "properties": {
                    "name": {"type": "string"},
                    "type": {"type": "string"},
                    "lower": _NUMBER,
                    "upper": _NUMBER,
                    "velocity": _NUMBER,
                },
            },
        },
        "frames": {"type": "array", "items": {"type": "string"}},
        "end_effector": {"type": "string"},
        "home": {"type": "array", "items": _NUMBER},
        "feet": {"type": "array", "items": {"type": "string"}},
        "starter_stack": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["kind", "priority"],
                "properties": {
                    "kind": {"type": "string"},
                    "frame": {"type": "string"},
                    "priority": {"type": "integer"},
                },
            },
        },
    },
}
