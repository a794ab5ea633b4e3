"""Grid lines the plots draw (the snapshots themselves are read by :mod:`gridfold.io.fields`)."""

from __future__ import annotations

import numpy as np

from ..grids import MaterialGrid
from ..io.fields import RunFields

__all__ = ["RunFields", "closed", "cortex_thickness", "interface_nodes"]


def cortex_thickness(grid: MaterialGrid) -> float:
    """Reference cortex thickness h: radial extent of the top ``cortex_cells`` rows."""
    radial = grid.mapping.radial_nodes
    return float(radial[-1] - radial[grid.interface_row])


def interface_nodes(grid: MaterialGrid) -> np.ndarray:
    """Nodes of the cortex/core interface (the cortex's lower boundary), ordered along it."""
    n_t = grid.shape[0]
    n_t_nodes = n_t if grid.periodic else n_t + 1
    return grid.node_index(np.arange(n_t_nodes), grid.interface_row)


def closed(indices: np.ndarray, periodic: bool) -> np.ndarray:
    """Append the first node to a periodic (closed) node line."""
    return np.append(indices, indices[0]) if periodic else indices
