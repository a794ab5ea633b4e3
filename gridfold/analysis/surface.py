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


def surface_coordinate(grid: MaterialGrid, positions: np.ndarray) -> np.ndarray:
    """Position of each surface node along the deformed surface, in surface order.

    On the rectangle this is the deformed x (the sides are held at u_x = 0, so wavelengths
    are horizontal distances between sulci, as in the paper's figures); on curved grids the
    arc length of the deformed surface from the first surface node.
    """
    surface = positions[grid.surface_nodes]
    if grid.mapping.is_flat:
        return surface[:, 0].copy()
    steps = np.linalg.norm(np.diff(surface, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def surface_length(grid: MaterialGrid, positions: np.ndarray) -> float:
    """Length of the deformed surface along :func:`surface_coordinate` (closed on a periodic
    grid)."""
    along = surface_coordinate(grid, positions)
    length = float(along[-1] - along[0])
    if grid.periodic:
        surface = positions[grid.surface_nodes]
        length += float(np.linalg.norm(surface[0] - surface[-1]))
    return length
