"""The paper's three figures for any run, with matplotlib (the optional ``plot`` extra).

* Fig. 5: the path in 3-D, desired against actual;
* Fig. 6: the yaw (position + yaw tasks) or each orientation error axis (pose tasks)
  against time;
* Fig. 7: the error along each axis against time, with the intervals where the reference
  was out of reach shaded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import FeedbackIKError
from .files import write_atomically
from .results import TrackingResult


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as pyplot
    except ImportError as error:
        raise FeedbackIKError(
            "plots need matplotlib: install the 'plot' extra, pip install 'feedback-ik[plot]'"
        ) from error
    return pyplot


def plot_result(result: TrackingResult, path: str | Path, title: str | None = None) -> Path:
    """Draw the paper's Fig. 5-7 for a run into one image file (PNG, SVG or PDF).

    Args:
        result: The run.
        path: The image file to write; its suffix picks the format.
        title: A title; by default the robot, trajectory, law and map.

    Returns:
        The path written.
    """
    pyplot = _pyplot()
    path = Path(path)
    figure = draw_result(result, title)
    formats = figure.canvas.get_supported_filetypes()
    if path.suffix.lstrip(".").lower() not in formats:
        pyplot.close(figure)
        raise FeedbackIKError(
            f"cannot plot to {path}: the suffix {path.suffix!r} is not an image format; expected one of "
            + ", ".join(f".{name}" for name in sorted(formats))
        )
    try:
        return write_atomically(path, lambda partial: figure.savefig(partial, dpi=110), "plot")
    finally:
        pyplot.close(figure)


def draw_result(result: TrackingResult, title: str | None = None) -> Any:
    """The figure of :func:`plot_result`, drawn but not saved (a ``matplotlib.figure.Figure``;
    close it with ``matplotlib.pyplot.close``)."""
    pyplot = _pyplot()
    panels = 3 if result.min_distance is None else 4
    figure = pyplot.figure(figsize=(5 * panels, 4.8), constrained_layout=True)
    figure.suptitle(
        title or f"{result.robot}: {result.trajectory}, law {result.law}, map {result.joint_map}, dt = {result.dt:g} s"
    )

    path_axes = figure.add_subplot(1, panels, 1, projection="3d")
    path_axes.plot(*result.position_d.T, color="tab:green", linewidth=2.0, label="desired")
    path_axes.plot(*result.position.T, color="tab:red", linewidth=1.0, linestyle="--", label="actual")
    path_axes.set_xlabel("x [m]")
    path_axes.set_ylabel("y [m]")
    path_axes.set_zlabel("z [m]")
    path_axes.set_title("end-effector path (Fig. 5)")
    path_axes.legend(loc="upper left")
    # The same span on the three axes, so that the path keeps its shape (a flat circle is not
    # stretched into a wave of round-off), and no offset notation over the labels.
    points = np.vstack([result.position_d, result.position])
    low, high = points.min(axis=0), points.max(axis=0)
    half = max(0.5 * float((high - low).max()) * 1.05, 5e-4)
    for set_limits, centre in zip(
        (path_axes.set_xlim, path_axes.set_ylim, path_axes.set_zlim), 0.5 * (low + high), strict=True
    ):
        set_limits(centre - half, centre + half)
    for axis in (path_axes.xaxis, path_axes.yaxis, path_axes.zaxis):
        axis.get_major_formatter().set_useOffset(False)
    # Constrained layout does not see a 3-D panel's tick labels and axis labels outside its
    # box: shrink the box inside its cell, so that the z label clears the next panel.
    path_axes.set_box_aspect((1.0, 1.0, 1.0), zoom=0.8)

    angle_axes = figure.add_subplot(1, panels, 2)
    if result.task == "position_yaw":
        angle_axes.plot(result.t, result.x_d[:, 3], color="tab:green", linewidth=2.0, label="desired yaw")
        angle_axes.plot(result.t, result.x[:, 3], color="tab:red", linestyle="--", label="actual yaw")
        angle_axes.set_ylabel("yaw [rad]")
        angle_axes.set_title("tool yaw (Fig. 6)")
    elif result.orientation_error is not None:
        for axis, label in enumerate("xyz"):
            angle_axes.plot(result.t, result.orientation_error[:, axis], label=f"rotation error {label}")
        angle_axes.set_ylabel("log3(R^T R_d) [rad]")
        angle_axes.set_title("orientation error (Fig. 6)")
    else:
        angle_axes.text(0.5, 0.5, "position task: no orientation", ha="center", transform=angle_axes.transAxes)
        angle_axes.set_title("orientation (Fig. 6)")
    angle_axes.set_xlabel("t [s]")
    angle_axes.legend(loc="best")

    error_axes = figure.add_subplot(1, panels, 3)
    errors = result.position_d - result.position
    for axis, label in enumerate("xyz"):
        error_axes.plot(result.t, errors[:, axis], label=f"e_{label}")
    intervals = result.out_of_reach or []
    for start, end in intervals:
        error_axes.axvspan(start, end, color="tab:gray", alpha=0.25, linewidth=0)
    if intervals:
        error_axes.axvspan(0, 0, color="tab:gray", alpha=0.25, label="out of reach")
    error_axes.set_xlabel("t [s]")
    error_axes.set_ylabel("x_d - x [m]")
    error_axes.set_title("position error per axis (Fig. 7)")
    spread = float(np.abs(errors).max())
    if spread > 0.0:
        error_axes.set_ylim(-1.1 * spread, 1.1 * spread)
    error_axes.legend(loc="best")
    if result.min_distance is not None:
        distance_axes = figure.add_subplot(1, panels, 4)
        distance_axes.plot(result.t, 1e3 * result.min_distance, color="tab:blue", label="closest pair")
        if result.safety_distance is not None:
            distance_axes.axhline(1e3 * result.safety_distance, color="tab:red", linestyle="--", label="d_s")
        distance_axes.set_xlabel("t [s]")
        distance_axes.set_ylabel("minimum distance [mm]")
        distance_axes.set_title("collision margin")
        distance_axes.set_ylim(bottom=min(0.0, 1e3 * float(result.min_distance.min())))
        distance_axes.legend(loc="best")
    return figure


def reach_slice_heights(reach_map: Any, slices: int = 3, floor: float | None = 0.0) -> np.ndarray:
    """The heights of the layers :func:`plot_reach_slices` draws [m]: ``slices`` of the map's
    layers at or above ``floor`` (every layer with ``None``, or when none is above it), spread
    evenly between its lowest and highest and leaving both ends out."""
    layers = np.unique(np.round(reach_map.centres[:, 2], 9))
    above = layers if floor is None or not np.any(layers >= floor) else layers[layers >= floor]
    return above[np.linspace(0, above.size - 1, min(slices, above.size) + 2).round().astype(int)[1:-1]]


def plot_reach_slices(reach_map: Any, path: str | Path, slices: int = 3, floor: float | None = 0.0) -> Path:
    """Draw horizontal slices of a reachability map (:class:`~feedback_ik.reach.ReachabilityMap`):
    each voxel of ``slices`` layers through the reach ball, coloured by its reachability index,
    as one image per layer (the voxels tile it, with no gap between them).

    Args:
        reach_map: The map.
        path: The image file to write; its suffix picks the format.
        slices: Layers drawn, spread over the map's height above ``floor``.
        floor: The height below which no layer is drawn [m], by default the base's plane; the
            map knows no floor (it tried those voxels), a picture of them would show poses a
            robot on the floor cannot take. ``None`` draws every layer.

    Returns:
        The path written.
    """
    pyplot = _pyplot()
    centres, index = reach_map.centres, reach_map.reachability_index
    resolution = float(reach_map.settings.resolution)
    chosen = reach_slice_heights(reach_map, slices, floor)
    figure, axes = pyplot.subplots(
        1, len(chosen), figsize=(4.6 * len(chosen), 4.2), squeeze=False, layout="constrained"
    )
    origin = centres[:, :2].min(axis=0)
    cells = np.round((centres[:, :2] - origin) / resolution).astype(int)
    columns, rows = cells.max(axis=0) + 1
    extent = (
        origin[0] - resolution / 2,
        origin[0] + (columns - 0.5) * resolution,
        origin[1] - resolution / 2,
        origin[1] + (rows - 0.5) * resolution,
    )
    for axis, height in zip(axes[0], chosen, strict=True):
        layer = np.isclose(centres[:, 2], height)
        image = np.full((rows, columns), np.nan)
        image[cells[layer, 1], cells[layer, 0]] = index[layer]
        drawn = axis.imshow(
            np.ma.masked_invalid(image),
            origin="lower",
            extent=extent,
            cmap="viridis",
            vmin=0.0,
            vmax=1.0,
            interpolation="nearest",
        )
        axis.set_title(f"z = {height:.2f} m")
        axis.set_xlabel("x [m]")
        axis.set_ylabel("y [m]")
        axis.locator_params(nbins=5)
    figure.colorbar(drawn, ax=axes[0].tolist(), label="reachability index (share of orientations solved)")
    figure.suptitle(
        f"{reach_map.robot}: {reach_map.settings.resolution:g} m voxels, {reach_map.settings.orientations} orientations"
    )
    try:
        return write_atomically(path, lambda partial: figure.savefig(partial, dpi=110), "plot")
    finally:
        pyplot.close(figure)
