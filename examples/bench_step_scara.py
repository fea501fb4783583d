"""Speed of one feedback step on the paper's SCARA run, against bare Pinocchio kinematics.

Runs the paper's experiment (PD+SMC, J^T map, dt = 1 ms, 10 s, 10,001 samples) several
times and, in the same process and between those runs, times a bare loop of one
``framesForwardKinematics`` + ``computeFrameJacobian`` pair per step on the same model.
It prints the median of each and their ratio for the compiled step and for plain numpy.
Same as ``feedback-ik-bench`` (and ``feedback-ik-bench --numpy``).

    python examples/bench_step_scara.py
"""

from __future__ import annotations

from feedback_ik_bench.tables import bench_step, format_step


def main() -> None:
    for compiled in (True, False):
        print(format_step(bench_step(repeats=7, compiled=compiled)))


if __name__ == "__main__":
    main()
