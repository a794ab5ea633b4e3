import numpy as np
import pytest
from helpers import KIND_RULES, random_state, small_grid

from gridfold.grids import CORTEX, rectangle_grid
from gridfold.mechanics import Dirichlet, HyperelasticOperator, Material, NewtonSolver
from gridfold.mechanics.operator import cell_colours

KINDS = ["rectangle", "curved", "axisymmetric"]


@pytest.mark.parametrize(("kind", "quadrature"), KIND_RULES)
@pytest.mark.parametrize("bulk_ratio", [10.0, 1e4])
def test_residual_is_energy_gradient(kind, quadrature, bulk_ratio, rng):
    op, u = random_state(kind, rng, bulk_ratio=bulk_ratio, quadrature=quadrature)
    residual = op.residual(u)
    eps = 1e-7 * np.sqrt(op.geometry.volume.mean())
    for _ in range(3):
        direction = rng.standard_normal(u.shape)
        fd = (op.energy(u + eps * direction) - op.energy(u - eps * direction)) / (2 * eps)
        # central differences: O(eps^2) truncation + round-off ~1e-16 |E| / eps, which does
        # not shrink with r.d; measured against |r| |d| (the scale of r.d, as the tangent
        # test measures against |K d|) so that a direction nearly orthogonal to r (one here
        # has r.d = 1e-4 |r| |d|) does not compare round-off with a near-zero
        scale = np.linalg.norm(residual) * np.linalg.norm(direction)
        assert abs(fd - residual @ direction) <= 1e-6 * scale


@pytest.mark.parametrize(("kind", "quadrature"), KIND_RULES)
@pytest.mark.parametrize("bulk_ratio", [10.0, 1e4])
def test_tangent_is_residual_derivative(kind, quadrature, bulk_ratio, rng):
    op, u = random_state(kind, rng, bulk_ratio=bulk_ratio, quadrature=quadrature)
    tangent = op.tangent(u).toarray()
    eps = 1e-7 * np.sqrt(op.geometry.volume.mean())
    for _ in range(3):
        direction = rng.standard_normal(u.shape)
        fd = (op.residual(u + eps * direction) - op.residual(u - eps * direction)) / (2 * eps)
        exact = tangent @ direction
        assert np.linalg.norm(fd - exact) <= 1e-6 * np.linalg.norm(exact)
    np.testing.assert_allclose(tangent, tangent.T, atol=1e-12 * np.abs(tangent).max())


@pytest.mark.parametrize("quadrature", ["2x2", "1x2"])
@pytest.mark.parametrize("kind", ["rectangle", "curved"])
def test_rigid_rotation_of_grown_state(kind, quadrature, rng):
    """Energy is invariant and residual rotates with the body; stress-free grown state
    rotated has zero residual."""
    op, u = random_state(kind, rng, quadrature=quadrature)
    x = op.positions(u).copy()
    angle = 0.7
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    x_rot = x @ rot.T + np.array([0.3, -0.2])
    assert op.energy(op.free_vector(x_rot)) == pytest.approx(op.energy(u), rel=1e-12)
    r = op.residual(u).reshape(-1, 2)
    r_rot = op.residual(op.free_vector(x_rot)).reshape(-1, 2)
    np.testing.assert_allclose(r_rot, r @ rot.T, atol=1e-12 * np.abs(r).max())
    # isotropic in-plane growth g: x = g X is stress free; rotated it stays so
    op.set_growth(1.3, 1.3)
    x_free = 1.3 * op.grid.node_positions @ rot.T
    assert np.abs(op.residual(op.free_vector(x_free))).max() < 1e-12 * op.force_scale


@pytest.mark.parametrize("quadrature", ["2x2", "1x2"])
@pytest.mark.parametrize("growth", [0.8, 1.0, 1.25])
@pytest.mark.parametrize("kind", ["rectangle", "curved"])
def test_patch_uniform_isotropic_growth(kind, growth, quadrature):
    """Uniform isotropic growth with only rigid-body motion removed (node (0, 0) pinned, the
    y of node (0, n_r) held; both grids have these two nodes on a horizontal line): Newton
    from the reference state finds x = X0 + g (X - X0) to round-off, with zero stress."""
    grid = small_grid(kind)
    pinned = grid.node_index(0, 0)
    other = grid.node_index(0, grid.shape[1])
    if kind == "rectangle":
        other = grid.node_index(grid.shape[0], 0)
    assert grid.node_positions[pinned, 1] == pytest.approx(grid.node_positions[other, 1])
    conditions = [Dirichlet([pinned], (0, 1)), Dirichlet([other], (1,))]
    op = HyperelasticOperator(
        grid, Material(beta=3.0, bulk_ratio=1e3), conditions, quadrature=quadrature
    )
    op.set_growth(growth, growth)
    u, report = NewtonSolver(residual_tol=1e-12).solve(op, op.free_vector(grid.node_positions))
    assert report.converged
    x = op.positions(u)
    origin = grid.node_positions[pinned]
    np.testing.assert_allclose(x, origin + growth * (grid.node_positions - origin), atol=1e-12)
    stress = op.stress(x)
    for name in ("xx", "yy", "xy", "zz"):
        assert np.abs(stress[name]).max() < 1e-10


def test_stress_directions_follow_the_deformation():
    """A rigid rotation of a uniaxially grown rectangle rotates sigma but keeps sigma_rr,
    sigma_tt (carried by n = F e / |F e|) unchanged."""
    grid = rectangle_grid(length=0.2, core_depth=0.1, cortex_thickness=0.05, cells_per_thickness=2)
    op = HyperelasticOperator(grid, Material(beta=1, bulk_ratio=100), [])
    op.set_growth(1.0, np.where(grid.cell_material == CORTEX, 1.2, 1.0))
    x = grid.node_positions.copy()
    x[:, 1] *= 1.05
    plain = op.stress(x)
    angle = 0.4
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    turned = op.stress(x @ rot.T)
    for name in ("rr", "tt", "rt"):
        np.testing.assert_allclose(turned[name], plain[name], atol=1e-12)
    np.testing.assert_allclose(plain["rr"], plain["yy"], atol=1e-14)
    np.testing.assert_allclose(plain["tt"], plain["xx"], atol=1e-14)
    assert not np.allclose(turned["xx"], plain["xx"])


@pytest.mark.parametrize(("kind", "quadrature"), KIND_RULES)
def test_parallel_assembly_equals_serial(kind, quadrature, rng):
    """The threads compute the cells, one thread adds them in cell order: the serial
    kernel's energy, residual and tangent to the last bit, for every evaluation."""
    op, u = random_state(kind, rng, quadrature=quadrature)
    threaded = HyperelasticOperator(op.grid, op.material, [], parallel=True, quadrature=quadrature)
    threaded.set_growth(op.growth_r, op.growth_t)
    assert len(threaded.assembly.cell_sets) == 1  # one parallel loop, no colours
    energy, residual, tangent = op.linearize(u)
    energy_p, residual_p, tangent_p = threaded.linearize(u)
    assert energy_p == energy
    np.testing.assert_array_equal(residual_p, residual)
    np.testing.assert_array_equal(tangent_p.data, tangent.data)
    assert threaded.energy(u) == op.energy(u)
    np.testing.assert_array_equal(threaded.residual(u), op.residual(u))


@pytest.mark.parametrize("kind", KINDS)
def test_cell_colours_share_no_node(kind, rng):
    """The greedy colouring (the slab's parallel kernels use it) covers every cell once and
    puts no two cells sharing a node in one colour, on every grid kind; a structured grid of
    quads needs 4 colours."""
    op, _ = random_state(kind, rng)
    colours = cell_colours(op.grid.connectivity, op.grid.n_nodes)
    assert np.array_equal(np.sort(np.concatenate(colours)), np.arange(op.grid.n_cells))
    for cells in colours:
        nodes = op.grid.connectivity[cells].ravel()
        assert len(np.unique(nodes)) == len(nodes)
    assert len(colours) == 4
