"""Self-contact of the free surface (gridfold.mechanics.contact): barrier derivatives, CCD,
non-penetration under load and under growth, and zero cost without active pairs."""

import ipctk
import numpy as np
import pytest
import scipy.sparse as sp

from gridfold.analysis.surface import (
    fold_amplitude,
    self_intersections,
    surface_self_intersections,
)
from gridfold.grids import CORTEX, rectangle_grid
from gridfold.grids.curved import ellipse_grid, ellipsoid_grid
from gridfold.growth import GrowthLaw, GrowthModel, ImplicitGrowthStep
from gridfold.mechanics import (
    Dirichlet,
    DofMap,
    HyperelasticOperator,
    LinearSolver,
    Material,
    NewtonSolver,
    rectangle_conditions,
)
from gridfold.mechanics.contact import ContactParameters, SurfaceContact
from gridfold.mechanics.supports import ellipse_conditions, ellipsoid_conditions
from gridfold.scene import SceneError, loads_scene
from gridfold.scene.build import build_setup

GRIDS = {
    "rectangle": (
        lambda: rectangle_grid(0.4, 0.1, 0.05, cells_per_thickness=2),
        lambda grid: rectangle_conditions(),
    ),
    "ellipse": (
        lambda: ellipse_grid(cortex_thickness=0.2, cells_per_thickness=1, grading=1.5),
        ellipse_conditions,
    ),
    "ellipsoid": (
        lambda: ellipsoid_grid(cortex_thickness=0.2, cells_per_thickness=1, grading=1.5),
        ellipsoid_conditions,
    ),
}


def hairpin(contact: SurfaceContact, gap: float, rng, jitter: float = 0.15) -> np.ndarray:
    """Surface vertex positions folded into a hairpin: the first half on y = 0, the second
    half back above it at height ``gap`` (shifted by a third of an edge, so vertex-edge and
    vertex-vertex pairs occur), each vertex jittered by ``jitter * gap``."""
    n, length = len(contact.nodes), contact.edge_length
    m = n // 2
    points = np.zeros((n, 2))
    points[:m, 0] = np.arange(m) * length
    points[m:, 0] = (m - 1) * length - np.arange(n - m) * length + length / 3
    points[m:, 1] = gap
    return points + rng.uniform(-jitter, jitter, points.shape) * gap


def make_contact(kind: str, **parameters):
    build, conditions = GRIDS[kind]
    grid = build()
    dofs = DofMap.from_conditions(grid, conditions(grid))
    return grid, dofs, SurfaceContact(grid, dofs, 2.5, ContactParameters(**parameters))


@pytest.mark.parametrize("kind", ["rectangle", "ellipse", "ellipsoid"])
@pytest.mark.parametrize("gap_over_dhat", [0.3, 0.6, 0.9])
def test_barrier_derivatives_match_central_differences(kind, gap_over_dhat, rng):
    """Gradient and Hessian of the contact energy on the free unknowns against central
    differences of energy and gradient. Step 1e-5 dhat: the truncation error is
    O((step / d)^2) ~ 1e-9 for d >= 0.2 dhat, the round-off O(eps E / step) ~ 1e-11
    relative; rtol 1e-6 of the largest entry leaves room for both and fails on any wrong
    term (a missing weight or a dropped pair is O(1))."""
    grid, dofs, contact = make_contact(kind)
    positions = grid.node_positions.copy()
    positions[contact.nodes] = hairpin(contact, gap_over_dhat * contact.dhat, rng)
    residual = np.zeros(dofs.n_free)
    energy = contact.evaluate(positions, residual, want_hess=True)
    assert contact.n_pairs > 0 and energy > 0
    hessian = contact.hessian.toarray()
    free = np.flatnonzero(dofs.free_mask)

    def state(u):
        x = positions.reshape(-1).copy()
        x[free] = u
        return x.reshape(-1, 2)

    def gradient(u):
        out = np.zeros(dofs.n_free)
        contact.evaluate(state(u), out)
        return out

    u = positions.reshape(-1)[free]
    step = 1e-5 * contact.dhat
    active = np.flatnonzero(residual)
    assert active.size
    fd_gradient, fd_hessian = [], []
    for k in active:
        e = np.zeros_like(u)
        e[k] = step
        fd_gradient.append(
            (contact.evaluate(state(u + e)) - contact.evaluate(state(u - e))) / (2 * step)
        )
        fd_hessian.append((gradient(u + e) - gradient(u - e)) / (2 * step))
    scale_g = np.abs(residual).max()
    np.testing.assert_allclose(fd_gradient, residual[active], rtol=0, atol=1e-6 * scale_g)
    scale_h = np.abs(hessian).max()
    np.testing.assert_allclose(
        np.array(fd_hessian).T, hessian[:, active], rtol=0, atol=1e-6 * scale_h
    )
    np.testing.assert_allclose(hessian, hessian.T, rtol=0, atol=1e-12 * scale_h)


@pytest.mark.parametrize("kind", ["rectangle", "ellipse"])
def test_contact_terms_are_the_same_to_the_last_bit_every_time(kind, rng):
    """ipctk's broad phase on two threads returns the pairs in an order that changes from
    call to call (27 orders in 30 builds of 6 372 pairs, measured); the energy, gradient and
    Hessian are summed in a canonical order of the pairs, so they do not depend on it.
    (SurfaceContact also puts ipctk on one thread: its other threaded queries differed at
    round-off between two fig10_row2 runs.)"""
    if kind == "rectangle":
        grid = rectangle_grid(8.0, 0.1, 0.05, cells_per_thickness=2)
    else:
        grid = ellipse_grid(3.0, 2.5, 0.05, cells_per_thickness=1)
    dofs = DofMap.from_conditions(grid, GRIDS[kind][1](grid))
    contact = SurfaceContact(grid, dofs, 2.5)
    assert ipctk.get_num_threads() == 1  # what makes whole runs bit-reproducible
    ipctk.set_num_threads(2)  # the pair order then changes from call to call
    positions = grid.node_positions.copy()
    positions[contact.nodes] = hairpin(contact, 0.5 * contact.dhat, rng)
    results = []
    try:
        for _ in range(12):
            residual = np.zeros(dofs.n_free)
            energy = contact.evaluate(positions, residual, want_hess=True)
            hessian = contact.hessian
            results.append((energy, residual, hessian.indptr, hessian.indices, hessian.data))
    finally:
        ipctk.set_num_threads(1)
    assert contact.n_pairs > 200
    first = results[0]
    for other in results[1:]:
        assert other[0] == first[0]
        for a, b in zip(first[1:], other[1:], strict=True):
            assert np.array_equal(a, b)


@pytest.mark.parametrize("kind", ["rectangle", "ellipse", "ellipsoid"])
def test_no_active_pair_changes_nothing(kind, rng):
    """Far from contact the contact term is exactly zero: energy, residual and tangent equal
    bit for bit those without it, and the tangent keeps the grid's own CSR arrays."""
    build, conditions = GRIDS[kind]
    grid = build()
    material = Material(beta=2.0, bulk_ratio=20.0)
    plain = HyperelasticOperator(grid, material, conditions(grid))
    with_contact = HyperelasticOperator(grid, material, conditions(grid))
    with_contact.contact = SurfaceContact(grid, with_contact.dofs, 2.0)
    u = plain.free_vector(plain.reference_positions())
    u = u + rng.normal(0, 1e-3, u.shape) * plain.min_cell_size
    e0, r0, k0 = plain.linearize(u)
    e1, r1, k1 = with_contact.linearize(u)
    assert with_contact.contact.n_pairs == 0 and with_contact.contact.hessian is None
    assert e0 == e1
    assert np.array_equal(r0, r1)
    assert np.array_equal(k0.data, k1.data)
    assert np.shares_memory(k1.indices, with_contact._indices32)
    assert with_contact.max_step_fraction(u, 1e-3 * plain.min_cell_size * np.ones_like(u)) == 1.0


def test_ccd_fraction_stops_a_vertex_before_an_edge(rng):
    """A step that carries one arm of a hairpin through the other: the collision-free
    fraction is in (0, 1), the state there is simple and the whole step is not."""
    grid, _, contact = make_contact("rectangle")
    start = grid.node_positions.copy()
    start[contact.nodes] = hairpin(contact, 3 * contact.dhat, rng, jitter=0.05)
    end = start.copy()
    upper = contact.nodes[len(contact.nodes) // 2 + 1 : -1]
    end[upper, 1] -= 6 * contact.dhat  # through the lower arm
    fraction = contact.max_step_fraction(start, end)
    assert 0.3 < fraction < 0.5  # the crossing is at about 3/6 of the way, minus jitter
    assert contact.intersects(end) and len(self_intersections(end[contact.nodes]))
    before = start + 0.99 * fraction * (end - start)
    assert not contact.intersects(before) and not len(self_intersections(before[contact.nodes]))
    assert contact.min_gap(before, contact.dhat) > 0


@pytest.mark.parametrize(
    ("points", "closed", "expected"),
    [
        ([[0, 0], [1, 0], [1, 1], [0, 1]], True, 0),  # a square
        ([[0, 0], [1, 1], [1, 0], [0, 1]], True, 1),  # a bow tie: two diagonals cross
        ([[0, 0], [2, 0], [2, 1], [1, 1], [1, -1]], False, 1),  # a hook through itself
        ([[0, 0], [2, 0], [2, 1], [1, 1], [1, 0]], False, 1),  # ends on the first segment
        ([[0, 0], [2, 0], [2, 1], [1, 1], [1, 0.01]], False, 0),  # stops just short of it
    ],
)
def test_self_intersections(points, closed, expected):
    assert len(self_intersections(np.array(points, dtype=float), closed)) == expected


def squeezed_ring(contact: bool):
    """An elliptic ring (A = 3, B = 1, cavity 0.9 x 0.3) whose outer surface is flattened,
    y -> (1 - s) y, in 20 steps to s = 0.5; a hole of aspect 3 across the load closes near
    s = 0.2. Returns (energies, cavity crossings, cavity signed areas, active pairs) per
    step."""
    grid = ellipse_grid(
        a=3.0, b=1.0, cortex_thickness=0.2, cells_per_thickness=2, inner_radius=0.3,
        grading=1.3, aspect_ratio=2.0,
    )  # fmt: skip
    material = Material(beta=1.0, bulk_ratio=10.0)
    y = grid.node_positions[grid.surface_nodes, 1]
    cavity = grid.node_sets["bottom"]
    newton = NewtonSolver(max_iterations=50)
    positions = grid.node_positions.copy()
    energies, crossings, areas, pairs = [], [], [], []
    for s in np.linspace(0.025, 0.5, 20):
        value = np.stack([np.zeros_like(y), -s * y], axis=1)
        op = HyperelasticOperator(grid, material, [Dirichlet("top", (0, 1), value)])
        if contact:
            op.contact = SurfaceContact(
                grid, op.dofs, material.cortex_shear_modulus, ContactParameters(cavity=True)
            )
        u, _ = newton.solve(op, op.free_vector(positions))
        positions = op.positions(u).copy()
        energies.append(op.energy(u))
        wall = positions[cavity]
        crossings.append(len(self_intersections(wall, closed=True)))
        areas.append(
            0.5
            * np.sum(wall[:, 0] * np.roll(wall[:, 1], -1) - np.roll(wall[:, 0], -1) * wall[:, 1])
        )
        pairs.append(op.contact.n_pairs if contact else 0)
    return np.array(energies), np.array(crossings), np.array(areas), np.array(pairs)


def test_squeezed_cavity_walls_never_cross_and_carry_the_load():
    """Without contact the cavity of a flattened ring turns inside out (its walls pass
    through each other, its signed area changes sign); with contact they never cross, the
    area stays positive, pairs are active once it closes, and the closed cavity carries
    load: the energy stored at the same prescribed flattening is much higher."""
    free_energy, _, free_areas, _ = squeezed_ring(contact=False)
    energy, crossings, areas, pairs = squeezed_ring(contact=True)
    assert free_areas[0] > 0 and free_areas[-1] < 0  # the test is meaningful: walls meet
    assert not crossings.any() and (areas > 0).all()
    assert pairs[-1] > 0 and pairs[:5].max() == 0  # closes on the way, not at the start
    assert energy[-1] > 1.25 * free_energy[-1]  # 1.35 measured; the open ring 1 by construction
    np.testing.assert_allclose(energy[:5], free_energy[:5], rtol=1e-12)  # open: identical


class IterateRecorder:
    """A problem wrapper that records the surface of every state Newton evaluates."""

    def __init__(self, op):
        self.op = op
        self.crossings, self.gaps = [], []

    def __getattr__(self, name):
        return getattr(self.op, name)

    def _record(self, u):
        x = self.op.positions(u).copy()
        self.crossings.append(len(surface_self_intersections(self.op.grid, x)))
        if self.op.contact is not None:
            self.gaps.append(self.op.contact.min_gap(x, self.op.contact.dhat))

    def energy_residual(self, u):
        self._record(u)
        return self.op.energy_residual(u)

    def linearize(self, u):
        self._record(u)
        return self.op.linearize(u)


def closed_crease():
    """Energy operator with contact, and the equilibrium positions of the block of
    :func:`test_crease_closed_by_growth_never_penetrates` at cortical growth G_t = 2, where
    the crease is closed and pairs are active."""
    grid = rectangle_grid(0.3, 0.3, 0.05, cells_per_thickness=2, grading=1.3)
    material = Material(beta=1.0, bulk_ratio=20.0)
    op = HyperelasticOperator(grid, material, rectangle_conditions())
    op.contact = SurfaceContact(grid, op.dofs, material.cortex_shear_modulus)
    newton = NewtonSolver(max_iterations=60, max_halvings=30)
    u = op.free_vector(op.reference_positions())
    x_cells = grid.cell_coordinates[0]
    cortex = grid.cell_material == CORTEX
    for g in np.arange(1.4, 2.01, 0.02):
        op.set_growth(1.0, np.where(cortex, g * (1 - 0.01 * np.cos(2 * np.pi * x_cells / 0.3)), 1))
        u, _ = newton.solve(op, u)
    return op, u


def test_implicit_growth_step_carries_the_contact_terms(rng):
    """The condensed (unsymmetric) tangent of the implicit growth step with active contact
    pairs against central differences of its residual: the contact gradient is in the
    residual and its Hessian in the tangent (step 1e-7 of the unknowns' scale; local
    updates are converged to 1e-12, so differences resolve ~1e-7 relative, as in
    tests/test_growth.py)."""
    op, u = closed_crease()
    model = GrowthModel(op.grid, op.material, GrowthLaw(2.5e-3))
    step = ImplicitGrowthStep(op, model)
    log_growth = np.log(np.stack([op.growth_r, op.growth_t], axis=1))
    step.prepare(log_growth, 0.01, 1e-3)
    _, residual, tangent = step.linearize(u)
    assert op.contact.n_pairs > 0 and op.contact.hessian is not None
    contact_part = op.contact.hessian.toarray()
    assert np.abs(contact_part).max() > 0
    tangent = tangent.toarray()
    eps = 1e-7
    for _ in range(3):
        direction = rng.standard_normal(u.shape)
        fd = (
            step.energy_residual(u + eps * direction)[1]
            - step.energy_residual(u - eps * direction)[1]
        ) / (2 * eps)
        exact = tangent @ direction
        assert np.linalg.norm(fd - exact) <= 1e-6 * np.linalg.norm(exact)
        # and the contact Hessian matters at this tolerance: without it the check fails
        without = exact - contact_part @ direction
        assert np.linalg.norm(fd - without) > 1e-4 * np.linalg.norm(exact)
    contact, op.contact = op.contact, None
    plain = step.energy_residual(u)[1]
    op.contact = contact
    gradient = np.zeros_like(u)
    contact.evaluate(op.positions(u), gradient)
    np.testing.assert_allclose(residual - plain, gradient, rtol=0, atol=1e-12 * np.abs(plain).max())
    assert np.abs(gradient).max() > 1e-6 * np.abs(plain).max()
    assert step.max_step_fraction(u, np.zeros_like(u)) == 1.0


@pytest.mark.parametrize("contact", [False, True])
def test_crease_closed_by_growth_never_penetrates(contact):
    """A neo-Hookean block (beta = 1) whose cortex grows tangentially creases near
    G_t = 1.6; the crease's walls then close. Without contact the surface passes through
    itself; with contact no state Newton evaluates (iterate or line-search trial)
    intersects, the gap stays > 0, and the closed crease has active pairs."""
    grid = rectangle_grid(0.3, 0.3, 0.05, cells_per_thickness=2, grading=1.3)
    material = Material(beta=1.0, bulk_ratio=20.0)
    op = HyperelasticOperator(grid, material, rectangle_conditions())
    if contact:
        op.contact = SurfaceContact(grid, op.dofs, material.cortex_shear_modulus)
    recorder = IterateRecorder(op)
    newton = NewtonSolver(max_iterations=60, max_halvings=30)
    u = op.free_vector(op.reference_positions())
    x_cells = grid.cell_coordinates[0]
    cortex = grid.cell_material == CORTEX
    for g in np.arange(1.4, 2.2, 0.02):
        # a 1 % dip of the growth at x = +-L/2 seeds one crease in the middle
        op.set_growth(1.0, np.where(cortex, g * (1 - 0.01 * np.cos(2 * np.pi * x_cells / 0.3)), 1))
        u, _ = newton.solve(recorder, u)
    positions = op.positions(u)
    assert fold_amplitude(grid, positions) > 1.0 * 0.05  # a deep crease, more than h
    if not contact:
        assert len(surface_self_intersections(grid, positions)) > 0
        return
    assert max(recorder.crossings) == 0
    assert min(recorder.gaps) > 0
    assert op.contact.n_pairs > 0


def test_superlu_pattern_cache_compares_the_pattern(rng):
    """Two matrices with the same number of entries but different patterns, factorised in
    turn with one ordering: each solve must be that of its own matrix (a cache keyed by nnz
    alone gathers the second matrix's values into the first one's pattern)."""
    n = 6
    base = sp.diags([4.0] * n).tocsr()
    a = (base + sp.csr_matrix(([1.0, 1.0], ([0, 1], [1, 0])), shape=(n, n))).tocsr()
    b = (base + sp.csr_matrix(([1.0, 1.0], ([2, 5], [5, 2])), shape=(n, n))).tocsr()
    assert a.nnz == b.nnz
    ordering = np.arange(n)[::-1].copy()
    solver = LinearSolver.from_name("superlu")
    rhs = rng.normal(size=n)
    for matrix in (a, b, a):
        solver.factorize(matrix, symmetric=True, ordering=ordering)
        np.testing.assert_allclose(matrix @ solver.solve(rhs), rhs, rtol=1e-12)


SCENE = """
[geometry]
kind = "rectangle"

[growth]
gamma_g = 2.5e-3

[run]
tau_end = 0.035
"""


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        ((), ContactParameters(0.25, 1.0, False)),
        (("contact.enabled=false",), None),
        (("contact.activation_distance=0.5", "contact.stiffness=10"), ContactParameters(0.5, 10)),
    ],
)
def test_scene_contact_section_builds_the_barrier(overrides, expected):
    """[contact] is on by default with the documented barrier parameters; off builds none."""
    setup, _ = build_setup(loads_scene(SCENE, overrides))
    if expected is None:
        assert setup.contact is None
    else:
        assert setup.contact == expected


@pytest.mark.parametrize(
    "override",
    ["contact.activation_distance=0", "contact.activation_distance=1.5", "contact.stiffness=-1"],
)
def test_scene_contact_rejects_bad_values(override):
    key = override.split("=")[0]
    with pytest.raises(SceneError, match=key.replace(".", r"\.")):
        loads_scene(SCENE, [override])
