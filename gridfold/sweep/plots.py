"""The figures of a sweep: λ/h against Γ_G over the closed forms, and a two-key phase map.

matplotlib is imported when a figure is drawn, not with the package (the command line and a
sweep's workers load it without drawing).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..io.atomic import write_figure_atomic
from ..theory import elastic_wavelength_over_thickness, wavelength_over_thickness
from .plan import Axis
from .table import cell_text

WAVELENGTH_PLOT = "sweep-wavelength.png"
PHASE_PLOT = "sweep-phase.png"


def _number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def plot_sweep_wavelengths(rows: Sequence[dict], path: str | Path) -> Path:
    """Figure 4a with the sweep: λ/h of each folded run against its Γ_G, coloured by its β,
    over the closed-form curves of eqs 11-12 (and the elastic limits A.9, dotted).

    Runs without a measured wavelength (fewer than two sulci, failed) are left out. Returns
    the path written.
    """
    gammas = [_number(r.get("gamma_g")) for r in rows]
    betas = sorted({_number(r.get("beta")) for r in rows} - {math.nan})
    betas = [b for b in betas if math.isfinite(b)] or [1.0]
    finite = [g for g in gammas if math.isfinite(g) and g > 0]
    low, high = (min(finite), max(finite)) if finite else (1e-5, 1.0)
    g = np.geomspace(min(1e-5, low / 3), max(1.0, high * 3), 200)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    ax = fig.subplots()
    for k, beta in enumerate(betas):
        color = f"C{k}"
        ax.semilogx(
            g, wavelength_over_thickness(g, beta), color=color, label=f"eq 11, β = {beta:g}"
        )
        ax.axhline(elastic_wavelength_over_thickness(beta), color=color, ls=":", lw=0.8)
        points = [
            (_number(r.get("gamma_g")), _number(r.get("wavelength_over_thickness")))
            for r in rows
            if _number(r.get("beta")) == beta and r.get("status") == "ok"
        ]
        points = [(x, y) for x, y in points if math.isfinite(x) and math.isfinite(y)]
        if points:
            x, y = np.array(points).T
            ax.semilogx(x, y, "o", mfc="none", color=color, ms=7, label=f"sweep, β = {beta:g}")
    ax.set_xlabel("Γ_G = G₀ / R_f")
    ax.set_ylabel("λ / h")
    ax.set_title("Sweep against eqs 11-12 (dotted: elastic limit A.9)")
    ax.legend(fontsize="small")
    path = Path(path)
    write_figure_atomic(path, fig, dpi=150)
    return path


def plot_phase_map(rows: Sequence[dict], axes: Sequence[Axis], path: str | Path) -> Path:
    """Phase map of a two-key sweep: λ/h and the onset τ as colour over the two axes.

    Runs that do not fold by ``tau_end`` (no onset) are hatched and marked *smooth*
    (lissencephalic); failed runs are crossed out; folded runs without a measured wavelength
    show "—" in the λ/h panel. Returns the path written.
    """
    if len(axes) != 2:
        raise ValueError(f"a phase map needs two swept keys, not {len(axes)}")
    ax_x, ax_y = axes
    shape = (len(ax_y.values), len(ax_x.values))
    lam, onset = np.full(shape, np.nan), np.full(shape, np.nan)
    state = np.full(shape, "missing", dtype=object)

    def index(axis: Axis, value) -> int | None:
        for i, (v, t) in enumerate(zip(axis.values, axis.texts, strict=True)):
            if str(value) in (str(v), t, cell_text(v)) or _number(value) == _number(v):
                return i
        return None

    for row in rows:
        i, j = index(ax_y, row.get(ax_y.key)), index(ax_x, row.get(ax_x.key))
        if i is None or j is None:
            continue
        if row.get("status") != "ok":
            state[i, j] = "failed"
            continue
        lam[i, j] = _number(row.get("wavelength_over_thickness"))
        onset[i, j] = _number(row.get("tau_onset"))
        state[i, j] = "folded" if math.isfinite(onset[i, j]) else "smooth"

    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 4.2), layout="constrained")
    panels = fig.subplots(1, 2)
    edges_x, edges_y = np.arange(shape[1] + 1) - 0.5, np.arange(shape[0] + 1) - 0.5
    for ax, values, title, fmt in (
        (panels[0], lam, "λ / h", "{:.3g}"),
        (panels[1], onset, "onset τ (fold amplitude 0.1 h)", "{:.3g}"),
    ):
        mesh = ax.pcolormesh(edges_x, edges_y, np.ma.masked_invalid(values), cmap="viridis")
        if np.isfinite(values).any():
            fig.colorbar(mesh, ax=ax, label=title)
        for i, j in np.ndindex(shape):
            kind = state[i, j]
            if kind in ("smooth", "failed"):
                ax.add_patch(
                    _rectangle(j, i, hatch="//" if kind == "smooth" else "xx", color="0.55")
                )
                text = "smooth" if kind == "smooth" else "failed"
            elif kind == "folded":
                text = fmt.format(values[i, j]) if math.isfinite(values[i, j]) else "—"
            else:
                text = ""
            ax.text(
                j,
                i,
                text,
                ha="center",
                va="center",
                fontsize=9,
                color="k",
                bbox={"facecolor": "white", "alpha": 0.6, "lw": 0, "pad": 1},
            )
        ax.set_xticks(range(shape[1]), [str(t) for t in ax_x.texts])
        ax.set_yticks(range(shape[0]), [str(t) for t in ax_y.texts])
        ax.set_xlabel(ax_x.key)
        ax.set_ylabel(ax_y.key)
        ax.set_title(title)
        ax.set_xlim(edges_x[0], edges_x[-1])
        ax.set_ylim(edges_y[0], edges_y[-1])
    fig.suptitle("Sweep phase map (hatched: no fold by tau_end, lissencephalic; crossed: failed)")
    path = Path(path)
    write_figure_atomic(path, fig, dpi=150)
    return path


def _rectangle(j: int, i: int, hatch: str, color: str):
    from matplotlib.patches import Rectangle

    return Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch=hatch, ec=color, lw=0.0)
