"""``feedback-ik precompile``: the numba stages compiled into numba's cache ahead of any run."""

from __future__ import annotations

import argparse
import time
from typing import Any

from ._common import strict_json


def add_parser(commands: Any) -> None:
    """Add ``feedback-ik precompile`` to the subparsers ``commands``."""
    precompile = commands.add_parser(
        "precompile",
        help="compile the numba stages into numba's cache now, so that no first run pays it",
        description=(
            "Run short workloads that reach every compiled stage (feedback_ik.precompile), in --jobs processes. "
            "Once done, every later process loads the stages from numba's cache."
        ),
    )
    precompile.add_argument("--jobs", type=int, default=2, help="processes to compile in (default 2)")
    precompile.add_argument("--json", action="store_true", help="print the seconds per workload as JSON")


def run(args: argparse.Namespace) -> int:
    """Compile every stage and print the seconds per workload (or JSON); returns the exit code."""
    from ..precompile import precompile  # the dispatch set PRECOMPILING: no first-compile notice

    start = time.perf_counter()
    seconds = precompile(args.jobs)
    if args.json:
        print(strict_json(seconds))
    else:
        for name, value in seconds.items():
            print(f"{name:14} {value:7.1f} s")
        print(f"compiled in {time.perf_counter() - start:.1f} s" if seconds else "numba is not installed")
    return 0
