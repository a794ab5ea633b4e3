"""Figure 4a: the closed-form wavelength against Gamma_G for three modulus ratios."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..io.atomic import write_figure_atomic
from ..theory import elastic_wavelength_over_thickness, wavelength_over_thickness


def plot_wavelength_curves(
    path, betas=(0.5, 1.0, 2.0), gamma_range=(1e-5, 1e0), points=None
) -> Path:
    """lambda/h of eqs 11-12 against Gamma_G (log axis) for each beta, with the elastic
    limits A.9 as dotted lines; ``points`` (Gamma_G, lambda/h) adds simulated values.

    Returns the path written.
    """
    gamma_g = np.geomspace(*gamma_range, 200)
    fig = Figure(figsize=(5.5, 4.0), layout="constrained")  # no pyplot: no global state
    ax = fig.subplots()
    for beta in betas:
        (line,) = ax.semilogx(
            gamma_g, wavelength_over_thickness(gamma_g, beta), label=f"β = {beta:g}"
        )
        ax.axhline(elastic_wavelength_over_thickness(beta), color=line.get_color(), ls=":", lw=0.8)
    if points is not None:
        g, lam = np.asarray(points, dtype=float).T
        ax.semilogx(g, lam, "o", mfc="none", color="k", label="simulation")
    ax.set_xlabel("Γ_G = G₀ / R_f")
    ax.set_ylabel("λ / h")
    ax.set_title("Eqs 11-12 (dotted: elastic limit A.9)")
    ax.legend()
    path = Path(path)
    write_figure_atomic(path, fig, dpi=150)
    return path
