"""The constant per-grid inputs of the compiled kernels, bundled in one named tuple.

The kernels of :mod:`~gridfold.mechanics.kernels`,
:mod:`~gridfold.mechanics.growth_derivatives` and :mod:`~gridfold.growth.step_kernel` read
the same dozen arrays: connectivity, shape functions, quadrature weights, material
directions, moduli and where each cell's entries go in the residual and the CSR tangent.
They do not change while a grid is simulated, so the operator builds :class:`GridKernelData`
once and passes it whole; a kernel takes the state (positions, growth), this bundle, its
outputs and its flags. Fields are read by name, so two arrays of the same type cannot be
swapped silently.

A :class:`typing.NamedTuple` of arrays is a heterogeneous tuple in Numba's nopython mode;
its type (and hence the disk-cache key) is the tuple class with the dtype, dimension and
layout of every field, so :func:`build_kernel_data` fixes all of them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..grids import MaterialGrid
from .geometry import CellGeometry


class GridKernelData(NamedTuple):
    """The per-grid, constant inputs of the kernels (C-contiguous arrays).

    Attributes
    ----------
    connectivity : numpy.ndarray
        Node indices of every cell, counter-clockwise, (n_cells, 4) int64.
    shape_gradients : numpy.ndarray
        dN_a/dX at the ``n_gauss`` (4 or 2) Gauss points and, last, the centre,
        (n_cells, n_gauss + 1, 4, 2).
    shape_values : numpy.ndarray
        N_a at those points, (n_gauss + 1, 4), the same for every cell.
    weights : numpy.ndarray
        Gauss weights (reference area, times the distance to the axis P axisymmetric),
        (n_cells, n_gauss).
    inverse_radius : numpy.ndarray
        1/P at the points (zeros in plane strain), (n_cells, n_gauss + 1).
    radial_direction, tangential_direction : numpy.ndarray
        The material directions e_r, e_t of every cell (eq 4), (n_cells, 2).
    shear_modulus, bulk_modulus : numpy.ndarray
        mu and kappa of every cell (eq 3), (n_cells,).
    axisymmetric : bool
        A meridian section of a body of revolution (else plane strain).
    free_index : numpy.ndarray
        Unknown number of every node component ``2 node + i``, -1 where prescribed,
        (2 n_nodes,) int64.
    csr_positions : numpy.ndarray
        Position of every local tangent entry in the CSR data (-1: prescribed row or column),
        (n_cells, 8, 8) int64.
    """

    connectivity: np.ndarray
    shape_gradients: np.ndarray
    shape_values: np.ndarray
    weights: np.ndarray
    inverse_radius: np.ndarray
    radial_direction: np.ndarray
    tangential_direction: np.ndarray
    shear_modulus: np.ndarray
    bulk_modulus: np.ndarray
    axisymmetric: bool
    free_index: np.ndarray
    csr_positions: np.ndarray


class CellKernelData(NamedTuple):
    """The kernel inputs of one cell: views into a :class:`GridKernelData` at one cell, made
    by :func:`gridfold.mechanics.kernels.cell_view`.

    Attributes
    ----------
    shape_gradients : numpy.ndarray
        dN_a/dX at the Gauss points and, last, the centre, (n_gauss + 1, 4, 2).
    shape_values : numpy.ndarray
        N_a at those points, (n_gauss + 1, 4).
    weights : numpy.ndarray
        Gauss weights, (n_gauss,).
    inverse_radius : numpy.ndarray
        1/P at the points, (n_gauss + 1,).
    radial_direction, tangential_direction : numpy.ndarray
        e_r, e_t (2,).
    shear_modulus, bulk_modulus : float
        mu, kappa.
    axisymmetric : bool
        The grid kind.
    """

    shape_gradients: np.ndarray
    shape_values: np.ndarray
    weights: np.ndarray
    inverse_radius: np.ndarray
    radial_direction: np.ndarray
    tangential_direction: np.ndarray
    shear_modulus: float
    bulk_modulus: float
    axisymmetric: bool


def build_kernel_data(
    grid: MaterialGrid,
    geometry: CellGeometry,
    shear_modulus: np.ndarray,
    bulk_modulus: np.ndarray,
    free_index: np.ndarray,
    csr_positions: np.ndarray,
) -> GridKernelData:
    """Bundle the kernel inputs of a grid with fixed dtypes and C layout (one compiled
    signature, one disk-cache entry, per kernel)."""

    def floats(a):
        return np.ascontiguousarray(a, dtype=np.float64)

    def ints(a):
        return np.ascontiguousarray(a, dtype=np.int64)

    return GridKernelData(
        connectivity=ints(grid.connectivity),
        shape_gradients=floats(geometry.shape_gradients),
        shape_values=floats(geometry.shape_values),
        weights=floats(geometry.weights),
        inverse_radius=floats(geometry.inverse_radius),
        radial_direction=floats(grid.radial_direction),
        tangential_direction=floats(grid.tangential_direction),
        shear_modulus=floats(shear_modulus),
        bulk_modulus=floats(bulk_modulus),
        axisymmetric=bool(grid.axisymmetric),
        free_index=ints(free_index),
        csr_positions=ints(csr_positions),
    )
