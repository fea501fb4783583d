"""Reachability maps and base placement, on every local core or on a Dask cluster.

**The map** (Zacharias et al. 2007; Makhal and Goins' Reuleaux, 2017). The voxel centres
``c_v`` of a cubic grid of spacing ``resolution`` [m] over the frame's proven reach ball
(:meth:`~feedback_ik.robot.Robot.proven_reach_ball`), and ``N`` orientations ``R_o`` spread
evenly over SO(3) by a super-Fibonacci spiral (Alexa, CVPR 2022: the quaternions

    s = o + 1/2,  r = sqrt(s / N),  R = sqrt(1 - s / N),
    q_o = (r sin(2 pi s / phi), r cos(2 pi s / phi), R sin(2 pi s / psi), R cos(2 pi s / psi)),

with ``phi = sqrt(2)`` and ``psi`` the root of ``psi^4 = psi + 4``), the same in every voxel.
Each pose ``(R_o, c_v)`` of the frame is given to the pose solve
(:func:`~feedback_ik.solve.solve`, restarts drawn from ``np.random.default_rng([seed, v,
o])``), seeded by the previous voxel's solution in the same orientation where there is one
(else the middle of the limits), and a pose left unsolved is tried once more from the next
voxel's solution: a neighbour's configuration is a seed close to the answer. A voxel stores
which orientations were solved (the solutions themselves, and each one's manipulability
``sqrt(det(J J^T))``), the share solved (the reachability index) and the mean manipulability
of its solutions.

**Chunks.** The voxels are cut into chunks of ``chunk_voxels``; :func:`map_chunk` computes one
from the robot, the chunk's voxel range and the settings alone (no clock, no shared state), so
the map is the same bit for bit whatever runs it: this process, a local pool of ``workers``
processes, or a Dask cluster (``client``, the ``scale`` extra), in any order of completion.

**Store.** With ``out``, a directory: ``map.json`` (the settings and the grid) and one
``chunk-NNNNNN.npz`` per chunk, each written atomically as its chunk completes. A run started
again with the same settings (``resume=True``) reads the chunks that are there and computes
only the others; a chunk a dead worker left unfinished was never written, and Dask computes it
again on another worker.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
import uuid
import warnings
import zipfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ._processes import die_with_parent
from .batch import MAX_WORKERS
from .checks import check_flag, check_instance, check_integer, check_real
from .collision import CollisionAvoidance
from .exceptions import FeedbackIKError, FeedbackIKWarning, InvalidParameterError, MemoryBudgetError
from .files import write_atomically
from .limits import nominal_configuration
from .memory import budget_text, memory_budget
from .native import one_line
from .robot import Robot
from .solve import solve

FloatArray = NDArray[np.float64]

#: The largest grid :func:`voxel_centres` builds (points of the cube around the reach ball).
MAX_GRID_POINTS = 50_000_000
#: The most orientations a voxel is tried in (their rotations alone are 72 MB).
MAX_ORIENTATIONS = 1_000_000
#: The most base headings :func:`place_base` tries (one per 0.1 degree).
MAX_YAWS = 3600
#: How long a scheduler's address is tried before the map is refused [s].
DASK_CONNECT_TIMEOUT = 10.0
#: The store's format, recorded in ``map.json``.
STORE_FORMAT = 2

#: The super-Fibonacci spiral's second constant: the real root of psi^4 = psi + 4.
_PSI = 1.533751168755204288118041


def orientations_on_so3(count: int) -> FloatArray:
    """``count`` rotations spread evenly over SO(3) by a super-Fibonacci spiral (module
    docstring), as ``(count, 3, 3)`` matrices.

    Raises:
        InvalidParameterError: if ``count`` is not a positive integer.
    """
    count = check_integer(count, "orientations", minimum=1, maximum=MAX_ORIENTATIONS)
    s = np.arange(count) + 0.5
    r, big = np.sqrt(s / count), np.sqrt(1.0 - s / count)
    alpha, beta = 2.0 * np.pi * s / math.sqrt(2.0), 2.0 * np.pi * s / _PSI
    rotations = np.empty((count, 3, 3))
    for index, (x, y, z, w) in enumerate(
        zip(r * np.sin(alpha), r * np.cos(alpha), big * np.sin(beta), big * np.cos(beta), strict=True)
    ):
        rotations[index] = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    return rotations


@dataclass(frozen=True)
class ReachSettings:
    """What a reachability map is computed with.

    Attributes:
        resolution: The voxels' edge [m].
        orientations: Orientations tried in each voxel (:func:`orientations_on_so3`).
        frame: The frame placed; the robot's end effector by default.
        tolerance: The solve's success threshold on ``|log6(T^-1 T_d)|``.
        max_seeds: Seeds per pose (the first the middle of the limits, the others random).
        iterations_per_seed: The solve's iterations before a seed counts as stalled.
        seed: The restarts' generator seed (with the voxel and orientation indices).
        chunk_voxels: Voxels per chunk, the unit of work and of the store.
        region: ``((x, y, z), (x, y, z))``, the lower and upper corners of a box [m, world]:
            only the voxels whose centres lie in it; the whole reach ball when ``None``. A
            region's map numbers its own voxels (the restarts' generators, the chunks and the
            neighbour seeds follow that numbering), so it is a map of its own, not a cut-out
            of the whole map.
        avoid_collisions: Count only solutions free of collision with these margins, the
            robot's own bodies and a scene's static obstacles
            (:class:`~feedback_ik.collision.CollisionAvoidance`; each solve then keeps the
            margins, as ``solve(..., avoid_collisions=...)`` does, and costs milliseconds).
    """

    resolution: float = 0.05
    orientations: int = 32
    frame: str | None = None
    tolerance: float = 1e-5
    max_seeds: int = 8
    iterations_per_seed: int = 30
    seed: int = 0
    chunk_voxels: int = 32
    region: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    avoid_collisions: CollisionAvoidance | None = None

    def __post_init__(self) -> None:
        checked = {
            "resolution": check_real(self.resolution, "resolution", positive=True, expected="a length [m]"),
            "orientations": check_integer(self.orientations, "orientations", minimum=1, maximum=MAX_ORIENTATIONS),
            "tolerance": check_real(self.tolerance, "tolerance", positive=True),
            "max_seeds": check_integer(self.max_seeds, "max_seeds", minimum=1),
            "iterations_per_seed": check_integer(self.iterations_per_seed, "iterations_per_seed", minimum=1),
            "seed": check_integer(self.seed, "seed", minimum=0),
            "chunk_voxels": check_integer(self.chunk_voxels, "chunk_voxels", minimum=1),
        }
        for name, value in checked.items():  # plain floats and ints, as the store's JSON holds them
            object.__setattr__(self, name, value)
        if self.frame is not None and not isinstance(self.frame, str):
            raise InvalidParameterError(f"frame must be a frame's name or None, got {self.frame!r}")
        if self.avoid_collisions is not None:
            check_instance(self.avoid_collisions, CollisionAvoidance, "avoid_collisions")
            if self.avoid_collisions.scene is not None and self.avoid_collisions.scene.moving:
                raise InvalidParameterError("a reachability map's avoid_collisions takes static obstacles only")
        if self.region is not None:
            corners = np.asarray(self.region, dtype=float) if _is_box(self.region) else None
            if corners is None or not np.isfinite(corners).all() or not (corners[0] <= corners[1]).all():
                raise InvalidParameterError(
                    f"region must be ((x, y, z), (x, y, z)), a lower and an upper corner [m], got {self.region!r}"
                )
            object.__setattr__(self, "region", tuple(tuple(float(v) for v in corner) for corner in corners))


def _is_box(value: Any) -> bool:
    try:
        return np.asarray(value, dtype=float).shape == (2, 3)
    except (TypeError, ValueError):
        return False


def voxel_centres(robot: Robot, frame: str, resolution: float) -> FloatArray:
    """The centres ``(V, 3)`` [m, world] of the cubic grid of edge ``resolution``, aligned on
    the reach ball's centre, whose voxels meet the ball, in x-major order.

    Raises:
        FeedbackIKError: if the frame has no proven reach ball (a floating base, say).
    """
    ball, reason = robot.proven_reach_ball(frame)
    if ball is None:
        raise FeedbackIKError(f"no reachability map for {frame!r}: it has no proven reach ball ({reason})")
    centre = np.asarray(ball.center, dtype=float)
    steps = math.ceil(ball.radius / resolution)
    if (2 * steps + 1) ** 3 > MAX_GRID_POINTS:
        raise MemoryBudgetError(
            f"a {resolution:g} m grid over the reach ball of {frame!r} (radius {ball.radius:.3g} m) has "
            f"{(2 * steps + 1) ** 3:,} points, more than {MAX_GRID_POINTS:,}: choose a coarser resolution or a region"
        )
    axis = resolution * np.arange(-steps, steps + 1)
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    half_diagonal = 0.5 * math.sqrt(3.0) * resolution
    return centre + grid[np.linalg.norm(grid, axis=1) <= ball.radius + half_diagonal]


@dataclass(frozen=True)
class ReachabilityMap:
    """A robot's reachability map (module docstring).

    Attributes:
        robot: The robot's name.
        settings: How it was computed.
        centres: ``(V, 3)`` the voxels' centres [m, world].
        orientations: ``(N, 3, 3)`` the orientations tried (frame to world).
        solved: ``(V, N)`` whether each pose was solved.
        q: ``(V, N, nq)`` the solutions (NaN where unsolved).
        manipulability: ``(V, N)`` each solution's ``sqrt(det(J J^T))`` (NaN where unsolved).
        seconds: Wall time of the computation, chunks read from a store excluded [s].
        computed_chunks: Chunks computed by this run (the others were read from the store).
    """

    robot: str
    settings: ReachSettings
    centres: FloatArray
    orientations: FloatArray
    solved: NDArray[np.bool_]
    q: FloatArray
    manipulability: FloatArray
    seconds: float = 0.0
    computed_chunks: int = 0

    @property
    def reachability_index(self) -> FloatArray:
        """``(V,)`` the share of orientations solved in each voxel (Zacharias et al.)."""
        return self.solved.mean(axis=1)

    @property
    def mean_manipulability(self) -> FloatArray:
        """``(V,)`` the mean manipulability of each voxel's solutions (NaN where none)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a voxel with no solution: NaN, as documented
            return np.nanmean(self.manipulability, axis=1)

    @property
    def solves(self) -> int:
        """Poses tried, ``V N``."""
        return int(self.solved.size)

    @property
    def solves_per_second(self) -> float:
        """Poses tried per second of :attr:`seconds` (the chunks computed by this run)."""
        computed = min(self.computed_chunks * self.settings.chunk_voxels, self.centres.shape[0])
        return computed * self.settings.orientations / self.seconds if self.seconds > 0.0 else 0.0


def map_chunk(robot: Robot, centres: FloatArray, first_voxel: int, settings: ReachSettings) -> dict[str, Any]:
    """One chunk of the map: the poses of voxels ``first_voxel ..`` at ``centres``, in every
    orientation. A pure function of its arguments: the same arrays wherever it runs.

    Each pose is solved from the previous voxel's solution in the same orientation where there
    is one (else from the middle of the limits), with ``max_seeds`` seeds; a pose left unsolved
    is tried once more from the next voxel's solution. Neighbours within the chunk only, so
    that the chunk depends on nothing else.

    Returns:
        ``{"solved": (C, N), "q": (C, N, nq), "manipulability": (C, N)}``.
    """
    frame = robot.end_effector if settings.frame is None else settings.frame
    rotations = orientations_on_so3(settings.orientations)
    count, orientations = centres.shape[0], rotations.shape[0]
    solved = np.zeros((count, orientations), dtype=bool)
    q = np.full((count, orientations, robot.nq), np.nan)
    manipulability = np.full((count, orientations), np.nan)
    nominal = nominal_configuration(robot)
    model, data, frame_id = robot.model, robot.model.createData(), robot.frame_id(frame)
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def attempt(row: int, column: int, seed: FloatArray, seeds: int) -> None:
        result = solve(
            robot,
            pin.SE3(rotations[column], centres[row]),
            q0=seed,
            frame=frame,
            tolerance=settings.tolerance,
            iterations_per_seed=settings.iterations_per_seed,
            max_seeds=seeds,
            rng=np.random.default_rng([settings.seed, first_voxel + row, column]),
            avoid_collisions=settings.avoid_collisions,
        )
        if result.success:
            solved[row, column] = True
            q[row, column] = result.q
            jacobian = pin.computeFrameJacobian(model, data, result.q, frame_id, world)
            manipulability[row, column] = math.sqrt(max(float(np.linalg.det(jacobian @ jacobian.T)), 0.0))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackIKWarning)  # an unreachable pose is a map's answer, not news
        # The previous voxel of the chunk (the next one down the grid's z) in the same orientation
        # seeds each pose where it was solved: a neighbour's solution is a seed close to this one.
        for row in range(count):
            for column in range(orientations):
                seed = q[row - 1, column] if row > 0 and solved[row - 1, column] else nominal
                attempt(row, column, seed, settings.max_seeds)
        # Then each pose still unsolved, once from the voxel after it where that one was solved.
        for row in range(count - 1):
            for column in range(orientations):
                if not solved[row, column] and solved[row + 1, column]:
                    attempt(row, column, q[row + 1, column].copy(), 1)
    return {"solved": solved, "q": q, "manipulability": manipulability}


def reachability_map(
    robot: Robot,
    settings: ReachSettings | None = None,
    *,
    workers: int = 1,
    client: Any = None,
    out: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> ReachabilityMap:
    """Compute a robot's reachability map (module docstring).

    Args:
        robot: The robot (fixed base: its frame needs a proven reach ball).
        settings: The grid, orientations and solve settings; the defaults of
            :class:`ReachSettings` when ``None``.
        workers: Local worker processes (1: in this process), when no ``client`` is given.
        client: A ``dask.distributed.Client`` (or a scheduler's address) to run the chunks on.
        out: A directory to store the map in, chunk by chunk as they complete.
        resume: With ``out``, read the chunks already there (the settings must match).
        progress: Called as ``progress(chunks_done, chunks)`` after each chunk.

    Raises:
        InvalidParameterError: on bad settings, a store of other settings, or a store that
            exists without ``resume``.
    """
    check_instance(robot, Robot, "reachability_map robot")
    settings = ReachSettings() if settings is None else settings
    check_instance(settings, ReachSettings, "reachability_map settings")
    workers = check_integer(workers, "workers", minimum=1, maximum=MAX_WORKERS)
    resume = check_flag(resume, "resume")
    if client is not None and not isinstance(client, str) and not hasattr(client, "submit"):
        raise InvalidParameterError(
            f"client must be a dask.distributed.Client or a scheduler's address, got {type(client).__name__}"
        )
    frame = robot.end_effector if settings.frame is None else settings.frame
    robot.frame_id(frame)
    centres = voxel_centres(robot, frame, settings.resolution)
    if settings.region is not None:
        low, high = np.asarray(settings.region)
        centres = centres[((centres >= low) & (centres <= high)).all(axis=1)]
        if not len(centres):
            raise InvalidParameterError(
                f"the region {settings.region} holds no voxel centre of the {settings.resolution:g} m grid over the "
                f"reach ball of {frame!r}"
            )
    _check_map_memory(len(centres), settings.orientations, robot.nq)
    chunks = [
        (first, min(first + settings.chunk_voxels, len(centres)))
        for first in range(0, len(centres), settings.chunk_voxels)
    ]
    store = None if out is None else _Store(Path(out), robot, settings, centres, resume)
    parts: dict[int, dict[str, Any]] = {} if store is None else store.read(chunks, settings.orientations, robot.nq)
    todo = [index for index in range(len(chunks)) if index not in parts]
    start = time.perf_counter()

    def finished(index: int, part: dict[str, Any]) -> None:
        parts[index] = part
        if store is not None:
            store.write(index, part)
        if progress is not None:
            progress(len(parts), len(chunks))

    for index, part in _run_chunks(robot, centres, chunks, todo, settings, workers, client):
        finished(index, part)
    seconds = time.perf_counter() - start
    ordered = [parts[index] for index in range(len(chunks))]
    return ReachabilityMap(
        robot=robot.name,
        settings=settings,
        centres=centres,
        orientations=orientations_on_so3(settings.orientations),
        solved=np.concatenate([part["solved"] for part in ordered])
        if ordered
        else np.zeros((0, settings.orientations), dtype=bool),
        q=np.concatenate([part["q"] for part in ordered])
        if ordered
        else np.zeros((0, settings.orientations, robot.nq)),
        manipulability=np.concatenate([part["manipulability"] for part in ordered])
        if ordered
        else np.zeros((0, settings.orientations)),
        seconds=seconds,
        computed_chunks=len(todo),
    )


def _run_chunks(
    robot: Robot,
    centres: FloatArray,
    chunks: Sequence[tuple[int, int]],
    todo: Sequence[int],
    settings: ReachSettings,
    workers: int,
    client: Any,
) -> Iterator[tuple[int, dict[str, Any]]]:
    """Each chunk of ``todo`` and its arrays, as they complete: on Dask, a local pool, or here."""
    if client is not None:
        yield from _run_on_dask(robot, centres, chunks, todo, settings, client)
        return
    if workers == 1 or len(todo) <= 1:
        for index in todo:
            first, last = chunks[index]
            yield index, map_chunk(robot, centres[first:last], first, settings)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn")
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=die_with_parent, initargs=(os.getpid(),)
    )
    try:
        futures = {
            pool.submit(
                map_chunk, robot, centres[chunks[index][0] : chunks[index][1]], chunks[index][0], settings
            ): index
            for index in todo
        }
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:  # on an error (a store that cannot be written, say), the chunks not started are dropped
        pool.shutdown(wait=True, cancel_futures=True)


def _run_on_dask(
    robot: Robot,
    centres: FloatArray,
    chunks: Sequence[tuple[int, int]],
    todo: Sequence[int],
    settings: ReachSettings,
    client: Any,
) -> Iterator[tuple[int, dict[str, Any]]]:
    try:
        from distributed import Client, as_completed
    except ImportError as error:
        raise FeedbackIKError("a Dask cluster needs the scale extra: pip install 'feedback-ik[scale]'") from error
    own = None
    if isinstance(client, str):
        address = client
        try:
            own = client = Client(address, timeout=DASK_CONNECT_TIMEOUT)
        except Exception as error:  # refused, timed out, a bad address, or something that is not a scheduler
            raise InvalidParameterError(
                f"no Dask scheduler answered at {address!r} within {DASK_CONNECT_TIMEOUT:g} s "
                f"({one_line(error)[:200]}); "
                "start one (dask scheduler) or check the address, e.g. tcp://host:8786"
            ) from None
    try:
        shared = client.scatter(robot, broadcast=True)
        run = uuid.uuid4().hex  # this run's keys on the scheduler, which no other run's match
        futures = {
            client.submit(
                map_chunk, shared, centres[chunks[index][0] : chunks[index][1]], chunks[index][0], settings,
                key=f"feedback-ik-reach-{run}-chunk-{index}", retries=3,
            ): index
            for index in todo
        }  # fmt: skip
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        if own is not None:
            own.close()


def _settings_record(settings: ReachSettings, robot: Robot) -> dict[str, Any]:
    """The settings as JSON holds them: the frame by its name (the robot's end effector for
    ``None``, so that a map made with the default resumes with the frame named, and the other
    way round), the collision settings by their margins and obstacles."""
    record = {key: value for key, value in asdict(settings).items() if key != "avoid_collisions"}
    record["frame"] = robot.end_effector if settings.frame is None else settings.frame
    avoid = settings.avoid_collisions
    if avoid is None:
        record["avoid_collisions"] = None
    else:
        obstacles = [] if avoid.scene is None else list(avoid.scene)
        record["avoid_collisions"] = {
            "safety_distance": avoid.safety_distance,
            "influence_distance": avoid.influence_distance,
            "self_collisions": avoid.self_collisions,
            "srdf": None if avoid.srdf is None else str(avoid.srdf),
            "obstacles": [
                {
                    "name": obstacle.name,
                    "shape": obstacle.shape,
                    "dimensions": [float(value) for value in obstacle.dimensions],
                    "mesh": None if obstacle.mesh_path is None else str(obstacle.mesh_path),
                    "placement": obstacle.transform_obstacle_to_world(0.0).homogeneous.round(12).tolist(),
                }
                for obstacle in obstacles
            ],
        }
    return record


class _Store:
    """The map's directory store (module docstring)."""

    def __init__(self, folder: Path, robot: Robot, settings: ReachSettings, centres: FloatArray, resume: bool) -> None:
        self.folder = folder
        self.header = {
            "format": STORE_FORMAT,
            "robot": robot.name,
            "nq": robot.nq,
            "urdf_sha1": hashlib.sha1(robot.urdf_xml.encode()).hexdigest() if robot.urdf_xml else None,
            "limits": [robot.lower_limits.tolist(), robot.upper_limits.tolist()],
            "model_sha1": _model_digest(robot),
            "settings": _settings_record(settings, robot),
            "voxels": int(centres.shape[0]),
            "centres_sum": float(centres.sum()),
        }
        meta = folder / "map.json"
        if meta.exists():
            if not resume:
                raise InvalidParameterError(
                    f"{folder} already holds a map: resume it (resume=True, --resume) or give another directory"
                )
            stored = read_map_header(folder)
            self.header = json.loads(json.dumps(self.header))  # as JSON reads it back (tuples as lists)
            if stored != self.header:
                changed = sorted(key for key in self.header if stored.get(key) != self.header[key])
                shown = "; ".join(
                    f"{key}: stored {_short(stored.get(key))}, asked {_short(self.header[key])}" for key in changed
                )
                raise InvalidParameterError(
                    f"{folder} holds a map of other settings or another robot model ({', '.join(changed)} differ): it "
                    f"cannot be resumed with these ({shown})"
                )
        else:
            try:
                folder.mkdir(parents=True, exist_ok=True)
            except OSError as error:
                raise InvalidParameterError(
                    f"cannot make the map's directory {folder}: {error.strerror or error}"
                ) from error
            write_atomically(meta, lambda path: path.write_text(json.dumps(self.header, indent=2)), "map header")

    def read(self, chunks: list[tuple[int, int]], orientations: int, nq: int) -> dict[int, dict[str, Any]]:
        """The stored chunks that are whole chunks of this map: a file named ``chunk-NNNNNN.npz``
        of a chunk the map has, holding exactly its three arrays with their dtypes and shapes
        (the chunk's voxels x the orientations) and finite solutions where solved. Any other
        file of that pattern is computed again (and written over), with a warning naming it
        and why: a store is not trusted to pair its voxels with the right centres."""
        parts = {}
        for path in sorted(self.folder.glob("chunk-*.npz")):
            index, reason = _chunk_index(path.name, len(chunks)), ""
            if index is None:
                reason = f"its name is not chunk-NNNNNN.npz of one of the map's {len(chunks)} chunks"
            else:
                voxels = chunks[index][1] - chunks[index][0]
                part, reason = _read_chunk(path, voxels, orientations, nq)
                if part is not None:
                    parts[index] = part
                    continue
            warnings.warn(
                FeedbackIKWarning(f"{path} is not a chunk of this map ({reason}): it is computed again"), stacklevel=3
            )
        return parts

    def write(self, index: int, part: dict[str, Any]) -> None:
        write_atomically(
            self.folder / f"chunk-{index:06d}.npz", lambda path: np.savez(path, **part), f"map chunk {index}"
        )


def _check_map_memory(voxels: int, orientations: int, nq: int) -> None:
    """Refuse, before any solve, a map whose arrays would not fit in
    :func:`~feedback_ik.memory.memory_budget`: per pose, ``nq`` floats of solution, a
    manipulability and a flag, held twice (the chunks and the map)."""
    per_pose = 2.0 * (8.0 * nq + 8.0 + 1.0)
    needed = float(voxels) * float(orientations) * per_pose
    available = memory_budget()
    if needed > available:
        raise MemoryBudgetError(
            f"a map of {voxels:,} voxels x {orientations:,} orientations ({float(voxels) * orientations:.3g} pose "
            f"solves) needs about {needed / 2**30:.3g} GiB, more than {budget_text()}; use a coarser resolution, "
            "fewer orientations or a region"
        )


def read_map_header(folder: Path) -> dict[str, Any]:
    """A stored map's header (``map.json``), checked to be one.

    Raises:
        InvalidParameterError: for a header that cannot be read or is not a map's, naming it.
    """
    meta = folder / "map.json"
    try:
        stored = json.loads(meta.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raise InvalidParameterError(f"cannot read the map header {meta}: {error}") from None
    if not isinstance(stored, dict) or not isinstance(stored.get("settings"), dict) or "format" not in stored:
        raise InvalidParameterError(f"{meta} is not a map header: expected the JSON object feedback-ik reach writes")
    if stored["format"] != STORE_FORMAT:
        raise InvalidParameterError(
            f"{meta} is a map of store format {stored['format']!r}; this feedback-ik reads format {STORE_FORMAT}: "
            "make the map again"
        )
    return stored


def _short(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _model_digest(robot: Robot) -> str:
    """A digest of the robot's reduced model: its joints' kinds, placements and limits, and its
    frames' placements, so that two robots of one URDF that differ in a locked joint's value
    (folded into a placement) have different digests."""
    model = robot.model
    digest = hashlib.sha1()
    for joint, placement in zip(model.joints, model.jointPlacements, strict=True):
        digest.update(joint.shortname().encode())
        digest.update(np.round(placement.homogeneous, 12).tobytes())
    for frame in model.frames:
        digest.update(frame.name.encode())
        digest.update(np.round(frame.placement.homogeneous, 12).tobytes())
    digest.update(np.round(np.concatenate([model.lowerPositionLimit, model.upperPositionLimit]), 12).tobytes())
    return digest.hexdigest()


def _chunk_index(name: str, chunks: int) -> int | None:
    """The chunk a file name ``chunk-NNNNNN.npz`` stores, or ``None`` for any other name."""
    stem = name[len("chunk-") : -len(".npz")] if name.startswith("chunk-") and name.endswith(".npz") else ""
    if len(stem) != 6 or not stem.isdigit() or int(stem) >= chunks:
        return None
    return int(stem)


def _read_chunk(path: Path, voxels: int, orientations: int, nq: int) -> tuple[dict[str, Any] | None, str]:
    """A stored chunk's arrays if they are a whole chunk (see :meth:`_Store.read`), else
    ``None`` and why not."""
    expected = {
        "solved": (np.dtype(bool), (voxels, orientations)),
        "q": (np.dtype(np.float64), (voxels, orientations, nq)),
        "manipulability": (np.dtype(np.float64), (voxels, orientations)),
    }
    try:
        with np.load(path, allow_pickle=False) as archive:
            if sorted(archive.files) != sorted(expected):
                return None, f"it holds {sorted(archive.files)}, expected {sorted(expected)}"
            part = {name: archive[name] for name in expected}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
        return None, f"it cannot be read: {error}"
    for name, (dtype, shape) in expected.items():
        if part[name].dtype != dtype or part[name].shape != shape:
            return None, f"its {name} is {part[name].dtype} {part[name].shape}, expected {dtype} {shape}"
    if not np.isfinite(part["q"][part["solved"]]).all():
        return None, "a solved pose has a non-finite configuration"
    return part, ""


@dataclass(frozen=True)
class BasePlacement:
    """The outcome of :func:`place_base`.

    Attributes:
        base: The chosen base pose in the world (a yaw about z and a position on the floor).
        predicted: The share of the task poses the map says the base reaches.
        verified: The share the pose solve reaches from it (each task pose solved again).
        solutions: ``(K, nq)`` each task pose's solution from the base (NaN where unsolved).
        candidates: ``(C, 4)`` the best candidates tried, ``(x, y, yaw, predicted share)``.
    """

    base: pin.SE3
    predicted: float
    verified: float
    solutions: FloatArray
    candidates: FloatArray


def place_base(
    robot: Robot,
    task_poses: Sequence[pin.SE3],
    reach_map: ReachabilityMap,
    *,
    yaws: int = 16,
    checked: int = 5,
    height: float = 0.0,
) -> BasePlacement:
    """A base pose on the floor from which the robot reaches the most of ``task_poses``
    (the inverse of the reachability map, as in Reuleaux).

    Each candidate base ``B`` (positions on a grid of the map's resolution around the task
    poses, ``yaws`` headings (at most :data:`MAX_YAWS`), at ``height``) sees each task pose as ``B^-1 T_k``; the map
    predicts it reached when it falls in a voxel and nearest orientation that the map solved.
    The ``checked`` best candidates are then checked by solving every task pose from them
    (:func:`~feedback_ik.solve.solve`, up to 50 seeds), and the best checked one is returned.

    Raises:
        InvalidParameterError: with no task pose, or a map of another robot.
    """
    check_instance(robot, Robot, "place_base robot")
    check_instance(reach_map, ReachabilityMap, "place_base reach_map")
    if reach_map.robot != robot.name:
        raise InvalidParameterError(f"the map is of {reach_map.robot!r}, not of {robot.name!r}")
    poses = [task_poses] if isinstance(task_poses, pin.SE3) else list(task_poses)
    if not poses:
        raise InvalidParameterError("place_base needs at least one task pose")
    for index, pose in enumerate(poses):
        check_instance(pose, pin.SE3, f"task pose {index}")
    yaws = check_integer(yaws, "yaws", minimum=1, maximum=MAX_YAWS)
    checked = check_integer(checked, "checked", minimum=1)
    height = check_real(height, "height", expected="a height [m]")
    if reach_map.settings.avoid_collisions is not None:
        raise InvalidParameterError(
            "place_base checks its candidates without collisions: give it a map made without avoid_collisions"
        )
    resolution = reach_map.settings.resolution
    frame = robot.end_effector if reach_map.settings.frame is None else reach_map.settings.frame
    ball, reason = robot.proven_reach_ball(frame)
    if ball is None:
        raise FeedbackIKError(f"no base placement for {frame!r}: it has no proven reach ball ({reason})")
    positions = np.array([pose.translation for pose in poses])
    rotations = np.array([pose.rotation for pose in poses])
    reach = ball.radius + float(np.linalg.norm(np.asarray(ball.center)[:2]))
    low, high = positions[:, :2].min(axis=0) - reach, positions[:, :2].max(axis=0) + reach
    xs = np.arange(low[0], high[0] + 0.5 * resolution, resolution)
    ys = np.arange(low[1], high[1] + 0.5 * resolution, resolution)
    headings = 2.0 * np.pi * np.arange(yaws) / yaws
    lookup = _VoxelLookup(reach_map)
    scores = []
    for heading in headings:
        c, s = math.cos(heading), math.sin(heading)
        base_rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        # The task poses in the base frame, for every base position at once: R_B^T (p_k - b), R_B^T R_k.
        local_rotations = np.einsum("ji,kjl->kil", base_rotation, rotations)
        orientation = lookup.orientation(local_rotations)  # (K,)
        bases = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
        offsets = positions[None, :, :] - np.concatenate([bases, np.full((len(bases), 1), height)], axis=1)[:, None, :]
        local = offsets @ base_rotation  # (B, K, 3): R_B^T (p - b) as rows
        reached = lookup.solved(local, orientation)  # (B, K)
        share = reached.mean(axis=1)
        scores.append(np.column_stack([bases, np.full(len(bases), heading), share]))
    table = np.concatenate(scores)
    best = table[np.argsort(-table[:, 3], kind="stable")[:checked]]
    chosen = None
    for x, y, heading, predicted in best:
        base = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, heading), np.array([x, y, height]))
        solutions = np.full((len(poses), robot.nq), np.nan)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FeedbackIKWarning)
            for index, pose in enumerate(poses):
                result = solve(robot, base.actInv(pose), frame=frame, rng=np.random.default_rng([0, index]))
                if result.success:
                    solutions[index] = result.q
        verified = float(np.isfinite(solutions[:, 0]).mean())
        if chosen is None or verified > chosen.verified:
            chosen = BasePlacement(base, float(predicted), verified, solutions, best)
    assert chosen is not None
    return chosen


class _VoxelLookup:
    """Which voxel and which of the map's orientations a pose falls in."""

    def __init__(self, reach_map: ReachabilityMap) -> None:
        centres, resolution = reach_map.centres, reach_map.settings.resolution
        self.origin = centres.min(axis=0)
        self.resolution = resolution
        index = np.rint((centres - self.origin) / resolution).astype(int)
        self.shape = index.max(axis=0) + 1
        self.table = np.full(tuple(self.shape), -1, dtype=np.int64)
        self.table[tuple(index.T)] = np.arange(len(centres))
        self.map = reach_map

    def orientation(self, rotations: FloatArray) -> NDArray[np.int64]:
        """The nearest of the map's orientations (largest ``trace(R_o^T R)``) to each rotation."""
        traces = np.einsum("oij,kij->ko", self.map.orientations, rotations)
        return np.argmax(traces, axis=1)

    def solved(self, points: FloatArray, orientation: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Whether the map solved the voxel of each point ``(..., K, 3)`` in orientation ``orientation[K]``."""
        index = np.rint((points - self.origin) / self.resolution).astype(int)
        inside = ((index >= 0) & (index < self.shape)).all(axis=-1)
        clipped = np.clip(index, 0, self.shape - 1)
        voxel = self.table[clipped[..., 0], clipped[..., 1], clipped[..., 2]]
        good = inside & (voxel >= 0)
        columns = np.broadcast_to(orientation, voxel.shape)
        return good & self.map.solved[np.where(good, voxel, 0), columns]
