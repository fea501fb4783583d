"""placo (Rhoban's whole-body QP solver, C++ on Pinocchio) on Talos's whole-body stack, side by
side with feedback-ik in one process.

placo 0.10.2 requires exactly ``pin==3.8.0``, so it runs in an environment of its own, which
this module makes and then runs itself in::

    python -m feedback_ik_bench.baselines.placo_peer --env ~/.cache/feedback-ik/placo-env

The environment gets placo, and this project (with its ``fast`` extra) installed from this
checkout, so that both solvers run on the same Pinocchio in the same process, timed in turn.

The stack is the Talos descriptor's (:func:`feedback_ik.standard_paths.default_stack`). In placo the
top level (both feet and the centre of mass) is "hard" (equality constraints of the QP), the
hands are "soft" with weight 1 and the posture "soft" with weight 1e-3; the floating base is
free, joint limits are on, and placo's URDF is the same file with its meshes stripped (IK needs
none). Each solver is timed by the wall clock around its whole run, set-up included, and every
answer is checked by feedback-ik's own forward kinematics.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

PLACO_VERSION = "0.10.2"


def make_environment(env: Path) -> Path:
    """Create (once) a virtual environment with placo and this checkout of the project and of
    its benchmarks (installed again there if the environment holds another checkout); return
    its python."""
    python = env / "bin" / "python"
    bench_root = Path(__file__).resolve().parents[2]  # bench/, the benchmarks' own project
    root = bench_root.parent
    if python.exists():  # made before: reuse it if it runs placo and this very checkout
        probe = "import placo, feedback_ik as a, feedback_ik_bench as b; print(a.__file__); print(b.__file__)"
        found = subprocess.run([str(python), "-c", probe], capture_output=True, text=True, check=False)
        if found.returncode == 0:
            core, bench = (Path(line).resolve() for line in found.stdout.split())
            if core.parents[1] == root and bench.parents[1] == bench_root:
                return python
    else:
        subprocess.run([sys.executable, "-m", "venv", str(env)], check=True)
    subprocess.run(
        [
            str(python),
            "-m",
            "pip",
            "install",
            "-q",
            f"placo=={PLACO_VERSION}",
            "-e",
            f"{root}[fast]",
            "-e",
            str(bench_root),
        ],
        check=True,
    )
    return python


def run_placo(robot: Any, tasks: list[Any], targets: list[Any], dt: float) -> tuple[np.ndarray, float, float]:
    """placo on the stack.

    Returns:
        feedback-ik's configurations (by joint name), the wall time of placo's set-up (its URDF
        parsed, its wrapper, solver and tasks made) [s], and the wall time of the run's steps [s]
        (each step: the moving targets set, ``solve(True)``, ``update_kinematics()`` and the
        configuration read).
    """
    import placo

    start = time.perf_counter()
    xml = re.sub(r"<(collision|visual)>.*?</\1>", "", robot.urdf_xml, flags=re.S)
    with tempfile.TemporaryDirectory(prefix="feedback-ik-placo-") as folder:  # placo reads it once
        (Path(folder) / "robot.urdf").write_text(xml)
        wrapper = placo.RobotWrapper(str(Path(folder) / "robot.urdf"), 0)
    names = list(robot.model.names)[2:]  # after the universe and the free flyer
    for name in names:
        wrapper.set_joint(name, float(robot.home[robot.model.joints[robot.model.getJointId(name)].idx_q]))
    base = np.eye(4)
    base[:3, :3] = _rotation(robot.home[3:7])
    base[:3, 3] = robot.home[:3]
    wrapper.set_T_world_fbase(base)
    wrapper.update_kinematics()
    solver = placo.KinematicsSolver(wrapper)
    solver.mask_fbase(False)
    solver.enable_joint_limits(True)
    solver.dt = dt
    for joint in ("gripper_left_joint", "gripper_right_joint"):
        if joint in wrapper.joint_names():
            solver.mask_dof(joint)
    peers = []
    for task, sampled in zip(tasks, targets, strict=True):
        if task.kind == "pose":
            peer = solver.add_frame_task(task.frame, sampled[0].homogeneous)
            peer.configure(task.name, "hard" if task.priority == 0 else "soft", 1.0, 1.0)
        elif task.kind == "center_of_mass":
            peer = solver.add_com_task(np.asarray(sampled[0], dtype=float))
            peer.configure(task.name, "hard", 1.0)
        else:  # the posture
            peer = solver.add_joints_task()
            peer.set_joints({name: float(wrapper.get_joint(name)) for name in names})
            peer.configure(task.name, "soft", 1e-3)
        peers.append(peer)
    count = len(targets[0])
    q = np.empty((count, robot.nq))

    def ours() -> np.ndarray:
        state = np.array(wrapper.state.q)
        configuration = np.empty(robot.nq)
        configuration[:7] = state[:7]
        for name in names:
            configuration[robot.model.joints[robot.model.getJointId(name)].idx_q] = state[
                wrapper.get_joint_offset(name)
            ]
        return configuration

    # The moving targets are converted to placo's 4 x 4 matrices inside the run, as our track()
    # samples its targets inside its own.
    moving = [
        (peer, sampled)
        for task, peer, sampled in zip(tasks, peers, targets, strict=True)
        if task.kind == "pose" and task.priority > 0
    ]
    loop = time.perf_counter()
    for k in range(count - 1):
        q[k] = ours()
        for peer, sampled in moving:
            peer.T_world_frame = sampled[k + 1].homogeneous
        solver.solve(True)
        wrapper.update_kinematics()
    q[-1] = ours()
    return q, loop - start, time.perf_counter() - loop


def _rotation(quaternion_xyzw: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return pin.Quaternion(np.asarray(quaternion_xyzw, dtype=float)).toRotationMatrix()


def compare(duration: float = 2.0, repeats: int = 3) -> dict[str, Any]:
    """Talos's stack in feedback-ik (compiled) and in placo, timed in turn, in this process.

    Set-up is apart on both sides: ours is ``FeedbackIK(...)`` (its stage compiled or loaded
    from numba's cache), placo's is its URDF parsed and its wrapper, solver and tasks made.
    The per-step figure is the wall clock around the run: ``track()`` (the targets sampled
    included) against placo's steps (its targets set, its solve, its kinematics).
    """
    import pinocchio as pin

    import feedback_ik as fik
    from feedback_ik.standard_paths import default_stack

    from .common import stack_errors

    robot = fik.load_robot("talos")
    tasks, paths = default_stack(robot, duration=duration)
    dt = 1e-3
    start = time.perf_counter()
    solver = fik.FeedbackIK(robot, tasks, dt=dt)
    ours_setup = time.perf_counter() - start
    stepper = solver.stepper
    t = next(iter(paths.values())).sample_times(dt)
    targets, _ = stepper.sample({stepper.tasks.index(task): path for task, path in paths.items()}, t, robot.home)
    solver.track(paths, progress=False)  # the first run, apart: it loads what the compiled stage has cached
    ours, theirs = "feedback-ik pd-smc + jt (compiled)", f"placo {PLACO_VERSION}"
    timings: dict[str, list[float]] = {ours: [], theirs: []}
    setups: dict[str, list[float]] = {ours: [ours_setup], theirs: []}
    runs: dict[str, np.ndarray] = {}
    for _ in range(repeats):
        start = time.perf_counter()
        runs[ours] = solver.track(paths, progress=False).q
        timings[ours].append(time.perf_counter() - start)
        q, setup, seconds = run_placo(robot, list(stepper.tasks), targets, dt)
        runs[theirs] = q
        timings[theirs].append(seconds)
        setups[theirs].append(setup)
    moving = {stepper.tasks.index(task) for task in paths}
    rows = []
    for method, seconds in timings.items():
        top_error, moving_error = stack_errors(stepper, targets, runs[method], moving)
        rows.append(
            {
                "method": method,
                "us_per_step": 1e6 * statistics.median(seconds) / (t.size - 1),
                "setup_ms": 1e3 * statistics.median(setups[method]),
                "top_level_max_error": top_error,
                "moving_max_error": moving_error,
            }
        )
    placo_us = rows[1]["us_per_step"]
    for row in rows:
        row["speed_vs_placo"] = placo_us / row["us_per_step"]
    return {"pinocchio": pin.__version__, "duration": duration, "repeats": repeats, "rows": rows}


def _placo_tracker(robot: Any, target: Any, dt: float) -> tuple[Any, Any, Any, list[str]]:
    """placo set up to track the end effector: a frame task (soft, weight 1) at ``target`` and
    the joint limits, the base fixed, from the robot's home; returns its robot wrapper, its
    solver, the frame task and the joint names."""
    import placo

    xml = re.sub(r"<(collision|visual)>.*?</\1>", "", robot.urdf_xml, flags=re.S)
    with tempfile.TemporaryDirectory(prefix="feedback-ik-placo-") as folder:  # placo reads it once
        (Path(folder) / "robot.urdf").write_text(xml)
        wrapper = placo.RobotWrapper(str(Path(folder) / "robot.urdf"), 0)
    names = list(robot.model.names)[1:]
    for name in names:
        wrapper.set_joint(name, float(robot.home[robot.model.joints[robot.model.getJointId(name)].idx_q]))
    wrapper.update_kinematics()
    solver = placo.KinematicsSolver(wrapper)
    solver.mask_fbase(True)
    solver.enable_joint_limits(True)
    solver.dt = dt
    task = solver.add_frame_task(robot.end_effector, target.homogeneous)
    task.configure("frame", "soft", 1.0, 1.0)
    return wrapper, solver, task, names


def _placo_configuration(robot: Any, wrapper: Any, names: list[str], states: np.ndarray) -> np.ndarray:
    """placo's states ``(N, n)`` as feedback-ik's configurations ``(N, nq)``."""
    q = np.empty((len(states), robot.nq))
    for name in names:
        q[:, robot.model.joints[robot.model.getJointId(name)].idx_q] = states[:, wrapper.get_joint_offset(name)]
    return q


def run_placo_tracking(robot: Any, targets: list[Any], dt: float) -> tuple[np.ndarray, float, float]:
    """placo tracking the end effector's sampled poses (:func:`_placo_tracker`), one
    ``solve(True)`` and ``update_kinematics()`` per step.

    Returns:
        feedback-ik's configurations ``(N, nq)``, the wall time of the whole run, set-up
        included [s], and the wall time of the steps alone [s] (each step: the target, the
        solve, the kinematics and placo's state copied to a preallocated log).
    """
    start = time.perf_counter()
    wrapper, solver, task, names = _placo_tracker(robot, targets[0], dt)
    matrices = [target.homogeneous for target in targets]
    states = np.empty((len(targets), len(wrapper.state.q)))
    loop = time.perf_counter()
    for k in range(len(targets) - 1):
        states[k] = wrapper.state.q
        task.T_world_frame = matrices[k + 1]
        solver.solve(True)
        wrapper.update_kinematics()
    states[-1] = wrapper.state.q
    end = time.perf_counter()
    return _placo_configuration(robot, wrapper, names, states), time.perf_counter() - start, end - loop


def compare_ticks(names: tuple[str, ...] = ("ur5", "panda"), ticks: int = 10_000, blocks: int = 10) -> dict[str, Any]:
    """One control tick at a time on each arm's 5 cm SE3 circle at 1 kHz: the wall clock around
    :meth:`feedback_ik.FeedbackController.step` (PD+SMC + J^T and P + DLS) and around placo's
    tick (the target set, ``solve(True)``, ``update_kinematics()`` and its configuration read,
    as ``step`` returns ours), in this process.

    The ``ticks`` of each method are taken in ``blocks`` interleaved blocks, so that a slow
    spell of the machine falls on every method alike. Each method's configurations are checked
    by feedback-ik's forward kinematics against the targets (largest position error).
    """
    import pinocchio as pin

    import feedback_ik as fik

    dt = 1e-3
    rows = []
    for name in names:
        robot = fik.load_robot(name)
        path = fik.se3_test_path(robot, duration=ticks * dt)
        targets = path.poses(path.sample_times(dt))[: ticks + 1]
        matrices = [target.homogeneous for target in targets]
        controllers = {
            "feedback-ik pd-smc + jt": fik.FeedbackController(
                fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector), dt=dt)
            ),
            "feedback-ik p + dls": fik.FeedbackController(
                fik.FeedbackIK(
                    robot, fik.PoseTask(robot.end_effector), fik.ProportionalLaw(), fik.DampedLeastSquares(), dt=dt
                )
            ),
        }
        wrapper, solver, task, joint_names = _placo_tracker(robot, targets[0], dt)
        placo_method = f"placo {PLACO_VERSION}"
        seconds = {method: np.empty(ticks) for method in [*controllers, placo_method]}
        configurations = {method: np.empty((ticks, robot.nq)) for method in controllers}
        states = np.empty((ticks, len(wrapper.state.q)))
        clock = time.perf_counter
        size = -(-ticks // blocks)
        for first in range(0, ticks, size):
            last = min(first + size, ticks)
            for method, controller in controllers.items():
                spent, log = seconds[method], configurations[method]
                for k in range(first, last):
                    start = clock()
                    log[k] = controller.step(targets[k], targets[k + 1])
                    spent[k] = clock() - start
            spent = seconds[placo_method]
            for k in range(first, last):
                start = clock()
                task.T_world_frame = matrices[k + 1]
                solver.solve(True)
                wrapper.update_kinematics()
                states[k] = wrapper.state.q  # the configuration to send, as ours returns it
                spent[k] = clock() - start
        configurations[placo_method] = _placo_configuration(robot, wrapper, joint_names, states)
        placo_median = float(np.median(seconds[placo_method]))
        for method, spent in seconds.items():
            errors = [
                np.linalg.norm(pin.log6(robot.transform_frame_to_world(configuration).actInv(target)).vector[:3])
                for configuration, target in zip(configurations[method], targets[1:], strict=True)
            ]
            rows.append(
                {
                    "robot": name,
                    "method": method,
                    "median_us": 1e6 * float(np.median(spent)),
                    "p99_us": 1e6 * float(np.percentile(spent, 99)),
                    "vs_placo": float(np.median(spent)) / placo_median,
                    "max_position_error": float(max(errors)),
                }
            )
    return {"pinocchio": pin.__version__, "ticks": ticks, "blocks": blocks, "rows": rows}


def compare_tracking(
    names: tuple[str, ...] = ("ur5", "panda"), duration: float = 10.0, repeats: int = 5
) -> dict[str, Any]:
    """The 5 cm SE3 circle at 1 kHz on each arm: feedback-ik's PD+SMC + J^T and P + DLS
    (compiled) and placo, timed in turn in this process, median of ``repeats``. Each run's
    pose error is measured by feedback-ik's forward kinematics on its configurations."""
    import pinocchio as pin

    import feedback_ik as fik

    dt = 1e-3
    rows = []
    for name in names:
        robot = fik.load_robot(name)
        path = fik.se3_test_path(robot, duration=duration)
        targets = path.poses(path.sample_times(dt))
        solvers = {
            "feedback-ik pd-smc + jt (compiled)": fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector), dt=dt),
            "feedback-ik p + dls (compiled)": fik.FeedbackIK(
                robot, fik.PoseTask(robot.end_effector), fik.ProportionalLaw(), fik.DampedLeastSquares(), dt=dt
            ),
        }
        for solver in solvers.values():
            solver.track(path, progress=False)  # compiles (or loads) the compiled run
        walls: dict[str, list[float]] = {method: [] for method in [*solvers, f"placo {PLACO_VERSION}"]}
        steps: dict[str, list[float]] = {method: [] for method in walls}
        runs: dict[str, np.ndarray] = {}
        for _ in range(repeats):
            for method, solver in solvers.items():
                start = time.perf_counter()
                result = solver.track(path, progress=False)
                walls[method].append(time.perf_counter() - start)
                steps[method].append(result.loop_seconds)
                runs[method] = result.q
            q, wall, loop = run_placo_tracking(robot, targets, dt)
            walls[f"placo {PLACO_VERSION}"].append(wall)
            steps[f"placo {PLACO_VERSION}"].append(loop)
            runs[f"placo {PLACO_VERSION}"] = q
        count = len(targets) - 1
        for method in walls:
            errors = np.array(
                [
                    pin.log6(robot.transform_frame_to_world(configuration).actInv(target)).vector
                    for configuration, target in zip(runs[method], targets, strict=True)
                ]
            )
            rows.append(
                {
                    "robot": name,
                    "method": method,
                    "us_per_step": 1e6 * statistics.median(steps[method]) / count,
                    "wall_us_per_step": 1e6 * statistics.median(walls[method]) / count,
                    "max_position_error": float(np.linalg.norm(errors[:, :3], axis=1).max()),
                    "max_orientation_error": float(np.linalg.norm(errors[:, 3:], axis=1).max()),
                }
            )
        placo_row = rows[-1]
        for row in rows[-len(walls) :]:
            row["speed_vs_placo"] = placo_row["us_per_step"] / row["us_per_step"]
            row["wall_speed_vs_placo"] = placo_row["wall_us_per_step"] / row["wall_us_per_step"]
    return {"pinocchio": pin.__version__, "duration": duration, "repeats": repeats, "rows": rows}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", type=Path, help="make this environment with placo and run there")
    parser.add_argument("--duration", type=float, default=2.0, help="seconds of motion; default: 2")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each, taken in turn; default: 3")
    parser.add_argument(
        "--tracking", action="store_true", help="the UR5 and Panda 5 cm SE3 circle at 1 kHz instead of Talos's stack"
    )
    parser.add_argument(
        "--ticks", type=int, default=0, help="with --tracking: also this many online ticks of each (compare_ticks)"
    )
    args = parser.parse_args(argv)
    if args.env is not None:
        python = make_environment(args.env.expanduser())
        command = [str(python), "-m", "feedback_ik_bench.baselines.placo_peer", "--duration", str(args.duration)]
        command += ["--repeats", str(args.repeats), *(["--tracking"] if args.tracking else [])]
        command += ["--ticks", str(args.ticks)]
        return subprocess.run(command, check=False).returncode
    figures = (
        compare_tracking(duration=args.duration, repeats=args.repeats)
        if args.tracking
        else compare(args.duration, args.repeats)
    )
    if args.tracking and args.ticks > 0:
        figures["ticks"] = compare_ticks(ticks=args.ticks)
    print(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
