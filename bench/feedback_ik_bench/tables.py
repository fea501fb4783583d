"""Benchmarks that print measured figures: never typed in, always as ratios or rates.

* :func:`bench_step` times the feedback loop's step on a tracking run and, in the same
  process, a bare Pinocchio ``framesForwardKinematics`` + ``computeFrameJacobian`` pair on
  the same model, and reports their ratio (these machines are noisy; the ratio travels).
* :func:`bench_methods` runs feedback IK and the baselines (Pinocchio's classic CLIK, pink,
  the paper's NN) on the same robots, trajectories and dt, and tabulates per-axis IAE, the
  largest error and the time per step (median of repeats), with each method's speed ratio
  to pink measured in the same run.
* :func:`bench_solve` runs TRAC-IK's protocol for the one-call pose solve: random joint
  configurations within the limits, forward kinematics gives the target, the solve starts
  from the mid-limit nominal configuration, success means a pose error ``<= 1e-5`` within
  a 5 ms budget, and the time of every solve, failures included, is counted.
"""

from __future__ import annotations

import os
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from feedback_ik.exceptions import InvalidParameterError
from feedback_ik.integrator import FeedbackIK
from feedback_ik.laws import PDSMCLaw, ProportionalLaw
from feedback_ik.limits import nominal_configuration
from feedback_ik.maps import DampedLeastSquares, JacobianTranspose
from feedback_ik.results import TrackingResult
from feedback_ik.robot import Robot
from feedback_ik.robots import load_robot
from feedback_ik.solve import solve
from feedback_ik.standard_paths import se3_test_path
from feedback_ik.tasks import PoseTask, PositionYawTask
from feedback_ik.trajectories import PaperTrajectory, Trajectory

#: TRAC-IK's published figures (its README): solve rate [%] and mean time [ms], timeouts included.
TRAC_IK_PUBLISHED = {"ur5": (99.17, 0.37), "panda": (99.88, 0.37)}


def bare_pair_us(robot: Robot, configurations: list[np.ndarray]) -> float:
    """Mean time of one ``framesForwardKinematics`` + ``computeFrameJacobian`` pair [us]."""
    model, data = robot.model, robot.data
    frame_id = robot.frame_id(robot.end_effector)
    frames_forward, frame_jacobian, world_aligned = (
        pin.framesForwardKinematics,
        pin.computeFrameJacobian,
        pin.LOCAL_WORLD_ALIGNED,
    )
    start = time.perf_counter()
    for q in configurations:
        frames_forward(model, data, q)
        frame_jacobian(model, data, q, frame_id, world_aligned)
    return 1e6 * (time.perf_counter() - start) / len(configurations)


def bench_step(repeats: int = 7, compiled: bool = True) -> dict[str, Any]:
    """The SCARA paper run (PD+SMC, J^T, dt = 1 ms, 10,001 samples) against the bare kinematics
    pair timed between those runs, medians of ``repeats``: the wall clock around ``track()`` per
    step (the headline), and the loop alone (a sub-figure)."""
    robot = load_robot("scara")
    solver = FeedbackIK(robot, PositionYawTask("tool"), PDSMCLaw(), JacobianTranspose(), dt=1e-3, compiled=compiled)
    trajectory = PaperTrajectory(reachable=False)
    rng = np.random.default_rng(0)
    configurations = [robot.random_configuration(rng) for _ in range(10_001)]
    solver.track(PaperTrajectory(duration=0.01))  # warm-up: loads the compiled step
    step_us, wall_us, pair_us = [], [], []
    steps = 0
    for _ in range(repeats):
        start = time.perf_counter()
        result = solver.track(trajectory, progress=False)
        wall_us.append(1e6 * (time.perf_counter() - start) / max(result.steps - 1, 1))
        steps = result.steps
        step_us.append(result.us_per_step)
        pair_us.append(bare_pair_us(robot, configurations))
    pair = statistics.median(pair_us)
    return {
        "robot": "scara",
        "trajectory": trajectory.name,
        "steps": steps,
        "compiled": solver.uses_compiled_step,
        "wall_us_per_step": statistics.median(wall_us),
        "wall_ratio": statistics.median(wall_us) / pair,
        "us_per_step": statistics.median(step_us),
        "us_per_bare_pair": pair,
        "ratio": statistics.median(step_us) / pair,
        "repeats": repeats,
    }


#: The peers of ``feedback-ik-bench --solve --peers all`` (:mod:`feedback_ik_bench.baselines.solve_peers`).
SOLVE_PEERS = ("trac-ik", "rtb-lm", "eaik", "ikpy")
#: ikpy takes about 15 ms a target: it gets this many of them.
IKPY_SAMPLES = 200


def bench_solve(
    name: str, samples: int = 10_000, seed: int = 0, timeout: float = 5e-3, peers: tuple[str, ...] = ()
) -> dict[str, Any]:
    """TRAC-IK's protocol on one robot (see the module docstring), and ``peers`` on the same
    targets from the same seed, each timed by the wall clock around its public call and each
    answer checked by our forward kinematics (:func:`feedback_ik_bench.baselines.solve_peers.run_peer`).
    ``name`` is a stock robot, or ``"iiwa"`` for pybullet's KUKA iiwa."""
    from .baselines.solve_peers import load_benchmark_robot, summarize, time_peer

    robot = load_benchmark_robot(name)
    rng = np.random.default_rng(seed)
    targets = [robot.transform_frame_to_world(robot.random_configuration(rng)) for _ in range(samples)]
    nominal = nominal_configuration(robot)
    warm_up = time.perf_counter()
    solve(robot, robot.transform_frame_to_world(robot.home), q0=nominal)  # loads the compiled step
    warm_up = time.perf_counter() - warm_up
    made = [_make_solve_peer(peer, robot) for peer in peers]
    timed = [peer for peer in made if not isinstance(peer, dict)]
    analytic, no_analytic = _analytic_stage(robot) if "eaik" in peers else (None, "")
    analytic_results: list[Any] = []
    analytic_walls: list[float] = []
    peer_times: list[list[np.ndarray]] = [[] for _ in timed]
    peer_answers: list[list[Any]] = [[] for _ in timed]
    results, walls = [], []
    clock = time.perf_counter
    # Chunks of targets in turn between us and each peer, so that the machine's load falls on all alike.
    for first in range(0, samples, _CHUNK):
        for target in targets[first : first + _CHUNK]:  # the wall clock around the public call, set-up included
            start = clock()
            results.append(solve(robot, target, q0=nominal, timeout=timeout, rng=rng))
            walls.append(clock() - start)
        if analytic is not None:  # every branch, by solve's analytic stage
            for target in targets[first : first + _CHUNK]:
                start = clock()
                analytic_results.append(solve(robot, target, q0=nominal, analytic=True, all_solutions=True))
                analytic_walls.append(clock() - start)
        for index, peer in enumerate(timed):
            part = targets[first : first + _CHUNK]
            if peer.name == "ikpy":  # about 15 ms a target: a subsample
                part = part[: max(0, IKPY_SAMPLES - sum(len(t) for t in peer_times[index]))]
            chunk_seconds, chunk_answers = time_peer(peer, part, nominal)
            peer_times[index].append(chunk_seconds)
            peer_answers[index] += chunk_answers
    seconds = np.array(walls)
    successes = sum(r.success for r in results)
    figures = {
        "robot": name,
        "samples": samples,
        "tolerance": 1e-5,
        "timeout_ms": 1e3 * timeout,
        "success_rate": 100.0 * successes / samples,
        "mean_ms": 1e3 * float(seconds.mean()),
        "median_ms": 1e3 * float(np.median(seconds)),
        "p99_ms": 1e3 * float(np.percentile(seconds, 99)),
        "max_ms": 1e3 * float(seconds.max()),  # the worst call, against the timeout
        "over_timeout": int((seconds > timeout).sum()),
        "inside_mean_ms": 1e3 * float(np.mean([r.seconds for r in results])),
        "verified_by_fk": _verified(robot, targets, results),
        "mean_iterations": float(np.mean([r.iterations for r in results])),
        "mean_seeds": float(np.mean([r.seeds for r in results])),
        "warm_up_ms": 1e3 * warm_up,
    }
    if name in TRAC_IK_PUBLISHED:
        rate, mean_ms = TRAC_IK_PUBLISHED[name]
        figures["trac_ik_published"] = {"success_rate": rate, "mean_ms": mean_ms}
    rows = iter(
        summarize(peer, robot, targets[: len(answers)], np.concatenate(times), answers)
        for peer, times, answers in zip(timed, peer_times, peer_answers, strict=True)
    )
    figures["peers"] = [peer if isinstance(peer, dict) else next(rows) for peer in made]
    if analytic_results:
        figures["analytic"] = _analytic_figures(robot, targets, analytic_results, np.array(analytic_walls))
        eaik = next((peer for peer in timed if peer.name == "eaik"), None)
        figures["analytic"]["batch"] = _analytic_batch_figures(robot, targets, nominal, eaik)
    elif "eaik" in peers:
        figures["analytic"] = {"skipped": no_analytic}
    for row in figures["peers"]:
        if row.get("mean_ms"):
            row["our_mean_over_theirs"] = figures["mean_ms"] / row["mean_ms"]
    return figures


#: Targets per turn when :func:`bench_solve` interleaves us and the peers.
_CHUNK = 250


def _analytic_stage(robot: Robot) -> tuple[Any, str]:
    """The robot's analytic stage (:class:`~feedback_ik.analytic.AnalyticIK`) and ``""``, or
    ``None`` and why there is none."""
    from feedback_ik.analytic import AnalyticIK
    from feedback_ik.exceptions import SolverError

    try:
        return AnalyticIK(robot), ""
    except SolverError as error:
        return None, str(error)


def _analytic_figures(robot: Robot, targets: list[pin.SE3], results: list[Any], seconds: np.ndarray) -> dict[str, Any]:
    """``solve(..., analytic=True, all_solutions=True)``: success, wall time, branches, and
    the share of every returned branch that our FK finds within 1e-5 of its target."""
    branches = [len(result.solutions) for result in results]
    checked = good = 0
    for target, result in zip(targets, results, strict=True):
        for row in result.solutions:
            checked += 1
            error = float(np.linalg.norm(pin.log6(robot.transform_frame_to_world(row).actInv(target)).vector))
            good += error <= 1e-5
    return {
        "settings": "solve(robot, target, q0=nominal, analytic=True, all_solutions=True): EAIK's branches, wrapped "
        "into the limits, checked by our FK to 1e-5",
        "success_rate": 100.0 * sum(result.success for result in results) / len(results),
        "mean_us": 1e6 * float(seconds.mean()),
        "median_us": 1e6 * float(np.median(seconds)),
        "p99_us": 1e6 * float(np.percentile(seconds, 99)),
        "branches_mean": float(np.mean(branches)),
        "verified_by_fk": 100.0 * good / max(checked, 1),
    }


#: Times :func:`_analytic_batch_figures` runs each batch, in turns.
BATCH_REPEATS = 3


def _analytic_batch_figures(
    robot: Robot, targets: list[pin.SE3], nominal: np.ndarray, eaik: Any | None
) -> dict[str, Any]:
    """Every branch of every target in one call, ``AnalyticIK(robot).solutions_many(targets,
    q0=nominal)`` (set-up included), against the eaik peer's own ``IK_batched`` on the same
    targets (its raw branches: no wrapping, no check) when it runs, both on every core, in
    turns; every row we return is checked by our FK."""
    from feedback_ik.analytic import AnalyticIK

    clock, threads, ours, theirs = time.perf_counter, os.cpu_count() or 1, [], []
    for _ in range(BATCH_REPEATS):
        start = clock()
        rows = AnalyticIK(robot).solutions_many(targets, q0=nominal, threads=threads)
        ours.append(clock() - start)
        if eaik is not None:
            theirs.append(eaik.batch_seconds(targets, threads))
    checked = good = 0
    for target, found in zip(targets, rows, strict=True):
        for row in found:
            checked += 1
            good += float(np.linalg.norm(pin.log6(robot.transform_frame_to_world(row).actInv(target)).vector)) <= 1e-5
    ours_us = 1e6 * statistics.median(ours) / len(targets)
    theirs_us = 1e6 * statistics.median(theirs) / len(targets) if theirs else None
    return {
        "settings": f"AnalyticIK(robot).solutions_many(targets, q0=nominal, threads={threads}), set-up included, "
        f"against eaik's UrdfRobot.IK_batched on {threads} threads (its raw branches), median of {BATCH_REPEATS} "
        "in turns",
        "success_rate": 100.0 * sum(found.shape[0] > 0 for found in rows) / len(rows),
        "us_per_target": ours_us,
        "eaik_us_per_target": theirs_us,
        "ours_over_eaik": None if theirs_us is None else ours_us / theirs_us,
        "branches_mean": float(np.mean([found.shape[0] for found in rows])),
        "verified_by_fk": 100.0 * good / max(checked, 1),
    }


def _make_solve_peer(name: str, robot: Robot) -> Any:
    """The peer, or the row saying why there is none (its library is missing, or it cannot take this robot)."""
    from .baselines.solve_peers import make_peer

    try:
        return make_peer(name, robot)
    except (ImportError, ValueError) as error:
        return {"peer": name, "skipped": str(error)}


def _verified(robot: Robot, targets: list[pin.SE3], results: list[Any], tolerance: float = 1e-5) -> float:
    """The share [%] of the reported successes whose pose error, by our own forward kinematics, is
    within ``tolerance``."""
    successes = [(target, result) for target, result in zip(targets, results, strict=True) if result.success]
    good = sum(
        float(np.linalg.norm(pin.log6(robot.transform_frame_to_world(result.q).actInv(target)).vector)) <= tolerance
        for target, result in successes
    )
    return 100.0 * good / max(len(successes), 1)


def bench_many(name: str, samples: int = 4_000, seed: int = 0, repeats: int = 3) -> dict[str, Any]:
    """:func:`~feedback_ik.batch.solve_many` on one and on two worker processes (the
    machine's cores), the same targets as :func:`bench_solve`, wall clock around each call
    (the workers' start included), ``repeats`` times each in turns (the median counts);
    checks that every call gives the same rows."""
    from feedback_ik.batch import solve_many

    robot = load_robot(name)
    rng = np.random.default_rng(seed)
    targets = [robot.transform_frame_to_world(robot.random_configuration(rng)) for _ in range(samples)]
    nominal = nominal_configuration(robot)
    solve(robot, targets[0], q0=nominal)  # loads the compiled step
    seconds: dict[int, list[float]] = {1: [], 2: []}
    results = []
    for _ in range(repeats):
        for workers in (1, 2):
            start = time.perf_counter()
            results.append(solve_many(robot, targets, workers=workers, q0=nominal))
            seconds[workers].append(time.perf_counter() - start)
    first = results[0]
    identical = all(
        np.array_equal(getattr(first, f), getattr(other, f))
        for other in results[1:]
        for f in ("q", "success", "iterations", "seeds")
    )
    rates = {workers: samples / statistics.median(times) for workers, times in seconds.items()}
    return {
        "robot": name,
        "samples": samples,
        "repeats": repeats,
        "success_rate": 100.0 * first.success_rate,
        "solves_per_second_1": rates[1],
        "solves_per_second_2": rates[2],
        "speed_up": rates[2] / rates[1],
        "identical": identical,
    }


def format_many(figures: dict[str, Any]) -> str:
    """One line for a :func:`bench_many` result."""
    return (
        f"{figures['robot']:10} solve_many: {figures['solves_per_second_1']:.0f} solves/s on 1 worker, "
        f"{figures['solves_per_second_2']:.0f} on 2 ({figures['speed_up']:.2f}x), "
        f"{figures['success_rate']:.2f} % solved, rows identical: {figures['identical']} "
        f"({figures['samples']} targets, median of {figures['repeats']} in turns)"
    )


def bench_reach(
    name: str = "panda", side: float = 0.4, resolution: float = 0.05, orientations: int = 32
) -> dict[str, Any]:
    """:func:`~feedback_ik.reach.reachability_map` over a cube of edge ``side`` [m] of the
    robot's map, centred half-way out along x from the reach ball's centre (reachable and
    unreachable voxels both), on one local worker, on two, and on a Dask cluster of two local
    worker processes (the ``scale`` extra, if installed), the wall clock around each call;
    checks that all give the same map."""
    from feedback_ik.reach import ReachSettings, reachability_map, voxel_centres

    robot = load_robot(name)
    ball, _ = robot.proven_reach_ball(robot.end_effector)
    assert ball is not None
    middle = np.asarray(ball.center) + np.array([0.5 * ball.radius, 0.0, 0.0])
    region = (tuple(middle - 0.5 * side), tuple(middle + 0.5 * side))
    settings = ReachSettings(resolution=resolution, orientations=orientations, frame=robot.end_effector, region=region)
    full = len(voxel_centres(robot, robot.end_effector, resolution))
    solve(robot, robot.transform_frame_to_world(robot.home))  # loads the compiled step
    runs: dict[str, tuple[Any, float]] = {}
    for label, workers in (("1 worker", 1), ("2 workers", 2)):
        start = time.perf_counter()
        runs[label] = (reachability_map(robot, settings, workers=workers), time.perf_counter() - start)
    try:
        import distributed
    except ImportError:
        distributed = None
    if distributed is not None:
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        with cluster, distributed.Client(cluster) as client:
            client.wait_for_workers(2)
            start = time.perf_counter()
            runs["dask, 2 workers"] = (reachability_map(robot, settings, client=client), time.perf_counter() - start)
    one = runs["1 worker"][0]
    return {
        "robot": name,
        "voxels": len(one.centres),
        "orientations": orientations,
        "resolution": resolution,
        "full_map_voxels": full,
        "solves": one.solves,
        "solved_share": float(one.solved.mean()),
        "solves_per_second": {label: one.solves / seconds for label, (_, seconds) in runs.items()},
        "speed_up": {label: runs["1 worker"][1] / seconds for label, (_, seconds) in runs.items()},
        "identical": {
            label: bool(np.array_equal(result.solved, one.solved) and np.array_equal(result.q, one.q, equal_nan=True))
            for label, (result, _) in runs.items()
        },
    }


def format_reach(figures: dict[str, Any]) -> str:
    """The lines of a :func:`bench_reach` result."""
    lines = [
        f"{figures['robot']} reachability map, {figures['voxels']} of its {figures['full_map_voxels']} voxels "
        f"({figures['resolution']:g} m) x {figures['orientations']} orientations = {figures['solves']} solves, "
        f"{100 * figures['solved_share']:.1f} % solved:"
    ]
    for label, rate in figures["solves_per_second"].items():
        lines.append(
            f"  {label:16} {rate:8.0f} solves/s ({figures['speed_up'][label]:.2f}x one worker), "
            f"same map: {figures['identical'][label]}"
        )
    return "\n".join(lines)


#: Where ``feedback-ik-bench --placo`` makes placo's environment by default.
PLACO_ENVIRONMENT = Path("~/.cache/feedback-ik/placo-env")


def bench_placo(
    environment: Path | None = None, duration: float = 10.0, repeats: int = 5, ticks: int = 10_000
) -> dict[str, Any]:
    """The UR5 and Panda 5 cm SE3 circles at 1 kHz in feedback-ik (PD+SMC + J^T and P + DLS,
    compiled) and in placo, timed in turn in one process: whole runs
    (:func:`feedback_ik_bench.baselines.placo_peer.compare_tracking`) and ``ticks`` online ticks of
    each (:func:`~feedback_ik_bench.baselines.placo_peer.compare_ticks`; none for 0).

    placo 0.10.2 pins ``pin==3.8.0``: where it cannot be imported here, the run happens in an
    environment of its own with placo and this checkout (made once, by
    :func:`~feedback_ik_bench.baselines.placo_peer.make_environment`), and its figures come back as JSON.
    """
    figures = _placo_run(environment, ["--tracking", "--duration", str(duration), "--repeats", str(repeats)], ticks)
    return figures


def _placo_run(environment: Path | None, arguments: list[str], ticks: int = 0) -> dict[str, Any]:
    """:mod:`feedback_ik_bench.baselines.placo_peer` run with ``arguments`` (its command line), here
    if placo imports, else in placo's own environment (made once), its figures read back as JSON."""
    import json
    import subprocess

    from .baselines import placo_peer

    try:
        import placo  # noqa: F401
    except ImportError:
        folder = (environment or PLACO_ENVIRONMENT).expanduser()
        python = placo_peer.make_environment(folder)
        command = [str(python), "-m", "feedback_ik_bench.baselines.placo_peer", *arguments, "--ticks", str(ticks)]
        completed = subprocess.run(command, check=True, capture_output=True, text=True)
        figures = json.loads(completed.stdout)
        figures["environment"] = str(folder)
        return figures
    options = dict(zip(arguments[1::2], arguments[2::2], strict=False)) if arguments[:1] == ["--tracking"] else {}
    if arguments[:1] == ["--tracking"]:
        figures = placo_peer.compare_tracking(duration=float(options["--duration"]), repeats=int(options["--repeats"]))
        if ticks > 0:
            figures["ticks"] = placo_peer.compare_ticks(ticks=ticks)
    else:
        options = dict(zip(arguments[::2], arguments[1::2], strict=True))
        figures = placo_peer.compare(float(options["--duration"]), int(options["--repeats"]))
    figures["environment"] = "this one"
    return figures


def format_placo(figures: dict[str, Any]) -> str:
    """The :func:`bench_placo` tables."""
    lines = [
        f"SE3 circle at 1 kHz, {figures['duration']:g} s, median of {figures['repeats']}; pin {figures['pinocchio']} "
        f"(environment: {figures['environment']})",
        f"{'robot':7}{'method':38}{'us/step':>9}{'x placo':>9}{'wall us/step':>14}{'x placo':>9}{'max |dp| [m]':>14}",
    ]
    for row in figures["rows"]:
        lines.append(
            f"{row['robot']:7}{row['method']:38}{row['us_per_step']:9.2f}{row['speed_vs_placo']:9.2f}"
            f"{row['wall_us_per_step']:14.2f}{row['wall_speed_vs_placo']:9.2f}{row['max_position_error']:14.2e}"
        )
    ticks = figures.get("ticks")
    if ticks:
        lines.append(
            f"online ticks, wall clock around each call: {ticks['ticks']} of each, "
            f"in {ticks['blocks']} interleaved blocks"
        )
        lines.append(f"{'robot':7}{'method':38}{'median us':>10}{'p99 us':>9}{'/ placo':>9}{'max |dp| [m]':>14}")
        for row in ticks["rows"]:
            lines.append(
                f"{row['robot']:7}{row['method']:38}{row['median_us']:10.2f}{row['p99_us']:9.2f}"
                f"{row['vs_placo']:9.2f}{row['max_position_error']:14.2e}"
            )
    return "\n".join(lines)


def format_solve(figures: dict[str, Any]) -> str:
    """One line for a :func:`bench_solve` result."""
    line = (
        f"{figures['robot']:10} {figures['success_rate']:7.2f} % solved, mean {figures['mean_ms']:.3f} ms, "
        f"median {figures['median_ms']:.3f} ms, p99 {figures['p99_ms']:.3f} ms, worst {figures['max_ms']:.3f} ms "
        f"({figures['over_timeout']} over the {figures['timeout_ms']:g} ms timeout), "
        f"{figures['mean_iterations']:.1f} iterations, {figures['mean_seeds']:.2f} seeds "
        f"({figures['samples']} samples)"
    )
    if "trac_ik_published" in figures:
        published = figures["trac_ik_published"]
        line += f"; TRAC-IK published: {published['success_rate']:.2f} % / {published['mean_ms']:.2f} ms"
    for row in figures.get("peers", []):
        if "skipped" in row:
            line += f"\n    {row['peer']:8} skipped: {row['skipped']}"
            continue
        ratio = row.get("our_mean_over_theirs")
        line += (
            f"\n    {row['peer']:8} {row['success_rate']:7.2f} % by our FK (it claimed "
            f"{'-' if row['claimed_rate'] is None else format(row['claimed_rate'], '.2f')} %), "
            f"mean {row['mean_ms']:.3f} ms, median {row['median_ms']:.3f} ms, p99 {row['p99_ms']:.3f} ms "
            f"({row['samples']} targets); ours / theirs {'-' if ratio is None else format(ratio, '.2f')}; "
            f"{row['settings']}"
        )
        if "all_branches_us" in row:
            line += f"; every branch {row['all_branches_us']:.1f} us"
    analytic = figures.get("analytic")
    if analytic is not None and "skipped" in analytic:
        line += f"\n    analytic stage skipped: {analytic['skipped']}"
    elif analytic is not None:
        line += (
            f"\n    feedback-ik analytic, every branch: {analytic['success_rate']:.2f} % solved, mean "
            f"{analytic['mean_us']:.1f} us, median {analytic['median_us']:.1f} us, p99 {analytic['p99_us']:.1f} us, "
            f"{analytic['branches_mean']:.2f} branches, {analytic['verified_by_fk']:.2f} % of them verified by our FK; "
            f"{analytic['settings']}"
        )
        batch = analytic["batch"]
        eaik = "-" if batch["eaik_us_per_target"] is None else format(batch["eaik_us_per_target"], ".1f")
        ratio = "-" if batch["ours_over_eaik"] is None else format(batch["ours_over_eaik"], ".2f")
        line += (
            f"\n    feedback-ik analytic batch, every branch: {batch['success_rate']:.2f} % solved, "
            f"{batch['us_per_target']:.1f} us a target (eaik's raw batch {eaik} us, ours / eaik {ratio}), "
            f"{batch['branches_mean']:.2f} branches, {batch['verified_by_fk']:.2f} % of them verified by our FK; "
            f"{batch['settings']}"
        )
    return line


def bench_limits(
    name: str = "panda", duration: float = 10.0, repeats: int = 5, joint_name: str | None = None
) -> dict[str, Any]:
    """What a joint held on its position limit costs a run: the arm's 5 cm SE3 circle at 1 kHz
    (PD+SMC + J^T), free, and with the upper limit of one joint (``joint_name``; by default the
    last one, the wrist, whose hold the other joints of a 7-DOF arm make up for) lowered to the
    median of that joint's free run, so that it sits on its limit for a good part of the run.
    Wall clock around ``track()``, divided by its steps, the two runs taken in turn, median of
    ``repeats``; each run's largest position error by our forward kinematics."""
    import warnings
    from xml.etree import ElementTree

    from feedback_ik.loading import load_urdf

    robot = load_robot(name)
    path = se3_test_path(robot, duration=duration)
    free_solver = FeedbackIK(robot, PoseTask(robot.end_effector))
    free = free_solver.track(path, progress=False)
    joint_name = robot.joint_names[-1] if joint_name is None else joint_name
    if joint_name not in robot.joint_names:
        raise InvalidParameterError(f"{name} has no joint {joint_name!r}; its joints: {', '.join(robot.joint_names)}")
    joint = robot.joint_names.index(joint_name)
    upper = float(np.median(free.q[:, joint]))
    document = ElementTree.fromstring(robot.urdf_xml)  # the robot's own <joint> (not a ros2_control one)
    limit = document.find(f"./joint[@name='{joint_name}']/limit")
    if limit is None:
        raise InvalidParameterError(f"{name}'s URDF gives joint {joint_name!r} no <limit> to lower")
    limit.set("upper", repr(upper))
    xml = ElementTree.tostring(document, encoding="unicode")
    home = robot.home.copy()
    home[joint] = min(home[joint], upper)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # meshes and reach: the same arm as above
        held_robot = load_urdf(xml, end_effector=robot.end_effector, home=home, locked_joints=robot.locked_joints)
    held_solver = FeedbackIK(held_robot, PoseTask(robot.end_effector))
    solvers = {"free": free_solver, "joint held": held_solver}
    walls: dict[str, list[float]] = {key: [] for key in solvers}
    runs: dict[str, TrackingResult] = {}
    for _ in range(repeats):
        for key, solver in solvers.items():
            start = time.perf_counter()
            runs[key] = solver.track(path, progress=False)
            walls[key].append(time.perf_counter() - start)
    rows = {}
    for key, run in runs.items():
        rows[key] = {
            "wall_us_per_step": 1e6 * statistics.median(walls[key]) / run.loop_steps,
            "held_share": float(np.mean(run.q[:, joint] >= upper)) if key == "joint held" else 0.0,
            "max_position_error": float(np.linalg.norm(run.position_d - run.position, axis=1).max()),
        }
    return {
        "robot": name,
        "joint": joint_name,
        "upper": upper,
        "duration": duration,
        "repeats": repeats,
        "rows": rows,
        "ratio": rows["joint held"]["wall_us_per_step"] / rows["free"]["wall_us_per_step"],
    }


def format_limits(figures: dict[str, Any]) -> str:
    """The :func:`bench_limits` lines."""
    lines = [
        f"{figures['robot']} SE3 circle, {figures['duration']:g} s at 1 kHz, PD+SMC + J^T, median of "
        f"{figures['repeats']}; {figures['joint']}'s upper limit at {figures['upper']:.4f}"
    ]
    for key, row in figures["rows"].items():
        lines.append(
            f"  {key:11} {row['wall_us_per_step']:8.2f} us a step (wall clock around track), on its limit "
            f"{100 * row['held_share']:5.1f} % of the run, max |dp| {row['max_position_error']:.2e} m"
        )
    lines.append(f"  held / free: {figures['ratio']:.2f}")
    return "\n".join(lines)


def format_step(figures: dict[str, Any]) -> str:
    """One line for a :func:`bench_step` result."""
    path = "compiled" if figures["compiled"] else "numpy"
    return (
        f"SCARA paper run ({path}), {figures['steps']} samples: track() {figures['wall_us_per_step']:.2f} us per step "
        f"by the wall clock around the call (its loop alone {figures['us_per_step']:.2f} us); bare "
        f"framesForwardKinematics + computeFrameJacobian {figures['us_per_bare_pair']:.2f} us; ratio "
        f"{figures['wall_ratio']:.2f} (the loop's {figures['ratio']:.2f}; medians of {figures['repeats']})"
    )


def _row(result: TrackingResult, method: str, seconds_per_step: list[float]) -> dict[str, Any]:
    orientation = result.orientation_iae
    if orientation is None and result.task == "position_yaw":
        orientation = np.array([np.nan, np.nan, float(result.iae[3])])
    return {
        "robot": result.robot,
        "trajectory": result.trajectory,
        "method": method,
        "iae_position": dict(zip("xyz", result.position_iae.tolist(), strict=True)),
        "iae_orientation": None
        if orientation is None
        else dict(zip("xyz", np.asarray(orientation).tolist(), strict=True)),
        "max_position_error": float(np.linalg.norm(result.position_d - result.position, axis=1).max()),
        "us_per_step": 1e6 * statistics.median(seconds_per_step),
        # A sub-figure: the method's own loop, without its set-up, sampling and result (the
        # headline is the wall clock around the call).
        "loop_us_per_step": result.us_per_step if result.loop_seconds > 0.0 else None,
    }


#: Two rows are compared at matched accuracy when the one's largest error is within this factor
#: of the other's.
MATCHED_ACCURACY = 10.0


def bench_methods(
    quick: bool = False, repeats: int = 5, with_pink: bool = True, with_nn: bool = True
) -> dict[str, Any]:
    """Every method on the default cases: the SCARA on the paper's trajectory and on its
    reachable variant, and UR5 and Panda on their SE3 test circles, all at dt = 1 ms.

    Args:
        quick: 2 s trajectories, one repeat and a small NN budget (about 15 s in all).
        repeats: Runs of each method, taken in turn with the other methods; the median
            time per step is kept, by wall clock around the whole call (each method's set-up,
            sampling and result included).
        with_pink: Include pink (needs the ``pink`` extra).
        with_nn: Include the NN baseline on the SCARA (needs the ``nn`` extra).
    """
    from .baselines.clik import run_clik
    from .baselines.neural import SCARA_TRAINING_BOX, run_neural, train_neural_ik
    from .baselines.pink_peer import run_pink

    duration = 2.0 if quick else 10.0
    repeats = 1 if quick else repeats
    dt = 1e-3
    start = time.perf_counter()
    scara = load_robot("scara")
    cases: list[tuple[Robot, Any, Trajectory]] = [
        (scara, PositionYawTask("tool"), PaperTrajectory(reachable=False, duration=duration)),
        (scara, PositionYawTask("tool"), PaperTrajectory(reachable=True, duration=duration)),
    ]
    for name in ("ur5", "panda"):
        robot = load_robot(name)
        cases.append((robot, PoseTask(robot.end_effector), se3_test_path(robot, duration=duration)))
    network = None
    nn_training_seconds = None
    if with_nn:
        budget = {"samples": 4_000, "epochs": 60} if quick else {}
        network = train_neural_ik(scara, PositionYawTask("tool"), SCARA_TRAINING_BOX, **budget)
        nn_training_seconds = network.training_seconds
    rows = []
    for robot, task, trajectory in cases:
        methods: dict[str, Any] = {
            "feedback-ik pd-smc + jt (paper)": lambda r=robot, k=task, tr=trajectory: FeedbackIK(r, k).track(
                tr, progress=False
            ),
            "feedback-ik p + dls": lambda r=robot, k=task, tr=trajectory: FeedbackIK(
                r, k, ProportionalLaw(), DampedLeastSquares()
            ).track(tr, progress=False),
            "clik (pinocchio)": lambda r=robot, k=task, tr=trajectory: run_clik(r, k, tr, dt),
        }
        if with_pink:
            methods["pink (daqp)"] = lambda r=robot, k=task, tr=trajectory: run_pink(r, k, tr, dt)
        if network is not None and robot.name == "scara":
            methods["nn (mlp, open loop)"] = lambda r=robot, k=task, tr=trajectory: run_neural(r, k, tr, network, dt)
        # The repeats go round the methods in turn, so that a slow spell of this noisy machine
        # falls on every method alike rather than on one method's runs.
        timings: dict[str, list[float]] = {method: [] for method in methods}
        results: dict[str, TrackingResult] = {}
        for _ in range(repeats):
            for method, run in methods.items():
                called = time.perf_counter()  # wall clock around the whole call, set-up included, on every side
                results[method] = run()
                timings[method].append((time.perf_counter() - called) / max(results[method].steps - 1, 1))
        case_rows = [_row(results[method], method, timings[method]) for method in methods]
        pink = next((row for row in case_rows if row["method"].startswith("pink")), None)
        for row in case_rows:
            row["speed_vs_pink"] = None if pink is None else pink["us_per_step"] / row["us_per_step"]
            # At matched accuracy: the row's largest error within 10x of pink's (a faster row
            # that tracks 100x worse has bought its speed).
            row["matched_to_pink"] = (
                None
                if pink is None
                else bool(row["max_position_error"] <= MATCHED_ACCURACY * max(pink["max_position_error"], 1e-12))
            )
        rows += case_rows
    return {
        "dt": dt,
        "duration": duration,
        "repeats": repeats,
        "nn_training_seconds": nn_training_seconds,
        "seconds": time.perf_counter() - start,
        "rows": rows,
    }


def _figure(value: float | None) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{value:.2e}"


def format_methods(table: dict[str, Any], markdown: bool = False) -> str:
    """The methods table, as aligned text or as Markdown."""
    header = [
        "robot",
        "trajectory",
        "method",
        "IAE x",
        "IAE y",
        "IAE z",
        "IAE rx",
        "IAE ry",
        "IAE rz",
        "max |e|",
        "us/step",
        "x pink",
        "loop us/step",
    ]
    lines = []
    for row in table["rows"]:
        orientation = row["iae_orientation"] or {}
        ratio = row["speed_vs_pink"]
        lines.append(
            [
                row["robot"],
                row["trajectory"],
                row["method"],
                *(_figure(row["iae_position"][a]) for a in "xyz"),
                *(_figure(orientation.get(a)) for a in "xyz"),
                _figure(row["max_position_error"]),
                f"{row['us_per_step']:.1f}",
                "-" if ratio is None else f"{ratio:.1f}" if row["matched_to_pink"] else f"({ratio:.1f})",
                "-" if row["loop_us_per_step"] is None else f"{row['loop_us_per_step']:.2f}",
            ]
        )
    footer = (
        f"dt = {table['dt'] * 1e3:g} ms, {table['duration']:g} s per run, time per step: median of "
        f"{table['repeats']}; IAE in m s (position, world axes) and rad s (orientation, tool axes; the "
        f"SCARA's yaw in rz); us/step = wall clock around the whole call (set-up, sampling and result "
        f"included) per step; 'x pink' = pink's us/step over the method's, in parentheses where the method's max "
        f"|e| is more than {MATCHED_ACCURACY:g}x pink's (not at matched accuracy); 'loop us/step' = the "
        f"method's loop alone, a sub-figure; NN trained in "
        f"{_figure(table['nn_training_seconds'])} s; whole benchmark {table['seconds']:.0f} s."
    )
    if markdown:
        out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        out += ["| " + " | ".join(cells) + " |" for cells in lines]
        return "\n".join([*out, "", footer])
    widths = [max(len(str(c)) for c in column) for column in zip(header, *lines, strict=True)]
    out = ["  ".join(str(c).ljust(w) for c, w in zip(header, widths, strict=True))]
    out += ["  ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True)) for cells in lines]
    return "\n".join([*out, footer])


def bench_whole_body(
    name: str = "talos",
    duration: float = 2.0,
    repeats: int = 3,
    with_pink: bool = True,
    with_placo: bool = True,
    placo_environment: Path | None = None,
) -> dict[str, Any]:
    """A stock robot's whole stack (its descriptor's ``[[stack]]``) side by side: feedback-ik
    compiled and numpy, and pink on the same tasks (see :mod:`feedback_ik_bench.baselines.pink_stack`
    for its costs), at dt = 1 ms; on Talos, placo too
    (:func:`feedback_ik_bench.baselines.placo_peer.compare`), in placo's own environment (it pins
    ``pin==3.8.0``), beside feedback-ik timed in that same process: those rows are ``placo``.

    Each method's time is the wall clock around its public call (our ``track``, sampling
    included; pink's whole run, its set-up included), per step, median of ``repeats`` taken in
    turn. Every method's errors come from our own forward kinematics of its configurations:
    the largest ``|e|`` over the run of the top level's tasks and of the moving tasks.
    """
    from feedback_ik.standard_paths import default_stack

    from .baselines.common import stack_errors
    from .baselines.pink_stack import run_pink_stack

    robot = load_robot(name)
    tasks, paths = default_stack(robot, duration=duration)
    dt = 1e-3
    first = time.perf_counter()
    compiled = FeedbackIK(robot, tasks, dt=dt)  # compiles (or loads from numba's cache) its stage
    warm_up_ms = 1e3 * (time.perf_counter() - first)
    solvers = {
        "feedback-ik pd-smc + jt (compiled)": compiled,
        "feedback-ik pd-smc + jt (numpy)": FeedbackIK(robot, tasks, dt=dt, compiled=False),
    }
    stepper = solvers["feedback-ik pd-smc + jt (numpy)"].stepper
    t = next(iter(paths.values())).sample_times(dt)
    chosen = {stepper.tasks.index(task): path for task, path in paths.items()}
    targets, _ = stepper.sample(chosen, t, robot.home)
    timings: dict[str, list[float]] = {method: [] for method in [*solvers, *(["pink (daqp)"] if with_pink else [])]}
    configurations: dict[str, np.ndarray] = {}
    for _ in range(repeats):
        for method, solver in solvers.items():
            start = time.perf_counter()
            result = solver.track(paths, progress=False)
            timings[method].append(time.perf_counter() - start)
            configurations[method] = result.q
        if with_pink:
            q, seconds = run_pink_stack(robot, stepper.tasks, targets, dt)
            timings["pink (daqp)"].append(seconds)
            configurations["pink (daqp)"] = q
    moving = {stepper.tasks.index(task) for task in paths}
    rows = []
    for method, seconds in timings.items():
        top_error, moving_error = stack_errors(stepper, targets, configurations[method], moving)
        rows.append(
            {
                "method": method,
                "us_per_step": 1e6 * statistics.median(seconds) / (t.size - 1),
                "top_level_max_error": top_error,
                "moving_max_error": moving_error,
            }
        )
    pink_us = next((row["us_per_step"] for row in rows if row["method"].startswith("pink")), None)
    for row in rows:
        row["speed_vs_pink"] = None if pink_us is None else pink_us / row["us_per_step"]
    figures: dict[str, Any] = {
        "robot": name,
        "tasks": [f"{task.name} (priority {task.priority})" for task in stepper.tasks],
        "dt": dt,
        "duration": duration,
        "repeats": repeats,
        "warm_up_ms": warm_up_ms,
        "rows": rows,
        "placo": None,
    }
    if with_placo and name == "talos":  # placo's stack (placo_peer.run_placo) is Talos's
        figures["placo"] = _placo_run(placo_environment, ["--duration", str(duration), "--repeats", str(repeats)])
    return figures


def format_whole_body(figures: dict[str, Any]) -> str:
    """The table of a :func:`bench_whole_body` result."""
    lines = [
        f"{figures['robot']}: {', '.join(figures['tasks'])}; dt = {figures['dt'] * 1e3:g} ms, "
        f"{figures['duration']:g} s, median of {figures['repeats']} (building the compiled solver, with its "
        f"compilation or cache load: {figures['warm_up_ms']:.0f} ms)",
        f"{'method':38}{'us/step':>10}{'top level max |e|':>20}{'moving max |e|':>17}{'vs pink':>9}",
    ]
    for row in figures["rows"]:
        ratio = "-" if row["speed_vs_pink"] is None else f"{row['speed_vs_pink']:.1f}x"
        lines.append(
            f"{row['method']:38}{row['us_per_step']:>10.1f}{_figure(row['top_level_max_error']):>20}"
            f"{_figure(row['moving_max_error']):>17}{ratio:>9}"
        )
    placo = figures.get("placo")
    if placo is not None:
        lines.append(
            f"beside placo, in one process of placo's environment (pin {placo['pinocchio']}; "
            "set-up apart on both sides):"
        )
        lines.append(
            f"{'method':38}{'us/step':>10}{'top level max |e|':>20}{'moving max |e|':>17}"
            f"{'vs placo':>10}{'set-up ms':>11}"
        )
        for row in placo["rows"]:
            lines.append(
                f"{row['method']:38}{row['us_per_step']:>10.1f}{_figure(row['top_level_max_error']):>20}"
                f"{_figure(row['moving_max_error']):>17}{row['speed_vs_placo']:>9.2f}x{row['setup_ms']:>11.1f}"
            )
    return "\n".join(lines)


def chain_urdf(joints: int) -> str:
    """A serial chain of ``joints`` revolute joints, 0.1 m apart, each link with an inertia."""
    lines = ['<robot name="chain">', '<link name="link_0"/>']
    for i in range(joints):
        lines.append(
            f'<link name="link_{i + 1}"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
            'ixy="0" ixz="0" iyz="0"/></inertial></link>'
        )
        lines.append(
            f'<joint name="joint_{i}" type="revolute"><parent link="link_{i}"/><child link="link_{i + 1}"/>'
            f'<origin xyz="0 0 0.1"/><axis xyz="0 {1 - i % 2} {i % 2}"/>'
            '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        )
    lines.append("</robot>")
    return "\n".join(lines)


def tree_urdf(leaves: int) -> str:
    """One revolute arm with ``leaves`` fixed child links, each with a box visual: a tree of
    ``leaves + 2`` links (a sensor skin, a point cloud of markers)."""
    lines = [
        '<robot name="tree">',
        '<link name="base"/>',
        '<link name="arm"/>',
        '<joint name="arm_joint" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>'
        '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>',
    ]
    for i in range(leaves):
        lines.append(f'<link name="leaf_{i}"><visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual></link>')
        lines.append(
            f'<joint name="leaf_joint_{i}" type="fixed"><parent link="arm"/><child link="leaf_{i}"/>'
            f'<origin xyz="{1e-4 * i:.6g} 0 0"/></joint>'
        )
    lines.append("</robot>")
    return "\n".join(lines)


def _resident_bytes() -> float | None:
    """This process's resident memory [bytes], where Linux's ``/proc`` says it."""
    try:
        with open("/proc/self/statm", encoding="ascii") as statm:
            return float(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


def pinocchio_data_bytes_measured(nv: int) -> float | None:
    """The resident memory one Pinocchio ``Data`` of an ``nv``-joint chain adds [bytes]."""
    model = pin.Model()
    parent = 0
    for i in range(nv):
        parent = model.addJoint(parent, pin.JointModelRY(), pin.SE3.Identity(), f"joint_{i}")
    before = _resident_bytes()
    data = model.createData()
    after = _resident_bytes()
    del data
    return None if before is None or after is None else after - before


def bench_urdf_scale(
    chains: tuple[int, ...] = (100, 200, 300), leaves: int = 40_000, repeats: int = 3
) -> dict[str, Any]:
    """Load times of large URDFs against Pinocchio's own, side by side in one process.

    Each file is written once; then, in turn and ``repeats`` times (once for the tree, whose
    Pinocchio build alone takes tens of seconds), the wall clock of Pinocchio's
    ``buildModelFromUrdf(path)`` + ``model.createData()`` and of our ``load_urdf(path)``
    (reading, validation, Pinocchio's build, the memory check and our robot, with its one
    ``Data``), medians kept. Also: one chain longer than :func:`~feedback_ik.memory.largest_nv`
    allows, and how fast it is refused; and the measured size of Pinocchio's ``Data``, against
    the ``32 nv^3`` bytes that :mod:`feedback_ik.memory` budgets.
    """
    import tempfile
    from pathlib import Path

    from feedback_ik.exceptions import MemoryBudgetError
    from feedback_ik.loading import load_urdf
    from feedback_ik.memory import DATA_BYTES_PER_NV_CUBED, largest_nv

    rows = []
    with tempfile.TemporaryDirectory() as folder:
        cases = [(f"chain of {n} joints", chain_urdf(n), repeats) for n in chains]
        cases.append((f"tree of {leaves + 2} links", tree_urdf(leaves), 1))
        for label, xml, times in cases:
            path = Path(folder) / "model.urdf"
            path.write_text(xml, encoding="utf-8")
            pinocchio_seconds, ours_seconds = [], []
            for _ in range(times):
                start = time.perf_counter()
                model = pin.buildModelFromUrdf(str(path))
                data = model.createData()
                pinocchio_seconds.append(time.perf_counter() - start)
                del model, data
                start = time.perf_counter()
                robot = load_urdf(path)
                ours_seconds.append(time.perf_counter() - start)
                del robot
            ours, theirs = statistics.median(ours_seconds), statistics.median(pinocchio_seconds)
            rows.append(
                {
                    "case": label,
                    "megabytes": len(xml) / 1e6,
                    "pinocchio_s": theirs,
                    "feedback_ik_s": ours,
                    "ratio": ours / theirs,
                }
            )
        limit = largest_nv()
        path = Path(folder) / "long.urdf"
        path.write_text(chain_urdf(limit + 1), encoding="utf-8")
        start = time.perf_counter()
        try:
            load_urdf(path)
            refusal = None
        except MemoryBudgetError as error:
            refusal = str(error)
        refused_seconds = time.perf_counter() - start
    probe = 200
    measured = pinocchio_data_bytes_measured(probe)
    return {
        "rows": rows,
        "largest_nv": limit,
        "refused_chain": limit + 1,
        "refused_seconds": refused_seconds,
        "refusal": refusal,
        "data_probe_nv": probe,
        "data_bytes_per_nv_cubed_measured": None if measured is None else measured / probe**3,
        "data_bytes_per_nv_cubed_budgeted": DATA_BYTES_PER_NV_CUBED,
        "repeats": repeats,
    }


def format_urdf_scale(figures: dict[str, Any]) -> str:
    """The table of a :func:`bench_urdf_scale` result."""
    lines = [
        f"load_urdf against Pinocchio's buildModelFromUrdf + createData, same file, median of {figures['repeats']} "
        "(the tree: 1)",
        f"{'case':26}{'MB':>7}{'pinocchio s':>13}{'feedback-ik s':>15}{'ratio':>8}",
    ]
    for row in figures["rows"]:
        lines.append(
            f"{row['case']:26}{row['megabytes']:>7.2f}{row['pinocchio_s']:>13.3f}{row['feedback_ik_s']:>15.3f}"
            f"{row['ratio']:>7.2f}x"
        )
    measured = figures["data_bytes_per_nv_cubed_measured"]
    lines.append(
        f"Pinocchio Data at nv = {figures['data_probe_nv']}: "
        + ("not measurable here" if measured is None else f"{measured:.1f}")
        + f" bytes per nv^3 (budgeted: {figures['data_bytes_per_nv_cubed_budgeted']:g})"
    )
    outcome = "loaded" if figures["refusal"] is None else "refused"
    lines.append(
        f"chain of {figures['refused_chain']} joints (the limit here is nv <= {figures['largest_nv']}): {outcome} in "
        f"{figures['refused_seconds'] * 1e3:.0f} ms" + ("" if figures["refusal"] is None else f": {figures['refusal']}")
    )
    return "\n".join(lines)


def bench_collisions(repeats: int = 3, with_pink: bool = True, samples: int = 300) -> dict[str, Any]:
    """What collision avoidance costs, timed around the public ``track`` call (median of
    ``repeats``, in turn with the runs it is compared to).

    * **Free space**: the UR5's and the Panda's 2 s SE3 test circles with a box far away and
      self-collisions on, against the same run without the constraint, compiled and numpy;
      and the first read of the result's ``min_distance`` (measured by coal when read),
      timed on its own.
    * **Rows**: the Panda holding its home pose for 0.5 s with ``k`` 1 cm spheres 4 cm from
      its bodies (self-collisions off), so that pairs are within ``d_i`` at every step (the
      number within ``d_i`` at home is reported: a sphere near two bodies counts twice).
    * **pink**: Baxter's hands on crossing paths (``examples/self_collision_baxter.py``, 2 s),
      ours against pink's ``SelfCollisionBarrier`` (``d_min = d_s``, gain 1, daqp) on the same
      hulls and pairs; the minimum distance of each run is measured by our collision model.
    * **Solve**: :func:`bench_collision_solve` with ``samples`` shelf targets.
    """
    from feedback_ik.collision import CollisionAvoidance, CollisionModel
    from feedback_ik.scene import Scene
    from feedback_ik.tasks import PositionTask
    from feedback_ik.trajectories import FunctionTrajectory, PoseFunctionTrajectory

    def timed(solver: FeedbackIK, path: Any) -> tuple[float, TrackingResult]:
        start = time.perf_counter()
        result = solver.track(path, progress=False)
        return time.perf_counter() - start, result

    free_space = []
    for name in ("ur5", "panda"):
        robot = load_robot(name)
        far = Scene()
        far.add_box("far", (0.1, 0.1, 0.1), (3.0, 3.0, 3.0))
        task = PoseTask(robot.end_effector)
        path = se3_test_path(robot, duration=2.0)
        solvers = {
            "without, compiled": FeedbackIK(robot, task),
            "without, numpy": FeedbackIK(robot, task, compiled=False),
            "with collision avoidance": FeedbackIK(robot, task, collisions=CollisionAvoidance(far)),
        }
        seconds: dict[str, list[float]] = {method: [] for method in solvers}
        reading: list[float] = []  # the distance record, measured when first read
        for _ in range(repeats):
            for method, solver in solvers.items():
                elapsed, result = timed(solver, path)
                seconds[method].append(elapsed)
                if result.distance_record is not None:
                    start = time.perf_counter()
                    result.min_distance  # noqa: B018 (the read is what is timed)
                    reading.append(time.perf_counter() - start)
        steps = path.sample_times(1e-3).size - 1
        us = {method: 1e6 * statistics.median(values) / steps for method, values in seconds.items()}
        constraint = solvers["with collision avoidance"].stepper.collisions
        free_space.append(
            {
                "robot": name,
                "pairs": len(constraint.model.pairs),
                "us_per_step": us,
                "record_us_per_sample": 1e6 * statistics.median(reading) / (steps + 1),
            }
        )

    panda = load_robot("panda")
    hold = PoseFunctionTrajectory(lambda t: panda.transform_frame_to_world(panda.home), 0.5)
    bodies = CollisionModel(panda, self_collisions=False)
    bodies.update(panda.home)
    rows = []
    for k in (1, 4, 16):
        scene = Scene()
        for index in range(k):
            body = 1 + index % (bodies.robot_bodies - 1)  # the moving bodies, in turn
            angle = 2.0 * np.pi * index / k
            direction = np.array([np.cos(angle), np.sin(angle), 0.3])
            origin = bodies.geometry_data.oMg[body].translation.copy()
            scene.add_sphere(
                f"s{index}", 0.01, _at_distance(bodies, origin, direction / np.linalg.norm(direction), 0.04)
            )
        solver = FeedbackIK(
            panda, PoseTask(panda.end_effector), collisions=CollisionAvoidance(scene, self_collisions=False)
        )
        constraint = solver.stepper.collisions
        constraint.rows(panda.home, 0.0)
        within = constraint.active
        seconds_k = [timed(solver, hold)[0] for _ in range(repeats)]
        rows.append({"spheres": k, "pairs_within_d_i": within, "us_per_step": 1e6 * statistics.median(seconds_k) / 500})

    baxter = load_robot("baxter")
    left = baxter.transform_frame_to_world(baxter.home, "left_gripper").translation
    right = baxter.transform_frame_to_world(baxter.home, "right_gripper").translation
    duration, lift = 2.0, np.array([0.0, 0.0, 0.03])

    def ease(t: float) -> float:
        return 0.5 - 0.5 * np.cos(np.pi * min(t, duration) / duration)

    paths = [
        FunctionTrajectory(lambda t: left + ease(t) * (right - left) + lift, duration),
        FunctionTrajectory(lambda t: right + ease(t) * (left - right) - lift, duration),
    ]
    settings = CollisionAvoidance(safety_distance=0.02)
    ours = FeedbackIK(baxter, [PositionTask("left_gripper"), PositionTask("right_gripper")], collisions=settings)
    pairs = CollisionModel(baxter)
    steps = paths[0].sample_times(1e-3).size - 1
    ours_seconds, pink_seconds, ours_min, pink_min = [], [], np.inf, None
    for _ in range(repeats):
        elapsed, result = timed(ours, paths)
        ours_seconds.append(elapsed)
        ours_min = float(result.min_distance.min())
        if with_pink:
            from .baselines.pink_barrier import run_pink_self_collision

            log, elapsed = run_pink_self_collision(baxter, ["left_gripper", "right_gripper"], paths, pairs, d_min=0.02)
            pink_seconds.append(elapsed)
            pink_min = float(min(pairs.min_distance(q) for q in log))
    side_by_side = {
        "pairs": len(pairs.pairs),
        "feedback_ik_us_per_step": 1e6 * statistics.median(ours_seconds) / steps,
        "feedback_ik_min_distance_m": ours_min,
        "pink_us_per_step": 1e6 * statistics.median(pink_seconds) / steps if pink_seconds else None,
        "pink_min_distance_m": pink_min,
    }
    return {
        "repeats": repeats,
        "free_space": free_space,
        "rows": rows,
        "pink": side_by_side,
        "solve": bench_collision_solve(samples),
    }


def shelf_scene() -> tuple[Any, tuple[float, float, float]]:
    """A shelf in front of the Panda: back, two sides and four boards, 2 cm thick; with its
    front [m], depth [m] and width [m]."""
    from feedback_ik.scene import Scene

    scene = Scene()
    front, depth, width, height, thick = 0.55, 0.3, 0.6, 0.9, 0.02
    scene.add_box("back", (thick, width, height), (front + depth, 0.0, height / 2))
    scene.add_box("left", (depth, thick, height), (front + depth / 2, width / 2, height / 2))
    scene.add_box("right", (depth, thick, height), (front + depth / 2, -width / 2, height / 2))
    for index, z in enumerate((0.0, 0.3, 0.6, 0.9)):
        scene.add_box(f"board{index}", (depth, width, thick), (front + depth / 2, 0.0, z))
    return scene, (front, depth, width)


def shelf_targets(robot: Robot, constraint: Any, count: int, seed: int = 1) -> list[pin.SE3]:
    """Tool poses of random configurations whose tool is inside the shelf and that are free of
    collision with the margins of ``constraint`` (a bound :class:`~feedback_ik.collision.CollisionAvoidance`)."""
    _, (front, depth, width) = shelf_scene()
    rng = np.random.default_rng(seed)
    data, frame = robot.model.createData(), robot.frame_id(robot.end_effector)
    targets: list[pin.SE3] = []
    while len(targets) < count:
        q = robot.random_configuration(rng)
        pin.framesForwardKinematics(robot.model, data, q)
        p = data.oMf[frame].translation
        if front < p[0] < front + depth and abs(p[1]) < width / 2 and constraint.clearance(q)[1] >= 0.0:
            targets.append(pin.SE3(data.oMf[frame]))
    return targets


def bench_collision_solve(samples: int = 300) -> dict[str, Any]:
    """The collision-free pose solve in the shelf (:func:`shelf_scene`): ``samples`` targets
    from :func:`shelf_targets`, each solved from the mid-limit seed with
    ``avoid_collisions``, timed around the call; every solution is checked again."""
    import warnings

    from feedback_ik.collision import CollisionAvoidance
    from feedback_ik.exceptions import FeedbackIKWarning

    panda = load_robot("panda")
    scene, _ = shelf_scene()
    settings = CollisionAvoidance(scene)
    constraint = settings.bind(panda)
    targets = shelf_targets(panda, constraint, samples)
    seconds, solved, verified = [], 0, 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FeedbackIKWarning)  # a failure is counted, not printed
        for target in targets:
            start = time.perf_counter()
            result = solve(panda, target, avoid_collisions=settings)
            seconds.append(time.perf_counter() - start)
            solved += bool(result.success)
            verified += bool(result.success and constraint.clearance(result.q)[1] >= -1e-9)
    return {
        "targets": samples,
        "solved": solved,
        "verified_free": verified,
        "mean_ms": 1e3 * float(np.mean(seconds)),
        "median_ms": 1e3 * float(np.median(seconds)),
    }


def _at_distance(bodies: Any, origin: np.ndarray, direction: np.ndarray, distance: float) -> np.ndarray:
    """The centre of a 1 cm sphere on the ray ``origin + s direction`` whose distance to the
    robot's bodies, placed by ``bodies`` (a :class:`~feedback_ik.collision.CollisionModel`
    after an update), is ``distance`` [m] (bisection on ``s``)."""
    import coal

    sphere = coal.Sphere(0.01)
    placed = [
        (body.geometry, coal.Transform3s(placement.rotation, placement.translation))
        for body, placement in zip(
            bodies.geometry.geometryObjects[: bodies.robot_bodies], bodies.geometry_data.oMg, strict=False
        )
    ]

    def gap(s: float) -> float:
        centre = coal.Transform3s(np.eye(3), origin + s * direction)
        return (
            min(
                coal.distance(sphere, centre, shape, where, coal.DistanceRequest(), coal.DistanceResult())
                for shape, where in placed
            )
            - distance
        )

    low, high = 0.0, 1.0
    for _ in range(30):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if gap(middle) < 0.0 else (low, middle)
    return origin + high * direction


def format_collisions(figures: dict[str, Any]) -> str:
    """The tables of a :func:`bench_collisions` result."""
    lines = [f"collision avoidance, us per step (median of {figures['repeats']}, dt = 1 ms)", "", "free space:"]
    for row in figures["free_space"]:
        us = row["us_per_step"]
        with_it = us["with collision avoidance"]
        lines.append(
            f"  {row['robot']:6} {row['pairs']:4} pairs: with {with_it:8.1f}, without {us['without, compiled']:6.1f} "
            f"compiled ({with_it / us['without, compiled']:.2f}x), {us['without, numpy']:6.1f} numpy "
            f"({with_it / us['without, numpy']:.2f}x); reading min_distance afterwards "
            f"{row['record_us_per_sample']:.1f} us per sample"
        )
    lines += ["", "Panda holding its pose, k spheres 4 cm from its bodies (self-collisions off):"]
    for row in figures["rows"]:
        lines.append(
            f"  k = {row['spheres']:2}: {row['pairs_within_d_i']:2} pairs within d_i, {row['us_per_step']:8.1f}"
        )
    pink = figures["pink"]
    lines += ["", f"Baxter's hands on crossing paths, {pink['pairs']} pairs:"]
    lines.append(
        f"  feedback-ik: {pink['feedback_ik_us_per_step']:8.1f} us/step, "
        f"closest {1e3 * pink['feedback_ik_min_distance_m']:.2f} mm"
    )
    if pink["pink_us_per_step"] is not None:
        ratio = pink["pink_us_per_step"] / pink["feedback_ik_us_per_step"]
        lines.append(
            f"  pink SelfCollisionBarrier (d_min 20 mm, gain 1, daqp): {pink['pink_us_per_step']:8.1f} us/step "
            f"({ratio:.1f}x slower), closest {1e3 * pink['pink_min_distance_m']:.2f} mm"
        )
    solved = figures["solve"]
    lines += [
        "",
        f"Panda, collision-free solve in a shelf: {solved['solved']} of {solved['targets']} solved, "
        f"{solved['verified_free']} verified free by coal; mean {solved['mean_ms']:.1f} ms, median "
        f"{solved['median_ms']:.1f} ms",
    ]
    return "\n".join(lines)
