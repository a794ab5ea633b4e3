"""Rate (or tangent eigenvalue) against wavenumber (rows of :mod:`gridfold.runs.stability`)."""

from __future__ import annotations

from matplotlib.figure import Figure

from ..io.atomic import write_figure_atomic


def plot_spectrum_rows(rows: list[dict], path) -> None:
    """One series per tau: the growth rate per unit tau (stress-driven core) or the
    eigenvalue of K v = lambda M v (elastic core) of each mode against its wavenumber."""
    fig = Figure(figsize=(5, 3.5), layout="constrained")  # no pyplot: no global state
    ax = fig.add_subplot()
    for tau in sorted({r["tau"] for r in rows}):
        pts = sorted(
            (r["wavenumber"], r["value"]) for r in rows if r["tau"] == tau and r["wavenumber"]
        )
        if pts:
            k, v = zip(*pts, strict=True)
            ax.plot(k, v, "o-", label=f"tau = {tau:g}")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("wavenumber k")
    ax.set_ylabel(
        "growth rate per unit tau" if rows and rows[0]["kind"] == "growth_rate" else "lambda"
    )
    ax.legend()
    write_figure_atomic(path, fig, dpi=120)
