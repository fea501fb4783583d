"""``feedback-ik reach``: a reachability map, on local processes or a Dask cluster."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

from ..exceptions import FeedbackIKError
from ..inputs import robot_from_argument
from ..progress import ProgressBar
from ._common import IMAGE_SUFFIXES, check_outputs, robot_command, strict_json


def add_parser(commands: Any) -> None:
    """Add ``feedback-ik reach`` to the subparsers ``commands``."""
    reach = robot_command(
        commands,
        "reach",
        "a reachability map: every voxel of the reach ball tried in many orientations",
        (
            "Solve the frame's pose at every voxel centre of a grid over its proven reach ball, in --orientations "
            "orientations spread evenly on SO(3) (feedback_ik.reach); on --workers local processes or a Dask cluster "
            "(--dask ADDRESS). With --out, each chunk is stored as it completes, and --resume goes on from there."
        ),
        default="panda",
    )
    reach.add_argument("--resolution", type=float, default=0.05, help="voxel edge [m]; default: 0.05")
    reach.add_argument("--orientations", type=int, default=32, help="orientations per voxel; default: 32")
    reach.add_argument("--max-seeds", type=int, default=8, help="seeds per pose; default: 8")
    reach.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="local worker processes; default: every core"
    )
    reach.add_argument("--dask", metavar="ADDRESS", help="a Dask scheduler to run the chunks on (the scale extra)")
    reach.add_argument("--out", type=Path, help="a directory to store the map in, chunk by chunk")
    reach.add_argument("--resume", action="store_true", help="with --out: go on from the chunks already stored")
    reach.add_argument("--plot", type=Path, help="draw slices of the reachability index to this image")
    reach.add_argument("--html", type=Path, help="write the map as coloured voxels around the robot, one HTML page")
    reach.add_argument("--json", action="store_true", help="print the summary as JSON")


def _reach_progress(total_solves_per_chunk: int) -> Any:
    """A progress callback drawing chunks done, solves per second and the time left."""
    bar: ProgressBar | None = None
    start = time.perf_counter()

    def update(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = ProgressBar(total, label="chunks")
        elapsed = time.perf_counter() - start
        rate = done * total_solves_per_chunk / elapsed if elapsed > 0 else 0.0
        left = (total - done) * elapsed / done if done else float("nan")
        bar.label = f"chunks  {rate:,.0f} solves/s  {left:.0f} s left"
        bar.update(done)
        if done == total:
            bar.close()

    return update


def run_reach(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``feedback-ik reach`` and return its JSON summary."""
    from ..reach import ReachSettings, reachability_map

    robot = robot_from_argument(args.robot, args.frame, args.home, xacro_args=args.xacro_arg, mimic=not args.no_mimic)
    if args.resume and args.out is None:
        raise FeedbackIKError("--resume goes on from a map stored with --out: give --out DIR")
    check_outputs(  # before the map: its hours are not lost to a path that cannot be written
        [
            ("--plot", args.plot, f"an image file ({', '.join(IMAGE_SUFFIXES)})", IMAGE_SUFFIXES),
            ("--html", args.html, "a .html file", (".html", ".htm")),
        ]
    )
    settings = ReachSettings(
        resolution=args.resolution, orientations=args.orientations, frame=robot.end_effector, max_seeds=args.max_seeds
    )
    result = reachability_map(
        robot,
        settings,
        workers=args.workers,
        client=args.dask,
        out=args.out,
        resume=args.resume,
        progress=_reach_progress(settings.chunk_voxels * settings.orientations),
    )
    if args.plot is not None:
        from ..plots import plot_reach_slices

        plot_reach_slices(result, args.plot)
    if args.html is not None:
        from ..viewer import Viewer

        with Viewer(robot) as viewer:
            viewer.save_reach_html(result, args.html)
    index = result.reachability_index
    return {
        "robot": robot.name,
        "frame": robot.end_effector,
        "resolution": settings.resolution,
        "orientations": settings.orientations,
        "voxels": int(index.size),
        "solves": result.solves,
        "solved": int(result.solved.sum()),
        "reachable_voxels": int((index > 0).sum()),
        "seconds": result.seconds,
        "solves_per_second": result.solves_per_second,
        "computed_chunks": result.computed_chunks,
        "backend": f"dask {args.dask}"
        if args.dask
        else f"{args.workers} local worker{'s' if args.workers != 1 else ''}",
        "out": None if args.out is None else str(args.out),
    }


def format_reach(summary: dict[str, Any]) -> str:
    """The text summary of ``feedback-ik reach``."""
    return (
        f"{summary['robot']} {summary['frame']}: {summary['voxels']} voxels of {summary['resolution']:g} m x "
        f"{summary['orientations']} orientations = {summary['solves']} solves, {summary['solved']} solved; "
        f"{summary['reachable_voxels']} voxels reachable in some orientation\n"
        f"{summary['seconds']:.1f} s on {summary['backend']} ({summary['computed_chunks']} chunks computed), "
        f"{summary['solves_per_second']:,.0f} solves per second"
    )


def run(args: argparse.Namespace) -> int:
    """Run ``feedback-ik reach`` and print its summary (or JSON); returns the exit code."""
    summary = run_reach(args)
    print(strict_json(summary) if args.json else format_reach(summary))
    return 0
