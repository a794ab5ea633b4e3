"""Small builders shared by the tests."""

import numpy as np

from gridfold.grids import CORTEX, MaterialGrid, RectangleMapping, TensorMapping, rectangle_grid
from gridfold.grids.curved import ellipse_grid, ellipsoid_grid
from gridfold.mechanics import HyperelasticOperator, Material, rectangle_conditions
from gridfold.mechanics.supports import ellipse_conditions, ellipsoid_conditions


class _QuarterAnnulus(TensorMapping):
    """A curved, axisymmetric-capable test domain: (t, r) -> (r cos t, r sin t) + offset."""

    def position(self, t, r):
        return np.stack([2.0 + r * np.cos(t), r * np.sin(t)], axis=-1)

    def frame(self, t, r):
        e_r = np.stack([np.cos(t), np.sin(t)], axis=-1)
        e_t = np.stack([-np.sin(t), np.cos(t)], axis=-1)
        return e_r, e_t


def small_grid(kind: str, n_t: int = 4, n_r: int = 4) -> MaterialGrid:
    """A few cells of a plane-strain rectangle, a curved plane-strain or an axisymmetric grid."""
    if kind == "rectangle":
        mapping = RectangleMapping(
            np.linspace(0, 0.4, n_t + 1), np.array([0, 0.1, 0.18, 0.24, 0.3])[: n_r + 1], 2
        )
    else:
        mapping = _QuarterAnnulus(
            np.linspace(0.0, 0.9, n_t + 1),
            np.linspace(0.5, 1.0, n_r + 1),
            2,
            axisymmetric=(kind == "axisymmetric"),
        )
    return MaterialGrid.from_mapping(mapping)


#: (grid kind, Gauss rule) of the operator tests: every rule on every grid it applies to
KIND_RULES = [
    ("rectangle", "2x2"),
    ("rectangle", "1x2"),
    ("curved", "2x2"),
    ("curved", "1x2"),
    ("axisymmetric", "2x2"),
]


def random_state(kind: str, rng, bulk_ratio=50.0, beta=2.5, amplitude=0.01, quadrature="2x2"):
    """Operator with random growth and a random (non-inverted) deformed state."""
    grid = small_grid(kind)
    op = HyperelasticOperator(
        grid, Material(beta=beta, bulk_ratio=bulk_ratio), [], quadrature=quadrature
    )
    op.set_growth(1 + 0.3 * rng.random(grid.n_cells), 1 + 0.5 * rng.random(grid.n_cells))
    x = grid.node_positions * (1.1 + 0.1 * rng.random(2))
    x = x + amplitude * rng.standard_normal(x.shape)
    return op, op.free_vector(x)


def banded_rectangle_setup(length: float, core_depth: float, cells_per_thickness: int = 1):
    """A small rectangle (h = 0.05, beta = 1, kappa/mu = 100, Gamma_G = 2.5e-3) seeded by the
    eq 13 band imperfection: the setup of a quick growth run."""
    from gridfold.grids import rectangle_grid
    from gridfold.growth import BandImperfection, GrowthLaw
    from gridfold.mechanics import rectangle_conditions
    from gridfold.simulation import GrowthSetup

    grid = rectangle_grid(length, core_depth, 0.05, cells_per_thickness)
    return GrowthSetup(
        grid,
        Material(1.0, 100.0),
        GrowthLaw(2.5e-3),
        [BandImperfection()],
        rectangle_conditions(),
        0.05,
    )


def grown_paper_operator(kind: str) -> HyperelasticOperator:
    """The operator of a coarse paper grid (``rectangle``, ``ellipse`` or ``ellipsoid``) with
    its cortex grown 10 %: a tangent with the grid's real structure, for the linear solvers."""
    if kind == "rectangle":
        grid = rectangle_grid(length=0.6, core_depth=0.3, cells_per_thickness=3)
        conditions = rectangle_conditions()
    elif kind == "ellipse":
        grid = ellipse_grid(cells_per_thickness=1, inner_radius=0.6)
        conditions = ellipse_conditions(grid)
    else:
        grid = ellipsoid_grid(cells_per_thickness=1, inner_radius=0.6)
        conditions = ellipsoid_conditions(grid)
    op = HyperelasticOperator(grid, Material(1.0, 100.0), conditions)
    op.set_growth(1.0, np.where(grid.cell_material == CORTEX, 1.1, 1.0))
    return op
