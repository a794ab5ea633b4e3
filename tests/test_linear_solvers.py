"""The band ordering of the grid's unknowns and the banded and automatic linear solvers."""

import numpy as np
import pytest
import scipy.sparse as sp
from helpers import grown_paper_operator

from gridfold.mechanics import LinearSolver
from gridfold.mechanics.linear_solvers import AutoSolver, BandedSolver, SuperLUSolver
from gridfold.mechanics.ordering import band_nodes


def _cell_pairs(n_t, n_r, periodic):
    """(a, b): the node pairs of every bilinear cell of the ``n_t`` x ``n_r`` node box."""
    i, j = np.meshgrid(np.arange(n_t if periodic else n_t - 1), np.arange(n_r - 1), indexing="ij")
    i_next = (i + 1) % n_t
    corners = [i * n_r + j, i_next * n_r + j, i * n_r + j + 1, i_next * n_r + j + 1]
    pairs = [(a, b) for k, a in enumerate(corners) for b in corners[k + 1 :]]
    return np.concatenate([a.ravel() for a, _ in pairs]), np.concatenate(
        [b.ravel() for _, b in pairs]
    )


@pytest.mark.parametrize("shape", [(1, 1), (3, 50), (50, 3), (37, 29), (200, 9)])
@pytest.mark.parametrize("periodic", [False, True])
def test_band_nodes_number_every_node_once_within_a_line(shape, periodic):
    """Every node once; two nodes of one cell at most one line and one node apart, the line
    across the shorter axis (on a periodic axis numbered zigzag: two lines, or one line
    along it and two nodes): the half bandwidth in nodes the banded LU relies on."""
    n_t, n_r = shape
    nodes = band_nodes(n_t, n_r, periodic)
    np.testing.assert_array_equal(np.sort(nodes), np.arange(n_t * n_r))
    rank = np.empty_like(nodes)
    rank[nodes] = np.arange(len(nodes))
    a, b = _cell_pairs(n_t, n_r, periodic)
    width = int(np.max(np.abs(rank[a] - rank[b]), initial=0))
    bound = min(2 * n_r + 1, n_t + 2) if periodic else min(n_t, n_r) + 1
    assert width <= bound


def _matrix(op, symmetric, rng):
    matrix = op.tangent(op.free_vector(op.reference_positions()))
    if not symmetric:  # an unsymmetric matrix with the same pattern
        matrix = matrix.copy()
        matrix.data *= 1 + 0.1 * rng.standard_normal(matrix.nnz)
    return matrix


@pytest.mark.parametrize("kind", ["rectangle", "ellipse", "ellipsoid"])
@pytest.mark.parametrize("symmetric", [True, False])
@pytest.mark.parametrize("use_grid_ordering", [True, False])
def test_banded_lu_solves_like_superlu(kind, symmetric, use_grid_ordering, rng):
    """The banded LU's solution equals SuperLU's, in the grid's band ordering and in reverse
    Cuthill-McKee, for the symmetric tangent and an unsymmetric matrix of its pattern; its
    residual is at round-off (these tangents have condition numbers near 1e6)."""
    op = grown_paper_operator(kind)
    matrix = _matrix(op, symmetric, rng)
    rhs = rng.standard_normal(op.n_free)
    banded, superlu = BandedSolver(), SuperLUSolver()
    ordering = banded.ordering_for(op) if use_grid_ordering else None
    banded.factorize(matrix, symmetric=symmetric, ordering=ordering)
    superlu.factorize(matrix, symmetric=symmetric, ordering=op.fill_reducing_ordering)
    x = banded.solve(rhs)
    assert np.linalg.norm(matrix @ x - rhs) <= 1e-9 * np.linalg.norm(rhs)
    np.testing.assert_allclose(x, superlu.solve(rhs), rtol=0, atol=1e-8 * np.abs(x).max())
    # several right-hand sides at once, as a column block
    block = rng.standard_normal((op.n_free, 3))
    np.testing.assert_allclose(
        banded.solve(block), np.column_stack([banded.solve(b) for b in block.T]), atol=1e-12
    )


def test_grid_band_is_one_node_line_wide():
    """On the rectangle the band ordering's half bandwidth is two dofs per node over one
    radial line of nodes and one node more, what ``AutoSolver`` compares with its limit."""
    op = grown_paper_operator("rectangle")
    n_r_nodes = op.grid.shape[1] + 1
    matrix = op.tangent(op.free_vector(op.reference_positions()))
    _, kl, ku, _ = BandedSolver().band_layout(matrix, op.band_ordering)
    assert kl == ku <= 2 * (n_r_nodes + 1) + 1
    assert kl >= 2 * n_r_nodes  # a cell couples the next line: not narrower than one line


@pytest.mark.parametrize("n", [5, 40])
def test_banded_lu_pivots_past_a_zero_diagonal(n, rng):
    """Partial pivoting: a nonsingular banded matrix with zeros on its diagonal (no LU
    without row interchanges) is solved to round-off."""
    sub = rng.uniform(1, 2, n - 1)
    matrix = sp.diags([sub, np.zeros(n), sub], [-1, 0, 1], format="csr")
    matrix = (matrix + sp.diags([np.full(n - 2, 0.1)], [2])).tocsr()
    if n % 2:  # an odd tridiagonal with zero diagonal is singular; the +2 diagonal fixes it
        assert abs(np.linalg.det(matrix.toarray())) > 1e-8
    rhs = rng.standard_normal(n)
    solver = BandedSolver()
    solver.factorize(matrix, symmetric=False, ordering=np.arange(n))
    x = solver.solve(rhs)
    assert np.linalg.norm(matrix @ x - rhs) <= 1e-12 * np.linalg.norm(rhs) * n


def test_banded_lu_reports_a_singular_matrix():
    matrix = sp.csr_matrix(np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0]]))
    with pytest.raises(RuntimeError, match="singular"):
        BandedSolver().factorize(matrix, ordering=np.arange(3))


def test_banded_lu_refuses_a_band_too_large_to_store(monkeypatch):
    op = grown_paper_operator("rectangle")
    matrix = op.tangent(op.free_vector(op.reference_positions()))
    monkeypatch.setattr(BandedSolver, "max_band_bytes", 1000)
    with pytest.raises(RuntimeError, match="superlu"):
        BandedSolver().factorize(matrix, ordering=op.band_ordering)


class _NoBandProblem:
    """A problem that offers only a fill-reducing ordering (as the 3D slab does)."""

    def __init__(self, op):
        self.fill_reducing_ordering = op.fill_reducing_ordering


@pytest.mark.parametrize(
    ("limit", "max_bytes", "problem_kind", "expected"),
    [
        (AutoSolver.max_half_bandwidth, BandedSolver.max_band_bytes, "grid", BandedSolver),
        (3, BandedSolver.max_band_bytes, "grid", SuperLUSolver),  # wider than the limit
        (AutoSolver.max_half_bandwidth, 1000, "grid", SuperLUSolver),  # too large to store
        (AutoSolver.max_half_bandwidth, BandedSolver.max_band_bytes, "no band", SuperLUSolver),
    ],
)
def test_auto_takes_the_banded_lu_on_a_narrow_band_only(
    limit, max_bytes, problem_kind, expected, monkeypatch, rng
):
    op = grown_paper_operator("rectangle")
    monkeypatch.setattr(AutoSolver, "max_half_bandwidth", limit)
    monkeypatch.setattr(BandedSolver, "max_band_bytes", max_bytes)
    problem = op if problem_kind == "grid" else _NoBandProblem(op)
    matrix = _matrix(op, symmetric=False, rng=rng)
    rhs = rng.standard_normal(op.n_free)
    auto = LinearSolver.from_name("auto")
    auto.factorize(matrix, symmetric=False, ordering=auto.ordering_for(problem))
    assert type(auto.chosen) is expected
    x = auto.solve(rhs)
    assert np.linalg.norm(matrix @ x - rhs) <= 1e-9 * np.linalg.norm(rhs)


def test_auto_sends_distant_couplings_to_superlu(rng):
    """A coupling of the first and last unknowns (self-contact across a fold) widens the
    band to the whole matrix: SuperLU factorises it, and the solve is right."""
    op = grown_paper_operator("rectangle")
    matrix = op.tangent(op.free_vector(op.reference_positions())).tolil()
    first, last = op.band_ordering[0], op.band_ordering[-1]
    matrix[first, last] = matrix[last, first] = 1e-3 * abs(matrix[first, first])
    matrix = matrix.tocsr()
    auto = AutoSolver()
    auto.factorize(matrix, ordering=auto.ordering_for(op))
    assert type(auto.chosen) is SuperLUSolver
    rhs = rng.standard_normal(op.n_free)
    assert np.linalg.norm(matrix @ auto.solve(rhs) - rhs) <= 1e-9 * np.linalg.norm(rhs)
