"""The hexahedron kernels (gridfold.mechanics.kernels3d): exact derivatives, patch test,
invariances, against the NumPy reference."""

import numpy as np
import pytest

from gridfold.mechanics import kernels3d
from gridfold.mechanics.geometry3d import HEX_CORNERS, HexGeometry
from gridfold.mechanics.kernel_data3d import CellKernelData3D, build_kernel_data3d
from gridfold.mechanics.operator import cell_colours
from gridfold.mechanics.reference import neo_hookean_energy_density
from gridfold.mechanics.reference3d import reference_cell_energies3d

MU, KAPPA = 1.3, 130.0
EDGES = np.array([0.3, 0.4, 0.2])


def random_cell(rng, distorted):
    """Reference corners (a box, or a box with every corner moved by 10 % of its edges), a
    random current state (F near I plus node noise) and a random growth g in [0.8, 1.5]^3."""
    corners = (HEX_CORNERS + 1) / 2 * EDGES
    if distorted:
        corners = corners + 0.1 * EDGES * rng.uniform(-1, 1, (8, 3))
    geometry = HexGeometry.from_corners(corners[None])
    data = CellKernelData3D(geometry.shape_gradients[0], geometry.weights[0], MU, KAPPA)
    deformation = np.eye(3) + 0.15 * rng.standard_normal((3, 3))
    x = corners @ deformation.T + 0.02 * EDGES * rng.standard_normal((8, 3))
    growth = rng.uniform(0.8, 1.5, 3)
    return corners, geometry, data, x, growth


def energy(x, data, growth):
    scratch = np.empty((24, 24))
    return kernels3d.cell_energy3d(
        x, data, growth, False, False, np.empty(24), scratch, False, scratch
    )


def gradient(x, data, growth):
    grad = np.empty(24)
    scratch = np.empty((24, 24))
    kernels3d.cell_energy3d(x, data, growth, True, False, grad, scratch, False, scratch)
    return grad


def all_derivatives(x, data, growth):
    grad = np.empty(24)
    hess = np.empty((24, 24))
    mixed = np.empty((24, 3))
    e = kernels3d.cell_energy3d(x, data, growth, True, True, grad, hess, True, mixed)
    return e, grad, hess, mixed


# central differences with step 1e-6 on O(1) coordinates: truncation ~1e-12, round-off
# ~1e-16 |E| / 1e-6; measured errors are ~1e-10 of the largest entry, 1e-6 leaves a margin
# of 1e4 and still catches any missing term (those are O(1) of the entry)
STEP = 1e-6
RTOL = 1e-6


@pytest.mark.parametrize("distorted", [False, True])
@pytest.mark.parametrize("seed", range(3))
def test_gradient_hessian_mixed_match_finite_differences(distorted, seed):
    rng = np.random.default_rng(1000 + seed)
    _, _, data, x, growth = random_cell(rng, distorted)
    e, grad, hess, mixed = all_derivatives(x, data, growth)
    assert np.isfinite(e)
    fd_grad = np.empty(24)
    fd_hess = np.empty((24, 24))
    for r in range(24):
        dx = np.zeros(24)
        dx[r] = STEP
        dx = dx.reshape(8, 3)
        fd_grad[r] = (energy(x + dx, data, growth) - energy(x - dx, data, growth)) / (2 * STEP)
        fd_hess[:, r] = (gradient(x + dx, data, growth) - gradient(x - dx, data, growth)) / (
            2 * STEP
        )
    fd_mixed = np.empty((24, 3))
    for c in range(3):
        dg = np.zeros(3)
        dg[c] = STEP
        fd_mixed[:, c] = (gradient(x, data, growth + dg) - gradient(x, data, growth - dg)) / (
            2 * STEP
        )
    np.testing.assert_allclose(grad, fd_grad, rtol=0, atol=RTOL * np.abs(grad).max())
    np.testing.assert_allclose(hess, fd_hess, rtol=0, atol=RTOL * np.abs(hess).max())
    np.testing.assert_allclose(mixed, fd_mixed, rtol=0, atol=RTOL * np.abs(mixed).max())
    # the Hessian of an energy: symmetric up to round-off of the sums
    np.testing.assert_allclose(hess, hess.T, rtol=0, atol=1e-13 * np.abs(hess).max())


@pytest.mark.parametrize("distorted", [False, True])
def test_energy_equals_numpy_reference(distorted, rng):
    for _ in range(3):
        _, geometry, data, x, growth = random_cell(rng, distorted)
        expected = reference_cell_energies3d(
            x[None], geometry, growth[None], np.array([MU]), np.array([KAPPA])
        )[0]
        assert energy(x, data, growth) == pytest.approx(expected, rel=1e-12)


def test_zero_energy_at_reference_without_growth(rng):
    corners, _, data, _, _ = random_cell(rng, True)
    e, grad, _, _ = all_derivatives(corners, data, np.ones(3))
    assert abs(e) < 1e-14 * MU * EDGES.prod()
    np.testing.assert_allclose(grad, 0.0, atol=1e-13 * KAPPA)


@pytest.mark.parametrize("distorted", [False, True])
def test_rigid_rotation_leaves_energy_unchanged(distorted, rng):
    _, _, data, x, growth = random_cell(rng, distorted)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    rotation = q * np.sign(np.linalg.det(q))  # a proper rotation
    rotated = x @ rotation.T + rng.standard_normal(3)
    assert energy(rotated, data, growth) == pytest.approx(energy(x, data, growth), rel=1e-12)


def test_inverted_cell_has_infinite_energy(rng):
    corners, _, data, _, growth = random_cell(rng, False)
    x = corners.copy()
    x[6] = x[0] - 0.05  # fold one corner through the cell
    assert energy(x, data, growth) == np.inf
    x = corners.copy()
    x[:, 2] *= -1.0  # mirrored: every J_q < 0
    assert energy(x, data, growth) == np.inf


def hex_block(n, size, rng, distortion):
    """Nodes (n+1)^3 of a cube block of n^3 cells with the interior nodes moved at random, and
    its VTK-ordered connectivity (a test fixture, not a grid)."""
    ticks = np.linspace(0.0, size, n + 1)
    gx, gy, gz = np.meshgrid(ticks, ticks, ticks, indexing="ij")
    nodes = np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1)
    index = np.arange((n + 1) ** 3).reshape(n + 1, n + 1, n + 1)
    interior = np.zeros((n + 1,) * 3, dtype=bool)
    interior[1:-1, 1:-1, 1:-1] = True
    interior = interior.ravel()
    nodes[interior] += distortion * size / n * rng.uniform(-1, 1, (interior.sum(), 3))
    offsets = ((HEX_CORNERS + 1) // 2).astype(int)  # VTK corner order
    cells = [
        [index[i + a, j + b, k + c] for a, b, c in offsets]
        for i in range(n)
        for j in range(n)
        for k in range(n)
    ]
    return nodes, np.array(cells), interior


@pytest.mark.parametrize("parallel", [False, True])
def test_patch_test_affine_deformation(parallel, rng):
    """x = A X with uniform growth: zero residual at the interior nodes and the energy
    V det(G) W(A G^-1) exactly, on a block of distorted cells."""
    nodes, connectivity, interior = hex_block(3, 1.0, rng, 0.2)
    n_cells = len(connectivity)
    geometry = HexGeometry.from_corners(nodes[connectivity])
    free_index = np.full(3 * len(nodes), -1, dtype=np.int64)
    free_dofs = np.flatnonzero(np.repeat(interior, 3))
    free_index[free_dofs] = np.arange(len(free_dofs))
    grows_y = np.ones(n_cells, dtype=bool)
    data = build_kernel_data3d(
        connectivity,
        np.zeros((n_cells, 8, 3)),
        geometry,
        grows_y,
        np.full(n_cells, MU),
        np.full(n_cells, KAPPA),
        free_index,
        np.full((n_cells, 24, 24), -1, dtype=np.int64),
    )
    deformation = np.eye(3) + 0.2 * rng.standard_normal((3, 3))
    x = nodes @ deformation.T
    growth_r, growth_t = 1.3, 0.9
    residual = np.zeros(len(free_dofs))
    # the parallel kernel scatters from its threads: one colour of cells per call, as the
    # operator calls it (all cells at once would race on the shared nodes' residual)
    if parallel:
        assemble, batches = kernels3d.assemble3d_parallel, cell_colours(connectivity, len(nodes))
    else:
        assemble, batches = kernels3d.assemble3d_serial, [np.arange(n_cells)]
    e = 0.0
    for cells in batches:
        e += assemble(
            cells,
            x,
            np.full(n_cells, growth_r),
            np.full(n_cells, growth_t),
            data,
            True,
            False,
            residual,
            np.zeros(0),
        )
    growth_tensor = np.diag([growth_t, growth_t, growth_r])
    density = neo_hookean_energy_density(deformation @ np.linalg.inv(growth_tensor), MU, KAPPA)
    expected = geometry.volume.sum() * np.linalg.det(growth_tensor) * density
    assert geometry.volume.sum() == pytest.approx(1.0, rel=1e-13)
    assert e == pytest.approx(expected, rel=1e-12)
    # interior nodal forces cancel up to round-off of the sum of ~8 cell forces of size
    # kappa |J* - 1| V_cell
    force = KAPPA * abs(np.linalg.det(deformation) / np.linalg.det(growth_tensor) - 1) / 27
    np.testing.assert_allclose(residual, 0.0, atol=1e-12 * max(force, MU))


def test_growth_stretches_map_radial_and_tangential():
    out = np.empty(3)
    kernels3d.growth_stretches(1.2, 1.5, True, out)
    np.testing.assert_array_equal(out, [1.5, 1.5, 1.2])
    kernels3d.growth_stretches(1.0, 1.5, False, out)
    np.testing.assert_array_equal(out, [1.5, 1.0, 1.0])


def test_reference_geometry_rejects_inverted_cells():
    corners = ((HEX_CORNERS + 1) / 2)[None].copy()
    corners[0, :, 2] *= -1
    with pytest.raises(ValueError, match="inverted"):
        HexGeometry.from_corners(corners)
