"""Output files written atomically: to a temporary file beside the target, renamed over it
only once complete, so that a failed or interrupted write never leaves a broken or
half-written file in place of a good one."""

from __future__ import annotations

import contextlib
import os
import stat
import zipfile
from collections.abc import Callable
from pathlib import Path

from .checks import check_output_path
from .exceptions import InvalidParameterError

__all__ = ["MAX_INPUT_BYTES", "check_input_file", "write_atomically"]

#: The largest input file read (a waypoint or target table, a scene): 256 MiB, and for an
#: ``.npz`` the same bound on what its members hold once decompressed.
MAX_INPUT_BYTES = 256 * 2**20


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


def check_input_file(path: Path, what: str, limit: int = MAX_INPUT_BYTES) -> Path:
    """``path`` if it is a regular file of at most ``limit`` bytes (for an ``.npz``, its
    members decompressed too), read before anything is: a device (``/dev/zero``) or a FIFO
    would be read until memory runs out, or forever.

    Raises:
        InvalidParameterError: naming ``what``, the file and the size or kind found.
    """
    try:
        status = path.stat()
    except OSError as error:
        raise InvalidParameterError(f"cannot read {what} {str(path)!r}: {error.strerror or error}") from None
    if not stat.S_ISREG(status.st_mode):
        raise InvalidParameterError(f"{what} {str(path)!r} is not a regular file (a device, a pipe or a folder)")
    if status.st_size > limit:
        raise InvalidParameterError(
            f"{what} {str(path)!r} is {status.st_size / 2**20:.1f} MiB; at most {limit / 2**20:g} MiB is read"
        )
    if path.suffix.lower() == ".npz":
        try:
            with zipfile.ZipFile(path) as archive:
                unpacked = sum(member.file_size for member in archive.infolist())
        except (OSError, zipfile.BadZipFile) as error:
            raise InvalidParameterError(f"cannot read {what} {str(path)!r}: {error}") from None
        if unpacked > limit:
            raise InvalidParameterError(
                f"{what} {str(path)!r} holds {unpacked / 2**20:.1f} MiB once decompressed; at most "
                f"{limit / 2**20:g} MiB is read"
            )
    return path
