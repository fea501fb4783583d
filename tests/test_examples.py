"""Every user-loop example runs, shortened, and does what its docstring says."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).parent.parent / "examples"


def example(name: str):
    return runpy.run_path(str(EXAMPLES / f"{name}.py"))["main"]


def test_circle_ur5() -> None:
    figures = example("circle_ur5")(duration=1.0)
    assert figures["max_position_error_m"] < 1e-5


def test_urdf_path_panda() -> None:
    figures = example("urdf_path_panda")(duration=1.0)
    assert figures["position_iae_m_s"] < 1e-4 and figures["solve_success"] == 1.0


def test_bimanual_baxter() -> None:
    figures = example("bimanual_baxter")(duration=1.0)
    assert figures["left_position_iae_m_s"] < 1e-4 and figures["right_max_error"] < 1e-6


def test_solve_panda() -> None:
    figures = example("solve_panda")(targets=5)
    assert figures["solved_share"] == 1.0
    assert figures["unreachable_success"] == 0.0 and figures["unreachable_residual"] > 0.5


def test_reach_panda() -> None:
    figures = example("reach_panda")(resolution=0.15, orientations=8, samples=400)
    assert figures["worst_stored_error"] <= 1e-5
    assert figures["bins_shown_reachable"] >= 50 and figures["share_of_them_in_the_map"] >= 0.95
    assert figures["base_verified_share"] >= 0.98


@pytest.mark.parametrize("name", sorted(path.stem for path in EXAMPLES.glob("*.py")), ids=lambda name: name)
def test_every_example_has_a_main_guard_and_a_docstring(name: str) -> None:
    text = (EXAMPLES / f"{name}.py").read_text(encoding="utf-8")
    assert text.startswith('"""') and 'if __name__ == "__main__":' in text


def test_obstacle_panda(tmp_path: Path) -> None:
    figures = example("obstacle_panda")(duration=5.0, html=str(tmp_path / "box.html"))
    assert figures["min_distance_m"] >= 0.019 and figures["max_pose_error"] > 0.01
    assert figures["catch_up_s"] <= 0.3
    assert (tmp_path / "box.html").stat().st_size > 0


def test_self_collision_baxter() -> None:
    figures = example("self_collision_baxter")(duration=1.5)
    assert figures["guarded_min_distance_m"] >= 0.019 and figures["unguarded_min_distance_m"] < 0.0


def test_live_ur5() -> None:
    figures = example("live_ur5")(duration=1.0, hop=0.25)
    assert figures["moves"] >= 2 and figures["worst_error_after_500_ticks_m"] <= 1e-4


def test_closed_chain_delta() -> None:
    figures = example("closed_chain_delta")(duration=1.0)
    assert figures["position_iae_m_s"] < 1e-5 and figures["worst_closure_m"] <= 1e-10
    assert figures["motor_range_rad"] > 0.05  # the motors move: the platform is driven through them


def test_closed_chain_cassie() -> None:
    figures = example("closed_chain_cassie")(duration=2.0)
    assert figures["feet_max_error"] <= 1e-6 and figures["worst_closure_m"] <= 1e-10
    assert figures["pelvis_max_error"] <= 1e-4 and figures["knee_range_rad"] > 0.01


def test_opening_four_bar_gripper() -> None:
    figures = example("opening_four_bar_gripper")(duration=1.0)
    assert figures["opening_max_error_m"] <= 1e-4 and figures["worst_closure_m"] <= 1e-10
    assert figures["motor_range_rad"] > 0.1


def test_wheels_tiago() -> None:
    figures = example("wheels_tiago")(side=0.2, duration=2.0)
    assert figures["tool_error_m"] <= 1e-4 and figures["largest_side_slip_m"] <= 1e-12
    assert abs(figures["base_turn_deg"]) > 5.0
