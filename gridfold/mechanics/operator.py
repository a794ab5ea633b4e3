"""The discrete hyperelastic operator: energy, residual, tangent and stress on a grid."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..grids import MaterialGrid
from . import kernels
from .boundary import Dirichlet, DofMap
from .contact import SurfaceContact
from .geometry import CellGeometry
from .kernel_data import GridKernelData, build_kernel_data
from .material import Material
from .ordering import band_dof_ordering, dof_ordering
from .sparsity import CsrPattern


def cell_colours(connectivity: np.ndarray, n_nodes: int) -> list[np.ndarray]:
    """Greedy colouring of cells so that no two cells of a colour share a node.

    Cells of one colour can be assembled in parallel without write conflicts.
    """
    colour = np.full(connectivity.shape[0], -1, dtype=np.int64)
    node_colours: list[set[int]] = [set() for _ in range(n_nodes)]
    for cell, nodes in enumerate(connectivity):
        used = set().union(*(node_colours[n] for n in nodes))
        c = 0
        while c in used:
            c += 1
        colour[cell] = c
        for n in nodes:
            node_colours[n].add(c)
    return [np.flatnonzero(colour == c) for c in range(colour.max() + 1)]


@dataclass(eq=False)
class TangentAssembly:
    """Where the kernels add the tangent, and which cells one kernel call assembles.

    Another evaluation on the same grid (the implicit growth step) adds into the same
    buffer, so :meth:`HyperelasticOperator.tangent_matrix` returns whichever was assembled
    last.

    Attributes
    ----------
    values : numpy.ndarray
        The CSR values of the tangent on the operator's fixed pattern, (nnz,).
    cell_sets : list of numpy.ndarray
        The cells of each kernel call: all cells in one set, or for a parallel kernel that
        scatters from its threads (the slab's) the colours of :func:`cell_colours` (no two
        cells of a set share a node, so the threads' scatter has no race).
    """

    values: np.ndarray
    cell_sets: list[np.ndarray]

    def zero(self) -> None:
        """Zero the tangent values before an assembly."""
        self.values[:] = 0.0


class HyperelasticOperator:
    """Energy E(x) = sum_cells det(G) W(F G^-1) V (eqs 1-3) and its exact derivatives.

    The unknowns are the current positions of the free node components (see
    :class:`~gridfold.mechanics.boundary.DofMap`); prescribed components sit at
    ``X + prescribed displacement``. External dead loads add ``-f . (x - X)`` to the energy.

    Parameters
    ----------
    grid : MaterialGrid
        The grid in reference coordinates.
    material : Material
        Moduli of cortex and core.
    conditions : iterable of Dirichlet
        Prescribed displacements.
    external_force : numpy.ndarray, optional
        Nodal dead loads, (n_nodes, 2).
    parallel : bool
        Assemble the cells on Numba's threads.
    contact : SurfaceContact, optional
        Self-contact barrier of the free surface (:mod:`gridfold.mechanics.contact`), added
        to energy, residual and tangent; also settable as the attribute ``contact``.
    quadrature : {"2x2", "1x2"}
        The cells' Gauss rule (:data:`~gridfold.mechanics.geometry.QUADRATURES`): ``"1x2"``
        (plane strain only) does not lock in bending along the surface.
    """

    def __init__(
        self,
        grid: MaterialGrid,
        material: Material,
        conditions: list[Dirichlet],
        external_force: np.ndarray | None = None,
        parallel: bool = False,
        contact: SurfaceContact | None = None,
        quadrature: str = "2x2",
    ):
        self.grid = grid
        self.material = material
        self.conditions = list(conditions)
        self.quadrature = quadrature
        self.geometry = CellGeometry.from_grid(grid, quadrature)
        self.dofs = DofMap.from_conditions(grid, self.conditions)
        self.pattern = CsrPattern.build(grid.connectivity, self.dofs.free_index)
        self.shear_modulus, self.bulk_modulus = material.cell_moduli(grid)
        self.kernel_data: GridKernelData = build_kernel_data(
            grid,
            self.geometry,
            self.shear_modulus,
            self.bulk_modulus,
            self.dofs.free_index,
            self.pattern.cell_positions,
        )
        self._init_state(external_force, parallel)
        self.contact = contact

    def _init_state(self, external_force, parallel: bool) -> None:
        """The state every operator starts with once its grid, dofs and pattern are built:
        no growth, the loads, the assembly buffers and the call counters."""
        grid = self.grid
        self.growth_r = np.ones(grid.n_cells)
        self.growth_t = np.ones(grid.n_cells)
        self.external_force = (
            None
            if external_force is None
            else np.asarray(external_force, dtype=float).reshape(-1, grid.dimension)
        )
        self.parallel = parallel
        self.assembly = TangentAssembly(
            values=np.zeros(self.pattern.nnz),
            cell_sets=(
                cell_colours(grid.connectivity, grid.n_nodes)
                if parallel and self._parallel_by_colour
                else [np.arange(grid.n_cells)]
            ),
        )
        self._indices32 = self.pattern.indices.astype(np.int32)
        self._indptr32 = self.pattern.indptr.astype(np.int32)
        self._x_full = self.reference_positions()
        self.counters = {"energy": 0, "residual": 0, "tangent": 0}

    symmetric = True
    """The tangent is the Hessian of an energy."""

    # the cell kernels of the grid's cells (the slab's operator has its own)
    _assemble_serial = staticmethod(kernels.assemble_serial)
    _assemble_parallel = staticmethod(kernels.assemble_parallel)
    _parallel_by_colour = False
    """Whether the parallel kernels take the cells one colour at a time (race-free scatter
    from the threads). The quads' kernels do not: their threads write each cell's part into
    a buffer and one thread adds them in cell order, the serial kernel's sums to the bit."""

    # state ---------------------------------------------------------------------------------
    @property
    def n_free(self) -> int:
        return self.dofs.n_free

    def set_growth(self, growth_r, growth_t) -> None:
        """Set the growth stretches G_r, G_t of every cell (eq 4)."""
        growth_r = np.broadcast_to(np.asarray(growth_r, dtype=float), (self.grid.n_cells,))
        growth_t = np.broadcast_to(np.asarray(growth_t, dtype=float), (self.grid.n_cells,))
        if not (np.all(growth_r > 0) and np.all(growth_t > 0)):
            raise ValueError("growth stretches G_r, G_t must be positive")
        self.growth_r = np.ascontiguousarray(growth_r)
        self.growth_t = np.ascontiguousarray(growth_t)

    def reference_positions(self) -> np.ndarray:
        """X + prescribed displacement for every node, (n_nodes, dim)."""
        return self.grid.node_positions + self.dofs.prescribed_displacement

    def free_vector(self, positions: np.ndarray) -> np.ndarray:
        """The unknown vector from full node positions (n_nodes, dim)."""
        return positions.reshape(-1)[self.dofs.free_mask].copy()

    def positions(self, u: np.ndarray) -> np.ndarray:
        """Full node positions (n_nodes, dim) from the unknown vector (a buffer reused by
        the next call)."""
        x = self._x_full.reshape(-1)
        x[self.dofs.free_mask] = u
        return self._x_full

    @functools.cached_property
    def fill_reducing_ordering(self) -> np.ndarray:
        """Nested-dissection order of the unknowns for the sparse factorisation
        (:mod:`gridfold.mechanics.ordering`), computed once."""
        return dof_ordering(self.grid, self.dofs.free_mask)

    @functools.cached_property
    def band_ordering(self) -> np.ndarray:
        """Band order of the unknowns for the banded LU
        (:func:`~gridfold.mechanics.ordering.band_dof_ordering`), computed once."""
        return band_dof_ordering(self.grid, self.dofs.free_mask)

    @functools.cached_property
    def min_cell_size(self) -> float:
        """Shortest reference cell edge (the grid is fixed: computed once)."""
        xe = self.grid.node_positions[self.grid.connectivity]
        return float(np.linalg.norm(xe - np.roll(xe, 1, axis=1), axis=-1).min())

    @property
    def force_scale(self) -> float:
        """Residual norm made by a stress of the largest shear modulus on every cell:
        mu_max * sqrt(sum of cell volumes). Convergence tolerances are relative to it."""
        return float(self.shear_modulus.max() * np.sqrt(self.geometry.volume.sum()))

    # evaluation ----------------------------------------------------------------------------
    def _run(self, u, want_grad, want_hess):
        x = self.positions(u)
        residual = np.zeros(self.n_free) if want_grad else np.zeros(0)
        if want_hess:
            self.assembly.zero()
        args = (
            x,
            self.growth_r,
            self.growth_t,
            self.kernel_data,
            want_grad,
            want_hess,
            residual,
            self.assembly.values,
        )
        assemble = self._assemble_parallel if self.parallel else self._assemble_serial
        energy = sum(assemble(cells, *args) for cells in self.assembly.cell_sets)
        if self.external_force is not None:
            displacement = x - self.grid.node_positions
            energy -= float(np.sum(self.external_force * displacement))
            if want_grad:
                residual -= self.external_force.reshape(-1)[self.dofs.free_mask]
        if self.contact is not None:
            energy += self.contact.evaluate(x, residual, want_hess)
        return energy, residual

    def energy(self, u: np.ndarray) -> float:
        """Total potential energy (inf if a cell is inverted)."""
        self.counters["energy"] += 1
        return self._run(u, False, False)[0]

    def residual(self, u: np.ndarray) -> np.ndarray:
        """dE/du."""
        self.counters["residual"] += 1
        return self._run(u, True, False)[1]

    def energy_residual(self, u: np.ndarray) -> tuple[float, np.ndarray]:
        self.counters["residual"] += 1
        return self._run(u, True, False)

    def linearize(self, u: np.ndarray) -> tuple[float, np.ndarray, sp.csr_matrix]:
        """Energy, residual and tangent d2E/du2 (symmetric CSR on the fixed pattern)."""
        self.counters["tangent"] += 1
        energy, residual = self._run(u, True, True)
        return energy, residual, self.tangent_matrix()

    def tangent(self, u: np.ndarray) -> sp.csr_matrix:
        return self.linearize(u)[2]

    def tangent_matrix(self) -> sp.csr_matrix:
        """The last assembled tangent as a CSR matrix sharing the pattern's arrays, plus
        the contact Hessian (another pattern) when a contact pair is active."""
        n = self.n_free
        matrix = sp.csr_matrix(
            (self.assembly.values, self._indices32, self._indptr32), shape=(n, n), copy=False
        )
        if self.contact is not None and self.contact.hessian is not None:
            return (matrix + self.contact.hessian).tocsr()
        return matrix

    def max_step_fraction(self, u: np.ndarray, step: np.ndarray) -> float:
        """Largest fraction of ``step`` from ``u`` free of surface self-intersection
        (continuous collision detection; 1 without contact)."""
        if self.contact is None:
            return 1.0
        start = self.positions(u).copy()
        return self.contact.max_step_fraction(start, self.positions(u + step))

    # post-processing -----------------------------------------------------------------------
    def stress(self, positions: np.ndarray) -> dict[str, np.ndarray]:
        """Cauchy stress per cell centre (eq 2), see :func:`kernels.cell_stress`."""
        out = np.empty((self.grid.n_cells, 7))
        kernels.cell_stress(
            np.ascontiguousarray(positions), self.growth_r, self.growth_t, self.kernel_data, out
        )
        names = ("xx", "yy", "xy", "zz", "rr", "tt", "rt")
        return {name: out[:, k] for k, name in enumerate(names)}
