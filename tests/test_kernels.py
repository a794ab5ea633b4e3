import numpy as np
import pytest
from helpers import KIND_RULES, random_state

from gridfold.mechanics import kernels, primitives
from gridfold.mechanics.reference import reference_energy


@pytest.mark.parametrize("axisymmetric", [False, True])
def test_potential_derivatives_match_finite_differences(axisymmetric, rng):
    p, a, e = (2 / 3, 0.0, 0.0) if axisymmetric else (1.0, 1 / 3, 1.0)
    for _ in range(5):
        z = np.array([2.0 + rng.random(), 0.8 + 0.4 * rng.random(), 0.8 + 0.4 * rng.random()])
        args = (1.3, 40.0, 1.0 + rng.random(), p, a, e)
        _, d, h = kernels.potential_derivatives(*z, *args)
        eps = 1e-6
        for k in range(3):
            dz = np.zeros(3)
            dz[k] = eps
            phi_p, d_p, _ = kernels.potential_derivatives(*(z + dz), *args)
            phi_m, d_m, _ = kernels.potential_derivatives(*(z - dz), *args)
            # central differences: truncation ~eps^2, round-off ~1e-16/eps; 1e-6 is safe
            assert (phi_p - phi_m) / (2 * eps) == pytest.approx(d[k], rel=1e-6, abs=1e-9)
            np.testing.assert_allclose((d_p - d_m) / (2 * eps), h[:, k], rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize(("kind", "quadrature"), KIND_RULES)
def test_kernel_energy_equals_numpy_reference(kind, quadrature, rng):
    op, u = random_state(kind, rng, quadrature=quadrature)
    assert op.energy(u) == pytest.approx(reference_energy(op, op.positions(u)), rel=1e-12)


def test_inverted_cell_has_infinite_energy(rng):
    op, u = random_state("rectangle", rng, amplitude=0.0)
    x = op.positions(u).copy()
    node = op.grid.connectivity[0, 2]
    x[node] = x[op.grid.connectivity[0, 0]] - 0.05  # fold one corner through the cell
    assert op.energy(op.free_vector(x)) == np.inf


def test_plane_strain_curvature_blocks_equal_btab(rng):
    """The node-block form of phi_s d2s/dx2 + phi_J d2J/dx2 in plane strain is B^T H B with
    H = phi_s d2s/df2 + phi_J d2J/df2 from the generic f-space helpers (both exact sums of
    the same products: round-off apart)."""
    for _ in range(3):
        xe = rng.random((4, 2))
        dndx = rng.standard_normal((4, 2))
        g = rng.standard_normal((2, 2))
        m = g @ g.T + np.eye(2)  # a metric G^-T G^-1: symmetric positive definite
        phi_s, phi_j = rng.standard_normal(2)
        b = np.empty((5, 8))
        f = primitives.point_operator(b, xe, dndx, np.zeros(4), 1.0, False)
        ds, dj, hs, hj = np.empty(5), np.empty(5), np.empty((5, 5)), np.empty((5, 5))
        primitives.invariant_derivatives(f, m, 1.0, False, ds, hs, dj, hj)
        expected = b.T @ (phi_s * hs + phi_j * hj) @ b
        blocks_s, blocks_j, hess = np.zeros((4, 4)), np.zeros((4, 4)), np.zeros((8, 8))
        primitives.add_plane_strain_curvature(dndx, m, 2.0 * phi_s, phi_j, blocks_s, blocks_j)
        primitives.add_plane_strain_blocks(blocks_s, blocks_j, hess)
        np.testing.assert_allclose(hess, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
