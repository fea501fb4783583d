"""Large models: URDF validation linear in the tree's size, Pinocchio's data budgeted
before it is allocated, and long runs kept in memory by keeping every N-th sample."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik import integrator
from feedback_ik.exceptions import InvalidParameterError, MemoryBudgetError, URDFError
from feedback_ik.memory import DATA_BYTES_PER_NV_CUBED, largest_nv, pinocchio_data_bytes
from feedback_ik.validation import validate_urdf
from feedback_ik_bench.tables import chain_urdf, pinocchio_data_bytes_measured, tree_urdf


def test_a_deep_chain_validates_and_a_cycle_at_its_end_is_named() -> None:
    """Walking every link up to the root was quadratic in depth with a list of links seen
    (cubic overall with list membership): 5,000 links took minutes; now each link is walked once."""
    xml = chain_urdf(5000)
    validate_urdf(ET.fromstring(xml), "chain")
    looped = xml.replace(
        '<parent link="link_0"/><child link="link_1"/>', '<parent link="link_5000"/><child link="link_1"/>'
    )
    with pytest.raises(URDFError, match=r"the joints form a cycle: link_1 -> link_5000 -> .* -> link_1"):
        validate_urdf(ET.fromstring(looped), "looped")


def test_a_tree_of_many_leaves_validates_and_lists_roots_briefly() -> None:
    xml = tree_urdf(20_000)
    validate_urdf(ET.fromstring(xml), "tree")
    orphans = "\n".join(line for line in xml.splitlines() if 'name="leaf_joint_' not in line)
    with pytest.raises(URDFError, match=r"the links form 20001 separate trees \(roots: .*\(19981 more\)\)"):
        validate_urdf(ET.fromstring(orphans), "orphans")


def test_pinocchio_data_size_is_what_the_budget_assumes() -> None:
    """The budget's 32 nv^3 bytes, against the resident memory one Data really adds."""
    measured = pinocchio_data_bytes_measured(160)
    if measured is None:
        pytest.skip("this system has no /proc/self/statm to read the resident memory from")
    assert 0.9 * pinocchio_data_bytes(160) < measured < 1.25 * pinocchio_data_bytes(160)
    assert pinocchio_data_bytes(160) == DATA_BYTES_PER_NV_CUBED * 160**3


def test_a_chain_past_the_memory_limit_is_refused_before_pinocchio_allocates(tmp_path) -> None:
    limit = largest_nv()
    assert (
        pinocchio_data_bytes(limit) * 3 <= 0.5 * fik.memory.memory_limit().bytes < pinocchio_data_bytes(limit + 1) * 3
    )
    path = tmp_path / "long.urdf"
    path.write_text(chain_urdf(limit + 1), encoding="utf-8")
    with pytest.raises(MemoryBudgetError, match=rf"nv = {limit + 1}.*four nv x nv x nv tensors.*nv <= {limit}"):
        fik.load_urdf(path)


def test_a_chain_within_the_limit_loads_and_tracks(tmp_path) -> None:
    path = tmp_path / "chain.urdf"
    path.write_text(chain_urdf(120), encoding="utf-8")
    robot = fik.load_urdf(path)
    assert robot.nv == 120
    start = robot.transform_frame_to_world(robot.home).translation
    path_d = fik.WaypointTrajectory([0.0, 0.05], [start, start + np.array([0.01, 0.0, 0.0])], boundary="clamped")
    result = fik.track(robot, fik.PositionTask(robot.end_effector), path_d)
    assert np.abs(result.e).max() < 1e-5


@pytest.fixture(scope="module")
def scara() -> fik.Robot:
    return fik.load_robot("scara")


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("log_every", [1, 3, 7, 1000])
def test_log_every_keeps_every_nth_sample_of_the_same_run(scara, monkeypatch, compiled: bool, log_every: int) -> None:
    """Windows of 5 steps (instead of 65,536) so that the run crosses many of them: the
    samples kept are bit for bit those of the full run, and the last one is always kept."""
    solver = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), dt=1e-3, compiled=compiled)
    full = solver.track(fik.PaperTrajectory(), progress=False)
    monkeypatch.setattr(integrator, "_WINDOW_STEPS", 5)
    kept = solver.track(fik.PaperTrajectory(), progress=False, log_every=log_every)
    rows = np.unique(np.append(np.arange(0, full.steps, log_every), full.steps - 1))
    np.testing.assert_array_equal(kept.t, full.t[rows])
    np.testing.assert_array_equal(kept.q, full.q[rows])
    np.testing.assert_array_equal(kept.e, full.e[rows])
    np.testing.assert_array_equal(kept.x_d, full.x_d[rows])
    assert kept.loop_steps == full.loop_steps == full.steps - 1
    assert kept.log_every == log_every


def test_log_every_on_a_stack_with_held_tasks(monkeypatch) -> None:
    """Held targets are taken once at q0, not again at each window's start."""
    robot = fik.load_robot("talos")
    tasks, paths = fik.standard_paths.default_stack(robot, duration=0.3)
    solver = fik.FeedbackIK(robot, tasks)
    full = solver.track(paths, progress=False)
    monkeypatch.setattr(integrator, "_WINDOW_STEPS", 17)
    kept = solver.track(paths, progress=False, log_every=4)
    rows = np.unique(np.append(np.arange(0, full.steps, 4), full.steps - 1))
    np.testing.assert_array_equal(kept.q, full.q[rows])
    for name, errors in full.task_errors.items():
        np.testing.assert_array_equal(kept.task_errors[name], errors[rows])


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "3", None])
def test_log_every_must_be_a_positive_integer(scara, bad) -> None:
    solver = fik.FeedbackIK(scara, fik.PositionYawTask("tool"))
    with pytest.raises(InvalidParameterError, match=r"log_every must be a positive integer number of steps"):
        solver.track(fik.PaperTrajectory(), progress=False, log_every=bad)


def test_the_memory_refusal_suggests_a_log_every_that_fits(scara) -> None:
    solver = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), dt=1e-7)
    with pytest.raises(MemoryBudgetError, match=r"log_every = (\d+) or more") as refused:
        solver.track(fik.PaperTrajectory(), progress=False)
    suggested = int(refused.value.args[0].rsplit("log_every = ", 1)[1].split()[0])
    solver.check_memory(fik.PaperTrajectory().duration, log_every=suggested)  # fits: no error


def test_the_suggested_log_every_fits_where_the_whole_runs_sample_times_alone_would_not(scara) -> None:
    """At dt = 1e-9 s the paper's 10 s run has 1e10 samples: their times alone, 80 GB, were
    always allocated, so the log_every the refusal suggested was refused again. The samples
    are now made window by window, and the suggestion fits."""
    solver = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), dt=1e-9)
    with pytest.raises(MemoryBudgetError, match=r"log_every = (\d+) or more") as refused:
        solver.check_memory(10.0)
    suggested = int(refused.value.args[0].rsplit("log_every = ", 1)[1].split()[0])
    solver.check_memory(10.0, log_every=suggested)
    grid = fik.PaperTrajectory().sample_grid(1e-9)
    assert grid.steps == 10**10 and grid.window(grid.steps - 1, grid.steps).tolist() == [10.0 - 1e-9, 10.0]


def test_the_command_line_keeps_every_nth_sample(capsys) -> None:
    from feedback_ik.cli import main

    assert main(["track", "--dt", "1e-4", "--duration", "0.5", "--log-every", "10", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["steps"] == 5001 and summary["log_every"] == 10
    assert summary["reachable_variant"]["max"]["x"] < 1e-5
