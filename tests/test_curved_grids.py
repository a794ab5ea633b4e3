"""Curved grids (elliptic section, ellipsoid meridian) and their supports."""

import numpy as np
import pytest

from gridfold.grids import CORTEX
from gridfold.grids.curved import cortex_normal_thickness, ellipse_grid, ellipsoid_grid
from gridfold.mechanics import Dirichlet, HyperelasticOperator, Material, NewtonSolver, kernels
from gridfold.mechanics.geometry import CellGeometry, shape_functions
from gridfold.mechanics.supports import (
    ellipse_conditions,
    ellipsoid_conditions,
    point_constraints,
    reaction_forces,
)

KINDS = ["ellipse", "ellipsoid"]
SEMI_AXES = [(1.2, 1.0), (1.0, 1.3)]


def small(kind, a=1.2, b=1.0, **kw):
    """A coarse grid: thick cortex, few cells (fast operator tests)."""
    params = {
        "a": a,
        "b": b,
        "cortex_thickness": 0.2,
        "cells_per_thickness": 2,
        "inner_radius": 0.5,
        "tangential_cells": 24 if kind == "ellipse" else 12,
    }
    params.update(kw)
    return (ellipse_grid if kind == "ellipse" else ellipsoid_grid)(**params)


def conditions(grid):
    return ellipse_conditions(grid) if grid.periodic else ellipsoid_conditions(grid)


def elliptic_radius(grid, points):
    a, b = grid.mapping.a, grid.mapping.b
    if grid.axisymmetric:  # (rho, z)
        return np.sqrt((points[..., 1] / a) ** 2 + (points[..., 0] / b) ** 2)
    return np.sqrt((points[..., 0] / a) ** 2 + (points[..., 1] / b) ** 2)


# geometry ----------------------------------------------------------------------------------
@pytest.mark.parametrize("a, b", SEMI_AXES)
@pytest.mark.parametrize("kind", KINDS)
def test_nodes_on_elliptic_coordinate_lines(kind, a, b):
    """Node (i, j) lies on r = radial_nodes[j] (r of the paper: sqrt(x^2/A^2 + y^2/B^2), or
    R = sqrt(z^2/A^2 + rho^2/B^2)); round-off tolerance."""
    grid = small(kind, a, b)
    n_t, n_r = grid.shape
    radius = elliptic_radius(grid, grid.node_positions).reshape(-1, n_r + 1)
    expected = np.broadcast_to(grid.mapping.radial_nodes, radius.shape)
    np.testing.assert_allclose(radius, expected, rtol=1e-14)
    assert grid.mapping.radial_nodes[0] == 0.5
    assert grid.mapping.radial_nodes[-1] == 1.0
    assert grid.n_nodes == (n_t if kind == "ellipse" else n_t + 1) * (n_r + 1)


@pytest.mark.parametrize("a, b", SEMI_AXES)
@pytest.mark.parametrize("kind", KINDS)
def test_frame_is_the_elliptic_frame(kind, a, b):
    """e_t, e_r orthonormal; e_t parallel to dX/dtheta (tangent of r = const, direction of
    increasing theta), e_r parallel to grad r and outward (eq 4-5 frame); round-off."""
    grid = small(kind, a, b)
    t, r = grid.cell_coordinates
    e_r, e_t = grid.radial_direction, grid.tangential_direction
    np.testing.assert_allclose(np.linalg.norm(e_r, axis=1), 1, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(e_t, axis=1), 1, atol=1e-14)
    np.testing.assert_allclose(np.einsum("ci,ci->c", e_r, e_t), 0, atol=1e-14)
    eps = 1e-6
    tangent = (grid.mapping.position(t + eps, r) - grid.mapping.position(t - eps, r)) / (2 * eps)
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    np.testing.assert_allclose(e_t, tangent, atol=1e-8)  # central difference O(eps^2)
    x = grid.mapping.position(t, r)
    grad = (x[:, ::-1] if kind == "ellipsoid" else x) / np.array([a * a, b * b])
    grad = grad[:, ::-1] if kind == "ellipsoid" else grad
    grad /= np.linalg.norm(grad, axis=1)[:, None]
    np.testing.assert_allclose(e_r, grad, atol=1e-14)


@pytest.mark.parametrize("n_t", [12, 40])
def test_ellipse_area_is_that_of_the_inscribed_polygons(n_t):
    """With uniform theta the grid is the affine image of regular polygons: the reference area
    is (n/2) sin(2 pi/n) A B (1 - r_in^2) exactly (round-off)."""
    grid = small("ellipse", tangential_cells=n_t)
    op = HyperelasticOperator(grid, Material(), [])
    expected = 0.5 * n_t * np.sin(2 * np.pi / n_t) * 1.2 * 1.0 * (1 - 0.5**2)
    assert op.geometry.volume.sum() == pytest.approx(expected, rel=1e-13)


def test_ellipsoid_volume_converges_to_the_shell():
    """Volume per radian of the meridian grid -> V / 2 pi = (2 A B^2 / 3)(1 - r_in^3) at
    O(dtheta^2): within 0.5 % for 48 theta cells (chord error ~ dtheta^2/12 ~ 4e-4)."""
    grid = small("ellipsoid", tangential_cells=48)
    op = HyperelasticOperator(grid, Material(), [])
    expected = 2 * 1.2 * 1.0**2 / 3 * (1 - 0.5**3)
    assert op.geometry.volume.sum() == pytest.approx(expected, rel=5e-3)


@pytest.mark.parametrize("h", [0.05, 0.1])
@pytest.mark.parametrize("kind", KINDS)
def test_cortex_is_the_outer_elliptic_shell(kind, h):
    """Cortex cells are exactly those with 1 - h/B < r < 1; the cortex is h thick at the
    minor-axis ends (a node line) and h A/B at the major-axis ends (exact geometry)."""
    grid = (ellipse_grid if kind == "ellipse" else ellipsoid_grid)(
        cortex_thickness=h, cells_per_thickness=2, inner_radius=0.6
    )
    _, r = grid.cell_coordinates
    np.testing.assert_array_equal(grid.cell_material == CORTEX, r > 1 - h / 1.0)
    assert grid.interface_coordinate == pytest.approx(1 - h, abs=1e-14)
    n_t = grid.shape[0]
    minor = n_t // 4 if kind == "ellipse" else n_t // 2  # theta = pi/2
    top = grid.node_positions[grid.node_index(minor, grid.shape[1])]
    interface = grid.node_positions[grid.node_index(minor, grid.interface_row)]
    assert np.linalg.norm(top - interface) == pytest.approx(h, rel=1e-12)
    thickness = cortex_normal_thickness(np.linspace(0, np.pi, 181), 1.2, 1.0, h)
    assert thickness[90] == pytest.approx(h, rel=1e-12)
    assert thickness[0] == pytest.approx(1.2 * h, rel=1e-12)
    assert thickness.min() == pytest.approx(h, rel=1e-12)
    assert thickness.max() == pytest.approx(1.2 * h, rel=1e-12)


@pytest.mark.parametrize("aspect", [1.0, 2.0])
@pytest.mark.parametrize("kind", KINDS)
def test_cortex_cells_square_at_the_minor_axis(kind, aspect):
    """Surface cortex cells at the minor-axis ends are aspect_ratio times wider than high;
    the cell count is rounded to a multiple of 4 (2), so within 4/n_theta (relative)."""
    h, n = 0.05, 4
    build = ellipse_grid if kind == "ellipse" else ellipsoid_grid
    grid = build(cortex_thickness=h, cells_per_thickness=n, aspect_ratio=aspect)
    n_t, n_r = grid.shape
    i = n_t // 4 if kind == "ellipse" else n_t // 2
    x = grid.node_positions
    width = np.linalg.norm(x[grid.node_index(i + 1, n_r)] - x[grid.node_index(i, n_r)])
    height = np.linalg.norm(x[grid.node_index(i, n_r)] - x[grid.node_index(i, n_r - 1)])
    assert height == pytest.approx(h / n, rel=1e-12)
    assert width / height == pytest.approx(aspect, rel=4 / n_t)
    assert n_t % (4 if kind == "ellipse" else 2) == 0


def test_angle_and_band_coordinate():
    """angle = theta; the ellipse's band coordinate wraps theta to (-pi, pi]."""
    grid = small("ellipse")
    theta = np.array([0.0, 0.5, np.pi, np.pi + 0.1, 2 * np.pi - 0.1])
    np.testing.assert_array_equal(grid.mapping.angle(theta), theta)
    np.testing.assert_allclose(
        grid.mapping.band_coordinate(theta), [0.0, 0.5, np.pi, -np.pi + 0.1, -0.1], atol=1e-14
    )
    meridian = small("ellipsoid")
    np.testing.assert_array_equal(meridian.mapping.band_coordinate(theta[:3]), theta[:3])


def test_axis_nodes_are_the_left_and_right_lines():
    """On the meridian exactly the theta = 0, pi node lines have rho = 0 (exactly), all other
    nodes rho > 0; the inner boundary ends on the axis."""
    grid = small("ellipsoid")
    rho = grid.node_positions[:, 0]
    axis = np.sort(np.concatenate([grid.node_sets["left"], grid.node_sets["right"]]))
    np.testing.assert_array_equal(np.flatnonzero(rho == 0.0), axis)
    assert np.all(np.delete(rho, axis) > 0)
    bottom = grid.node_sets["bottom"]
    assert rho[bottom[0]] == 0 and rho[bottom[-1]] == 0
    assert "left" not in small("ellipse").node_sets


@pytest.mark.parametrize(
    "kw",
    [
        {"inner_radius": 0.95},  # inside the cortex
        {"inner_radius": 0.0},
        {"cortex_thickness": -0.1},
        {"cells_per_thickness": 0},
        {"grading": 0.9},
        {"a": 0.0},
    ],
)
@pytest.mark.parametrize("kind", KINDS)
def test_invalid_parameters(kind, kw):
    with pytest.raises(ValueError):
        (ellipse_grid if kind == "ellipse" else ellipsoid_grid)(**kw)


# operator on curved grids ------------------------------------------------------------------
def random_state(kind, rng, bulk_ratio=50.0, amplitude=0.01):
    grid = small(kind)
    op = HyperelasticOperator(grid, Material(beta=2.5, bulk_ratio=bulk_ratio), conditions(grid))
    op.set_growth(1 + 0.3 * rng.random(grid.n_cells), 1 + 0.5 * rng.random(grid.n_cells))
    x = grid.node_positions * (1.1 + 0.1 * rng.random(2))
    x = x + amplitude * rng.standard_normal(x.shape)  # prescribed components are dropped
    return op, op.free_vector(x)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("bulk_ratio", [10.0, 1e4])
def test_residual_and_tangent_are_derivatives(kind, bulk_ratio, rng):
    """Central differences of energy and residual (as tests/test_operator.py): relative error
    1e-6 covers O(eps^2) truncation and round-off 1e-16 |E| / eps; on the curved grids
    including the cells touching the axis."""
    op, u = random_state(kind, rng, bulk_ratio=bulk_ratio)
    residual = op.residual(u)
    tangent = op.tangent(u).toarray()
    eps = 1e-7 * np.sqrt(op.geometry.volume.mean())
    for _ in range(3):
        direction = rng.standard_normal(u.shape)
        fd = (op.energy(u + eps * direction) - op.energy(u - eps * direction)) / (2 * eps)
        assert fd == pytest.approx(residual @ direction, rel=1e-6)
        fd_r = (op.residual(u + eps * direction) - op.residual(u - eps * direction)) / (2 * eps)
        exact = tangent @ direction
        assert np.linalg.norm(fd_r - exact) <= 1e-6 * np.linalg.norm(exact)


def test_axis_cells_have_finite_energy_residual_and_stress(rng):
    """Cells with two nodes on the axis (rho = 0): Gauss points and centre are off the axis,
    so energy, residual and all stress components there are finite."""
    op, u = random_state("ellipsoid", rng)
    assert np.isfinite(op.energy(u))
    assert np.all(np.isfinite(op.residual(u)))
    stress = op.stress(op.positions(u))
    column = np.unravel_index(np.arange(op.grid.n_cells), op.grid.shape)[0]
    axis = (column == 0) | (column == op.grid.shape[0] - 1)
    assert axis.sum() == 2 * op.grid.shape[1]
    for values in stress.values():
        assert np.all(np.isfinite(values[axis]))


# supports ----------------------------------------------------------------------------------
@pytest.mark.parametrize("kind, modes", [("ellipse", 3), ("ellipsoid", 1)])
def test_supports_remove_exactly_the_rigid_modes(kind, modes):
    """Statically determinate: the unsupported body (only the axis kinematics on the
    ellipsoid) has exactly ``modes`` zero eigenvalues of the tangent at the reference state,
    the point constraints are ``modes`` dofs, and with them the tangent is positive definite.
    Zero eigenvalues are |lambda| < 1e-10 max|lambda| (round-off of a matrix of norm ~1e3)."""
    grid = small(kind)
    base = [] if kind == "ellipse" else [Dirichlet("left", (0,)), Dirichlet("right", (0,))]
    free = HyperelasticOperator(grid, Material(bulk_ratio=100), base)
    eig = np.linalg.eigvalsh(free.tangent(free.free_vector(grid.node_positions)).toarray())
    assert np.sum(np.abs(eig) < 1e-10 * eig.max()) == modes
    supports = conditions(grid)
    assert len(point_constraints(supports, grid)) - len(point_constraints(base, grid)) == modes
    op = HyperelasticOperator(grid, Material(bulk_ratio=100), supports)
    eig = np.linalg.eigvalsh(op.tangent(op.free_vector(grid.node_positions)).toarray())
    assert eig.min() > 1e-6 * eig.max()


@pytest.mark.parametrize("kind", KINDS)
def test_point_supports_carry_no_reaction(kind, rng):
    """No artificial stiffening: at the equilibrium of a random grown state the full energy
    gradient at the point-constrained dofs (their reactions) vanishes to the solver tolerance
    (|R| <= 1e-11 force_scale, so 1e-9 force_scale is a safe bound); an over-constrained set
    (two fully pinned inner nodes) does carry reactions, so the check can fail."""
    grid = small(kind)
    material = Material(beta=2.0, bulk_ratio=100)
    growth_r = 1 + 0.02 * rng.random(grid.n_cells)
    growth_t = 1 + 0.02 * rng.random(grid.n_cells)
    bottom = grid.node_sets["bottom"]
    if kind == "ellipse":
        over = [Dirichlet([bottom[0], bottom[len(bottom) // 2]], (0, 1))]
    else:
        over = [*conditions(grid)[:2], Dirichlet([bottom[len(bottom) // 2], bottom[1]], (0, 1))]
    for supports, should_vanish in ((conditions(grid), True), (over, False)):
        op = HyperelasticOperator(grid, material, supports)
        op.set_growth(growth_r, growth_t)
        u, report = NewtonSolver(residual_tol=1e-11, max_iterations=40).solve(
            op, op.free_vector(grid.node_positions)
        )
        assert report.converged
        forces = reaction_forces(op, op.positions(u)).ravel()
        points = point_constraints(supports if kind == "ellipse" else supports[2:], grid)
        np.testing.assert_array_less(np.abs(forces[op.dofs.free_mask]), 1e-9 * op.force_scale)
        largest = np.abs(forces[points]).max()
        if should_vanish:
            assert largest < 1e-9 * op.force_scale
        else:
            assert largest > 1e-4 * op.force_scale


@pytest.mark.parametrize("growth", [0.8, 1.25])
@pytest.mark.parametrize("kind", KINDS)
def test_uniform_isotropic_growth_is_stress_free(kind, growth):
    """Patch test on the supported curved grids: uniform G_r = G_t (= G_phi) = g. Newton from
    the reference finds x = X0 + g (X - X0) (X0 the pinned node; the origin on the meridian)
    to round-off, with zero stress in every cell, in particular the cells on the axis."""
    grid = small(kind)
    supports = conditions(grid)
    op = HyperelasticOperator(grid, Material(beta=3.0, bulk_ratio=1e3), supports)
    op.set_growth(growth, growth)
    u, report = NewtonSolver(residual_tol=1e-12).solve(op, op.free_vector(grid.node_positions))
    assert report.converged
    x = op.positions(u)
    origin = grid.node_positions[grid.node_sets["bottom"][0]] if kind == "ellipse" else 0.0
    np.testing.assert_allclose(x, origin + growth * (grid.node_positions - origin), atol=1e-12)
    for name, values in op.stress(x).items():
        assert np.abs(values).max() < 1e-10, name


@pytest.mark.parametrize("kind", KINDS)
def test_fixed_inner_boundary_option(kind):
    """inner='fixed' clamps the whole inner boundary (both components)."""
    grid = small(kind)
    build = ellipse_conditions if kind == "ellipse" else ellipsoid_conditions
    dofs = point_constraints(build(grid, inner="fixed"), grid)
    bottom = grid.node_sets["bottom"]
    assert set(np.concatenate([2 * bottom, 2 * bottom + 1])) <= set(dofs)
    with pytest.raises(ValueError):
        build(grid, inner="sliding")


def test_mean_dilatation_is_the_current_volume(rng):
    """Axisymmetric J0 (kernels.mean_dilatation): V Jbar is the current volume per radian of
    the deformed bilinear cell, int x_rho dA(x) (a 6x6 Gauss rule on the deformed cell, to
    round-off), so a uniform pressure is in equilibrium: d(sum_cells V Jbar)/dx vanishes at
    every interior node (with J0 at the cell centre it is O(1) per unit volume in the z
    equation of the axis nodes, the source of the axis-cell stress errors before)."""
    grid = small("ellipsoid")
    geo = CellGeometry.from_grid(grid)
    data = HyperelasticOperator(grid, Material(), []).kernel_data
    x = grid.node_positions * 1.05 + 2e-3 * rng.standard_normal(grid.node_positions.shape)
    x[grid.node_positions[:, 0] == 0.0, 0] = 0.0
    nodes, weights = np.polynomial.legendre.leggauss(6)
    pts = np.array([(p, q) for p in nodes for q in nodes])
    w = np.array([p * q for p in weights for q in weights])
    values, ref_grads = shape_functions(pts)
    gradient = np.zeros_like(x)
    bq, hjq, djbar = np.empty((4, 5, 8)), np.empty((4, 5, 5)), np.empty(8)
    for cell in range(grid.n_cells):
        xe = np.ascontiguousarray(x[grid.connectivity[cell]])
        jbar = kernels.mean_dilatation(xe, kernels.cell_view(data, cell), bq, hjq, djbar)
        det = np.abs(np.linalg.det(np.einsum("ai,qak->qik", xe, ref_grads)))
        current = np.sum(w * det * (values @ xe[:, 0]))
        assert geo.volume[cell] * jbar == pytest.approx(current, rel=1e-13)
        gradient[grid.connectivity[cell]] += geo.volume[cell] * djbar.reshape(4, 2)
    boundary = np.unique(np.concatenate(list(grid.node_sets.values())))
    interior = np.setdiff1d(np.arange(grid.n_nodes), boundary)
    scale = geo.volume.sum() / np.sqrt(geo.volume.mean())
    assert np.abs(gradient[interior]).max() < 1e-13 * scale
