"""``feedback-ik-bench``: the benchmarks' command line. Every table times the public call (wall
clock around ``track()``, ``FeedbackController.step()``, ``solve()``) beside a peer or a
baseline measured in the same run; ``--json`` prints the figures."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from feedback_ik.cli import run_command, strict_json
from feedback_ik.exceptions import FeedbackIKError

from .tables import (
    SOLVE_PEERS,
    bench_collisions,
    bench_limits,
    bench_many,
    bench_methods,
    bench_placo,
    bench_reach,
    bench_solve,
    bench_step,
    bench_urdf_scale,
    bench_whole_body,
    format_collisions,
    format_limits,
    format_many,
    format_methods,
    format_placo,
    format_reach,
    format_solve,
    format_step,
    format_urdf_scale,
    format_whole_body,
)


def parser() -> argparse.ArgumentParser:
    """The command's flags: one mode (the methods table by default) and its options."""
    bench = argparse.ArgumentParser(
        prog="feedback-ik-bench",
        description=(
            "Default: feedback IK against Pinocchio's classic CLIK, pink and the paper's NN baseline, on the "
            "SCARA (paper trajectory and reachable variant) and on UR5 and Panda (SE3 test circles): one table of "
            "per-axis IAE, max error and us per step, with each method's speed ratio to pink. "
            "--step: the SCARA paper run's step against a bare Pinocchio framesForwardKinematics + "
            "computeFrameJacobian pair, measured in the same run. --solve: TRAC-IK's protocol for the pose "
            "solve (random configurations, FK targets, mid-limit seed, success at a 1e-5 pose error within "
            "5 ms, failures' time included)."
        ),
    )
    mode = bench.add_mutually_exclusive_group()
    mode.add_argument("--step", action="store_true", help="time the loop's step against bare Pinocchio kinematics")
    mode.add_argument("--solve", action="store_true", help="benchmark the one-call pose solve")
    mode.add_argument(
        "--urdf-scale",
        action="store_true",
        help="load times of 100- to 300-joint chains and a 40,002-link tree against Pinocchio's own build",
    )
    mode.add_argument(
        "--whole-body",
        action="store_true",
        help="a robot's own stack (default: talos; --robot for others with a stack) against pink on the same tasks",
    )
    mode.add_argument(
        "--placo",
        action="store_true",
        help="the UR5 and Panda SE3 circles against placo, per step and by wall clock (placo in its own environment)",
    )
    mode.add_argument(
        "--limits",
        action="store_true",
        help="what a joint held on its position limit costs a run, against the same arm free (--robot, a 7-DOF arm)",
    )
    mode.add_argument(
        "--many",
        action="store_true",
        help="solve_many's throughput on one and two worker processes (--robot, --samples)",
    )
    bench.add_argument(
        "--reach",
        action="store_true",
        help="a reachability map's throughput on one and two local workers and a Dask cluster of two (--robot)",
    )
    mode.add_argument(
        "--closed-chains",
        action="store_true",
        help="closed-loop solve (--robot, default delta; --samples, default 1000) against toolbox-parallel-robots",
    )
    mode.add_argument(
        "--collisions",
        action="store_true",
        help="what collision avoidance costs: free space, k pairs within reach, and pink's SelfCollisionBarrier",
    )
    bench.add_argument("--quick", action="store_true", help="methods table on 2 s runs with one repeat (< 20 s)")
    bench.add_argument("--markdown", action="store_true", help="print the methods table as Markdown")
    bench.add_argument("--no-pink", action="store_true", help="leave pink out of the methods table")
    bench.add_argument("--no-nn", action="store_true", help="leave the NN baseline out of the methods table")
    bench.add_argument("--no-placo", action="store_true", help="leave placo out of the whole-body table")
    bench.add_argument(
        "--robot",
        action="append",
        help="robot for --solve (default: ur5 and panda) or --whole-body (default: talos); repeatable",
    )
    bench.add_argument(
        "--samples",
        type=int,
        help="targets per robot for --solve (default: 10000), or in the shelf for --collisions (300)",
    )
    bench.add_argument(
        "--repeats", type=int, help="runs of each timed method; the median is kept (default: 7 for --step, 5 otherwise)"
    )
    bench.add_argument("--numpy", action="store_true", help="time the plain numpy step, not the compiled one")
    bench.add_argument(
        "--peers",
        action="append",
        choices=["all", "trac-ik", "rtb-lm", "eaik", "ikpy"],
        help="for --solve: peers run on the same targets (the 'peers' extra); repeatable, 'all' for every one",
    )
    bench.add_argument(
        "--placo-env",
        type=Path,
        help="for --placo: the environment with placo, made there if absent (default: ~/.cache/feedback-ik/placo-env)",
    )
    bench.add_argument("--json", action="store_true", help="print the figures as JSON")

    return bench


def run(args: argparse.Namespace) -> None:
    """Run the mode ``args`` names and print its table (or JSON)."""
    if (args.samples is not None and args.samples < 1) or (args.repeats is not None and args.repeats < 1):
        raise FeedbackIKError(f"--samples and --repeats must be >= 1, got {args.samples} and {args.repeats}")
    if args.solve:
        samples = args.samples or 10_000
        peers = SOLVE_PEERS if "all" in (args.peers or []) else tuple(args.peers or ())
        names = args.robot or ["ur5", "panda"]
        rows = [bench_solve(name, samples=samples, peers=peers) for name in names]
        print(strict_json(rows) if args.json else "\n".join(format_solve(row) for row in rows))
    elif args.placo:
        figures = bench_placo(
            args.placo_env,
            duration=2.0 if args.quick else 10.0,
            repeats=args.repeats or 5,
            ticks=2_000 if args.quick else 10_000,
        )
        print(strict_json(figures) if args.json else format_placo(figures))
    elif args.limits:
        figures = bench_limits(args.robot[0] if args.robot else "panda", repeats=args.repeats or 5)
        print(strict_json(figures) if args.json else format_limits(figures))
    elif args.reach:
        figures = bench_reach(args.robot[0] if args.robot else "panda")
        print(strict_json(figures) if args.json else format_reach(figures))
    elif args.many:
        rows = [
            bench_many(name, samples=args.samples or 4_000, repeats=args.repeats or 3)
            for name in (args.robot or ["ur5", "panda"])
        ]
        print(strict_json(rows) if args.json else "\n".join(format_many(row) for row in rows))
    elif args.step:
        figures = bench_step(repeats=args.repeats or 7, compiled=not args.numpy)
        print(strict_json(figures) if args.json else format_step(figures))
    elif args.urdf_scale:
        figures = bench_urdf_scale(repeats=args.repeats or 3)
        print(strict_json(figures) if args.json else format_urdf_scale(figures))
    elif args.closed_chains:
        from .baselines.closed_chain_peer import bench_closed_chains, format_closed_chains

        figures = bench_closed_chains(args.robot[0] if args.robot else "delta", samples=args.samples or 1000)
        print(strict_json(figures) if args.json else format_closed_chains(figures))
    elif args.collisions:
        figures = bench_collisions(repeats=args.repeats or 3, with_pink=not args.no_pink, samples=args.samples or 300)
        print(strict_json(figures) if args.json else format_collisions(figures))
    elif args.whole_body:
        names = args.robot or ["talos"]
        tables = [
            bench_whole_body(
                name,
                duration=1.0 if args.quick else 2.0,
                repeats=args.repeats or 3,
                with_pink=not args.no_pink,
                with_placo=not args.no_placo,
                placo_environment=args.placo_env,
            )
            for name in names
        ]
        print(strict_json(tables) if args.json else "\n\n".join(format_whole_body(table) for table in tables))
    else:
        table = bench_methods(
            quick=args.quick, repeats=args.repeats or 5, with_pink=not args.no_pink, with_nn=not args.no_nn
        )
        print(strict_json(table) if args.json else format_methods(table, markdown=args.markdown))


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``feedback-ik-bench``; returns the exit code (2 on a bad argument, 130 on Ctrl-C)."""
    args = parser().parse_args(argv)
    return run_command("feedback-ik-bench", lambda: run(args))


if __name__ == "__main__":
    raise SystemExit(main())
