"""The run's figure (Fig. 5-7) is drawn without overlapping labels: every axis label and tick
label of one panel stays clear of every text of the others, once rendered."""

from __future__ import annotations

import pytest

import feedback_ik as fik

pytest.importorskip("matplotlib", reason="the plot extra (matplotlib) draws the figures")


def panel_texts(axes) -> list:
    """The axis labels and the tick labels drawn (those of ticks within the view) of a panel."""
    axes_list = [axes.xaxis, axes.yaxis] + ([axes.zaxis] if hasattr(axes, "zaxis") else [])
    texts = []
    for axis in axes_list:
        low, high = sorted(axis.get_view_interval())
        texts.append(axis.label)
        texts += [tick.label1 for tick in axis.get_major_ticks() if low <= tick.get_loc() <= high]
    return [text for text in texts if text.get_visible() and text.get_text()]


@pytest.mark.parametrize(
    ("robot", "task", "path"),
    [("scara", "position_yaw", "paper"), ("ur5", "pose", "circle")],
)
def test_no_label_of_one_panel_overlaps_another(robot: str, task: str, path: str) -> None:
    import matplotlib.pyplot as pyplot

    from feedback_ik.cli.track import build_trajectory
    from feedback_ik.plots import draw_result

    arm = fik.load_robot(robot)
    result = fik.FeedbackIK(arm, fik.tasks.make_task(task, arm.end_effector)).track(
        build_trajectory(path, arm, task, 1.0), progress=False
    )
    figure = draw_result(result)
    try:
        figure.canvas.draw()
        renderer = figure.canvas.get_renderer()
        panels = [[text.get_window_extent(renderer) for text in panel_texts(axes)] for axes in figure.axes]
        for i, first in enumerate(panels):
            for j, second in enumerate(panels):
                if i < j:
                    overlaps = [(a, b) for a in first for b in second if a.overlaps(b)]
                    assert not overlaps, f"panels {i} and {j} overlap: {overlaps[:2]}"
    finally:
        pyplot.close(figure)
