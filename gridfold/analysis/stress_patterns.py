"""Stress patterns of the folded state against the dissection results of figure 1.

Figure 1 (ferret dissections, ref 21): radial cuts through gyri stay closed except at the
surface, radial cuts through sulcal fundi open in the subcortical layers (circumferential
tension beneath fundi), circumferential cuts through gyri open (radial tension along the
gyral axes). With the eq 14 target the model's tangential stress inside gyri becomes
compressive (figure 5).
"""

from __future__ import annotations

import numpy as np

from ..grids import CORTEX, MaterialGrid
from .peaks import prominent_peaks
from .surface import surface_deflection


def stress_pattern(
    grid: MaterialGrid,
    positions,
    stress: dict,
    cortex_thickness: float,
    prominence: float = 0.05,
    depth: float = 3.0,
) -> dict:
    """Mean core stresses in the gyral cores and beneath the sulcal fundi.

    Gyri and sulci are the maxima and minima of the outward surface deflection standing out
    by ``prominence`` h. Each one's core window is, in reference coordinates, the core cells
    within one cortex thickness h of it along the surface and within ``depth`` h below the
    cortex/core interface ("inside the gyrus": the first h below the interface).

    Returns
    -------
    dict
        ``radial_beneath_gyri`` (mean sigma_rr, in mu_f), ``tangential_beneath_sulci``,
        ``tangential_inside_gyri`` (means of sigma_tt), ``n_gyri``, ``n_sulci``, and the
        signs as the dissections read them: ``radial_tension_in_gyri``,
        ``tangential_tension_beneath_sulci``, ``tangential_compression_in_gyri`` (None where
        there is no gyrus or sulcus).
    """
    h = cortex_thickness
    deflection = surface_deflection(grid, positions)
    gyri = prominent_peaks(deflection, prominence * h, grid.periodic)
    sulci = prominent_peaks(-deflection, prominence * h, grid.periodic)
    t_cells, r_cells = grid.cell_coordinates
    surface_t = grid.mapping.tangential_nodes[: len(grid.surface_nodes)]
    # distances in reference length: along the surface and below the interface
    scale = _tangential_length_scale(grid)
    below = grid.interface_coordinate - r_cells
    core = grid.cell_material != CORTEX

    def window(index, max_depth):
        along = np.abs(t_cells - surface_t[index]) * scale
        if grid.periodic:
            period = grid.mapping.tangential_nodes[-1] - grid.mapping.tangential_nodes[0]
            along = np.minimum(along, period * scale - along)
        return core & (along <= h) & (below >= 0) & (below <= max_depth * h)

    def mean(indices, component, max_depth):
        if len(indices) == 0:
            return None
        mask = np.zeros(grid.n_cells, dtype=bool)
        for i in indices:
            mask |= window(i, max_depth)
        return float(np.mean(stress[component][mask])) if mask.any() else None

    radial = mean(gyri, "rr", depth)
    beneath = mean(sulci, "tt", depth)
    inside = mean(gyri, "tt", 1.0)
    return {
        "radial_beneath_gyri": radial,
        "tangential_beneath_sulci": beneath,
        "tangential_inside_gyri": inside,
        "n_gyri": len(gyri),
        "n_sulci": len(sulci),
        "radial_tension_in_gyri": None if radial is None else radial > 0,
        "tangential_tension_beneath_sulci": None if beneath is None else beneath > 0,
        "tangential_compression_in_gyri": None if inside is None else inside < 0,
    }


def _tangential_length_scale(grid: MaterialGrid) -> float:
    """Reference surface length per unit of the tangential mapping coordinate."""
    surface = grid.node_positions[grid.surface_nodes]
    t = grid.mapping.tangential_nodes[: len(surface)]
    length = np.sum(np.linalg.norm(np.diff(surface, axis=0), axis=1))
    return float(length / (t[-1] - t[0]))
