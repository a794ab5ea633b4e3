"""Stability of the equilibrium at frozen growth: the smallest eigenvalue of the tangent.

At fixed G the equilibrium is a minimum of the discrete energy while the tangent K is
positive definite; a bifurcation (the onset of folding without any imperfection) is where
its smallest eigenvalue crosses zero, and the eigenvector is the buckling mode. This estimate
does not depend on the imperfection that triggers the folds of a run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

from ..grids import MaterialGrid
from ..mechanics import HyperelasticOperator
from ..mechanics.eigen import arpack_start_vector
from .surface import surface_coordinate, surface_deflection


@dataclass
class Eigenpair:
    """The eigenvalue of K nearest zero, and its mode as node displacements (n_nodes, 2)."""

    value: float
    mode: np.ndarray


def smallest_eigenpair(op: HyperelasticOperator, u: np.ndarray, count: int = 6) -> Eigenpair:
    """Smallest eigenvalue of the tangent at ``u`` among the ``count`` nearest zero
    (shift-invert Lanczos about 0), and its mode.

    Near a bifurcation the spectrum is dense (the critical stress depends little on the
    wavenumber), so several eigenvalues are computed and the smallest kept. Once eigenvalues
    have crossed zero the most negative one need *not* belong to the mode that crossed
    first (on a film over a soft core it belongs to a longer mode, whose eigenvalue falls
    faster with the load), and the plain eigenvalues of K, unlike those of K v = lambda M v,
    order the modes differently on different grids. For the critical mode and its
    wavelength use :func:`gridfold.analysis.bifurcation.locate_bifurcation`, which refines
    the crossing and takes the null vector there.

    The eigenvalue is divided by mu_max times the squared smallest cell size, so that it
    does not scale with the grid.
    """
    matrix = op.tangent(u).astype(float)
    # a tiny negative shift keeps K - sigma I non-singular at the crossing itself
    sigma = -1e-8 * abs(matrix.diagonal()).max()
    count = max(1, min(count, matrix.shape[0] - 2))
    values, vectors = spla.eigsh(
        matrix, k=count, sigma=sigma, which="LM", v0=arpack_start_vector(matrix.shape[0])
    )
    k = int(np.argmin(values))
    mode = np.zeros(op.grid.n_nodes * 2)
    mode[op.dofs.free_mask] = vectors[:, k]
    scale = op.shear_modulus.max() * op.min_cell_size**2
    return Eigenpair(float(values[k]) / scale, mode.reshape(-1, 2))


def mode_wavelength(grid: MaterialGrid, mode: np.ndarray) -> float | None:
    """Wavelength of a mode's outward surface deflection: twice the mean distance between
    its sign changes along the reference surface (None with fewer than two)."""
    deflection = surface_deflection(grid, grid.node_positions + mode)
    along = surface_coordinate(grid, grid.node_positions)
    sign = np.signbit(deflection)
    k = np.flatnonzero(sign[1:] != sign[:-1])
    if len(k) < 2:
        return None
    # sign changes located by linear interpolation between nodes
    crossings = along[k] + deflection[k] / (deflection[k] - deflection[k + 1]) * (
        along[k + 1] - along[k]
    )
    return float(2 * (crossings[-1] - crossings[0]) / (len(crossings) - 1))


def zero_crossing(taus, values) -> float | None:
    """First tau where ``values`` changes sign from positive, linearly interpolated."""
    taus, values = np.asarray(taus, dtype=float), np.asarray(values, dtype=float)
    below = np.flatnonzero(values <= 0)
    if below.size == 0 or below[0] == 0:
        return None if below.size == 0 else float(taus[0])
    k = below[0]
    v0, v1 = values[k - 1], values[k]
    return float(taus[k - 1] + v0 / (v0 - v1) * (taus[k] - taus[k - 1]))
