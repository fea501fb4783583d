"""``feedback-ik bench``: it only says where the benchmarks went, the ``feedback-ik-bench``
command of their own project (``bench/``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any


def add_parser(commands: Any) -> None:
    """Add ``feedback-ik bench`` to the subparsers ``commands``, for its line in ``--help``."""
    # The benchmarks are the feedback-ik-bench project (bench/): this only says so.
    commands.add_parser("bench", help="moved: the benchmarks are `feedback-ik-bench` (pip install -e ./bench)")


def tell(arguments: Sequence[str]) -> int:
    """Say on standard error where the benchmarks went, with the command to run instead.

    Args:
        arguments: the flags given after ``bench``, the other command's own.

    Returns:
        The exit code, 2.
    """
    print(
        "feedback-ik: error: the benchmarks moved to their own project: `pip install -e ./bench` in this "
        f"repository, then `{' '.join(['feedback-ik-bench', *arguments])}` (the same flags)",
        file=sys.stderr,
    )
    return 2


def run(args: argparse.Namespace) -> int:
    """Say where the benchmarks went; returns 2. (:func:`feedback_ik.cli.main` calls :func:`tell`
    before parsing, since the flags after ``bench`` are the other command's.)"""
    return tell([])
