"""The negative-curvature-safe energy minimiser (gridfold.mechanics.minimize)."""

import numpy as np
import pytest
import scipy.sparse as sp

from gridfold.grids import MaterialGrid, RectangleMapping
from gridfold.mechanics import Dirichlet, HyperelasticOperator, Material, NewtonSolver
from gridfold.mechanics.minimize import EnergyMinimizer, ShiftedFactorization


@pytest.mark.parametrize("n_negative", [0, 1, 3])
def test_factorization_reads_positive_definiteness_off_the_pivots(rng, n_negative):
    """Sylvester: the pivots of a pivot-free LU of a symmetric matrix have the signs of its
    eigenvalues, so the factorisation says 'positive definite' exactly when it is."""
    n = 40
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    values = np.linspace(0.5, 3.0, n)
    values[:n_negative] = -np.linspace(0.1, 1.0, n_negative)
    a = sp.csr_matrix(q @ np.diag(values) @ q.T)
    factor = ShiftedFactorization(a, rng.permutation(n))
    assert factor.factorize(None) == (n_negative == 0)
    # shifted past the most negative eigenvalue it is positive definite
    assert factor.factorize(sp.eye(n) * 1.5)
    x = factor.solve(np.ones(n))
    np.testing.assert_allclose((a + 1.5 * sp.eye(n)) @ x, np.ones(n), rtol=1e-10)


def compressed_strip(strain=0.05):
    """A slender clamped strip (1 x 0.04) shortened by ``strain``: Euler buckling at about
    pi^2 t^2 / (3 L^2) = 0.5 % strain, so the straight state is a saddle."""
    mapping = RectangleMapping(np.linspace(0, 1.0, 51), np.linspace(0, 0.04, 4), 1)
    grid = MaterialGrid.from_mapping(mapping)
    conditions = [
        Dirichlet("left", (0, 1)),
        Dirichlet("right", (0,), -strain),
        Dirichlet("right", (1,)),
    ]
    op = HyperelasticOperator(grid, Material(beta=1.0, bulk_ratio=10.0), conditions)
    x = grid.node_positions.copy()
    x[:, 0] *= 1 - strain
    return op, op.free_vector(x)


def test_minimizer_leaves_the_saddle_of_a_buckled_strip():
    op, u_affine = compressed_strip()
    # Newton keeps the symmetry of the straight start and stops at the saddle
    u_saddle, _ = NewtonSolver(residual_tol=1e-10).solve(op, u_affine)
    deflection = np.abs(op.positions(u_saddle)[:, 1] - op.grid.node_positions[:, 1]).max()
    assert deflection < 0.04  # straight: only the lateral (Poisson) expansion of the strip
    minimizer = EnergyMinimizer(residual_tol=1e-10)
    u_min, report = minimizer.minimize(op, u_saddle)
    assert report.converged
    assert report.indefinite_iterations >= 1
    assert report.smallest_eigenvalues[0] < 0  # it started at a saddle
    assert report.shifts[-1] == 0  # ended at a positive definite Hessian
    assert np.linalg.norm(op.residual(u_min)) <= 1e-10 * op.force_scale
    assert report.energy_released > 0
    assert op.energy(u_min) < op.energy(u_saddle)
    buckled = np.abs(op.positions(u_min)[:, 1] - op.grid.node_positions[:, 1]).max()
    # a clamped buckle of 5 % end shortening: deflection ~ (2/pi) L sqrt(strain) ~ 0.14
    assert buckled > 0.05


def test_minimizer_at_a_minimum_returns_it():
    op, u_affine = compressed_strip(strain=0.001)  # below the buckling strain: a minimum
    u_eq, _ = NewtonSolver(residual_tol=1e-10).solve(op, u_affine)
    u_min, report = EnergyMinimizer(residual_tol=1e-10).minimize(op, u_eq)
    assert report.converged and report.indefinite_iterations == 0
    np.testing.assert_allclose(u_min, u_eq, atol=1e-12)


@pytest.mark.parametrize("strain", [0.03, 0.05])
def test_minimizer_from_a_saddle_takes_the_same_route_every_time(strain):
    """Two minimisations from the same saddle are bit-identical: the negative mode they
    descend along is computed from a fixed ARPACK start (SciPy's own start is random on
    every call, which made runs with snap steps differ from run to run)."""
    op, u_affine = compressed_strip(strain)
    u_saddle, _ = NewtonSolver(residual_tol=1e-10).solve(op, u_affine)
    runs = [EnergyMinimizer(residual_tol=1e-10).minimize(op, u_saddle) for _ in range(2)]
    (u_first, first), (u_second, second) = runs
    assert first.indefinite_iterations >= 1  # the mode was computed
    assert first.smallest_eigenvalues == second.smallest_eigenvalues
    assert first.iterations == second.iterations
    np.testing.assert_array_equal(u_first, u_second)
