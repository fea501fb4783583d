"""Argument checks for the public entry points: a value of the wrong type, size or range is
refused with the project's errors, naming the argument, the value and what was expected,
before it reaches NumPy, Pinocchio or numba (whose own messages name none of these).

Numbers the user gives (lengths [m], angles [rad], times [s], gains) must be real, finite and
at most :data:`LARGEST` in magnitude: squares and products of two such numbers stay far from
overflow, and no robot, trajectory or gain needs more.
"""

from __future__ import annotations

import numbers
import os
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .exceptions import InvalidParameterError, ShapeMismatchError

__all__ = [
    "LARGEST",
    "RIGID_TOLERANCE",
    "check_flag",
    "check_generator",
    "check_instance",
    "check_integer",
    "check_output_path",
    "check_pose",
    "check_pose_array",
    "check_real",
    "check_rotation",
    "check_text",
    "check_translation",
    "float_array",
    "real_array",
    "rigid_motion_error",
    "rotation_entries_error",
]

#: The largest magnitude accepted for a number the user gives (a length [m], a time [s], a gain).
LARGEST = 1e12


def _shown(value: Any) -> str:
    """``value``'s repr on one line of at most 80 characters (an array's rows joined)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 80 else text[:77] + "..."


def check_real(
    value: Any,
    name: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    largest: float = LARGEST,
    expected: str | None = None,
) -> float:
    """A real number (Python or NumPy, not a boolean), finite and at most ``largest`` in size.

    Args:
        value: The value.
        name: The argument, for messages.
        positive: Whether it must be > 0.
        nonnegative: Whether it must be >= 0.
        largest: The largest magnitude accepted.
        expected: What the message says is expected, instead of the default.

    Raises:
        InvalidParameterError: naming ``name``, the value and what was expected.
    """
    if (
        type(value) is float
        and abs(value) <= largest
        and (value > 0.0 if positive else value >= 0.0 or not nonnegative)
    ):
        return value  # the common case, checked without the general conversions below (NaN fails <=)
    condition = " and > 0" if positive else " and >= 0" if nonnegative else ""
    wanted = expected or f"finite{condition}"
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise InvalidParameterError(f"{name} must be {expected or f'a real number, {wanted}'}, got {_shown(value)}")
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the doubles
        number = float("inf")
    if not np.isfinite(number) or (positive and not number > 0.0) or (nonnegative and not number >= 0.0):
        raise InvalidParameterError(f"{name} must be {wanted}, got {value!r}")
    if abs(number) > largest:
        raise InvalidParameterError(f"{name} must be at most {largest:g} in size, got {value!r}")
    return number


def check_integer(value: Any, name: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """An integer (Python or NumPy, not a boolean) within ``[minimum, maximum]``.

    Raises:
        InvalidParameterError: naming ``name``, the value and the range.
    """
    if type(value) is int and (minimum is None or value >= minimum) and (maximum is None or value <= maximum):
        return value  # the common case, without the general conversions below
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise InvalidParameterError(f"{name} must be an integer, got {_shown(value)}")
    number = int(value)
    if (minimum is not None and number < minimum) or (maximum is not None and number > maximum):
        bounds = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise InvalidParameterError(f"{name} must be an integer {bounds}, got {number}")
    return number


def check_flag(value: Any, name: str) -> bool:
    """``True`` or ``False`` (a NumPy boolean too).

    Raises:
        InvalidParameterError: for anything else, such as an array or a string.
    """
    if not isinstance(value, bool | np.bool_):
        raise InvalidParameterError(f"{name} must be True or False, got {_shown(value)}")
    return bool(value)


def check_text(value: Any, name: str) -> str:
    """A string.

    Raises:
        InvalidParameterError: for anything else.
    """
    if not isinstance(value, str):
        raise InvalidParameterError(f"{name} must be a string, got {_shown(value)}")
    return value


def check_instance(value: Any, kind: type | tuple[type, ...], name: str) -> Any:
    """An instance of ``kind``; a class given instead of an instance gets a hint.

    Raises:
        InvalidParameterError: naming what was expected and what was given.
    """
    if isinstance(value, kind):
        return value
    kinds = kind if isinstance(kind, tuple) else (kind,)
    expected = " or ".join(k.__name__ for k in kinds)
    if isinstance(value, type):
        raise InvalidParameterError(
            f"{name} must be a {expected} instance, got the class {value.__name__}; call it: {value.__name__}()"
        )
    raise InvalidParameterError(f"{name} must be a {expected}, got {type(value).__name__} {_shown(value)}")


def check_generator(value: Any, name: str = "rng") -> np.random.Generator | None:
    """``None`` or a NumPy ``Generator`` (such as ``np.random.default_rng(0)``).

    Raises:
        InvalidParameterError: for anything else (an integer seed too: make a generator).
    """
    if value is None or isinstance(value, np.random.Generator):
        return value
    raise InvalidParameterError(
        f"{name} must be a numpy Generator such as np.random.default_rng(0), or None; got {_shown(value)}"
    )


#: Vectors up to this size are checked in Python by :func:`real_array` (configurations, poses).
_SMALL = 64


def real_array(
    value: Any,
    name: str,
    *,
    shape: tuple[int, ...] | None = None,
    ndim: int | None = None,
    largest: float = LARGEST,
    finite: bool = True,
) -> NDArray[np.float64]:
    """An array of real, finite numbers of at most ``largest`` in size, as float64.

    Args:
        value: Anything array-like: a list, a tuple, a NumPy array of a real dtype.
        name: The argument, for messages.
        shape: The shape it must have, if any.
        ndim: The number of dimensions it must have, if any.
        largest: The largest magnitude accepted.
        finite: Whether NaN and infinities are refused here (``False`` leaves them to the
            caller, which can name the sample and time).

    Raises:
        InvalidParameterError: for text, objects, complex or non-finite values, or values
            too large.
        ShapeMismatchError: for a ragged nesting or the wrong shape.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.ndim == 1 and value.size <= _SMALL:
        # A short float vector, checked entry by entry in Python: the same checks, fewer numpy calls.
        entries = value.tolist()
        fits = (shape is None or value.shape == shape) and (ndim is None or ndim == 1)
        if fits and all(abs(entry) <= largest for entry in entries):  # finite and small enough (NaN fails <=)
            return value.copy()
    if isinstance(value, str | bytes | dict | set) or value is None:
        raise InvalidParameterError(f"{name} must be an array of numbers, got {_shown(value)}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as error:
        raise ShapeMismatchError(f"{name} is not a rectangular array of numbers: {_shown(value)} ({error})") from None
    if raw.dtype.kind not in "iuf":
        kind = {"c": "complex", "b": "boolean"}.get(raw.dtype.kind, "non-numeric")
        raise InvalidParameterError(f"{name} must hold real numbers, got {kind} values: {_shown(value)}")
    array = np.array(raw, dtype=float)
    if shape is not None and array.shape != shape:
        raise ShapeMismatchError(f"{name} has shape {array.shape}, expected {shape}")
    if ndim is not None and array.ndim != ndim:
        raise ShapeMismatchError(f"{name} has {array.ndim} dimensions (shape {array.shape}), expected {ndim}")
    valid = np.isfinite(array)
    if finite and not valid.all():
        first = tuple(int(i) for i in np.argwhere(~valid)[0])
        where = f" at index {first[0] if len(first) == 1 else list(first)}" if first else ""
        raise InvalidParameterError(
            f"{name} has non-finite values: {array[first] if first else array.item()}{where} "
            f"({int((~valid).sum())} of {array.size})"
        )
    magnitudes = np.abs(array[valid])
    if magnitudes.size and float(magnitudes.max()) > largest:
        raise InvalidParameterError(
            f"{name} has a value of {float(magnitudes.max()):.3g}, larger than the {largest:g} accepted"
        )
    return array


def float_array(value: Any, what: str, expected: str) -> NDArray[np.float64]:
    """``value`` as a float64 array, unchecked for finiteness or shape, or a clear error for
    complex values (which a float conversion would truncate) and for what cannot convert.

    Raises:
        InvalidParameterError: for complex values.
        ShapeMismatchError: for text, objects or ragged nestings: "{what} must be {expected}".
    """
    if np.iscomplexobj(value):
        raise InvalidParameterError(f"{what} has complex values: {_shown(value)}")
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeMismatchError(f"{what} must be {expected}, got {_shown(value)}") from None


def check_output_path(value: Any, name: str = "path") -> Path:
    """A file path for output: a string or ``os.PathLike`` (not bytes), without a NUL byte.

    Raises:
        InvalidParameterError: for anything else.
    """
    if isinstance(value, bytes) or not isinstance(value, str | os.PathLike):
        raise InvalidParameterError(f"{name} must be a file path (a str or pathlib.Path), got {_shown(value)}")
    text = os.fspath(value)
    if not isinstance(text, str) or "\x00" in text or not text:
        raise InvalidParameterError(f"{name} must be a file path without NUL bytes, got {_shown(value)}")
    return Path(text)


#: How far a rotation may be from orthonormal with det +1 (``|R^T R - I|`` and ``|det R - 1|``,
#: largest entry) and still count as one: round-off of a few products of rotations is 1e-15.
RIGID_TOLERANCE = 1e-9


def rotation_entries_error(
    a: float, b: float, c: float, d: float, e: float, f: float, g: float, h: float, i: float
) -> tuple[float, float]:
    """``(max |R^T R - I|, |det R - 1|)`` of the rotation ``[[a, b, c], [d, e, f], [g, h, i]]``
    in plain arithmetic on its entries (also compiled, as is, by
    :mod:`feedback_ik._compiled_checks`, so that both compute the same sums)."""
    gram = max(
        abs(a * a + d * d + g * g - 1.0),
        abs(b * b + e * e + h * h - 1.0),
        abs(c * c + f * f + i * i - 1.0),
        abs(a * b + d * e + g * h),
        abs(a * c + d * f + g * i),
        abs(b * c + e * f + h * i),
    )
    determinant = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return gram, abs(determinant - 1.0)


def rigid_motion_error(rotations: NDArray[np.float64]) -> tuple[float, float]:
    """``(max |R^T R - I|, max |det R - 1|)`` over one ``(3, 3)`` rotation or an ``(N, 3, 3)``
    stack of them."""
    if isinstance(rotations, np.ndarray) and rotations.shape == (3, 3) and rotations.dtype == np.float64:
        return rotation_entries_error(*rotations.ravel().tolist())  # one rotation: in Python floats
    stack = np.asarray(rotations, dtype=float).reshape(-1, 9)
    if not stack.shape[0]:
        return 0.0, 0.0
    a, b, c, d, e, f, g, h, i = stack.T  # rotation_entries_error's sums, on every rotation at once
    gram = np.maximum.reduce(
        [
            np.abs(a * a + d * d + g * g - 1.0),
            np.abs(b * b + e * e + h * h - 1.0),
            np.abs(c * c + f * f + i * i - 1.0),
            np.abs(a * b + d * e + g * h),
            np.abs(a * c + d * f + g * i),
            np.abs(b * c + e * f + h * i),
        ]
    )
    determinant = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return float(gram.max()), float(np.abs(determinant - 1.0).max())


def check_rotation(rotations: NDArray[np.float64], what: str) -> None:
    """Raise :class:`InvalidParameterError` unless every rotation is orthonormal with det +1
    within :data:`RIGID_TOLERANCE`, saying how far off the worst one is."""
    orthonormal, determinant = rigid_motion_error(rotations)
    if not (orthonormal <= RIGID_TOLERANCE and determinant <= RIGID_TOLERANCE):
        raise InvalidParameterError(
            f"{what} is not a rigid motion: its rotation is {orthonormal:.3g} from orthonormal "
            f"(largest |R^T R - I|) and its determinant {determinant:.3g} from +1; expected both "
            f"within {RIGID_TOLERANCE:g} (a sheared or scaled matrix is not a pose)"
        )


def check_pose(target: Any, what: str, kind: str = "pose") -> pin.SE3:
    """A finite, rigid ``pinocchio.SE3`` (see :func:`check_rotation`), or a clear error naming
    ``what`` and the task ``kind``."""
    if not isinstance(target, pin.SE3):
        raise ShapeMismatchError(f"{what} of a {kind} task must be a pinocchio.SE3, got {type(target).__name__}")
    if not np.isfinite(target.homogeneous).all():
        shown = np.array2string(target.homogeneous[:3], precision=4, separator=", ", max_line_width=10**6)
        raise InvalidParameterError(f"{what} is not finite: its [R | p] rows are {' '.join(shown.split())}")
    check_translation(target.translation, what)
    check_rotation(target.rotation, what)
    return target


#: How far from 1 the norm of a given unit quaternion may be (it is then normalised).
QUATERNION_TOLERANCE = 1e-6


def unit_quaternion(quaternion: Any, what: str) -> NDArray[np.float64]:
    """``(qx, qy, qz, qw)``, scalar last, checked finite and of norm 1 to
    :data:`QUATERNION_TOLERANCE`, and normalised; or an error naming ``what`` and the norm (a
    NaN has no norm, and is refused as such)."""
    q = real_array(quaternion, f"{what} quaternion (qx, qy, qz, qw)", shape=(4,))
    norm = float(np.linalg.norm(q))
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        raise InvalidParameterError(
            f"{what}: the quaternion (qx, qy, qz, qw) {q.tolist()} has norm {norm:.6g}; expected a unit quaternion, "
            f"to {QUATERNION_TOLERANCE:g}"
        )
    return q / norm


def pose_from_xyzquat(values: Any, what: str) -> pin.SE3:
    """The pose ``(x, y, z, qx, qy, qz, qw)`` (position [m], unit quaternion scalar last) as a
    checked ``pinocchio.SE3``: the one check of every pose given as numbers (the command
    line's ``--target``, target and task files, waypoint files)."""
    row = real_array(values, what, shape=(7,), finite=False)
    position = real_array(row[:3], f"{what} position (x, y, z)")
    quaternion = unit_quaternion(row[3:], what)
    return check_pose(pin.XYZQUATToSE3(np.concatenate([position, quaternion])), what)


def check_translation(translation: NDArray[np.float64], what: str) -> None:
    """Raise :class:`InvalidParameterError` if a position is farther than
    :data:`LARGEST` metres from the origin."""
    largest = float(np.abs(translation).max()) if np.size(translation) else 0.0
    if largest > LARGEST:
        raise InvalidParameterError(f"{what} is {largest:.3g} m from the origin; at most {LARGEST:g} m is accepted")


def check_pose_array(targets: Any, what: str) -> NDArray[np.float64]:
    """Poses given as ``pinocchio.SE3`` objects or an ``(N, 4, 4)`` array of homogeneous
    matrices, as an ``(N, 4, 4)`` array of rigid motions, or an error naming the first bad one."""
    if isinstance(targets, np.ndarray):
        if targets.dtype.kind not in "biuf":  # complex (its imaginary part would be dropped), text, objects
            raise InvalidParameterError(f"{what} must be an array of real numbers, got dtype {targets.dtype}")
        matrices = np.ascontiguousarray(targets, dtype=float)
    else:
        try:
            matrices = np.array([target.homogeneous for target in targets], dtype=float).reshape(-1, 4, 4)
        except (AttributeError, TypeError) as error:
            raise ShapeMismatchError(f"{what} must be pinocchio.SE3 poses or an (N, 4, 4) array; got {error}") from None
    if matrices.ndim != 3 or matrices.shape[1:] != (4, 4):
        raise ShapeMismatchError(f"{what} must be an (N, 4, 4) array of poses, got shape {matrices.shape}")
    finite = np.isfinite(matrices).all(axis=(1, 2))
    bottom = (matrices[:, 3] == (0.0, 0.0, 0.0, 1.0)).all(axis=1)
    for index in np.flatnonzero(~(finite & bottom))[:1]:
        raise InvalidParameterError(
            f"{what}[{index}] is not a finite homogeneous transform (bottom row [0, 0, 0, 1]): "
            f"{matrices[index].tolist()}"
        )
    rotations = matrices[:, :3, :3]
    gram = np.abs(np.einsum("nji,njk->nik", rotations, rotations) - np.eye(3)).max(axis=(1, 2))
    determinant = np.abs(np.linalg.det(rotations) - 1.0) if len(rotations) else np.zeros(0)
    for index in np.flatnonzero(~((gram <= RIGID_TOLERANCE) & (determinant <= RIGID_TOLERANCE)))[:1]:
        check_rotation(rotations[index], f"{what}[{index}]")
    for index in np.flatnonzero(np.abs(matrices[:, :3, 3]).max(axis=1) > LARGEST)[:1]:
        check_translation(matrices[index, :3, 3], f"{what}[{index}]")
    return matrices
