"""Closed-form checks: exact homogeneous plane-strain state; cantilever vs Timoshenko."""

import numpy as np
import pytest

from gridfold.grids import CORTEX, rectangle_grid
from gridfold.mechanics import HyperelasticOperator, Material, NewtonSolver, rectangle_conditions
from gridfold.verification import (
    cantilever_tip_deflection,
    confined_layer_stretch,
    plane_strain_stress,
    timoshenko_tip_deflection,
)


@pytest.mark.parametrize("bulk_ratio", [10.0, 1e3])
@pytest.mark.parametrize("core_growth", [(1.0, 1.0), (1.1, 0.95)])
@pytest.mark.parametrize("tau", [0.05, 0.3])
def test_confined_rectangle_matches_exact_homogeneous_solution(bulk_ratio, core_growth, tau):
    """Laterally confined rectangle, growing cortex (eq 9), core with a given uniform growth:
    every layer is homogeneous, F = diag(1, lambda) with sigma_yy = 0 (free top). The
    discrete solution reproduces it to the Newton tolerance (bilinear cells represent the
    piecewise-linear displacement exactly)."""
    beta = 2.0
    grid = rectangle_grid(
        length=0.4, core_depth=0.3, cortex_thickness=0.05, cells_per_thickness=2, grading=1.3
    )
    op = HyperelasticOperator(
        grid, Material(beta=beta, bulk_ratio=bulk_ratio), rectangle_conditions()
    )
    cortex = grid.cell_material == CORTEX
    core_r, core_t = core_growth
    op.set_growth(np.where(cortex, 1.0, core_r), np.where(cortex, 1 + tau, core_t))
    u, _ = NewtonSolver(residual_tol=1e-12).solve(op, op.free_vector(grid.node_positions))
    x = op.positions(u)
    stress = op.stress(x)

    for mask, g_t, g_r, mu in ((cortex, 1 + tau, 1.0, beta), (~cortex, core_t, core_r, 1.0)):
        stretch = confined_layer_stretch(g_t, g_r, mu, bulk_ratio * mu)
        exact = plane_strain_stress(1.0, stretch, g_t, g_r, mu, bulk_ratio * mu)
        scale = max(abs(exact[0]), mu)
        # Newton tolerance 1e-12 relative to mu sqrt(area): stresses to ~1e-9 of mu
        np.testing.assert_allclose(stress["xx"][mask], exact[0], rtol=1e-8, atol=1e-9 * scale)
        np.testing.assert_allclose(stress["yy"][mask], 0.0, atol=1e-8 * scale)
        np.testing.assert_allclose(stress["zz"][mask], exact[2], rtol=1e-8, atol=1e-9 * scale)
        np.testing.assert_allclose(stress["tt"][mask], exact[0], rtol=1e-8, atol=1e-9 * scale)
    top = x[grid.surface_nodes, 1]
    core_stretch = confined_layer_stretch(core_t, core_r, 1.0, bulk_ratio)
    cortex_stretch = confined_layer_stretch(1 + tau, 1.0, beta, bulk_ratio * beta)
    np.testing.assert_allclose(top, 0.3 * core_stretch + 0.05 * cortex_stretch, rtol=1e-10)
    np.testing.assert_allclose(
        x[grid.surface_nodes, 0], grid.node_positions[grid.surface_nodes, 0], atol=1e-12
    )


def _relative_error(cells, bulk_ratio, quadrature="2x2"):
    exact = timoshenko_tip_deflection(1e-5, 10.0, 1.0, 1.0, bulk_ratio)
    return abs(cantilever_tip_deflection(cells, bulk_ratio, quadrature=quadrature) / exact - 1)


@pytest.mark.parametrize(("cells", "bound"), [(4, 0.05), (8, 0.02)])
def test_cantilever_bending_at_near_incompressibility(cells, bound):
    """Slender cantilever (L/t = 10, square cells) at kappa/mu = 1e4 within 5 % (4 cells
    through the thickness) and 2 % (8 cells) of Timoshenko's plane-strain deflection."""
    assert _relative_error(cells, 1e4) < bound


@pytest.mark.parametrize("quadrature", ["2x2", "1x2"])
@pytest.mark.parametrize("cells", [4, 8])
def test_cantilever_does_not_lock(cells, quadrature):
    """The error at kappa/mu = 1e4 is at most 1.5 times the error at kappa/mu = 10."""
    high = _relative_error(cells, 1e4, quadrature)
    assert high <= 1.5 * _relative_error(cells, 10.0, quadrature)


@pytest.mark.parametrize("quadrature", ["2x2", "1x2"])
def test_cantilever_converges_at_second_order(quadrature):
    """Errors against Timoshenko for 4, 8, 16 cells: observed order ~2 (bilinear cells),
    with either Gauss rule (the 1x2 one is the more flexible: +4.8 % against +3.2 % at 4
    cells, examples/ex03_cantilever.py). The exact plane solution differs from Timoshenko
    by 3 nu' P L/(10 E' t) (< 0.1 %), so the fit uses errors above that floor."""
    errors = np.array([_relative_error(n, 1e4, quadrature) for n in (4, 8, 16)])
    order = np.polyfit(np.log([4, 8, 16]), np.log(errors), 1)[0]
    assert -2.4 < order < -1.6
