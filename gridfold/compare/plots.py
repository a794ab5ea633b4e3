"""The overlay plot of a comparison.

matplotlib is imported when the plot is drawn, not with the package (``gridfold run`` loads
this package with the command line and draws no overlay).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.atomic import write_figure_atomic
from .rows import Comparison


def plot_overlay(comparison: Comparison, path: str | Path) -> Path:
    """The overlay plot: both deformed surfaces, their outward displacement along the surface
    with the difference, and (for a mesh reference) the displacement difference over the body.

    Returns the path written.
    """
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure

    s = comparison.surface
    h = s["h"]
    has_field = s["u_reference"] is not None
    fig = Figure(figsize=(16.0 if has_field else 11.0, 4.2), layout="constrained")
    panels = fig.subplots(1, 3 if has_field else 2)
    ax_surface, ax_profile = panels[0], panels[1]
    ours, curve = s["ours_positions"], s["reference_curve"]
    ax_surface.plot(ours[:, 0], ours[:, 1], "-", color="C0", lw=1.5, label="gridfold")
    ax_surface.plot(curve[:, 0], curve[:, 1], "--", color="C3", lw=1.2, label="reference")
    ax_surface.set_title("deformed surface")
    ax_surface.set_xlabel("x")
    ax_surface.set_ylabel("y")
    ax_surface.legend(fontsize="small")
    along, covered = s["along"], s["covered"]
    ax_profile.plot(along, s["outward_ours"] / h, color="C0", label="gridfold")
    ax_profile.plot(
        along[covered], s["outward_reference"][covered] / h, "--", color="C3", label="reference"
    )
    ax_profile.plot(
        along[covered],
        (s["outward_reference"] - s["outward_ours"])[covered] / h,
        color="k",
        lw=0.8,
        label="reference − gridfold",
    )
    ax_profile.set_xlabel("along the surface (reference)")
    ax_profile.set_ylabel("outward displacement / h")
    ax_profile.set_title(f"surface profile, τ = {comparison.tau:.4g}")
    ax_profile.legend(fontsize="small")
    if has_field:
        grid = s["grid"]
        ax = panels[2]
        diff = np.linalg.norm(s["u_reference"] - s["u_ours"], axis=1)
        deformed = grid.node_positions + s["u_ours"]
        polys = PolyCollection(deformed[grid.connectivity], cmap="magma", edgecolors="none")
        cell_diff = diff[grid.connectivity].mean(axis=1) / h
        polys.set_array(cell_diff)
        polys.set_clim(0.0, max(float(cell_diff.max()), 1e-12))
        ax.add_collection(polys)
        ax.autoscale_view()
        ax.set_aspect("equal")
        fig.colorbar(polys, ax=ax, label="|u_reference − u_gridfold| / h", shrink=0.8)
        ax.set_title("displacement difference (on gridfold's deformed grid)")
    verdict = "agree" if comparison.agree else "DIFFER"
    fig.suptitle(f"gridfold vs {Path(comparison.reference_path).name}: {verdict}")
    path = Path(path)
    write_figure_atomic(path, fig, dpi=150)
    return path
