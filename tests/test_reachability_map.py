"""Reachability maps (feedback_ik.reach): the same map bit for bit here, on a local pool, on a
Dask LocalCluster and on a scheduler with two worker processes on loopback; a killed worker
and a killed run lose nothing; every stored solution reaches its pose by our FK; the map
misses nothing that a dense forward-kinematics sample shows reachable; base placement."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.reach import (
    ReachSettings,
    orientations_on_so3,
    place_base,
    reachability_map,
    voxel_centres,
)

SMALL = ReachSettings(resolution=0.3, orientations=4, max_seeds=2, chunk_voxels=40)


@pytest.fixture(scope="module")
def ur5() -> fik.Robot:
    return fik.load_robot("ur5")


@pytest.fixture(scope="module")
def reference(ur5: fik.Robot):
    """The small map computed in this process: what every backend must give."""
    return reachability_map(ur5, SMALL)


def assert_same_map(one, other) -> None:
    np.testing.assert_array_equal(one.solved, other.solved)
    np.testing.assert_array_equal(one.q, other.q)
    np.testing.assert_array_equal(one.manipulability, other.manipulability)
    np.testing.assert_array_equal(one.centres, other.centres)


def test_orientations_are_rotations_spread_over_so3() -> None:
    rotations = orientations_on_so3(64)
    assert rotations.shape == (64, 3, 3)
    np.testing.assert_allclose(
        np.einsum("nji,njk->nik", rotations, rotations), np.broadcast_to(np.eye(3), (64, 3, 3)), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(rotations), 1.0, atol=1e-12)
    # Evenly: every random rotation is within 1 rad of one of them (64 balls of 1 rad cover SO(3)).
    rng = np.random.default_rng(0)
    for _ in range(200):
        random = pin.Quaternion(*rng.normal(size=4)).normalized().toRotationMatrix()
        traces = np.einsum("nij,ij->n", rotations, random)
        assert np.arccos(np.clip((traces.max() - 1.0) / 2.0, -1.0, 1.0)) < 1.0


def test_the_grid_covers_the_reach_ball(ur5: fik.Robot) -> None:
    centres = voxel_centres(ur5, ur5.end_effector, 0.1)
    ball, _ = ur5.proven_reach_ball(ur5.end_effector)
    rng = np.random.default_rng(1)
    for _ in range(300):  # every reachable position lies in some voxel of the grid
        point = ur5.transform_frame_to_world(ur5.random_configuration(rng)).translation
        assert np.abs(centres - point).max(axis=1).min() <= 0.05 + 1e-12
    assert np.linalg.norm(centres - np.asarray(ball.center), axis=1).max() <= ball.radius + 0.1


def test_every_stored_solution_reaches_its_pose_by_our_fk(ur5: fik.Robot, reference) -> None:
    assert reference.solved.any() and not reference.solved.all()
    for voxel, orientation in zip(*np.nonzero(reference.solved), strict=True):
        target = pin.SE3(reference.orientations[orientation], reference.centres[voxel])
        reached = ur5.transform_frame_to_world(reference.q[voxel, orientation])
        assert np.linalg.norm(pin.log6(reached.actInv(target)).vector) <= SMALL.tolerance
    assert np.isnan(reference.q[~reference.solved]).all()
    index = reference.reachability_index
    assert ((index >= 0.0) & (index <= 1.0)).all()


def test_two_local_workers_give_the_same_map(ur5: fik.Robot, reference) -> None:
    assert_same_map(reachability_map(ur5, SMALL, workers=2), reference)


class KilledError(Exception):
    """What :func:`kill_after`'s progress callback raises: a run stopped after some chunks."""


def kill_after(chunks: int) -> Callable[[int, int], None]:
    """A progress callback that stops a map once ``chunks`` chunks are done (and stored)."""

    def progress(done: int, total: int) -> None:
        if done == chunks:
            raise KilledError

    return progress


def test_a_killed_run_resumes_without_recomputing_its_chunks(ur5: fik.Robot, reference, tmp_path: Path) -> None:
    out = tmp_path / "map"
    with pytest.raises(KilledError):
        reachability_map(ur5, SMALL, out=out, progress=kill_after(2))
    assert len(list(out.glob("chunk-*.npz"))) == 2
    with pytest.raises(InvalidParameterError, match="already holds a map"):
        reachability_map(ur5, SMALL, out=out)
    other = ReachSettings(resolution=0.3, orientations=5, max_seeds=2, chunk_voxels=40)
    with pytest.raises(InvalidParameterError, match="other settings"):
        reachability_map(ur5, other, out=out, resume=True)
    resumed = reachability_map(ur5, SMALL, out=out, resume=True)
    chunks = -(-len(reference.centres) // SMALL.chunk_voxels)
    assert resumed.computed_chunks == chunks - 2
    assert_same_map(resumed, reference)


distributed = pytest.importorskip("distributed", reason="the Dask backends need the scale extra")


def test_a_dask_local_cluster_gives_the_same_map(ur5: fik.Robot, reference) -> None:
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        assert_same_map(reachability_map(ur5, SMALL, client=client), reference)


@pytest.fixture()
def loopback_cluster(tmp_path: Path):
    """A scheduler and two workers, each a process of its own, on 127.0.0.1."""
    scheduler_file = tmp_path / "scheduler.json"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
         "--scheduler-file", str(scheduler_file), "--dashboard-address", ":0"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
    )  # fmt: skip
    for _ in range(200):
        if scheduler_file.exists() and scheduler_file.stat().st_size:
            break
        time.sleep(0.05)
    workers = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_worker",
                "--scheduler-file",
                str(scheduler_file),
                "--nworkers",
                "1",
                "--nthreads",
                "1",
                "--no-nanny",
                "--dashboard-address",
                ":0",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=env,
        )
        for _ in range(2)
    ]
    client = distributed.Client(scheduler_file=str(scheduler_file))
    client.wait_for_workers(2, timeout=60)
    try:
        yield client, workers
    finally:
        client.close()
        for process in [*workers, scheduler]:
            if process.poll() is None:
                process.kill()
            process.wait(timeout=30)


def test_a_scheduler_with_two_worker_processes_gives_the_same_map(ur5: fik.Robot, reference, loopback_cluster) -> None:
    client, _ = loopback_cluster
    assert_same_map(reachability_map(ur5, SMALL, client=client), reference)


def test_a_worker_killed_mid_run_loses_nothing(ur5: fik.Robot, reference, loopback_cluster, tmp_path: Path) -> None:
    """One worker process is killed (SIGKILL, by its pid) once the first chunk is stored: the
    scheduler gives its chunks to the other, and the map is complete and the same."""
    client, workers = loopback_cluster
    settings = ReachSettings(resolution=0.3, orientations=4, max_seeds=2, chunk_voxels=10)
    expected = reachability_map(ur5, settings)
    killed = threading.Event()

    def kill_one(done: int, total: int) -> None:
        if done == 1 and not killed.is_set():
            os.kill(workers[0].pid, signal.SIGKILL)
            killed.set()

    out = tmp_path / "map"
    result = reachability_map(ur5, settings, client=client, out=out, progress=kill_one)
    assert killed.is_set() and workers[0].wait(timeout=30) == -signal.SIGKILL
    assert_same_map(result, expected)
    assert len(list(out.glob("chunk-*.npz"))) == -(-len(expected.centres) // settings.chunk_voxels)


def test_the_map_misses_nothing_a_dense_fk_sample_reaches(ur5: fik.Robot) -> None:
    """Random configurations' tool poses, each in some voxel and nearest orientation of the
    map (its bin): where a solve started from the sampled configuration itself reaches the
    bin's own pose (so forward kinematics shows that pose reachable, without the map's seeds),
    the map must have solved that bin, in >= 99 % of cases."""
    settings = ReachSettings(resolution=0.2, orientations=8, max_seeds=8, chunk_voxels=60)
    reach_map = reachability_map(ur5, settings, workers=2)
    rng = np.random.default_rng(2)
    hits = misses = 0
    for _ in range(600):
        q = ur5.random_configuration(rng)
        pose = ur5.transform_frame_to_world(q)
        voxel = int(np.argmin(np.abs(reach_map.centres - pose.translation).max(axis=1)))
        orientation = int(np.argmax(np.einsum("nij,ij->n", reach_map.orientations, pose.rotation)))
        target = pin.SE3(reach_map.orientations[orientation], reach_map.centres[voxel])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", fik.FeedbackIKWarning)  # a voxel centre beyond the reach ball
            local = fik.solve(ur5, target, q0=q, max_seeds=1, iterations_per_seed=100)
        if not local.success:
            continue  # the bin's own pose is not shown reachable from here
        if reach_map.solved[voxel, orientation]:
            hits += 1
        else:
            misses += 1
    assert hits + misses >= 100
    assert hits / (hits + misses) >= 0.99, f"the map missed {misses} of {hits + misses} bins shown reachable"


def test_base_placement_on_a_table_reaches_the_task_poses() -> None:
    """50 task poses on a table top, pointing down; the best base the map finds is checked by
    solving every one from it: >= 98 % solve."""
    panda = fik.load_robot("panda")
    settings = ReachSettings(resolution=0.1, orientations=16, max_seeds=4, chunk_voxels=200)
    reach_map = reachability_map(panda, settings, workers=2)
    rng = np.random.default_rng(3)
    down = pin.utils.rpyToMatrix(np.pi, 0.0, 0.0)
    tasks = [
        pin.SE3(down @ pin.utils.rpyToMatrix(0.0, 0.0, rng.uniform(-np.pi, np.pi)), np.array([x, y, 0.4]))
        for x, y in zip(rng.uniform(1.2, 1.5, 50), rng.uniform(-0.2, 0.2, 50), strict=True)
    ]
    placement = place_base(panda, tasks, reach_map)
    assert placement.verified >= 0.98
    for task, q in zip(tasks, placement.solutions, strict=True):
        if np.isfinite(q).all():
            reached = placement.base * panda.transform_frame_to_world(q)
            assert np.linalg.norm(pin.log6(reached.actInv(task)).vector) <= 1e-5


def test_bad_settings_are_refused_by_name(ur5: fik.Robot) -> None:
    with pytest.raises(InvalidParameterError, match="resolution"):
        ReachSettings(resolution=0.0)
    with pytest.raises(InvalidParameterError, match="orientations"):
        ReachSettings(orientations=0)
    with pytest.raises(InvalidParameterError, match="workers"):
        reachability_map(ur5, SMALL, workers=0)


@pytest.mark.skipif(
    shutil.which("chromium") is None and not os.environ.get("CI"),
    reason="Debian's chromium is not installed (.ci/run installs it; CI never skips this)",
)
def test_the_html_export_draws_the_voxels_in_colour(ur5: fik.Robot, reference, tmp_path: Path) -> None:
    """The map's page, rendered by headless Chromium, shows its voxels: yellow where every
    orientation was solved, dark blue where few were."""
    from browser import colour_mask, screenshot_file

    from feedback_ik.viewer import Viewer

    with Viewer(ur5) as viewer:
        page = viewer.save_reach_html(reference, tmp_path / "map.html")
    assert page.stat().st_size > 10_000
    image = screenshot_file(page)
    full = reference.reachability_index.max() == 1.0
    yellow = colour_mask(image, (253, 231, 37)).sum()
    coloured = colour_mask(image, (68, 1, 84)).sum() + colour_mask(image, (33, 145, 140)).sum() + yellow
    assert coloured > 200, "no voxel drawn"
    assert yellow > 0 or not full


def test_a_run_killed_by_sigkill_resumes_to_the_same_map(ur5: fik.Robot, tmp_path: Path) -> None:
    """`feedback-ik reach --out` killed (SIGKILL) once some chunks are stored, then run again
    with --resume: only the missing chunks are computed, and the map is the one computed whole."""
    out = tmp_path / "map"
    command = [
        sys.executable, "-m", "feedback_ik.cli", "reach", "--robot", "ur5", "--resolution", "0.3",
        "--orientations", "4", "--max-seeds", "2", "--workers", "1", "--out", str(out), "--json",
    ]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list(out.glob("chunk-*.npz"))) < 2 and process.poll() is None:
        time.sleep(0.01)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    stored = len(list(out.glob("chunk-*.npz")))
    settings = ReachSettings(resolution=0.3, orientations=4, max_seeds=2, frame=ur5.end_effector)
    whole = reachability_map(ur5, settings)
    chunks = -(-len(whole.centres) // settings.chunk_voxels)
    assert 2 <= stored < chunks, f"the run was not killed mid-way ({stored} of {chunks} chunks stored)"
    resumed = reachability_map(ur5, settings, out=out, resume=True)
    assert resumed.computed_chunks == chunks - stored
    assert_same_map(resumed, whole)


def test_a_map_with_a_scene_counts_only_collision_free_solutions(ur5: fik.Robot) -> None:
    """With avoid_collisions, every stored solution keeps the margin from a wall beside the
    arm and from itself, by coal; poses inside the wall are not solved."""
    from feedback_ik.collision import CollisionAvoidance
    from feedback_ik.scene import Scene

    scene = Scene()
    scene.add_box("wall", (0.1, 1.0, 1.0), (0.45, 0.0, 0.4))
    avoid = CollisionAvoidance(scene, safety_distance=0.02)
    region = ((0.2, -0.3, 0.2), (0.6, 0.3, 0.6))
    settings = ReachSettings(resolution=0.2, orientations=2, max_seeds=3, region=region, avoid_collisions=avoid)
    reach_map = reachability_map(ur5, settings)
    constraint = avoid.bind(ur5)  # its margins: d_s, or half the home distance of a self pair inside it
    assert reach_map.solved.any()
    for voxel, orientation in zip(*np.nonzero(reach_map.solved), strict=True):
        assert constraint.clearance(reach_map.q[voxel, orientation])[1] >= -1e-9
    inside = np.abs(reach_map.centres[:, 0] - 0.45) < 0.05
    assert inside.any() and not reach_map.solved[inside].any()


def test_place_on_the_command_line_reaches_its_task_poses(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from feedback_ik.cli import main

    tasks = tmp_path / "poses.csv"
    tasks.write_text("x,y,z,qx,qy,qz,qw\n1.3,0.0,0.4,1,0,0,0\n1.35,0.1,0.4,1,0,0,0\n")
    code = main(
        ["place", "--robot", "ur5", "--tasks", str(tasks), "--resolution", "0.3", "--orientations", "4", "--json"]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["tasks"] == 2 and summary["verified_share"] == 1.0


def _spoil(path: Path, how: str, orientations: int, nq: int) -> None:
    """Make a stored chunk something else than a chunk of its map."""
    if how == "other shape":  # a valid .npz, one voxel short: the later voxels would meet wrong centres
        with np.load(path) as archive:
            part = {name: archive[name][:-1] for name in archive.files}
        np.savez(path, **part)
    elif how == "truncated":
        path.write_bytes(path.read_bytes()[:100])
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "no keys":
        np.savez(path, other=np.zeros(3))
    elif how == "wrong dtype":
        with np.load(path) as archive:
            part = {name: archive[name] for name in archive.files}
        np.savez(path, **{**part, "solved": part["solved"].astype(np.int8)})


@pytest.mark.parametrize("how", ["other shape", "truncated", "empty", "no keys", "wrong dtype"])
def test_a_spoiled_chunk_is_computed_again_and_named(ur5: fik.Robot, reference, tmp_path: Path, how: str) -> None:
    """A store is not trusted: a chunk that is not a whole chunk of its map (other shape,
    truncated, empty, other keys or dtypes) is computed again with a warning naming it, and
    the resumed map is the map computed whole. It used to be accepted (712 voxels of 739, each
    later voxel paired with the wrong centre) or to end in a raw BadZipFile or KeyError."""
    out = tmp_path / "map"
    reachability_map(ur5, SMALL, out=out)
    spoiled = out / "chunk-000001.npz"
    _spoil(spoiled, how, SMALL.orientations, ur5.nq)
    (out / "chunk-abc.npz").write_bytes(b"not a chunk")  # an odd name too
    with pytest.warns(fik.FeedbackIKWarning, match=r"chunk-000001\.npz is not a chunk of this map") as caught:
        resumed = reachability_map(ur5, SMALL, out=out, resume=True)
    assert any("chunk-abc.npz" in str(warning.message) for warning in caught)
    assert resumed.computed_chunks == 1
    assert_same_map(resumed, reference)


def test_robots_that_differ_only_in_a_locked_joint_do_not_share_a_store(tmp_path: Path) -> None:
    """Two Pandas with their fingers locked at different openings wrote identical headers, so a
    resumed map mixed them; the header now holds a digest of the reduced model."""
    panda = fik.load_robot("panda")
    full = panda._urdf_model  # the layout of locked_configuration
    fingers = [full.joints[full.getJointId(f"panda_finger_joint{i}")].idx_q for i in (1, 2)]  # 2 mimics 1
    closed = np.array(panda.locked_configuration, dtype=float)
    wide = closed.copy()
    closed[fingers], wide[fingers] = 0.0, 0.03
    hands = [
        fik.load_urdf(panda.urdf_xml, end_effector="panda_link8", locked_joints=["panda_finger_joint1"],
                      locked_configuration=opening)
        for opening in (closed, wide)
    ]  # fmt: skip
    out = tmp_path / "map"
    settings = ReachSettings(resolution=0.4, orientations=2, max_seeds=1, chunk_voxels=40, frame="panda_leftfinger")
    reachability_map(hands[0], settings, out=out)
    other = hands[1]
    with pytest.raises(InvalidParameterError, match=r"another robot model \(.*model_sha1.*differ\)"):
        reachability_map(other, settings, out=out, resume=True)


@pytest.mark.parametrize(
    ("header", "message"),
    [
        ("{not json", r"cannot read the map header .*map\.json"),
        ("[1, 2]", r"map\.json is not a map header"),
        ('{"format": 2, "robot": "ur5", "settings": {"resolution": 0.3, "bogus": 1}}', r"settings are not a map's"),
    ],
)
def test_place_with_a_bad_map_header_is_one_line(tmp_path: Path, header: str, message: str) -> None:
    folder = tmp_path / "map"
    folder.mkdir()
    (folder / "map.json").write_text(header)
    tasks = tmp_path / "tasks.csv"
    tasks.write_text("x,y,z,qx,qy,qz,qw\n0.4,0.1,0.3,0,0,0,1\n")
    command = [sys.executable, "-m", "feedback_ik.cli", "place", "--robot", "ur5", "--tasks", str(tasks)]
    completed = subprocess.run([*command, "--map", str(folder)], capture_output=True, text=True, check=False)
    assert completed.returncode == 2, completed.stderr[-2000:]
    assert completed.stderr.count("\n") == 1 and re.search(message, completed.stderr), completed.stderr


def test_maps_too_large_are_refused_before_any_solve(ur5: fik.Robot) -> None:
    """``--orientations 1000000000`` grew to 22.5 GB before the kernel killed it, and a map of
    540 M solves was accepted: both are refused up front, with the estimate."""
    from feedback_ik.exceptions import MemoryBudgetError

    with pytest.raises(InvalidParameterError, match=r"orientations must be an integer in \[1, 1000000\]"):
        ReachSettings(orientations=1_000_000_000)
    with pytest.raises(MemoryBudgetError, match=r"needs about .* GiB, more than 50% of this machine's memory"):
        reachability_map(ur5, ReachSettings(resolution=0.01, orientations=100_000))


def test_place_with_another_robots_map_names_both_and_a_refused_resume_shows_what_differs(
    ur5: fik.Robot, tmp_path: Path
) -> None:
    """``place`` with another robot's map said "unknown frame"; a refused resume dumped both
    full headers."""
    folder = tmp_path / "map"
    reachability_map(ur5, ReachSettings(resolution=0.4, orientations=1, max_seeds=1, frame="tool0"), out=folder)
    tasks = tmp_path / "tasks.csv"
    tasks.write_text("x,y,z,qx,qy,qz,qw\n0.4,0.1,0.3,0,0,0,1\n")
    command = [sys.executable, "-m", "feedback_ik.cli", "place", "--robot", "panda", "--tasks", str(tasks)]
    completed = subprocess.run([*command, "--map", str(folder)], capture_output=True, text=True, check=False)
    assert completed.returncode == 2
    assert re.search(r"is a map of robot 'ur5', not of 'panda'", completed.stderr), completed.stderr
    with pytest.raises(InvalidParameterError) as refused:
        reachability_map(ur5, ReachSettings(resolution=0.4, orientations=2, max_seeds=1, frame="tool0"), out=folder,
                         resume=True)  # fmt: skip
    message = str(refused.value)
    assert "settings: stored" in message and len(message) < 600, message


def test_a_map_made_with_the_default_frame_resumes_with_the_frame_named(ur5: fik.Robot, tmp_path: Path) -> None:
    """The API's default frame (None: the end effector) was stored as null and the command
    line's as "tool0", so the same map could not be resumed from the other. The header now
    stores the frame's name."""
    out = tmp_path / "map"
    with pytest.raises(KilledError):
        reachability_map(ur5, SMALL, out=out, progress=kill_after(1))
    assert json.loads((out / "map.json").read_text())["settings"]["frame"] == "tool0"
    named = ReachSettings(resolution=0.3, orientations=4, max_seeds=2, chunk_voxels=40, frame="tool0")
    resumed = reachability_map(ur5, named, out=out, resume=True)
    assert resumed.computed_chunks == -(-len(resumed.centres) // SMALL.chunk_voxels) - 1


@pytest.mark.parametrize("address", ["closed port", "not an address"])
def test_a_dask_address_that_does_not_answer_is_one_line(address: str, monkeypatch, capsys) -> None:
    """A scheduler address where nothing listens waited 30 s and ended in a traceback of
    distributed's internals. It is now refused in one line, naming the address."""
    from feedback_ik import reach
    from feedback_ik.cli import main

    if address == "closed port":
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            address = f"tcp://127.0.0.1:{probe.getsockname()[1]}"  # closed when the block ends
    monkeypatch.setattr(reach, "DASK_CONNECT_TIMEOUT", 2.0)
    assert main(["reach", "--robot", "ur5", "--resolution", "0.3", "--orientations", "2", "--dask", address]) == 2
    error = capsys.readouterr().err
    assert f"no Dask scheduler answered at {address!r} within 2 s" in error
    assert len(error.strip().splitlines()) == 1 and "Traceback" not in error


def test_the_slices_picture_tiles_its_voxels_with_no_gap_and_nothing_under_the_floor(reference, tmp_path: Path) -> None:
    """The slices were scattered squares that left white lines between voxels, and a layer
    under the base was drawn as reachable: now each layer is one image, every voxel of it a
    block of colour that meets its neighbours, and only layers at or above z = 0 are drawn."""
    pytest.importorskip("matplotlib", reason="the plot extra (matplotlib) draws the figure")
    import matplotlib.image

    from feedback_ik.plots import plot_reach_slices, reach_slice_heights

    assert reach_slice_heights(reference, 3, floor=None).min() < 0.0  # the map has layers under the base
    assert reach_slice_heights(reference, 3).min() >= 0.0 and len(reach_slice_heights(reference, 3)) == 3
    path = plot_reach_slices(reference, tmp_path / "slices.png", slices=3)
    picture = matplotlib.image.imread(path)[..., :3]
    # Inside the first slice's disk of voxels (the middle 40 % of the box its colours span, well
    # inside the disk), no white pixel: the voxels meet.
    white = np.all(picture > 0.97, axis=2)
    first_panel = picture[:, : picture.shape[1] // 4]
    coloured = first_panel.max(axis=2) - first_panel.min(axis=2) > 0.15
    rows, columns = np.nonzero(coloured)
    top, bottom, left, right = rows.min(), rows.max(), columns.min(), columns.max()
    inside = white[
        int(top + 0.3 * (bottom - top)) : int(top + 0.7 * (bottom - top)),
        int(left + 0.3 * (right - left)) : int(left + 0.7 * (right - left)),
    ]
    assert inside.size > 1000 and inside.mean() == 0.0, f"{inside.mean():.1%} white inside the first slice"
