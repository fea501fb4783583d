"""The exception family of feedback-ik.

Every error the toolkit raises on purpose derives from :class:`FeedbackIKError`, so a caller
can catch the whole family in one ``except`` clause. Messages name what is wrong, the value
that was given and what was expected. Errors that come from Pinocchio or from an XML parser
are caught at the boundary and re-raised as one of these, never raw.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class FeedbackIKError(Exception):
    """Base class of every error raised by feedback-ik."""


class URDFError(FeedbackIKError):
    """A URDF could not be read or describes an invalid kinematic tree."""


class RobotNotFoundError(FeedbackIKError, KeyError):
    """No robot descriptor has the requested name."""

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0]) if self.args else ""


class FrameNotFoundError(FeedbackIKError, KeyError):
    """The model has no frame of the requested name."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class InvalidParameterError(FeedbackIKError, ValueError):
    """A parameter has the wrong value: non-positive, non-finite, out of range."""


class ShapeMismatchError(InvalidParameterError):
    """An array has a shape that does not match the robot, task or trajectory."""


class MemoryBudgetError(InvalidParameterError, MemoryError):
    """A model or a run would need more memory than its budget (see :mod:`feedback_ik.memory`);
    refused before anything is allocated."""


class JointLimitError(FeedbackIKError, ValueError):
    """A configuration lies outside the model's joint position limits."""


class NonFiniteStateError(FeedbackIKError, FloatingPointError):
    """A run produced a non-finite value; it is stopped rather than returning NaN."""


class SolverError(FeedbackIKError, RuntimeError):
    """An internal solve did not meet its tolerance."""


class FeedbackIKWarning(UserWarning):
    """Something usable but incomplete, such as a URDF whose mesh files are missing."""


def unknown_name_message(kind: str, name: str, known: Iterable[str]) -> str:
    """Build the message for an unknown name, with close matches and the full list.

    Args:
        kind: What was looked up, for example ``"frame"`` or ``"robot"``.
        name: The name that was asked for.
        known: The names that exist.

    Returns:
        A one-paragraph message such as ``unknown frame 'tol'; did you mean 'tool'?
        Known frames: ...``.
    """
    names = sorted(set(known))
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.6)
    hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else "."
    return f"unknown {kind} {name!r}{hint} Known {kind}s: {', '.join(names)}"
