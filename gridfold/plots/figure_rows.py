"""Figures laid out like the paper's figures 6-11: one row per run, chosen columns.

A column is a field at a snapshot, written ``"G_r@0.1"`` (the snapshot nearest tau = 0.1)
or ``"G_t"`` (the row's own tau, by default its last snapshot), or ``"sigma_rr@3d"``: the
axisymmetric body revolved about its axis with its surface coloured by a field (the 3D
views of figures 8-11). The fields are those of ``fields.h5`` (G_r, G_t, sigma_rr, sigma_tt,
sigma_rt). Sections of an axisymmetric body are drawn mirrored about the axis, as a whole
cross-section; the 2D panels show the deformed cells as in :func:`plot_panels`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import PolyCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ..grids import MaterialGrid
from ..io.atomic import write_figure_atomic
from ..io.fields import FIELD_LABELS
from ._data import RunFields, closed, interface_nodes
from .panels import GROWTH_CMAP, STRESS_CMAP

TITLES = {
    "G_r": r"radial growth $G_r$",
    "G_t": r"tangential growth $G_t$",
    "sigma_rr": r"radial stress $\sigma_r/\mu_f$",
    "sigma_tt": r"tangential stress $\sigma_t/\mu_f$",
    "sigma_rt": r"shear stress $\sigma_{rt}/\mu_f$",
}
"""Panel titles of the fields."""


@dataclass(frozen=True)
class Column:
    """One column: ``field`` at ``tau`` (None: the row's tau), or a 3D view if ``view3d``."""

    field: str
    tau: float | None = None
    view3d: bool = False

    @classmethod
    def parse(cls, spec: str) -> Column:
        """``"G_r"``, ``"G_r@0.1"`` or ``"sigma_rr@3d"``."""
        field, _, at = spec.partition("@")
        if field not in FIELD_LABELS:
            msg = f"column {spec!r}: field must be one of {FIELD_LABELS}, got {field!r}"
            raise ValueError(msg)
        if at == "3d":
            return cls(field, view3d=True)
        try:
            return cls(field, float(at) if at else None)
        except ValueError:
            msg = f"column {spec!r}: after '@' give a tau or '3d', got {at!r}"
            raise ValueError(msg) from None

    def title(self, row_tau: float) -> str:
        where = "surface, 3D" if self.view3d else rf"$\tau = {self.tau or row_tau:.3g}$"
        return f"{TITLES[self.field]}\n({where})"


@dataclass(frozen=True)
class Row:
    """A run shown in one row: its folder, grid, label and tau (None: its last snapshot)."""

    run_dir: Path
    grid: MaterialGrid
    label: str = ""
    tau: float | None = None


def _norm(label: str, values: np.ndarray) -> Normalize:
    if label.startswith("sigma"):
        m = float(np.max(np.abs(values))) or 1.0
        return Normalize(-m, m)
    lo, hi = float(values.min()), float(values.max())
    if hi - lo < 1e-12:
        lo, hi = lo - 0.05, hi + 0.05
    return Normalize(lo, hi)


def _cmap(label: str) -> str:
    return STRESS_CMAP if label.startswith("sigma") else GROWTH_CMAP


def _mirrored(points: np.ndarray) -> np.ndarray:
    return points * np.array([-1.0, 1.0])


def draw_section(ax, fields: RunFields, grid: MaterialGrid, k: int, label: str) -> PolyCollection:
    """The deformed cells of snapshot ``k`` coloured by ``label``, with the surface and the
    cortex/core interface outlined; an axisymmetric section is mirrored about its axis."""
    x = fields.positions(k)
    verts = x[fields.connectivity]
    values = fields.field(k, label)
    lines = [
        x[closed(grid.surface_nodes, grid.periodic)],
        x[closed(interface_nodes(grid), grid.periodic)],
    ]
    if grid.axisymmetric:
        verts = np.concatenate([verts, _mirrored(verts)])
        values = np.concatenate([values, values])
        lines += [_mirrored(line) for line in lines]
    coll = PolyCollection(
        verts,
        array=values,
        cmap=_cmap(label),
        norm=_norm(label, values),
        edgecolors="face",
        linewidths=0.2,
        rasterized=True,
    )
    ax.add_collection(coll)
    for line, width in zip(lines, [1.0, 0.6] * 2, strict=False):
        ax.plot(*line.T, color="k", lw=width)
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_axis_off()
    return coll


def surface_cells(grid: MaterialGrid) -> np.ndarray:
    """The cells of the outermost row, in surface order (cell i lies between surface nodes
    i and i + 1)."""
    n_t, n_r = grid.shape
    return np.arange(n_t) * n_r + (n_r - 1)


def draw_revolved_surface(
    ax, fields: RunFields, grid: MaterialGrid, k: int, label: str, n_azimuth: int = 96
) -> ScalarMappable:
    """The deformed surface of an axisymmetric body revolved about its axis (z), each band
    coloured by ``label`` in the surface cell beneath it, on a 3D axes ``ax``."""
    if not grid.axisymmetric:
        raise ValueError("a revolved 3D view needs an axisymmetric grid")
    x = fields.positions(k)[grid.surface_nodes]  # (rho, z) from pole to pole
    values = fields.field(k, label)[surface_cells(grid)]
    phi = np.linspace(0.0, 2 * np.pi, n_azimuth + 1)
    rho, z = x[:, 0:1], x[:, 1:2]
    norm = _norm(label, values)
    colours = colormaps[_cmap(label)](norm(values))  # (n_bands, 4)
    # plot_surface colours the patch starting at [row, col]: pad the last row and column
    face = np.broadcast_to(np.vstack([colours, colours[-1:]])[:, None, :], (len(x), phi.size, 4))
    ax.plot_surface(
        rho * np.cos(phi),
        rho * np.sin(phi),
        np.broadcast_to(z, (len(x), phi.size)),
        facecolors=face,
        rstride=1,
        cstride=1,
        linewidth=0,
        antialiased=False,
        shade=False,  # shading would darken the colour code
    )
    extent = float(np.abs(rho).max())
    ax.set_box_aspect((2 * extent, 2 * extent, float(np.ptp(z))), zoom=1.3)
    ax.view_init(elev=15, azim=-60)
    ax.set_axis_off()
    return ScalarMappable(norm=norm, cmap=_cmap(label))


def plot_figure_rows(
    rows: Sequence[Row],
    columns: Sequence[str],
    path,
    *,
    title: str | None = None,
    panel_size: float = 2.6,
    dpi: float = 150,
) -> Figure:
    """One row per run, one column per ``columns`` spec (see the module docstring).

    Parameters
    ----------
    rows : sequence of Row
        The runs, each with its grid (for the surface, the interface and the axis).
    columns : sequence of str
        Column specs such as ``["G_r@0.1", "G_r", "G_t", "sigma_rr", "sigma_tt",
        "sigma_rr@3d"]`` (figure 8 of the paper).
    path : str or os.PathLike
        Output image (format from the suffix).
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        The saved figure (not registered with pyplot).
    """
    specs = [Column.parse(c) for c in columns]
    fig = Figure(
        figsize=(panel_size * len(specs) + 0.8, (panel_size + 0.7) * len(rows) + 0.4),
        dpi=dpi,
        layout="constrained",
    )
    FigureCanvasAgg(fig)
    grid_spec = fig.add_gridspec(len(rows), len(specs))
    for i, row in enumerate(rows):
        fields = RunFields.read(row.run_dir)
        fields.check_grid(row.grid)
        k_row = fields.index(row.tau)
        for j, spec in enumerate(specs):
            k = k_row if spec.tau is None else fields.index(spec.tau)
            if spec.view3d:
                ax = fig.add_subplot(grid_spec[i, j], projection="3d")
                mappable = draw_revolved_surface(ax, fields, row.grid, k, spec.field)
            else:
                ax = fig.add_subplot(grid_spec[i, j])
                mappable = draw_section(ax, fields, row.grid, k, spec.field)
            ax.set_title(spec.title(fields.times[k]) if i == 0 else "", fontsize=8)
            if spec.tau is not None and i > 0:
                ax.set_title(rf"$\tau = {fields.times[k]:.3g}$", fontsize=8)
            bar = fig.colorbar(mappable, ax=ax, location="bottom", shrink=0.8, aspect=18)
            bar.ax.tick_params(labelsize=7)
            bar.ax.xaxis.set_major_locator(MaxNLocator(4))
            if j == 0:
                label = f"{row.label}\n" + rf"$\tau = {fields.times[k_row]:.3g}$"
                put = ax.text2D if spec.view3d else ax.text
                put(
                    -0.06,
                    0.5,
                    label,
                    transform=ax.transAxes,
                    rotation=90,
                    ha="right",
                    va="center",
                    fontsize=8,
                )
    if title:
        fig.suptitle(title, fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_figure_atomic(path, fig, dpi=dpi)
    return fig
