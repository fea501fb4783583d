"""What the native libraries say, as one line each.

Pinocchio parses URDFs with urdfdom, which reports a malformed element on the process's
standard error (file descriptor 2, out of Python's reach) and then goes on without it: a mass
of ``"abc"`` prints four lines and loads a link of zero mass. coal and assimp raise errors of
five to seven lines (source file, function, line, message, hint). This module captures the
first and condenses the second, so that the loader can raise one
:class:`~feedback_ik.exceptions.URDFError` of one line, naming urdfdom's own words.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

__all__ = ["NativeOutput", "captured_stderr", "one_line"]

_CAPTURE = threading.Lock()
# urdfdom's console_bridge lines: "Error:   <message>" then "         at line N in <file>".
_REPORT = re.compile(r"^(Error|Warning):\s+(.*?)\s*$")
_WHERE = re.compile(r"^\s+at line \d+ in \S+\s*$")
# coal's and hpp-fcl's exceptions: "From file: ...", "in function: ...", "at line: ...", "message: ...".
_FRAME_LINE = re.compile(r"^\s*(From file|in function|at line)\s*:")


@dataclass
class NativeOutput:
    """What native code wrote on standard error during a :func:`captured_stderr` block.

    Attributes:
        errors: urdfdom's ``Error:`` messages, in order, without their source lines.
        warnings: urdfdom's ``Warning:`` messages.
        other: Any other text, which is written back to standard error as it came.
    """

    errors: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    other: str = ""

    def parse(self, text: str) -> None:
        """Sort ``text`` into errors, warnings and the rest."""
        rest = []
        for line in text.splitlines(keepends=True):
            report = _REPORT.match(line)
            if report:
                (self.errors if report.group(1) == "Error" else self.warnings).append(report.group(2))
            elif not _WHERE.match(line):
                rest.append(line)
        self.other = "".join(rest)

    def error_text(self) -> str:
        """urdfdom's errors as one line: ``"a; b"``."""
        return "; ".join(dict.fromkeys(self.errors))


@contextmanager
def captured_stderr() -> Iterator[NativeOutput]:
    """Capture file descriptor 2 while the block runs, for the native libraries' reports.

    Text that is not urdfdom's is written back to standard error afterwards. Where the
    descriptor cannot be redirected (closed, or another thread is capturing it), the block
    runs uncaptured and the output stays empty.
    """
    output = NativeOutput()
    if not _CAPTURE.acquire(blocking=False):
        yield output
        return
    try:
        try:
            sys.stderr.flush()
            saved = os.dup(2)
        except (OSError, ValueError, AttributeError):
            yield output
            return
        with tempfile.TemporaryFile() as sink:
            os.dup2(sink.fileno(), 2)
            try:
                yield output
            finally:
                os.dup2(saved, 2)
                os.close(saved)
                sink.seek(0)
                output.parse(sink.read().decode("utf-8", errors="replace"))
        if output.other:
            sys.stderr.write(output.other)
            sys.stderr.flush()
    finally:
        _CAPTURE.release()


def one_line(error: BaseException) -> str:
    """A native library's error message on one line: coal's and hpp-fcl's source-file,
    function and line fields dropped, its ``message:`` and hint kept, lines joined by ``"; "``."""
    parts = []
    for line in str(error).splitlines():
        line = line.strip()
        if not line or _FRAME_LINE.match(line):
            continue
        parts.append(line.removeprefix("message:").strip())
    return "; ".join(parts) or type(error).__name__
