"""The deformed cortical surface."""

from __future__ import annotations

import numpy as np

from ..grids import MaterialGrid

GLOBAL_MODES = 2
"""Angular modes up to this order are the global shape of a curved body, not folds."""


def surface_deflection(grid: MaterialGrid, positions: np.ndarray) -> np.ndarray:
    """Outward displacement of the surface nodes, without the global change of shape.

    Outward is the reference e_r at each surface node (vertical on the rectangle). What is
    removed is not folding: on the rectangle the mean (uniform thickening of the flat state);
    on curved grids first the rigid translation the supports leave (the mean displacement of
    the surface nodes; on a meridian its axial part), which on an ellipse projects onto all
    odd angular modes, then the angular modes n <= 2 (the ellipse's or ellipsoid's change of
    overall shape, which dominates the raw displacement): the Fourier modes 0-2 of a periodic
    surface, the least-squares fit of 1, cos theta, cos 2 theta on a meridian.
    """
    nodes = grid.surface_nodes
    displacement = positions[nodes] - grid.node_positions[nodes]
    if not grid.mapping.is_flat:
        translation = displacement.mean(axis=0)
        if grid.axisymmetric:
            translation[0] = 0.0  # only an axial translation is a rigid motion here
        displacement = displacement - translation
    t = grid.mapping.tangential_nodes[: len(nodes)]
    r = np.full(len(nodes), grid.mapping.radial_nodes[-1])
    e_r, _ = grid.mapping.frame(t, r)
    outward = np.einsum("ni,ni->n", displacement, e_r)
    if grid.mapping.is_flat:
        return outward - outward.mean()
    if grid.periodic:
        spectrum = np.fft.rfft(outward)
        spectrum[: GLOBAL_MODES + 1] = 0.0
        return np.fft.irfft(spectrum, n=len(outward))
    theta = grid.mapping.angle(t)
    basis = np.cos(np.outer(theta, np.arange(GLOBAL_MODES + 1)))
    coefficients, *_ = np.linalg.lstsq(basis, outward, rcond=None)
    return outward - basis @ coefficients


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
