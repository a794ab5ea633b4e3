"""The cells' Gauss rules (gridfold.mechanics.geometry): exact volumes, no zero-energy mode,
and the 1x2 rule's bending without the bilinear cell's spurious shear."""

import dataclasses

import numpy as np
import pytest
from helpers import small_grid

from gridfold.grids import MaterialGrid, RectangleMapping
from gridfold.mechanics import HyperelasticOperator, Material, kernels
from gridfold.mechanics.geometry import QUADRATURES, CellGeometry


def _distorted(kind, rng):
    """A small grid of ``kind`` with every node moved by up to 15 % of the smallest cell."""
    grid = small_grid(kind)
    size = np.sqrt(CellGeometry.from_grid(grid).volume.min())
    x = grid.node_positions + 0.15 * size * rng.uniform(-1, 1, grid.node_positions.shape)
    return dataclasses.replace(grid, node_positions=x)


def _shoelace(corners):
    """Area of the quadrilaterals (n, 4, 2) by the shoelace formula."""
    x, y = corners[..., 0], corners[..., 1]
    return 0.5 * np.abs(np.sum(x * np.roll(y, -1, -1) - np.roll(x, -1, -1) * y, axis=-1))


@pytest.mark.parametrize("quadrature", sorted(QUADRATURES))
@pytest.mark.parametrize("kind", ["rectangle", "curved"])
def test_weights_sum_to_the_cell_area(kind, quadrature):
    """Both rules integrate the (linear) Jacobian of a bilinear plane cell exactly."""
    grid = small_grid(kind)
    geometry = CellGeometry.from_grid(grid, quadrature)
    area = _shoelace(grid.node_positions[grid.connectivity])
    np.testing.assert_allclose(geometry.weights.sum(axis=1), area, rtol=1e-13)
    np.testing.assert_allclose(geometry.volume, area, rtol=1e-13)
    assert geometry.n_gauss == len(QUADRATURES[quadrature][1])


@pytest.mark.parametrize("quadrature", sorted(QUADRATURES))
@pytest.mark.parametrize("kind", ["rectangle", "curved"])
@pytest.mark.parametrize("bulk_ratio", [10.0, 1e4])
def test_no_zero_energy_mode_but_the_rigid_ones(kind, quadrature, bulk_ratio, rng):
    """The Hessian of the whole free grid at its (distorted) reference state has exactly 3
    zero eigenvalues (two translations, one rotation), all others positive: the 1x2 rule
    leaves no hourglass mode (a 1x1 rule fails this with 5). Relative to the largest
    eigenvalue, round-off puts the rigid ones near 1e-16, the softest deformation mode of
    these grids is above 3e-6 (at bulk_ratio 1e4: about mu/kappa)."""
    grid = _distorted(kind, rng)
    material = Material(beta=2.0, bulk_ratio=bulk_ratio)
    op = HyperelasticOperator(grid, material, [], quadrature=quadrature)
    eigenvalues = np.linalg.eigvalsh(op.tangent(op.free_vector(grid.node_positions)).toarray())
    scale = eigenvalues.max()
    assert np.sum(np.abs(eigenvalues) < 1e-10 * scale) == 3
    assert eigenvalues[3] > 1e-7 * scale


@pytest.mark.parametrize("quadrature", sorted(QUADRATURES))
@pytest.mark.parametrize("aspect", [0.5, 1.0, 2.0])
def test_pure_bending_energy_of_a_cell(quadrature, aspect):
    """A rectangular cell a x b bent along x, u = (k x y, 0) about its centre (the bilinear
    bending mode), at small k. Its exact energy is that of the axial strain k y alone,
    mu k^2 a b^3 / 24 (the F-bar J0 = 1: the deviatoric part (k y / 2)(1, -1) of plane
    strain). The 2x2 rule adds the mode's spurious shear k x, mu k^2 a^3 b / 24 (locking:
    a bent cortex of cells a = b is twice as stiff per cell); the 1x2 rule samples it at
    x = 0 and gets the exact energy. Tolerance 1e-3: the strains are 1e-4, the neo-Hookean
    energy's departure from the quadratic one is of that relative order."""
    width, height = 0.1 * aspect, 0.1
    mapping = RectangleMapping(np.array([0.0, width]), np.array([0.0, height, 2 * height]), 1)
    grid = MaterialGrid.from_mapping(mapping)
    op = HyperelasticOperator(grid, Material(beta=1.0, bulk_ratio=100.0), [], quadrature=quadrature)
    corners = grid.node_positions[grid.connectivity[0]]
    centre = corners.mean(axis=0)
    curvature = 1e-4 / max(width, height)
    xe = corners.copy()
    xe[:, 0] += curvature * (corners[:, 0] - centre[0]) * (corners[:, 1] - centre[1])
    energy = kernels.cell_energy(
        xe,
        kernels.cell_view(op.kernel_data, 0),
        1.0,
        1.0,
        False,
        False,
        np.empty(8),
        np.empty((8, 8)),
    )
    mu = op.shear_modulus[0]
    bending = mu * curvature**2 * width * height**3 / 24
    spurious_shear = mu * curvature**2 * width**3 * height / 24
    expected = bending + (spurious_shear if quadrature == "2x2" else 0.0)
    assert energy == pytest.approx(expected, rel=1e-3)
