"""The discrete hyperelastic operator of the 3D slab: energy, residual, tangent and stress on
a :class:`~gridfold.grids.SlabGrid` of trilinear hexahedra (:mod:`~gridfold.mechanics.
kernels3d`), with the interface of :class:`~gridfold.mechanics.operator.HyperelasticOperator`
so the Newton solver and the growth steppers use either."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from ..grids import CORTEX, SlabGrid
from . import kernels3d, stress3d
from .boundary import Dirichlet, DofMap
from .geometry3d import HexGeometry
from .kernel_data3d import GridKernelData3D, build_kernel_data3d
from .material import Material
from .operator import HyperelasticOperator
from .ordering3d import dof_ordering3d
from .sparsity import CsrPattern

CORTEX_GROWTH = ("isotropic", "x")
"""How the cortex grows tangentially (eq 9 in the slab): in the whole plane, or along x."""

STRESS_COMPONENTS = ("xx", "yy", "zz", "xy", "xz", "yz", "rr", "tt")
"""Keys of :meth:`SlabOperator.stress` (see :mod:`~gridfold.mechanics.stress3d`)."""

#: The 12 edges of a hexahedron in VTK corner order.
_HEX_EDGES = np.array(
    [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]]
)


class SlabOperator(HyperelasticOperator):
    """Energy E(x) = sum_cells sum_q w_q det(G) W(Fbar_q G^-1) (eqs 1-3) of the slab and its
    exact derivatives, G = diag(g_x, g_y, g_z) per cell (:mod:`~gridfold.mechanics.kernels3d`).

    The unknowns are the current positions of the free node components ``3 node + i``
    (:class:`~gridfold.mechanics.boundary.DofMap`); prescribed components sit at
    ``X + prescribed displacement``. External dead loads add ``-f . (x - X)``.

    Parameters
    ----------
    grid : SlabGrid
        The slab in reference coordinates.
    material : Material
        Moduli of cortex and core.
    conditions : iterable of Dirichlet
        Prescribed displacements (:func:`~gridfold.mechanics.boundary.slab_conditions`).
    cortex_growth : {"isotropic", "x"}
        The cortex's tangential growth G_t acts along x and y, or along x only (g_y = 1).
        The core always grows along x and y (g_x = g_y = G_t, g_z = G_r).
    grows_y : numpy.ndarray, optional
        Per cell, whether G_t acts along y, (n_cells,) bool: overrides ``cortex_growth``
        (all False makes a slab one cell wide the 2D plane-strain model, growth law included).
    external_force : numpy.ndarray, optional
        Nodal dead loads, (n_nodes, 3).
    parallel : bool
        Assemble cell colours in parallel threads.
    """

    symmetric = True
    """The tangent is the Hessian of an energy."""

    contact = None
    """No self-contact in 3D (:meth:`max_step_fraction` is 1)."""

    quadrature = "2x2x2"
    """The hexahedra's Gauss rule (:mod:`~gridfold.mechanics.kernels3d`)."""

    # The constructor builds the slab's own per-grid data (it does not call the 2D one);
    # the state and evaluation methods (positions, set_growth, energy, residual, linearize,
    # tangent_matrix, force_scale, ...) are HyperelasticOperator's, run with the
    # hexahedron kernels below.

    def __init__(
        self,
        grid: SlabGrid,
        material: Material,
        conditions: list[Dirichlet],
        cortex_growth: str = "isotropic",
        grows_y: np.ndarray | None = None,
        external_force: np.ndarray | None = None,
        parallel: bool = False,
    ):
        if not isinstance(grid, SlabGrid):
            msg = f"SlabOperator needs a SlabGrid, got {type(grid).__name__}"
            raise TypeError(msg)
        if cortex_growth not in CORTEX_GROWTH:
            msg = (
                f"growth.cortex_growth must be one of {list(CORTEX_GROWTH)}, got {cortex_growth!r}"
            )
            raise ValueError(msg)
        self.grid = grid
        self.material = material
        self.conditions = list(conditions)
        self.cortex_growth = cortex_growth
        if grows_y is None:
            grows_y = (grid.cell_material != CORTEX) | (cortex_growth == "isotropic")
        grows_y = np.asarray(grows_y)
        if grows_y.shape != (grid.n_cells,) or grows_y.dtype != np.bool_:
            msg = f"grows_y must be a bool array of shape ({grid.n_cells},), got {grows_y.shape}"
            raise ValueError(msg)
        self.grows_y = grows_y
        self.geometry = HexGeometry.from_corners(grid.cell_corners(grid.node_positions))
        self.dofs = DofMap.from_conditions(grid, self.conditions)
        self.pattern = CsrPattern.build(grid.connectivity, self.dofs.free_index, dim=3)
        self.shear_modulus, self.bulk_modulus = material.cell_moduli(grid)
        self.kernel_data: GridKernelData3D = build_kernel_data3d(
            grid.connectivity,
            grid.cell_node_shift,
            self.geometry,
            grows_y,
            self.shear_modulus,
            self.bulk_modulus,
            self.dofs.free_index,
            self.pattern.cell_positions,
        )
        # keep one copy of the cell positions, the kernels' (int32 when it fits)
        self.pattern = dataclasses.replace(
            self.pattern, cell_positions=self.kernel_data.csr_positions
        )
        self._init_state(external_force, parallel)

    @functools.cached_property
    def fill_reducing_ordering(self) -> np.ndarray:
        """Nested-dissection order of the unknowns (:mod:`~gridfold.mechanics.ordering3d`)."""
        return dof_ordering3d(self.grid.node_shape, self.grid.periodic, self.dofs.free_mask)

    #: No band ordering: a 3D grid's band is a whole plane of nodes wide, so ``auto``
    #: factorises with SuperLU in nested dissection.
    band_ordering = None

    @functools.cached_property
    def min_cell_size(self) -> float:
        """Shortest reference cell edge."""
        corners = self.grid.cell_corners(self.grid.node_positions)
        edges = corners[:, _HEX_EDGES[:, 1]] - corners[:, _HEX_EDGES[:, 0]]
        return float(np.linalg.norm(edges, axis=-1).min())

    # evaluation: HyperelasticOperator's, with these kernels ---------------------------------
    _assemble_serial = staticmethod(kernels3d.assemble3d_serial)
    _assemble_parallel = staticmethod(kernels3d.assemble3d_parallel)
    _parallel_by_colour = True  # its threads scatter: one colour per call

    # post-processing -----------------------------------------------------------------------
    def stress(self, positions: np.ndarray) -> dict[str, np.ndarray]:
        """Cauchy stress per cell centre (eq 2; :func:`~gridfold.mechanics.stress3d.
        cell_stress3d`): the Cartesian components and ``rr`` (along the deformed normal),
        ``tt`` (mean tangential), keys :data:`STRESS_COMPONENTS`, and ``rt`` = ``xz`` (the
        shear of the x-z plane, stored as ``sigma_rt`` like the 2D plane's)."""
        out = np.empty((self.grid.n_cells, stress3d.N_STRESS))
        stress3d.cell_stress3d(
            np.ascontiguousarray(positions, dtype=float),
            self.growth_r,
            self.growth_t,
            self.kernel_data,
            out,
        )
        stress = {name: out[:, k] for k, name in enumerate(STRESS_COMPONENTS)}
        # the shear of the fields.h5 layout (sigma_rt): the x-z one, the 2D plane's
        stress["rt"] = stress["xz"]
        return stress
