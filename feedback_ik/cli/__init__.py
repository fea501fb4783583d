"""The ``feedback-ik`` command line.

One module a subcommand, each with ``add_parser(commands)`` (its flags) and ``run(args)`` (its
work and output, returning the exit code), listed in :data:`COMMANDS`; ``_common`` holds what
they share. :func:`main` parses, dispatches and turns errors into exit codes (:func:`run_command`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Sequence
from typing import Any, Protocol

from .._numba_cache import PRECOMPILING
from ._common import end_on_sigterm, run_command, show_warning, strict_json

__all__ = ["COMMANDS", "main", "parser", "run_command", "strict_json"]


class Command(Protocol):
    """The shape of a subcommand's module."""

    def add_parser(self, commands: Any) -> None: ...

    def run(self, args: argparse.Namespace) -> int: ...


#: The subcommands, by name, in the order ``feedback-ik --help`` lists them, and the module of
#: this package that holds each (imported when the parser is built, inside :func:`main`'s
#: handling of Ctrl-C: they load the numerical stack).
COMMANDS: dict[str, str] = {
    "track": "track",
    "live": "live",
    "solve": "solve",
    "inspect": "inspect",
    "bench": "moved",
    "robots": "robots",
    "reach": "reach",
    "place": "place",
    "precompile": "precompile",
}


def command(name: str) -> Command:
    """The module of subcommand ``name`` (:data:`COMMANDS`)."""
    module: Command = importlib.import_module(f"{__name__}.{COMMANDS[name]}")  # type: ignore[assignment]
    return module


def parser() -> argparse.ArgumentParser:
    """The command's parser: one subparser a name of :data:`COMMANDS`."""
    top = argparse.ArgumentParser(
        prog="feedback-ik",
        description="Inverse kinematics solved online as a feedback loop (Kara & Mary's PD + sliding mode).",
    )
    commands = top.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        command(name).add_parser(commands)
    return top


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``feedback-ik``; returns the exit code.

    Everything after the first line runs inside :func:`run_command`, the subcommands' imports
    too: Ctrl-C at any moment of a run, start-up included, is one line and exit code 130."""
    arguments = sys.argv[1:] if argv is None else list(argv)
    shown, warnings.showwarning = warnings.showwarning, show_warning
    try:
        return run_command("feedback-ik", lambda: _dispatch(arguments))
    finally:
        warnings.showwarning = shown


def _dispatch(arguments: list[str]) -> int:
    """Parse ``arguments`` and run the subcommand they name."""
    end_on_sigterm()
    if arguments[:1] == ["bench"]:  # its flags are the other command's: say where it went
        return command("bench").tell(arguments[1:])  # type: ignore[attr-defined, no-any-return]
    if arguments[:1] == ["precompile"]:  # it compiles on purpose: no first-compile notice, from the parser on
        os.environ[PRECOMPILING] = "1"
    args = parser().parse_args(arguments)
    return command(args.command).run(args)
