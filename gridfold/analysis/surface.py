"""The deformed cortical surface."""

from __future__ import annotations

import numpy as np

from ..grids import MaterialGrid


def surface_deflection(grid: MaterialGrid, positions: np.ndarray) -> np.ndarray:
    """Outward displacement of the surface nodes, minus its mean, in surface order.

    Outward is the reference e_r at the surface (vertical on the rectangle). The mean is the
    uniform thickening of the flat state, not a fold.
    """
    nodes = grid.surface_nodes
    displacement = positions[nodes] - grid.node_positions[nodes]
    t = grid.mapping.tangential_nodes[: len(nodes)]
    r = np.full(len(nodes), grid.mapping.radial_nodes[-1])
    e_r, _ = grid.mapping.frame(t, r)
    outward = np.einsum("ni,ni->n", displacement, e_r)
    return outward - outward.mean()


def fold_amplitude(grid: MaterialGrid, positions: np.ndarray) -> float:
    """Half the peak-to-valley outward deflection of the surface (same units as X)."""
    deflection = surface_deflection(grid, positions)
    return 0.5 * float(deflection.max() - deflection.min())
