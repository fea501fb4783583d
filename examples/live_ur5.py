"""Drag the UR5's tool in the browser: the online controller follows in real time.

Opens a page on 127.0.0.1 with the robot and an orange ball at the tool's target; drag the ball
and the tool follows, one control tick per millisecond of the wall clock. A script can move the
target too, as this one does every two seconds (``set_target_point``), and read from the
session's history how closely the tool followed, in loop time.

    python examples/live_ur5.py [--duration 30]
"""

from __future__ import annotations

import argparse

import numpy as np

import feedback_ik as fik
from feedback_ik.live import LiveSession

#: Ticks the tool is given to follow each move of the target: 0.5 s at 1 ms.
FOLLOW_TICKS = 500


def main(duration: float | None = 30.0, hop: float = 2.0) -> dict[str, float]:
    """Run the page for ``duration`` seconds (for ever with ``None``), moving the target 5 cm
    up and back every ``hop`` seconds while nobody drags it; print and return how far the tool
    was from its target 500 ticks after each move (loop time: the machine's load cannot change it)."""
    robot = fik.load_robot("ur5")
    solver = fik.FeedbackIK(robot, fik.PoseTask("tool0"), dt=1e-3)
    worst, moves = 0.0, 0
    with LiveSession(solver) as session:
        print(f"Drag the orange ball at {session.url}")
        start, elapsed, up = session.target_point, 0.0, True
        while duration is None or elapsed < duration:
            step = hop if duration is None else min(hop, duration - elapsed)
            session.wait(step)
            elapsed += step
            if session.received > moves:  # someone dragged the ball: leave the target to them
                continue
            session.set_target_point(start + (np.array([0.0, 0.0, 0.05]) if up else 0.0))
            moves, up, moved = moves + 1, not up, session.ticks
            while session.ticks <= moved + FOLLOW_TICKS + 1:  # the move reaches the loop at its next tick
                session.wait(0.01)
            worst = max(worst, session.follow_error(moved + 1 + FOLLOW_TICKS))
        ticks = session.ticks
    figures = {"ticks": float(ticks), "moves": float(moves), "worst_error_after_500_ticks_m": worst}
    print(
        f"{ticks} ticks of {solver.dt * 1e3:g} ms; {FOLLOW_TICKS} ticks after each of {moves} moves of 5 cm, "
        f"the tool was at most {worst:.1e} m from its target"
    )
    return figures


if __name__ == "__main__":
    arguments = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    arguments.add_argument("--duration", type=float, default=30.0, help="seconds to run; default: 30")
    main(arguments.parse_args().duration)
