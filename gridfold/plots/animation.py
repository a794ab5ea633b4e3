"""Animation of the four field panels over the snapshots of a run."""

from __future__ import annotations

import shutil
from pathlib import Path

from matplotlib.animation import FFMpegWriter, PillowWriter

from ..grids import MaterialGrid
from ..io.atomic import atomic_path
from ._data import RunFields
from .panels import _update, panel_artists


def animate(
    run_dir,
    grid: MaterialGrid,
    path=None,
    *,
    fps: float = 4,
    depth: float | None = 10.0,
    figsize: tuple[float, float] | None = None,
    dpi: float = 100,
    title: str | None = None,
    stress_limit: float | None = None,
) -> Path:
    """Animate the G_r, G_t, sigma_r, sigma_t panels of :func:`plot_panels` over all snapshots.

    The view and the colour limits are fixed over the whole run, so frames are comparable.
    The file is a GIF (matplotlib's PillowWriter) unless ``path`` ends in ``.mp4`` and
    ``ffmpeg`` is on the PATH, in which case it is an MP4 (FFMpegWriter). An ``.mp4`` path
    without ffmpeg is written as a GIF next to it (suffix replaced by ``.gif``).

    Parameters
    ----------
    run_dir : str or os.PathLike
        Run folder containing ``fields.h5``.
    grid : MaterialGrid
        The grid of the run.
    path : str or os.PathLike, optional
        Output file; ``run_dir/fields.gif`` if None.
    fps : float
        Frames (snapshots) per second.
    depth, figsize, title, stress_limit
        As in :func:`gridfold.plots.plot_panels`.
    dpi : float
        Resolution of the frames; frames are ``figsize * dpi`` pixels.

    Returns
    -------
    pathlib.Path
        Path of the written file.
    """
    fields = RunFields.read(run_dir)
    fields.check_grid(grid)
    path = Path(run_dir) / "fields.gif" if path is None else Path(path)
    if path.suffix.lower() == ".mp4" and shutil.which("ffmpeg"):
        writer = FFMpegWriter(fps=fps)
    else:
        if path.suffix.lower() == ".mp4":
            path = path.with_suffix(".gif")
        writer = PillowWriter(fps=fps)
    path.parent.mkdir(parents=True, exist_ok=True)

    frames = range(len(fields))
    panels = panel_artists(
        fields,
        grid,
        frames,
        depth=depth,
        figsize=figsize,
        dpi=dpi,
        title=title,
        stress_limit=stress_limit,
    )
    # Fix the constrained layout of the first frame, so all frames have the same geometry.
    panels.figure.canvas.draw()
    panels.figure.set_layout_engine("none")
    with atomic_path(path) as tmp, writer.saving(panels.figure, str(tmp), dpi):
        for k in frames:
            _update(panels, fields, k, title)
            writer.grab_frame()
    return path
