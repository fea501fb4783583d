"""The paper's Fig. 5-7 for the SCARA run, on the literal trajectory and its reachable variant.

Writes examples/figures/scara_paper.png and examples/figures/scara_reachable.png (the
pictures the README shows), or into the folder given.

    python examples/plots_scara.py [folder]
"""

from __future__ import annotations

import sys
from pathlib import Path

import feedback_ik as fik
from feedback_ik.plots import plot_result


def main() -> None:
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "figures"
    folder.mkdir(parents=True, exist_ok=True)
    robot = fik.load_robot("scara")
    solver = fik.FeedbackIK(robot, fik.PositionYawTask("tool"), fik.PDSMCLaw(), fik.JacobianTranspose(), dt=1e-3)
    for name, reachable in (("scara_paper", False), ("scara_reachable", True)):
        result = solver.track(fik.PaperTrajectory(reachable=reachable))
        print(plot_result(result, folder / f"{name}.png"))


if __name__ == "__main__":
    main()
