"""feedback-ik-bench --placo: the SE3 circles against placo, in placo's own environment."""

from __future__ import annotations

import json
import subprocess
import sys

from feedback_ik_bench.tables import PLACO_ENVIRONMENT


def test_bench_placo_measures_both_solvers_on_the_same_path() -> None:
    """The bench makes (once) or reuses placo's environment, runs both solvers there and
    reports, for the UR5 and the Panda, every method's time per step and by wall clock and its
    largest position error measured by our forward kinematics, and the same for online ticks. ``.ci/run`` makes the
    environment before the tests, so that this test does not time pip."""
    command = [sys.executable, "-m", "feedback_ik_bench.cli", "--placo", "--quick", "--repeats", "1", "--json"]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=900, check=False)
    assert completed.returncode == 0, completed.stderr[-2000:]
    figures = json.loads(completed.stdout)
    assert figures["environment"] in ("this one", str(PLACO_ENVIRONMENT.expanduser()))
    rows = {(row["robot"], row["method"]): row for row in figures["rows"]}
    for robot in ("ur5", "panda"):
        placo = rows[(robot, "placo 0.10.2")]
        dls = rows[(robot, "feedback-ik p + dls (compiled)")]
        smc = rows[(robot, "feedback-ik pd-smc + jt (compiled)")]
        for row in (placo, dls, smc):
            assert row["us_per_step"] > 0.0 and row["wall_us_per_step"] >= row["us_per_step"]
        # The same path and accuracy: the 5 cm circle tracked to well under a millimetre.
        assert placo["max_position_error"] < 1e-4 and dls["max_position_error"] < 1e-4
        assert smc["max_position_error"] < 1e-4
        assert placo["speed_vs_placo"] == 1.0
    # The online ticks: each method's wall clock around its tick, on the same targets.
    ticks = {(row["robot"], row["method"]): row for row in figures["ticks"]["rows"]}
    assert figures["ticks"]["ticks"] == 2_000
    for robot in ("ur5", "panda"):
        for method in ("feedback-ik pd-smc + jt", "feedback-ik p + dls", "placo 0.10.2"):
            row = ticks[(robot, method)]
            assert 0.0 < row["median_us"] <= row["p99_us"]
            assert row["max_position_error"] < 1e-4
        assert ticks[(robot, "placo 0.10.2")]["vs_placo"] == 1.0


def test_the_whole_body_table_has_placo_beside_pink_with_each_ones_errors() -> None:
    """``feedback-ik-bench --whole-body``: Talos's stack in feedback-ik, pink and placo (in placo's
    environment, beside feedback-ik timed in that process), every error from our FK."""
    command = [sys.executable, "-m", "feedback_ik_bench.cli", "--whole-body", "--quick", "--repeats", "1", "--json"]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=900, check=False)
    assert completed.returncode == 0, completed.stderr[-2000:]
    (table,) = json.loads(completed.stdout)
    methods = {row["method"]: row for row in table["rows"]}
    assert {"feedback-ik pd-smc + jt (compiled)", "pink (daqp)"} <= set(methods)
    beside = {row["method"]: row for row in table["placo"]["rows"]}
    assert set(beside) == {"feedback-ik pd-smc + jt (compiled)", "placo 0.10.2"}
    for row in [*methods.values(), *beside.values()]:
        assert row["us_per_step"] > 0.0
        # The feet and the centre of mass held by every method; the hands tracked by ours.
        assert row["top_level_max_error"] < 1e-6, row
    assert beside["feedback-ik pd-smc + jt (compiled)"]["moving_max_error"] < 1e-4
    assert methods["feedback-ik pd-smc + jt (compiled)"]["moving_max_error"] < 1e-4
    assert beside["placo 0.10.2"]["speed_vs_placo"] == 1.0 and beside["placo 0.10.2"]["setup_ms"] > 0.0
