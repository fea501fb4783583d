"""Hard inputs, round 2: flags that were silently reinterpreted, outputs that could destroy
output, interrupted runs, numeric types, complex values and nearly coincident waypoints."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
import tracemalloc
import warnings
from functools import cache
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.cli import main
from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.plots import plot_result
from feedback_ik.trajectories import PoseCoordinatesTrajectory


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--save", "{tmp}/run.npz", "--html", "{tmp}/run.npz"], r"--save and --html both write"),
        (["--save", "{tmp}"], r"--save .* is a directory"),
        (["--save", "{tmp}/missing/run.npz"], r"the folder .*missing does not exist"),
        (["--duration", "0"], r"--duration must be a positive number of seconds, got 0\.0"),
        (["--dt=-1e-3"], r"--dt must be a positive number"),
        (["--loop"], r"--loop replays a --view run"),
        (["--log-every", "0"], r"--log-every must be a positive number of steps, got 0"),
    ],
)
def test_track_refuses_bad_flags_before_running(flags, message, tmp_path, capsys) -> None:
    arguments = [flag.replace("{tmp}", str(tmp_path)) for flag in flags]
    start = time.perf_counter()
    assert main(["track", *arguments]) == 2
    assert time.perf_counter() - start < 2.0  # refused up front, not after a 10 s run
    error = capsys.readouterr().err
    assert error.startswith("feedback-ik: error: ")
    import re

    assert re.search(message, error), error


def _interrupt_once_loaded(library: str | None) -> subprocess.CompletedProcess[str]:
    """A long run started as from a terminal, Ctrl-C sent as soon as the process has mapped
    ``library`` (read from ``/proc/<pid>/maps``: so the signal lands in start-up, wherever the
    machine's load puts it), or 4 s in for ``None``, then again every 5 s while it runs, as a
    user would.

    The run starts with Ctrl-C's default disposition: a child inherits an ignored SIGINT, and
    in full runs of the suite the worker running this test had come to ignore it."""
    process = subprocess.Popen(
        [sys.executable, "-m", "feedback_ik.cli", "track", "--robot", "talos", "--duration", "600"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    maps, waited = f"/proc/{process.pid}/maps", 0
    if library is None:
        time.sleep(4.0)
    while library is not None and process.poll() is None:
        with open(maps, encoding="utf-8", errors="replace") as file:
            if library in file.read():
                break
        time.sleep(0.002)
        waited += 1
        if waited > 60_000:  # two minutes or more: the library's name is not what this test knows
            process.kill()
            pytest.fail(f"the run never mapped {library}")
    for _ in range(12):
        process.send_signal(signal.SIGINT)
        try:
            out, error = process.communicate(timeout=5)
            return subprocess.CompletedProcess(process.args, process.returncode, out, error)
        except subprocess.TimeoutExpired:
            continue
    process.kill()
    pytest.fail("the run did not stop on Ctrl-C within 60 s")


@pytest.mark.skipif(not os.path.exists("/proc/self/maps"), reason="reads the child's memory maps in /proc (Linux)")
@pytest.mark.parametrize("library", ["_multiarray_umath", "pinocchio_pywrap", None])
def test_ctrl_c_is_one_line_and_exit_130_start_up_included(library: str | None) -> None:
    """Ctrl-C while the command line imports NumPy, or Pinocchio, or once the run is under way:
    the package's names load on first use, inside the command's handling of Ctrl-C."""
    completed = _interrupt_once_loaded(library)
    assert completed.returncode == 130, completed.stderr[-2000:]
    assert completed.stderr.strip().splitlines() == ["feedback-ik: interrupted"]


def test_a_failed_save_raises_a_project_error_and_leaves_no_partial_file(tmp_path) -> None:
    robot = fik.load_robot("scara")
    result = fik.FeedbackIK(robot, fik.PositionYawTask("tool")).track(
        fik.PaperTrajectory(reachable=True, duration=0.05), progress=False
    )
    good = tmp_path / "run.npz"
    result.save(good)
    before = good.read_bytes()
    with pytest.raises(InvalidParameterError, match=r"cannot write the run to /proc/self/run\.npz"):
        result.save("/proc/self/run.npz")
    result.save(good)  # rewriting goes through a temporary file, renamed over the old one
    assert good.read_bytes() == before
    assert [path.name for path in tmp_path.iterdir()] == ["run.npz"]


def test_dt_takes_any_real_number_but_not_a_boolean(ur5: fik.Robot) -> None:
    solver = fik.FeedbackIK(ur5, fik.PoseTask("tool0"), dt=np.float32(1e-3))
    assert solver.dt == pytest.approx(1e-3)
    with pytest.raises(InvalidParameterError, match=r"dt must be a positive number of seconds, got True"):
        fik.FeedbackIK(ur5, fik.PoseTask("tool0"), dt=True)


def test_complex_targets_are_refused(ur5: fik.Robot) -> None:
    controller = fik.FeedbackController(fik.FeedbackIK(ur5, fik.PositionTask("tool0")))
    with pytest.raises(InvalidParameterError, match="complex values"):
        controller.step(np.array([0.1 + 1j, 0.2, 0.3]))
    pose = ur5.transform_frame_to_world(ur5.home).homogeneous.astype(complex)
    with pytest.raises(InvalidParameterError, match="complex values"):
        fik.solve(ur5, pose)


def test_waypoints_nearly_on_top_of_each_other_are_refused() -> None:
    with pytest.raises(InvalidParameterError, match=r"waypoints 1 and 2 are [\d.e-]+ s apart"):
        fik.WaypointTrajectory([0.0, 0.5, 0.5 + 1e-15, 1.0], np.zeros((4, 3)))
    spline = fik.WaypointTrajectory([0.0, 0.5, 0.5 + 1e-6, 1.0], np.array([[0.0], [1.0], [1.0], [0.0]]))
    assert np.abs(spline.positions(np.linspace(0.0, 1.0, 101))).max() < 10.0


def test_module_entry_point_runs(tmp_path) -> None:
    """``python -m feedback_ik.cli`` is the same command (used above for the interrupt)."""
    done = subprocess.run(
        [sys.executable, "-m", "feedback_ik.cli", "robots", "--json"], capture_output=True, text=True, env=os.environ
    )
    assert done.returncode == 0 and '"talos"' in done.stdout


@pytest.mark.parametrize("dt", [1e-7, 1e-300])
def test_a_run_too_large_for_memory_is_refused_up_front(dt: float) -> None:
    solver = fik.FeedbackIK(fik.load_robot("scara"), fik.PositionYawTask("tool"), dt=dt)
    tracemalloc.start()
    try:
        with pytest.raises(InvalidParameterError, match=r"logs need about .* GiB, more than 50% of this machine"):
            solver.track(fik.PaperTrajectory(), progress=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 2**20  # refused before anything of the run's size is allocated


def test_an_interrupted_write_leaves_the_old_file_and_no_partial_one(tmp_path) -> None:
    from feedback_ik.files import write_atomically

    good = tmp_path / "page.html"
    good.write_text("<html>good</html>", encoding="utf-8")

    def interrupted(partial):
        partial.write_text("<html>half", encoding="utf-8")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomically(good, interrupted, "HTML page")
    assert good.read_text(encoding="utf-8") == "<html>good</html>"
    assert [path.name for path in tmp_path.iterdir()] == ["page.html"]


def test_plots_and_pages_are_written_whole_and_a_bad_image_suffix_is_refused(tmp_path) -> None:
    pytest.importorskip("matplotlib", reason="the plot extra (matplotlib) draws the figures")
    robot = fik.load_robot("scara")
    result = fik.FeedbackIK(robot, fik.PositionYawTask("tool")).track(
        fik.PaperTrajectory(reachable=True, duration=0.05), progress=False
    )
    figure = tmp_path / "run.png"
    plot_result(result, figure)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    before = figure.read_bytes()
    with pytest.raises(fik.FeedbackIKError, match=r"the suffix '\.txt' is not an image format; expected one of"):
        plot_result(result, tmp_path / "run.txt")
    assert figure.read_bytes() == before
    assert sorted(path.name for path in tmp_path.iterdir()) == ["run.png"]
    code = main(["track", "--duration", "0.05", "--plot", str(tmp_path / "run.txt")])
    assert code == 2


HUGE = 2**70  # beyond int64: numpy and numba cannot hold it


def _integer_argument_cases() -> list[tuple[str, Any]]:
    """Every integer argument of the public API, each given :data:`HUGE`."""
    from feedback_ik.reach import ReachSettings, place_base, reachability_map

    def ur5() -> fik.Robot:
        return fik.load_robot("ur5")

    def home_target(robot: fik.Robot) -> Any:
        return robot.transform_frame_to_world(robot.home)

    def scara_run(**options: Any) -> Any:
        return fik.FeedbackIK(fik.load_robot("scara"), fik.PositionYawTask("tool")).track(
            fik.PaperTrajectory(reachable=True, duration=0.01), progress=False, **options
        )

    @cache
    def small_map() -> Any:
        return reachability_map(ur5(), ReachSettings(resolution=0.3, orientations=1))

    def place(**options: Any) -> Any:
        robot = ur5()
        return place_base(robot, [home_target(robot)], small_map(), **options)

    return [
        ("solve max_seeds", lambda: fik.solve(ur5(), home_target(ur5()), max_seeds=HUGE)),
        ("solve iterations_per_seed", lambda: fik.solve(ur5(), home_target(ur5()), iterations_per_seed=HUGE)),
        ("solve_many workers", lambda: fik.solve_many(ur5(), [home_target(ur5())], workers=HUGE)),
        ("solve_many seed", lambda: fik.solve_many(ur5(), [home_target(ur5())], workers=1, seed=HUGE)),
        ("solve_many chunk_size", lambda: fik.solve_many(ur5(), [home_target(ur5())], workers=1, chunk_size=HUGE)),
        ("solve_many max_seeds", lambda: fik.solve_many(ur5(), [home_target(ur5())], workers=1, max_seeds=HUGE)),
        ("track log_every", lambda: scara_run(log_every=HUGE)),
        ("task priority", lambda: fik.FeedbackIK(ur5(), fik.PoseTask("tool0", priority=HUGE))),
        ("scene color", lambda: fik.Scene().add_box("box", size=(0.1, 0.1, 0.1), position=(0, 0, 1), color=HUGE)),
        ("reach orientations", lambda: ReachSettings(orientations=HUGE)),
        ("reach max_seeds", lambda: ReachSettings(max_seeds=HUGE)),
        ("reach iterations_per_seed", lambda: ReachSettings(iterations_per_seed=HUGE)),
        ("reach seed", lambda: ReachSettings(seed=HUGE)),
        ("reach chunk_voxels", lambda: ReachSettings(chunk_voxels=HUGE)),
        ("reach workers", lambda: reachability_map(ur5(), ReachSettings(resolution=0.5, orientations=1), workers=HUGE)),
        ("place yaws", lambda: place(yaws=HUGE)),
        ("place checked", lambda: place(checked=HUGE)),
    ]


@pytest.mark.parametrize(
    ("name", "call"), _integer_argument_cases(), ids=lambda value: value if isinstance(value, str) else ""
)
def test_every_integer_argument_beyond_int64_is_taken_or_refused_by_name(name: str, call: Any) -> None:
    """An integer larger than int64 either means what it says (a bound that is never reached)
    or is refused by a project error naming the argument: never ``OverflowError`` or a raw
    traceback from numpy or numba."""
    try:
        call()
    except fik.FeedbackIKError as error:
        argument = name.split()[-1]
        assert argument in str(error) or argument.replace("_", " ") in str(error), (name, str(error))


def _children(pid: int) -> set[int]:
    """The live processes whose parent is ``pid`` (from ``/proc``)."""
    found = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat", encoding="utf-8") as file:
                    fields = file.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                found.add(int(entry))
    return found


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", encoding="utf-8") as file:
            return file.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


POOLS = {
    "solve_many": (
        "import numpy as np, feedback_ik as fik\n"
        "robot = fik.load_robot('ur5'); rng = np.random.default_rng(0)\n"
        "targets = np.array([robot.transform_frame_to_world(robot.random_configuration(rng)).homogeneous "
        "for _ in range(2000)])\n"
        "fik.solve_many(robot, np.tile(targets, (200, 1, 1)), workers=2)\n"
    ),
    "reachability_map": (
        "import feedback_ik as fik\n"
        "from feedback_ik.reach import ReachSettings, reachability_map\n"
        "reachability_map(fik.load_robot('ur5'), ReachSettings(resolution=0.02, orientations=32), workers=2)\n"
    ),
}


@pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="reads the processes' parents in /proc (Linux)")
@pytest.mark.parametrize("pool", sorted(POOLS))
def test_pool_workers_end_when_their_parent_is_killed(pool: str) -> None:
    """``SIGKILL`` of the parent (what the out-of-memory killer sends) leaves no worker behind:
    each worker was 170 MB, and they used to run on, orphaned."""
    parent = subprocess.Popen([sys.executable, "-c", POOLS[pool]], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    workers: set[int] = set()
    for _ in range(6000):  # until both workers run (up to two minutes on a loaded machine)
        workers = _children(parent.pid)
        if len(workers) >= 2 or parent.poll() is not None:
            break
        time.sleep(0.02)
    assert len(workers) >= 2 and parent.poll() is None, parent.stderr.read().decode()[-2000:] if parent.stderr else ""
    time.sleep(0.5)  # the workers have started their initializers
    workers = _children(parent.pid)
    parent.kill()
    parent.wait()
    for _ in range(300):  # the kernel's signal is at once; the watcher thread's within a second
        if not any(_alive(pid) for pid in workers):
            break
        time.sleep(0.1)
    left = [pid for pid in workers if _alive(pid)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert left == [], f"{len(left)} of {len(workers)} workers outlived their parent"


@pytest.mark.parametrize(
    ("flag", "value", "message"),
    [
        (
            "--plot",
            "/no/such/folder/map.png",
            r"--plot /no/such/folder/map\.png: the folder /no/such/folder does not exist",
        ),
        ("--html", "/proc/map.html", r"--html /proc/map\.html cannot be written"),
        ("--plot", "map.txt", r"--plot map\.txt: expected an image file"),
    ],
)
def test_reach_checks_its_outputs_before_the_map(flag: str, value: str, message: str, tmp_path) -> None:
    """A map of a million solves (hours) is not computed only to be lost to an output path that
    cannot be written: the command refuses at once (the map would not finish in the timeout)."""
    command = [
        sys.executable,
        "-m",
        "feedback_ik.cli",
        "reach",
        "--robot",
        "panda",
        "--resolution",
        "0.01",
        flag,
        value,
    ]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=tmp_path, check=False)
    assert completed.returncode == 2, completed.stderr[-2000:]
    import re

    assert re.search(message, completed.stderr), completed.stderr
    assert completed.stderr.strip().count("\n") == 0


@pytest.mark.parametrize("kind", ["device", "fifo"])
def test_a_scene_that_is_not_a_file_is_refused_at_once(kind: str, tmp_path) -> None:
    """``--scene /dev/zero`` read until memory ran out, and a FIFO hung: both are refused
    before any read (in a child, so that a hang fails the test instead of the suite)."""
    path = "/dev/zero" if kind == "device" else str(tmp_path / "scene.toml")
    if kind == "fifo":
        os.mkfifo(path)
    code = f"import feedback_ik as fik; fik.load_scene({path!r})"
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert completed.returncode == 1
    assert "is not a regular file (a device, a pipe or a folder)" in completed.stderr.splitlines()[-1]


def test_a_waypoint_table_with_a_byte_order_mark_and_an_npz_that_expands_too_far(tmp_path) -> None:
    """A spreadsheet's UTF-8 BOM was part of the first column's name (refused with columns that
    printed identically); an .npz of 300 MiB once decompressed (a few hundred kB on disk) is
    refused before it is decompressed."""
    from feedback_ik.exceptions import InvalidParameterError
    from feedback_ik.inputs import read_waypoints

    table = tmp_path / "waypoints.csv"
    table.write_text("t,x,y,z\n0,0.4,0,0.4\n1,0.4,0.1,0.4\n", encoding="utf-8-sig")
    kind, trajectory = read_waypoints(table)
    assert kind == "position" and trajectory.duration == 1.0
    bomb = tmp_path / "waypoints.npz"
    np.savez_compressed(bomb, t=np.zeros(2), position=np.zeros((13_000_000, 3)))
    assert bomb.stat().st_size < 2**20
    with pytest.raises(InvalidParameterError, match=r"holds 29\d\.\d MiB once decompressed; at most 256 MiB is read"):
        read_waypoints(bomb)


def test_a_stack_too_large_for_its_dense_systems_is_refused_before_it_is_bound(panda: fik.Robot) -> None:
    """2,000 position tasks on one level built 6,000 x 6,000 systems for 52 s before the first
    step (6.6 s a step at 1,000 tasks), with nothing refused. The number of tasks is checked
    before any is bound, and each level's rows before its systems exist; a large stack spread
    over priorities still binds."""
    frames = panda.frame_names

    def tasks(count: int, per_level: int) -> list[fik.Task]:
        return [fik.PositionTask(frames[i % len(frames)], name=f"t{i}", priority=i // per_level) for i in range(count)]

    with pytest.raises(InvalidParameterError, match=r"a stack of 1001 tasks: at most 1000"):
        fik.FeedbackIK(panda, tasks(1001, 1001))
    with pytest.raises(InvalidParameterError, match=r"the 342 tasks of priority 0 have 1026 rows.* at most 1024 rows"):
        fik.FeedbackIK(panda, tasks(342, 342))
    assert len(fik.FeedbackIK(panda, tasks(600, 300)).stepper.levels) == 2


_UNDER_A_LIMIT = """
import json, resource, sys
import feedback_ik as fik
from feedback_ik.cli import main
from feedback_ik.memory import memory_limit
status = dict(line.split(":", 1) for line in open("/proc/self/status").read().splitlines() if ":" in line)
mapped = int(status["VmSize"].split()[0]) * 1024
resource.setrlimit(resource.RLIMIT_AS, (mapped + 2 * 2**30, resource.RLIM_INFINITY))  # 2 GiB more than now
limit = memory_limit()
print(json.dumps({"bytes": limit.bytes, "source": limit.source}))
sys.exit(main(sys.argv[1:]))
"""


def _under_a_limit(*flags: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", _UNDER_A_LIMIT, *flags], capture_output=True, text=True, env=os.environ, timeout=600
    )


def test_the_memory_budget_is_the_limit_that_applies_not_the_machines_memory(tmp_path) -> None:
    """Under ``ulimit -v`` (2 GiB above what the process maps) a 10 s run at dt = 1 us (1e7
    samples, about 5 GB of logs and references) was accepted against half the machine's
    23.5 GiB and died in numpy's allocation (``_ArrayMemoryError`` while sampling its circle).
    The budget is now half of what the limit leaves, and the run is refused first, naming the
    limit."""
    done = _under_a_limit("track", "--robot", "ur5", "--dt", "1e-6", "--duration", "10", "--json")
    limit = json.loads(done.stdout.splitlines()[0])
    assert limit["bytes"] <= 2 * 2**30 and "ulimit -v" in limit["source"]
    assert done.returncode == 2, done.stderr[-2000:]
    assert "MemoryError" not in done.stderr and "Traceback" not in done.stderr
    assert re.search(r"need about .* GiB, more than 50% of what the ulimit -v limit", done.stderr)


def test_the_outputs_written_from_a_run_count_in_its_memory_budget(tmp_path) -> None:
    """The logs of this run fit the budget, but its CSV (64 B a number while written, measured
    32-46) does not: it was accepted, and the write ran 1.5-3.5x over the estimate. It is now
    refused before the run, naming the CSV; without --save the same run goes through."""
    flags = ("track", "--robot", "ur5", "--dt", "1e-5", "--duration", "5", "--json")
    done = _under_a_limit(*flags, "--save", str(tmp_path / "run.csv"))
    assert done.returncode == 2, done.stderr[-2000:]
    assert re.search(r"whose logs and the csv written from them need about", done.stderr)
    assert not (tmp_path / "run.csv").exists()
    assert _under_a_limit(*flags).returncode == 0


def test_a_cgroup_memory_limit_is_read_from_the_group_and_its_parents(tmp_path) -> None:
    """v2 (``memory.max``) and v1 (``memory.limit_in_bytes``) limits, a parent's binding its
    child, and "max" or v1's 2^63 as no limit."""
    from feedback_ik.memory import cgroup_memory_limit

    proc = tmp_path / "cgroup"
    (tmp_path / "a" / "b").mkdir(parents=True)
    (tmp_path / "a" / "memory.max").write_text("3221225472\n")
    (tmp_path / "a" / "b" / "memory.max").write_text("max\n")
    proc.write_text("0::/a/b\n")
    assert cgroup_memory_limit(tmp_path, proc) == 3 * 2**30
    (tmp_path / "a" / "b" / "memory.max").write_text("1073741824\n")
    assert cgroup_memory_limit(tmp_path, proc) == 2**30
    v1 = tmp_path / "v1"
    (v1 / "memory" / "docker" / "x").mkdir(parents=True)
    (v1 / "memory" / "memory.limit_in_bytes").write_text("9223372036854771712\n")
    (v1 / "memory" / "docker" / "x" / "memory.limit_in_bytes").write_text("536870912\n")
    proc.write_text("5:cpu:/\n4:memory:/docker/x\n0::/\n")
    assert cgroup_memory_limit(v1, proc) == 2**29
    (v1 / "memory" / "docker" / "x" / "memory.limit_in_bytes").write_text("9223372036854771712\n")
    assert cgroup_memory_limit(v1, proc) == float("inf")


NAN_QUATERNION = ["0.4", "0.1", "0.4", "nan", "0", "0", "1"]


@pytest.mark.parametrize("where", ["--target", "target file", "task file", "waypoint file", "scene"])
def test_a_nan_quaternion_is_refused_by_the_one_pose_check(where: str, tmp_path, capsys) -> None:
    """``abs(norm - 1) > 1e-6`` is False for a NaN norm, so a NaN quaternion passed each of
    four copies of the check. Every pose given as numbers now goes through
    ``checks.pose_from_xyzquat`` (``unit_quaternion`` for an obstacle), which refuses it."""
    table = tmp_path / "poses.csv"
    table.write_text("x,y,z,qx,qy,qz,qw\n" + ",".join(NAN_QUATERNION) + "\n")
    if where == "scene":
        with pytest.raises(InvalidParameterError, match=r"obstacle 'box' quaternion \(qx, qy, qz, qw\) has non-finite"):
            fik.Scene().add_box("box", [0.1, 0.1, 0.1], [0.5, 0.0, 0.2], quaternion=[float("nan"), 0.0, 0.0, 1.0])
        return
    if where == "waypoint file":
        waypoints = tmp_path / "path.csv"
        waypoints.write_text("t,x,y,z,qx,qy,qz,qw\n0,0.4,0.1,0.4,0,0,0,1\n1," + ",".join(NAN_QUATERNION) + "\n")
        flags = ["track", "--robot", "ur5", "--trajectory", str(waypoints)]
    elif where == "--target":
        flags = ["solve", "--robot", "ur5", "--target", *NAN_QUATERNION]
    elif where == "target file":
        flags = ["solve", "--robot", "ur5", "--target-file", str(table)]
    else:
        flags = ["place", "--robot", "ur5", "--tasks", str(table)]
    assert main(flags) == 2
    error = capsys.readouterr().err
    assert "has non-finite values" in error, error  # a file's table is refused whole, a --target by its part
    assert where != "--target" or "target 0 quaternion (qx, qy, qz, qw) has non-finite values" in error, error
    assert len(error.strip().splitlines()) == 1


_INERTIAL = '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>'
_FREE_JOINT_URDF = (
    '<robot name="{kind}"><link name="world"/>'
    f'<link name="base">{_INERTIAL}</link><link name="l1">{_INERTIAL}</link>'
    '<joint name="free" type="{kind}"><parent link="world"/><child link="base"/><axis xyz="0 0 1"/></joint>'
    '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0.5 0 0"/>'
    '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
)


@pytest.mark.parametrize("kind", ["planar", "floating"])
def test_a_urdfs_own_planar_or_floating_joint_raises_no_numpy_warning(kind: str) -> None:
    """Loading such a URDF printed numpy's "invalid value encountered in add": the home's
    mid-limits were taken of its infinite limits, -inf + inf. Loading, a run and a solve are now
    silent under warnings as errors."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", fik.FeedbackIKWarning)  # a planar robot's z is out of its reach, and says so
        robot = fik.load_urdf(_FREE_JOINT_URDF.format(kind=kind), end_effector="l1")
        assert np.isfinite(robot.home).all()
        start = robot.transform_frame_to_world(robot.home)
        fik.FeedbackIK(robot, fik.PositionTask("l1")).track(
            PoseCoordinatesTrajectory(fik.CirclePoseTrajectory(start, radius=0.02, duration=0.05)), progress=False
        )
        goal = start.translation + np.array([0.05, 0.02, 0.0])
        assert fik.solve(robot, goal, frame=None, task=fik.PositionTask("l1")).success


def test_a_circles_start_pose_is_checked_as_every_pose_is() -> None:
    """A NaN or sheared start pose made a circle of NaN or sheared poses, found (or not) only
    when a run sampled it."""
    sheared = pin.SE3(np.diag([1.0, 1.0, 2.0]), np.zeros(3))
    with pytest.raises(InvalidParameterError, match=r"the circle's start pose .*rotation"):
        fik.CirclePoseTrajectory(sheared)
    broken = pin.SE3(np.eye(3), np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(InvalidParameterError, match=r"the circle's start pose is not finite"):
        fik.CirclePoseTrajectory(broken)
