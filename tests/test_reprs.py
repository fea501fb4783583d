"""Reprs are short and say what an object is: a robot's is not its URDF, a run's not its logs."""

from __future__ import annotations

import feedback_ik as fik


def test_reprs_are_short_and_name_the_essentials() -> None:
    talos = fik.load_robot("talos")
    text = repr(talos)
    assert len(text) < 300 and "name='talos'" in text and "nv=36" in text and "free-flyer" in text
    tasks, paths = fik.standard_paths.default_stack(talos, duration=0.2)
    solver = fik.FeedbackIK(talos, tasks)
    assert len(repr(solver)) < 2000
    result = solver.track(paths, progress=False)
    text = repr(result)
    assert len(text) < 300 and "samples=201" in text and "task='stack'" in text
    ur5 = fik.load_robot("ur5")
    solved = fik.solve(ur5, ur5.transform_frame_to_world(ur5.home))
    text = repr(solved)
    assert len(text) < 300 and text.startswith("SolveResult(success=True")
