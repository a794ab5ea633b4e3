"""Nested-dissection ordering of the grid's unknowns for the sparse factorisation."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from helpers import grown_paper_operator

from gridfold.grids import rectangle_grid
from gridfold.mechanics import HyperelasticOperator, LinearSolver, Material, rectangle_conditions
from gridfold.mechanics.ordering import nested_dissection_nodes


@pytest.mark.parametrize("shape", [(1, 1), (3, 50), (50, 3), (37, 29), (200, 9)])
@pytest.mark.parametrize("periodic", [False, True])
def test_every_node_once(shape, periodic):
    nodes = nested_dissection_nodes(*shape, periodic)
    np.testing.assert_array_equal(np.sort(nodes), np.arange(shape[0] * shape[1]))


@pytest.mark.parametrize("kind", ["rectangle", "ellipse", "ellipsoid"])
@pytest.mark.parametrize("symmetric", [True, False])
def test_superlu_with_the_grid_ordering_solves_like_its_own(kind, symmetric, rng):
    """The same solution with the nested-dissection permutation as with SuperLU's minimum
    degree, for the symmetric tangent and (read transposed) an unsymmetric matrix."""
    op = grown_paper_operator(kind)
    u = op.free_vector(op.reference_positions())
    matrix = op.tangent(u)
    if not symmetric:  # an unsymmetric matrix with the same pattern
        matrix = matrix.copy()
        matrix.data *= 1 + 0.1 * rng.standard_normal(matrix.nnz)
    rhs = rng.standard_normal(op.n_free)
    own, grid_ordered = LinearSolver.from_name("superlu"), LinearSolver.from_name("superlu")
    own.factorize(matrix, symmetric=symmetric)
    grid_ordered.factorize(matrix, symmetric=symmetric, ordering=op.fill_reducing_ordering)
    x = grid_ordered.solve(rhs)
    assert np.linalg.norm(matrix @ x - rhs) <= 1e-9 * np.linalg.norm(rhs)
    np.testing.assert_allclose(x, own.solve(rhs), rtol=0, atol=1e-8 * np.abs(x).max())


def test_nested_dissection_fills_less_than_minimum_degree_on_a_large_grid():
    """At 48k unknowns (benchmarks/newton.py's 50k grid) the grid's nested dissection fills
    the LU factors markedly less than SuperLU's minimum degree on A^T + A (measured: 6.3M
    against 8.7M entries), which is what makes the factorisation scale better."""
    grid = rectangle_grid(cells_per_thickness=12, grading=1.2)
    op = HyperelasticOperator(grid, Material(1.0, 100.0), rectangle_conditions())
    matrix = op.tangent(op.free_vector(op.reference_positions())).tocsc()
    perm = op.fill_reducing_ordering
    options = {"SymmetricMode": True}
    mmd = spla.splu(matrix, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.01, options=options)
    nd = spla.splu(
        matrix[perm][:, perm].tocsc(),
        permc_spec="NATURAL",
        diag_pivot_thresh=0.01,
        options=options,
    )
    assert nd.L.nnz + nd.U.nnz < 0.85 * (mmd.L.nnz + mmd.U.nnz)
