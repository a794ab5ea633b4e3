"""Creasing of a compressed neo-Hookean block: a test with a known answer.

A neo-Hookean half-space compressed in plane strain creases at a compressive strain of
about 0.35 (the strain at which a creased surface has less energy than the flat one: Hong,
Zhao & Suo 2009, Appl. Phys. Lett. 95:111901; Tallinen, Biggins & Mahadevan 2013, PRL
110:024302), well before Biot's linear surface wrinkling at 0.456 (strain 1 - lambda). A
perfect flat surface is metastable up to Biot's strain; a surface defect lets the crease
nucleate earlier, the earlier the stronger the defect, down to the energetic threshold.

Here the block (beta = 1: homogeneous, kappa/mu = 100) is compressed by homogeneous
tangential growth G_t of the whole block between side walls (u_x = 0; bottom held): the
elastic stretch is lambda = 1/G_t, the strain 1 - 1/G_t. The defect is a 2 x 2 cell patch at
the middle of the surface that grows 30 % less (G_t (1 - 0.3)). The load goes up in steps of
0.005 strain; each state is the energy minimum reached downhill from the last one
(:class:`~gridfold.mechanics.minimize.EnergyMinimizer`, the minimiser of the snap step), so
at the limit point of the flat branch the surface snaps into a crease: the depth of the
surface at the defect jumps from under two cells to several (8.6 cells measured with the
surface's self-contact barrier, which keeps the closing walls apart).

Measured (cells_per_thickness = 8, so the surface cells are 1/80 of the block width):
the crease forms between 0.360 and 0.365; with weaker defects later (-20 %: 0.375-0.380,
-10 %: 0.400-0.405, -5 %: 0.415-0.420), all well below 0.456. The tolerance, onset in
[0.33, 0.40], is the spread of the nucleation strain with the defect's strength at this
resolution (the onset approaches 0.35 from above as the defect strengthens); Biot's 0.456 is
far outside it.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from gridfold.grids import rectangle_grid
from gridfold.mechanics import (
    HyperelasticOperator,
    Material,
    SurfaceContact,
    rectangle_conditions,
)
from gridfold.mechanics.minimize import EnergyMinimizer

BIOT_WRINKLING_STRAIN = 0.456
CREASING_STRAIN = 0.35


def crease_block(cells_per_thickness=8, defect=-0.3):
    grid = rectangle_grid(
        length=1.0,
        core_depth=0.6,
        cortex_thickness=0.1,
        cells_per_thickness=cells_per_thickness,
        grading=1.15,
    )
    material = Material(beta=1.0, bulk_ratio=100.0)
    op = HyperelasticOperator(grid, material, rectangle_conditions())
    # the surface's self-contact barrier (the scene default): inactive until the crease walls
    # close, so the onset is that of the plain energy
    op.contact = SurfaceContact(grid, op.dofs, material.cortex_shear_modulus)
    cell = 0.1 / cells_per_thickness
    x_c, y_c = grid.cell_coordinates
    patch = (np.abs(x_c) < 1.01 * cell) & (y_c > y_c.max() - 1.01 * cell)
    assert patch.sum() == 4
    return grid, op, patch, cell


def load(op, patch, strain, defect=-0.3):
    growth_t = np.full(op.grid.n_cells, 1 / (1 - strain))
    growth_t[patch] *= 1 + defect
    op.set_growth(1.0, growth_t)


def surface_depth(grid, op, u, cell):
    """Depth of the surface at the defect below the median surface height, in cells."""
    surface = grid.surface_nodes
    middle = surface[np.argmin(np.abs(grid.node_positions[surface, 0]))]
    y = op.positions(u)[:, 1]
    return (np.median(y[surface]) - y[middle]) / cell


def segments_cross(points):
    """Whether the polyline through ``points`` crosses itself (non-adjacent segments)."""
    a, b = points[:-1], points[1:]
    n = len(a)

    def orient(p, q, r):
        return np.sign(
            (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
            - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])
        )

    i, j = np.triu_indices(n, k=2)
    p1, p2, q1, q2 = a[i], b[i], a[j], b[j]
    crossing = (orient(p1, p2, q1) != orient(p1, p2, q2)) & (
        orient(q1, q2, p1) != orient(q1, q2, p2)
    )
    return bool(np.any(crossing))


def load_until_crease(grid, op, patch, cell, minimizer):
    """Load in 0.005 steps (0.25 to 0.30 in one step first); (strain, u, report) at the first
    step where the depth at the defect jumps by more than two cells."""
    u = op.free_vector(op.reference_positions())
    depth_before = 0.0
    for strain in (0.25, *np.arange(0.30, 0.4651, 0.005)):
        load(op, patch, strain)
        u, report = minimizer.minimize(op, u)
        depth = surface_depth(grid, op, u, cell)
        if depth - depth_before > 2:
            return strain, u, report, depth_before, depth
        depth_before = depth
    pytest.fail(f"no crease up to strain 0.465 (depth {depth:.2f} cells)")


@pytest.fixture(scope="module")
def creased():
    """The block loaded until it creases (computed once for the tests of this module)."""
    grid, op, patch, cell = crease_block()
    minimizer = EnergyMinimizer(residual_tol=1e-9)
    strain, u, report, before, after = load_until_crease(grid, op, patch, cell, minimizer)
    return SimpleNamespace(
        grid=grid,
        op=op,
        patch=patch,
        minimizer=minimizer,
        strain=strain,
        u=u,
        report=report,
        before=before,
        after=after,
    )


@pytest.mark.slow
def test_block_creases_near_the_energetic_threshold_not_at_biot(creased):
    c = creased
    onset = c.strain - 0.0025  # between the last flat and the first creased state
    assert 0.33 <= onset <= 0.40, onset
    assert onset < BIOT_WRINKLING_STRAIN - 0.05
    # a limit point: the flat state's Hessian had a negative eigenvalue, the snap released
    # energy, and the crease is a localised, deep fold (not a wrinkle of the whole surface)
    assert c.report.indefinite_iterations > 0
    assert c.report.energy_released > 0
    # depth at the defect in cells: measured 1.68 -> 8.57 with the contact barrier (without
    # it the walls pass through each other and the 'crease' reaches > 10 cells)
    assert c.before < 2 and c.after > 4 * c.before
    load(c.op, c.patch, c.strain)
    assert np.linalg.norm(c.op.residual(c.u)) <= 1e-9 * c.op.force_scale


@pytest.mark.slow
def test_crease_continues_without_self_penetration(creased):
    grid, op, u = creased.grid, creased.op, creased.u.copy()
    for later in np.arange(creased.strain + 0.005, creased.strain + 0.0301, 0.005):
        load(op, creased.patch, later)
        u, _ = creased.minimizer.minimize(op, u)
        assert not segments_cross(op.positions(u)[grid.surface_nodes]), later
        assert np.linalg.norm(op.residual(u)) <= 1e-9 * op.force_scale
