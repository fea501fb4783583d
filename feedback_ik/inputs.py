"""What the command line reads: a robot from a stock name or a URDF path, a configuration
from text, and time-stamped waypoints from a ``.csv`` or ``.npz`` file.

Waypoint files (``--trajectory FILE``):

* ``.csv``: a header row, then one row per waypoint. The header names the columns:
  ``t,x,y,z`` (a position [s, m]), ``t,x,y,z,yaw`` (position + yaw [rad]) or
  ``t,x,y,z,qx,qy,qz,qw`` (a pose: position and unit quaternion, scalar last).
* ``.npz``: an array ``t`` of shape ``(N,)`` and one of ``position`` ``(N, 3)``,
  ``position_yaw`` ``(N, 4)`` or ``pose`` ``(N, 7)``, with the columns above.

Times are strictly increasing (at least two), in seconds, and the run starts at the first.
Positions and yaws are joined by a C2 cubic spline that starts and stops at rest; poses by
geodesics between the samples.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from .checks import pose_from_xyzquat, real_array
from .end_effector import suggest_end_effector
from .exceptions import FeedbackIKError, InvalidParameterError, ShapeMismatchError
from .files import check_input_file
from .loading import load_urdf
from .robot import Robot
from .robots import list_robots, load_robot
from .trajectories import SampledPoseTrajectory, Trajectory, WaypointTrajectory

__all__ = [
    "WAYPOINT_COLUMNS",
    "parse_numbers",
    "read_targets",
    "read_waypoints",
    "robot_from_argument",
    "suggest_end_effector",
]

#: The waypoint columns after ``t``, by the task kind they give.
WAYPOINT_COLUMNS = {
    "position": ("x", "y", "z"),
    "position_yaw": ("x", "y", "z", "yaw"),
    "pose": ("x", "y", "z", "qx", "qy", "qz", "qw"),
}


def parse_numbers(text: str, what: str, count: int | None = None) -> np.ndarray:
    """Numbers separated by commas or spaces, such as ``"0.1,-0.5,1.2"``.

    Raises:
        InvalidParameterError: for text that is not numbers, or not ``count`` of them.
    """
    tokens = [token for token in text.replace(",", " ").split() if token]
    try:
        values = [float(token) for token in tokens]
    except ValueError:
        raise InvalidParameterError(f"{what} must be numbers separated by commas, got {text!r}") from None
    if count is not None and len(values) != count:
        raise InvalidParameterError(f"{what} must be {count} numbers, got {len(values)}: {text!r}")
    return real_array(values, what)


def robot_from_argument(
    value: str,
    frame: str | None = None,
    home: str | None = None,
    mimic: bool = True,
    flag: str = "--robot",
    floating_base: bool = False,
    xacro_args: Sequence[str] = (),
) -> Robot:
    """A stock robot by name, or any URDF by path, with its end effector and home as asked.

    Args:
        value: A stock name (``feedback-ik robots``) or a path to a ``.urdf`` file.
        frame: The end-effector frame; by default the descriptor's, or for a URDF the frame
            :func:`suggest_end_effector` picks.
        home: The start configuration as text, ``"q1,q2,..."`` (``nq`` values); by default
            the descriptor's home, or for a URDF a well-conditioned one
            (:func:`~feedback_ik.loading.load_urdf`).
        mimic: For a URDF, build its mimic joints as Pinocchio mimic joints; ``False`` (the
            command line's ``--no-mimic``) makes them independent joints. A stock robot's
            descriptor decides for it, so ``False`` is refused there.
        flag: How the command line spells the argument, for messages (``--robot``, or
            ``inspect``'s positional argument).
        floating_base: For a URDF, a free-flyer root joint (``--floating-base``).
        xacro_args: For a xacro file, its arguments as ``name:=value`` (``--xacro-arg``).

    Raises:
        RobotNotFoundError: for a name that is neither a stock robot nor an existing file.
        URDFError, FrameNotFoundError, JointLimitError, InvalidParameterError: as the loaders do.
    """
    path = Path(value).expanduser()
    stock = is_stock_robot(value)
    if stock or not (path.suffix.lower() in (".urdf", ".xacro") or path.is_file()):
        if floating_base and stock:
            raise FeedbackIKError(
                f"--floating-base applies to a URDF path; the stock robot {value!r} has its descriptor's base"
            )
        if not mimic and stock:
            raise InvalidParameterError(
                f"--no-mimic applies to a URDF path; the stock robot {value!r} builds its mimic joints as its "
                "descriptor says"
            )
        if xacro_args:
            raise InvalidParameterError(f"--xacro-arg applies to a .xacro path, not to {value!r}")
        robot = load_robot(value)
    else:
        if not path.is_file():
            raise FeedbackIKError(f"{flag} {value}: no such URDF file")
        arguments = _xacro_arguments(xacro_args) if xacro_args else None
        if arguments is not None and path.suffix.lower() != ".xacro":
            raise InvalidParameterError(f"--xacro-arg applies to a .xacro path, not to {str(path)!r}")
        robot = load_urdf(path, end_effector=frame, mimic=mimic, floating_base=floating_base, xacro_args=arguments)
    if frame is not None and frame != robot.end_effector:
        robot.frame_id(frame)
        # The descriptor's reach model is its own end effector's: another frame gets its own.
        robot = replace(robot, end_effector=frame, workspace_model=None)
    if home is not None:
        q = parse_numbers(home, "--home", robot.nq)
        robot = replace(robot, home=robot.check_configuration(q, what="--home"))
    return robot


def is_stock_robot(name: str) -> bool:
    """Whether ``name`` is a stock robot's (``feedback-ik robots``)."""
    return name in {descriptor.name for descriptor in list_robots()}


def _xacro_arguments(values: Sequence[str]) -> dict[str, str]:
    """``--xacro-arg name:=value`` flags as a mapping, as ``xacro`` itself reads them."""
    arguments = {}
    for value in values:
        name, separator, text = value.partition(":=")
        if not separator or not name.strip():
            raise InvalidParameterError(
                f"--xacro-arg {value!r}: expected NAME:=VALUE, such as --xacro-arg prefix:=left_"
            )
        arguments[name.strip()] = text
    return arguments


def read_waypoints(path: str | Path) -> tuple[str, Trajectory]:
    """Read a waypoint file (see the module docstring).

    Returns:
        The task kind the columns give (``"position"``, ``"position_yaw"`` or ``"pose"``) and
        the trajectory.

    Raises:
        InvalidParameterError: for a missing or unreadable file, an unknown suffix, columns
            that are none of the three layouts, or values that are not finite numbers.
        ShapeMismatchError: for rows of different lengths.
    """
    path = Path(path).expanduser()
    if not path.is_file():
        raise InvalidParameterError(f"--trajectory {path}: no such file (expected a .csv or .npz of waypoints)")
    if path.suffix.lower() == ".csv":
        kind, t, values = _read_csv(path)
    elif path.suffix.lower() == ".npz":
        kind, t, values = _read_npz(path)
    else:
        raise InvalidParameterError(f"--trajectory {path}: expected a .csv or .npz file of waypoints")
    if t.ndim != 1 or t.size < 2 or values.shape != (t.size, len(WAYPOINT_COLUMNS[kind])):
        raise ShapeMismatchError(
            f"{path}: need at least 2 waypoints of {len(WAYPOINT_COLUMNS[kind])} values each after t, got "
            f"t of shape {t.shape} and values of shape {values.shape}"
        )
    name = path.stem
    if kind != "pose":
        return kind, WaypointTrajectory(
            t, values, boundary="clamped", angle_columns=(3,) if kind == "position_yaw" else (), name=name
        )
    poses = []
    for index, row in enumerate(values):
        poses.append(pose_from_xyzquat(row, f"{path}: waypoint {index}"))
    return kind, SampledPoseTrajectory(t, poses, name=name)


def _kind_of(columns: tuple[str, ...], origin: str) -> str:
    for kind, names in WAYPOINT_COLUMNS.items():
        if columns == ("t", *names):
            return kind
    layouts = "; ".join(",".join(("t", *names)) for names in WAYPOINT_COLUMNS.values())
    raise InvalidParameterError(f"{origin}: the columns are {','.join(columns)}; expected one of: {layouts}")


def _csv_table(path: Path, rows_needed: int, what: str) -> tuple[tuple[str, ...], np.ndarray]:
    """A CSV file's header (lower case) and its rows as a table of finite numbers."""
    check_input_file(path, f"{what[:-1]} file")
    try:  # utf-8-sig: a spreadsheet's byte-order mark is not part of the first column's name
        with path.open(newline="", encoding="utf-8-sig") as stream:
            rows = [row for row in csv.reader(stream) if row and any(cell.strip() for cell in row)]
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise InvalidParameterError(f"cannot read {path}: {error}") from None
    if len(rows) < 1 + rows_needed:
        raise InvalidParameterError(f"{path}: expected a header row and at least {rows_needed} {what}")
    width = len(rows[0])
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != width:
            raise ShapeMismatchError(f"{path}: row {number} has {len(row)} values, the header {width}")
    try:
        table = np.array([[float(cell) for cell in row] for row in rows[1:]])
    except ValueError as error:
        raise InvalidParameterError(f"{path}: a {what[:-1]} is not a number ({error})") from None
    return tuple(cell.strip().lower() for cell in rows[0]), real_array(table, str(path))


def _npz_arrays(path: Path) -> dict[str, np.ndarray]:
    check_input_file(path, "array file")
    try:
        with np.load(path, allow_pickle=False) as archive:
            return {name: archive[name] for name in archive.files}
    except (OSError, ValueError) as error:
        raise InvalidParameterError(f"cannot read {path}: {error}") from None


def _read_csv(path: Path) -> tuple[str, np.ndarray, np.ndarray]:
    header, table = _csv_table(path, 2, "waypoints")
    kind = _kind_of(header, str(path))
    return kind, table[:, 0], table[:, 1:]


def _read_npz(path: Path) -> tuple[str, np.ndarray, np.ndarray]:
    arrays = _npz_arrays(path)
    kinds = [kind for kind in WAYPOINT_COLUMNS if kind in arrays]
    if "t" not in arrays or len(kinds) != 1:
        raise InvalidParameterError(
            f"{path} holds {', '.join(sorted(arrays)) or 'nothing'}; expected t and one of "
            + ", ".join(WAYPOINT_COLUMNS)
        )
    kind = kinds[0]
    return kind, real_array(arrays["t"], f"{path}: t"), real_array(arrays[kind], f"{path}: {kind}")


def read_targets(path: str | Path) -> np.ndarray:
    """Pose targets, one per row ``(x, y, z, qx, qy, qz, qw)``: a ``.csv`` with that header, or a
    ``.npz`` with an array ``pose`` of shape ``(N, 7)``.

    Raises:
        InvalidParameterError: for a missing or unreadable file, another suffix, header or array.
        ShapeMismatchError: for rows that are not 7 values.
    """
    path = Path(path).expanduser()
    if not path.is_file():
        raise InvalidParameterError(f"--target-file {path}: no such file")
    if path.suffix.lower() == ".npz":
        arrays = _npz_arrays(path)
        if "pose" not in arrays:
            raise InvalidParameterError(f"{path} holds {', '.join(arrays)}; expected an array pose (N, 7)")
        rows = real_array(arrays["pose"], f"{path}: pose")
    elif path.suffix.lower() == ".csv":
        header, rows = _csv_table(path, 1, "targets")
        if header != WAYPOINT_COLUMNS["pose"]:
            raise InvalidParameterError(f"{path}: the header is {','.join(header)}; expected x,y,z,qx,qy,qz,qw")
    else:
        raise InvalidParameterError(f"--target-file {path}: expected a .csv or .npz file")
    if rows.ndim != 2 or rows.shape[1] != 7 or rows.shape[0] < 1:
        raise ShapeMismatchError(f"{path}: expected rows of 7 values (x, y, z, qx, qy, qz, qw), got shape {rows.shape}")
    return rows
