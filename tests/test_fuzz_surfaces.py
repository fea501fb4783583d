"""Property tests of the surfaces added since the first fuzz: scenes and their files, reach
maps and their stores, stacks of tasks, and trajectory files.

The contract is the one of ``tests/test_api_fuzz.py`` (:func:`attempt`): every call either
returns something finite and right, or raises a :class:`~feedback_ik.FeedbackIKError` whose
message is one line; no other exception, no warning but a
:class:`~feedback_ik.FeedbackIKWarning`, no crash of the process. Beyond it:

- a scene file that loads gives a collision constraint that binds and a short run that keeps
  its margin or says it could not;
- a map store with a damaged chunk or header resumes to the very map of an undamaged run, or
  is refused;
- a stack that binds runs, and reports every task it was given (and the default posture);
- a waypoint file that reads gives a trajectory of finite targets over its own times.

``FEEDBACK_IK_LONG_TESTS=1`` draws ten times as many examples (and shrinks failures)::

    FEEDBACK_IK_LONG_TESTS=1 python -m pytest tests/test_fuzz_surfaces.py
"""

from __future__ import annotations

import io
import json
import math
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st
from test_api_fuzz import assert_finite, check_tracking, fuzz_settings
from test_api_fuzz import attempt as attempt_any

import feedback_ik as fik
from feedback_ik.inputs import read_waypoints
from feedback_ik.reach import ReachabilityMap, ReachSettings, reachability_map
from feedback_ik.scene import SHAPES, load_scene


def attempt(function: Any, *args: Any, **kwargs: Any) -> tuple[bool, Any]:
    """:func:`test_api_fuzz.attempt`, and an error's message is one line."""
    done, value = attempt_any(function, *args, **kwargs)
    assert done or "\n" not in str(value), f"a message of {str(value).count(chr(10)) + 1} lines: {value}"
    return done, value


# -- values ------------------------------------------------------------------------------------

NUMBERS = st.one_of(
    st.floats(-2.0, 2.0),
    st.sampled_from([0.0, -0.0, 1e-12, 1e-300, 1e13, -1e13, math.nan, math.inf, -math.inf]),
    st.integers(-3, 3),
)
TOML_VALUES = st.one_of(NUMBERS, st.text(max_size=4), st.booleans(), st.lists(NUMBERS, max_size=5))


def spoiled(fields: list[str]) -> st.SearchStrategy[str]:
    """The one field an example gets wrong, or ``""`` (half the time) for none: so that half
    the examples pass every check, and the others fail exactly one."""
    return st.one_of(st.just(""), st.sampled_from(fields))


def _toml(value: Any) -> str:
    """``value`` as a TOML value (nan and inf as TOML spells them)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(item) for item in value) + "]"
    return str(value)


# -- scenes ------------------------------------------------------------------------------------


@st.composite
def mesh_files(draw: st.DrawFn, folder: Path, wrong: bool) -> str:
    """An OBJ file: a solid of a few vertices, or (``wrong``) a flat, a degenerate, an empty
    or a junk one."""
    kind = draw(st.sampled_from(["flat", "line", "junk", "empty"])) if wrong else "solid"
    path = folder / f"mesh-{draw(st.integers(0, 10**6))}.obj"
    if kind == "junk":
        path.write_bytes(draw(st.binary(max_size=64)))
        return path.name
    count = draw(st.integers(0 if kind == "empty" else 4, 8))
    points = np.array(draw(st.lists(st.tuples(*[st.floats(-0.2, 0.2)] * 3), min_size=count, max_size=count)))
    points = points.reshape(-1, 3)
    if kind == "flat":
        points[:, 2] = 0.1
    elif kind == "line":
        points[:, 1:] = 0.0
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in points]
    lines += [f"f {i + 1} {i + 2} {i + 3}" for i in range(max(count - 2, 0))]
    path.write_text("\n".join(lines) + "\n")
    return path.name


SCENE_FIELDS = ["shape", "name", "size", "mesh", "scale", "normal", "offset", "position", "quaternion", "extra"]


@st.composite
def scene_files(draw: st.DrawFn, folder: Path) -> Path:
    """A scene file of up to three obstacles of every shape, right but for at most one field."""
    spoil = draw(spoiled(SCENE_FIELDS))

    def pick(field: str, good: st.SearchStrategy[Any], bad: st.SearchStrategy[Any]) -> Any:
        return draw(bad if field == spoil else good)

    length = st.floats(0.01, 0.2)
    unit = st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).map(np.array)
    unit = unit.filter(lambda q: np.linalg.norm(q) > 0.1).map(lambda q: (q / np.linalg.norm(q)).tolist())
    tables = []
    for index in range(draw(st.integers(0, 3))):
        shape = pick("shape", st.sampled_from(SHAPES), st.sampled_from(["cone", "", "Box"]))
        entry: dict[str, Any] = {
            "name": pick("name", st.just(f"o{index}"), st.sampled_from(["o0", ""])),
            "shape": shape,
        }
        if shape == "sphere":
            entry["size"] = pick("size", length, st.one_of(NUMBERS, st.lists(NUMBERS, max_size=2)))
        elif shape in ("box", "capsule", "cylinder"):
            sizes = 3 if shape == "box" else 2
            entry["size"] = pick(
                "size", st.lists(length, min_size=sizes, max_size=sizes), st.lists(NUMBERS, max_size=4)
            )
        elif shape == "mesh":
            entry["file"] = draw(mesh_files(folder, spoil == "mesh"))
            if draw(st.booleans()):
                entry["scale"] = pick("scale", st.floats(0.5, 2.0), NUMBERS)
        elif shape == "halfspace":
            entry["normal"] = pick("normal", st.just([0.0, 0.0, 1.0]), st.lists(NUMBERS, min_size=2, max_size=4))
            entry["offset"] = pick("offset", st.floats(-0.5, 0.0), NUMBERS)
        if shape != "halfspace":
            entry["position"] = pick(
                "position", st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3), st.lists(NUMBERS, max_size=4)
            )
            if draw(st.booleans()) or spoil == "quaternion":
                entry["quaternion"] = pick("quaternion", unit, st.lists(NUMBERS, min_size=3, max_size=5))
        if spoil == "extra":
            entry[draw(st.sampled_from(["color", "radius", "size", "scale", "normal"]))] = draw(TOML_VALUES)
        tables.append("[[obstacle]]\n" + "".join(f"{key} = {_toml(value)}\n" for key, value in entry.items()))
    path = folder / "scene.toml"
    path.write_text("\n".join(tables))
    return path


@pytest.fixture(scope="module")
def ur5() -> fik.Robot:
    return fik.load_robot("ur5")


@fuzz_settings(25)
@given(data=st.data())
def test_scene_files(ur5: fik.Robot, data: st.DataObject) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = data.draw(scene_files(Path(folder)))
        loaded, scene = attempt(load_scene, path)
        event(f"scene {'loaded' if loaded else 'refused: ' + str(scene).split(': ', 1)[-1][:50]}")
        if not loaded:
            return
        assert isinstance(scene, fik.Scene)
        avoid = fik.CollisionAvoidance(scene=scene, self_collisions=False)
        start = ur5.transform_frame_to_world(ur5.home)
        circle = fik.CirclePoseTrajectory(start, radius=0.02, duration=0.02)
        ran, result = attempt(fik.FeedbackIK(ur5, fik.PoseTask("tool0"), collisions=avoid).track, circle, None, False)
        event(f"run {'done' if ran else 'refused'} beside {len(list(scene))} obstacles")
        if ran:
            check_tracking(result)


# -- reach maps and their stores ---------------------------------------------------------------

MAP = ReachSettings(resolution=0.45, orientations=2, max_seeds=2, chunk_voxels=8)


@pytest.fixture(scope="module")
def reference_map(ur5: fik.Robot) -> ReachabilityMap:
    return reachability_map(ur5, MAP)


def _npz(arrays: dict[str, Any]) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


@st.composite
def damages(draw: st.DrawFn) -> tuple[str, Any]:
    """One way to damage a stored map: a chunk truncated, replaced by junk or by another valid
    archive, removed, renamed, or the header rewritten."""
    kind = draw(st.sampled_from(["truncate", "junk", "archive", "remove", "rename", "header", "empty zip"]))
    if kind == "truncate":
        return kind, draw(st.floats(0.0, 0.99))
    if kind == "junk":
        return kind, draw(st.binary(max_size=200))
    if kind == "archive":
        key = draw(st.sampled_from(["q", "solved", "manipulability", "x"]))
        shape = draw(st.lists(st.integers(0, 9), min_size=0, max_size=3))
        dtype = draw(st.sampled_from(["float64", "float32", "int64", "bool", "U2"]))
        return kind, (key, tuple(shape), dtype)
    if kind == "rename":
        return kind, draw(st.sampled_from(["chunk-999999.npz", "chunk-x.npz", "chunk-000000.npz.bak", "chunk-1.npz"]))
    if kind == "header":
        return kind, draw(
            st.one_of(
                st.binary(max_size=40),
                st.sampled_from([b"{}", b"[]", b"null", b'{"format": 2}', b'{"robot": "ur5", "settings": 3}']),
            )
        )
    return kind, None


@fuzz_settings(12)
@given(damage=damages(), which=st.integers(0, 100))
def test_damaged_map_stores(
    ur5: fik.Robot, reference_map: ReachabilityMap, damage: tuple[str, Any], which: int
) -> None:
    kind, value = damage
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "map"
        reachability_map(ur5, MAP, out=out)
        chunks = sorted(out.glob("chunk-*.npz"))
        chunk = chunks[which % len(chunks)]
        if kind == "truncate":
            chunk.write_bytes(chunk.read_bytes()[: int(value * chunk.stat().st_size)])
        elif kind == "junk":
            chunk.write_bytes(value)
        elif kind == "archive":
            key, shape, dtype = value
            fields = {"q": None, "solved": None, "manipulability": None}
            with np.load(chunk) as archive:
                fields = {name: archive[name] for name in archive.files}
            fields[key] = np.zeros(shape, dtype=dtype)
            chunk.write_bytes(_npz(fields))
        elif kind == "remove":
            chunk.unlink()
        elif kind == "rename":
            chunk.rename(out / value)
        elif kind == "empty zip":
            with zipfile.ZipFile(chunk, "w"):
                pass
        else:
            (out / "map.json").write_bytes(value)
        resumed, result = attempt(reachability_map, ur5, MAP, out=out, resume=True)
        event(f"{kind}: {'resumed' if resumed else 'refused'}")
        if not resumed:
            return
        assert isinstance(result, ReachabilityMap)
        np.testing.assert_array_equal(result.solved, reference_map.solved)
        np.testing.assert_allclose(result.q[result.solved], reference_map.q[reference_map.solved], atol=1e-9)


# -- stacks ------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def panda() -> fik.Robot:
    return fik.load_robot("panda")


TASK_KINDS = {
    "position": (fik.PositionTask, 1),
    "orientation": (fik.OrientationTask, 1),
    "pose": (fik.PoseTask, 1),
    "com": (fik.CenterOfMassTask, 0),
    "posture": (fik.JointTask, 0),
    "relative": (fik.RelativePoseTask, 2),
    "axis": (fik.AxisTask, 1),
}


@st.composite
def stacks(draw: st.DrawFn, frames: tuple[str, ...]) -> list[tuple[type, tuple[str, ...], dict[str, Any]]]:
    """The hand's pose task, then up to four more tasks of any kind, frame, priority and weight,
    as recipes (their names may collide, and a relative pose may be of a frame to itself: both
    are refused)."""
    recipes: list[tuple[type, tuple[str, ...], dict[str, Any]]] = [
        (fik.PoseTask, ("panda_hand_tcp",), {"name": "hand"})
    ]
    for index in range(draw(st.integers(0, 4))):
        options = {
            "priority": draw(st.integers(0, 3)),
            "weight": draw(st.sampled_from([1.0, 0.1, 10.0, 1e-6])),
            "name": draw(st.sampled_from([f"task{index}"] * 4 + ["hand", "task0"])),
        }
        kind, count = TASK_KINDS[draw(st.sampled_from(sorted(TASK_KINDS)))]
        recipes.append((kind, tuple(draw(st.sampled_from(frames)) for _ in range(count)), options))
    return recipes


@fuzz_settings(25)
@given(data=st.data())
def test_stacks(panda: fik.Robot, data: st.DataObject) -> None:
    tasks = []
    for kind, frames, options in data.draw(stacks(tuple(panda.frame_names))):
        made, task = attempt(kind, *frames, **options)
        if not made:
            return
        tasks.append(task)
    law = data.draw(st.sampled_from(["pd-smc", "pd", "p"]))
    law = {"pd-smc": fik.PDSMCLaw, "pd": fik.PDLaw, "p": fik.ProportionalLaw}[law]()
    built, solver = attempt(fik.FeedbackIK, panda, tasks, law)
    event(f"stack of {len(tasks)} {'built' if built else 'refused'}")
    if not built:
        return
    start = panda.transform_frame_to_world(panda.home, "panda_hand_tcp")
    circle = fik.CirclePoseTrajectory(start, radius=0.02, duration=0.02)
    ran, result = attempt(solver.track, {"hand": circle}, None, False)
    if ran:
        check_tracking(result)
        given = {task.name for task in tasks}  # and the posture that a redundant arm gets by default
        assert given <= set(result.task_errors) <= given | {"posture"}
    controller = fik.FeedbackController(solver)
    for _ in range(3):
        stepped, q = attempt(controller.step, None)
        if not stepped:
            break
        assert_finite("controller.step", q)


# -- trajectory files --------------------------------------------------------------------------

COLUMNS = ["t", "x", "y", "z", "yaw", "qx", "qy", "qz", "qw", "T", " x", "w", ""]
LAYOUTS = [
    ["t", "x", "y", "z"],
    ["t", "x", "y", "z", "yaw"],
    ["t", "x", "y", "z", "qx", "qy", "qz", "qw"],
]


WAYPOINT_FIELDS = ["header", "rows", "times", "value", "quaternion", "ragged", "kind"]


@st.composite
def waypoint_files(draw: st.DrawFn, folder: Path) -> Path:
    """A CSV (maybe with a byte-order mark) or an npz of waypoints, right but for at most one
    field: the header, too few rows, unsorted or non-finite times, a bad value, a quaternion of
    another norm, a ragged row, or an npz key of another layout."""
    spoil = draw(spoiled(WAYPOINT_FIELDS))
    header = draw(st.lists(st.sampled_from(COLUMNS), max_size=9) if spoil == "header" else st.sampled_from(LAYOUTS))
    rows = draw(st.integers(0, 1) if spoil == "rows" else st.integers(2, 6))
    times = sorted(set(draw(st.lists(st.floats(0.0, 1.0), min_size=rows, max_size=rows))))
    if spoil == "times":
        times = draw(st.lists(NUMBERS, min_size=rows, max_size=rows))
    table = []
    for time in times:
        values = [time, *[draw(st.floats(-0.5, 0.5)) for _ in header[1:]]]
        if header[-4:] == ["qx", "qy", "qz", "qw"]:
            quaternion = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)))
            scale = draw(st.floats(0.5, 2.0)) if spoil == "quaternion" else 1.0
            values[-4:] = (scale * quaternion / max(np.linalg.norm(quaternion), 1e-9)).tolist()
        table.append(values)
    if spoil == "value" and table and len(header) > 1:
        table[draw(st.integers(0, len(table) - 1))][draw(st.integers(1, len(header) - 1))] = draw(NUMBERS)
    if draw(st.booleans()):
        path = folder / "path.csv"
        lines = [",".join(header)] + [",".join(str(value) for value in row) for row in table]
        if table and spoil == "ragged":
            lines[-1] += draw(st.sampled_from([",1", ",x", ",,"]))
        text = ("\ufeff" if draw(st.booleans()) else "") + "\n".join(lines) + "\n"
        path.write_text(text, encoding="utf-8")
        return path
    path = folder / "path.npz"
    layout = {4: "position", 5: "position_yaw", 8: "pose"}.get(len(header), "other")
    kind = draw(st.sampled_from(["position", "position_yaw", "pose", "other"])) if spoil == "kind" else layout
    width = {"position": 3, "position_yaw": 4, "pose": 7, "other": 2}[kind]
    values = np.array([row[1 : width + 1] + [0.0] * (width + 1 - len(row)) for row in table]).reshape(-1, width)
    path.write_bytes(_npz({"t": np.array([row[0] for row in table]), kind: values}))
    return path


@fuzz_settings(60)
@given(data=st.data())
def test_waypoint_files(ur5: fik.Robot, data: st.DataObject) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = data.draw(waypoint_files(Path(folder)))
        read, loaded = attempt(read_waypoints, path)
        event(f"{path.suffix} {'read' if read else 'refused: ' + str(loaded).split(': ', 1)[-1][:50]}")
        if not read:
            return
        kind, trajectory = loaded
        assert kind in ("position", "position_yaw", "pose")
        t = np.linspace(0.0, trajectory.duration, 7)
        if kind == "pose":
            assert_finite("poses", trajectory.matrices(t))
        else:
            assert_finite("positions", trajectory.positions(t))
            assert_finite("velocities", trajectory.velocities(t))
