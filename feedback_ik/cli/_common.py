"""What the subcommands of ``feedback-ik`` share: the robot flags, strict JSON, and the run
wrapper that turns errors, Ctrl-C, SIGTERM and a closed pipe into exit codes."""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..exceptions import FeedbackIKError

#: Image formats every matplotlib build writes.
IMAGE_SUFFIXES = (".png", ".svg", ".pdf", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff", ".webp")


def check_outputs(outputs: list[tuple[str, Any, str, tuple[str, ...]]]) -> None:
    """Check every output file a command will write, before its work starts (hours of a reach
    map are not lost to a bad ``--plot`` path): each a file name in a folder that exists and
    can be written, with an expected suffix, and no two the same file.

    Args:
        outputs: ``(flag, value, expected, suffixes)`` per output flag; a ``None`` (or empty)
            value is not given; ``suffixes`` (lower case) empty for any, ``expected`` names them
            (``"an image file name"``).

    Raises:
        FeedbackIKError: naming the flag, its value and what is wrong.
    """
    seen: dict[Path, str] = {}
    for flag, value, expected, suffixes in outputs:
        if not value:
            continue
        path = Path(value).expanduser().resolve()
        if path in seen:
            raise FeedbackIKError(f"{seen[path]} and {flag} both write {value}; give each output its own file")
        seen[path] = flag
        if path.is_dir():
            raise FeedbackIKError(f"{flag} {value} is a directory; expected a file name")
        if not path.parent.is_dir():
            raise FeedbackIKError(f"{flag} {value}: the folder {path.parent} does not exist")
        if suffixes and path.suffix.lower() not in suffixes:
            raise FeedbackIKError(f"{flag} {value}: expected {expected}")
        if path.exists() and not os.access(path, os.W_OK):
            raise FeedbackIKError(f"{flag} {value} cannot be written (permission denied)")
        try:  # a file made and removed in its folder: what the write will need (root passes access checks)
            with tempfile.TemporaryFile(dir=path.parent):
                pass
        except OSError as error:
            raise FeedbackIKError(f"{flag} {value} cannot be written: {error.strerror or error}") from None


def robot_command(commands: Any, name: str, help_text: str, description: str, default: str) -> argparse.ArgumentParser:
    """A subcommand that takes a robot: ``--robot`` (``default``) and :func:`robot_flags`.

    Args:
        commands: the parser's subparsers action.
        name: the subcommand's name.
        help_text: its line in ``feedback-ik --help``.
        description: its ``--help`` text.
        default: the stock robot it runs without ``--robot``.

    Returns:
        The subcommand's parser, for its own flags.
    """
    command = commands.add_parser(name, help=help_text, description=description)
    command.add_argument("--robot", default=default, help=f"a stock robot name or a .urdf path; default: {default}")
    robot_flags(command)
    return command


def robot_flags(command: argparse.ArgumentParser) -> None:
    """Add ``--frame``, ``--home`` and ``--no-mimic``, the flags of any command that loads a robot."""
    command.add_argument(
        "--frame", help="the end-effector frame; default: the descriptor's, or for a URDF the tip of its longest chain"
    )
    command.add_argument(
        "--home",
        metavar="Q1,Q2,...",
        help="the start configuration, nq numbers separated by commas; default: the descriptor's, or for a URDF "
        "a well-conditioned one within the limits",
    )
    mimic_flag(command)
    xacro_flag(command)


def xacro_flag(command: argparse.ArgumentParser) -> None:
    """Add ``--xacro-arg NAME:=VALUE``: a xacro file's arguments (repeatable)."""
    command.add_argument(
        "--xacro-arg",
        action="append",
        default=[],
        metavar="NAME:=VALUE",
        help="for a .xacro path: the value of one of its <xacro:arg> (repeat for more), as xacro NAME:=VALUE",
    )


def mimic_flag(command: argparse.ArgumentParser) -> None:
    """Add ``--no-mimic``: a URDF's mimic joints built as independent joints."""
    command.add_argument(
        "--no-mimic",
        action="store_true",
        help="for a URDF path: build its mimic joints as independent joints (needed only where a mimic joint sits "
        "above its own primary in the tree); default: mimic joints follow their primary",
    )


def plain(value: Any) -> Any:
    """``value`` with NaN and infinities as ``None`` and NumPy scalars and arrays as Python values."""
    import numpy as np  # here: the command line answers Ctrl-C before the numerical stack loads

    if isinstance(value, dict):
        return {str(key): plain(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [plain(item) for item in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        return plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def strict_json(value: Any) -> str:
    """Strict JSON (RFC 8259): an undefined number is ``null``, never ``NaN`` or ``Infinity``."""
    return json.dumps(plain(value), allow_nan=False)


def run_command(program: str, command: Callable[[], int | None]) -> int:
    """Run a command line's work and return its exit code, errors told as the command's own.

    A :class:`~feedback_ik.exceptions.FeedbackIKError` is one line ``<program>: error: ...`` on
    standard error and exit code 2, Ctrl-C is ``<program>: interrupted`` and 130, and a reader
    that closed the pipe ends the run quietly with 141, the shells' code for SIGPIPE.

    Args:
        program: the command's name, which starts its messages (``feedback-ik``).
        command: the work; it prints its output and returns its exit code (``None`` for 0).

    Returns:
        The exit code.
    """
    try:
        code = command()
        sys.stdout.flush()  # here, so that a closed pipe is met inside the handlers below
    except FeedbackIKError as error:
        print(f"{program}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{program}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader closed the pipe (``feedback-ik robots --json | head``): stop quietly,
        # with the shells' code for SIGPIPE, and keep Python from flushing into it again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    return code or 0


def _terminated(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


def end_on_sigterm() -> None:
    """End on SIGTERM as on Ctrl-C: by an exception, so that the viewer's server is stopped
    on the way out (in the main thread only; elsewhere Python cannot install handlers)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminated)


def show_warning(
    message: Warning | str, category: type[Warning], filename: str, lineno: int, file: Any = None, line: Any = None
) -> None:
    """A warning on the command line: one line, ``feedback-ik: warning: ...``."""
    print(f"feedback-ik: warning: {message}", file=sys.stderr)
