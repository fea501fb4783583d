"""The online controller closing the loop with a simulated arm: examples/sim_loop_iiwa.py, run
for 1 s. PyBullet integrates the iiwa's dynamics under gravity with its torque limits, and
the end-effector error is measured in PyBullet's own kinematics."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

pytest.importorskip("pybullet", reason="the sim extra (pybullet) runs the simulator")


def test_the_simulated_iiwa_tracks_a_circle_within_a_millimetre() -> None:
    example = Path(__file__).parent.parent / "examples" / "sim_loop_iiwa.py"
    figures = runpy.run_path(str(example))["main"](duration=1.0)
    assert figures["max_error_after_0.5s_m"] <= 1e-3
    assert figures["rms_error_m"] <= 1e-3
