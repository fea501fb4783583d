"""Output files written atomically: to a temporary file beside the target, renamed over it
only once complete, so that a failed or interrupted write never leaves a broken or
half-written file in place of a good one."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable
from pathlib import Path

from .checks import check_output_path
from .exceptions import InvalidParameterError

__all__ = ["write_atomically"]


def write_atomically(path: str | Path, write: Callable[[Path], None], what: str = "file") -> Path:
    """Write a file through ``write(temporary_path)``, then rename it over ``path``.

    The temporary file sits in the target's folder (so the rename is atomic on one file
    system) and keeps the target's suffix (so writers that read the format from it, such as
    matplotlib's ``savefig``, write the same format).

    Args:
        path: The target.
        write: Writes the complete file to the path it is given.
        what: What is written, for the message (``"run"``, ``"HTML page"``...).

    Returns:
        The target path.

    Raises:
        InvalidParameterError: if the file cannot be written (the system's reason is given);
            the target is left as it was.
    """
    path = check_output_path(path, f"the {what}'s path")
    partial = path.with_name(f".{path.stem}.{os.getpid()}.partial{path.suffix}")
    try:
        write(partial)
        os.replace(partial, path)
    except OSError as error:
        _remove(partial)
        raise InvalidParameterError(f"cannot write the {what} to {path}: {error.strerror or error}") from error
    except BaseException:
        _remove(partial)
        raise
    return path


def _remove(partial: Path) -> None:
    """Remove a temporary file, if it was made (a name too long never was)."""
    with contextlib.suppress(OSError):
        partial.unlink(missing_ok=True)
