"""Growth derivatives for implicit core growth (eq 10) against finite differences of the kernels
of the energy (eqs 1-5) and of the stress (eq 2)."""

import numpy as np
import pytest
from helpers import KIND_RULES, random_state

from gridfold.mechanics import growth_derivatives, kernels

# Central differences have truncation error ~ h^2 f'''/6 and round-off ~ 1e-16 |f| / h
# (relative). The growth stretches and the deformation gradient entries are O(1) (cells of size
# ~0.1 scale a node step by ~10 in F), so a relative step h = 1e-5 in G and an absolute step
# 1e-6 in the node coordinates (a 1e-5 change of F) sit near the optimum h ~ (1e-16)^(1/3):
# measured errors are ~1e-10 here, growing as h^2 for larger and as 1/h for smaller steps
# (1e-8 at 10x, 1e-9 at 0.01x), so the 1e-6 tolerance has a wide margin either way.
STEP_GROWTH = 1e-5
STEP_X = 1e-6
RTOL = 1e-6


def _cells(op, u):
    """Per-cell arguments of the kernels, as the operator passes them."""
    x = op.positions(u)
    grid = op.grid
    for cell in range(grid.n_cells):
        xe = np.ascontiguousarray(x[grid.connectivity[cell]])
        yield (
            cell,
            xe,
            {
                "cell_data": kernels.cell_view(op.kernel_data, cell),
                "growth": (op.growth_r[cell], op.growth_t[cell]),
            },
        )


def _gradient(xe, c, growth):
    grad = np.empty(8)
    hess = np.empty((8, 8))
    energy = kernels.cell_energy(xe, c["cell_data"], *growth, True, False, grad, hess)
    return energy, grad


def _stress(xe, c, growth):
    """sigma_rr, sigma_tt of one cell from kernels.centre_stress (as cell_stress gives them)."""
    out = np.empty(7)
    kernels.centre_stress(xe, c["cell_data"], *growth, out)
    return out[4:6]


def _stress_derivatives(xe, c, want_dx=True):
    d_dx = np.full((2, 8), -7.0)
    d_dgrowth = np.empty((2, 2))
    sigma = growth_derivatives.cell_centre_stress_derivatives(
        xe, c["cell_data"], *c["growth"], d_dx, d_dgrowth, want_dx
    )
    return np.array(sigma), d_dx, d_dgrowth


def _relative_error(approx, exact):
    return np.linalg.norm(approx - exact) / np.linalg.norm(exact)


@pytest.mark.parametrize(("kind", "quadrature"), KIND_RULES)
def test_gradient_growth_derivative_matches_finite_differences(kind, quadrature, rng):
    op, u = random_state(kind, rng, quadrature=quadrature)
    for _, xe, c in _cells(op, u):
        mixed = np.empty((8, 2))
        energy = growth_derivatives.cell_gradient_growth_derivative(
            xe, c["cell_data"], *c["growth"], mixed
        )
        assert energy == pytest.approx(_gradient(xe, c, c["growth"])[0], rel=1e-13)
        for k in range(2):
            h = STEP_GROWTH * c["growth"][k]
            plus, minus = list(c["growth"]), list(c["growth"])
            plus[k] += h
            minus[k] -= h
            fd = (_gradient(xe, c, plus)[1] - _gradient(xe, c, minus)[1]) / (2 * h)
            assert _relative_error(fd, mixed[:, k]) <= RTOL


@pytest.mark.parametrize("kind", ["rectangle", "curved", "axisymmetric"])
def test_stress_derivatives_match_finite_differences(kind, rng):
    op, u = random_state(kind, rng)
    for _, xe, c in _cells(op, u):
        sigma, d_dx, d_dgrowth = _stress_derivatives(xe, c)
        np.testing.assert_allclose(sigma, _stress(xe, c, c["growth"]), rtol=1e-12)
        fd_x = np.empty((2, 8))
        for r in range(8):
            step = np.zeros((4, 2))
            step.reshape(-1)[r] = STEP_X
            fd_x[:, r] = (
                _stress(xe + step, c, c["growth"]) - _stress(xe - step, c, c["growth"])
            ) / (2 * STEP_X)
        for row in range(2):
            assert _relative_error(fd_x[row], d_dx[row]) <= RTOL
        for k in range(2):
            h = STEP_GROWTH * c["growth"][k]
            plus, minus = list(c["growth"]), list(c["growth"])
            plus[k] += h
            minus[k] -= h
            fd_g = (_stress(xe, c, plus) - _stress(xe, c, minus)) / (2 * h)
            assert _relative_error(fd_g, d_dgrowth[:, k]) <= RTOL


@pytest.mark.parametrize("kind", ["rectangle", "curved", "axisymmetric"])
def test_stress_without_x_derivatives_is_the_same(kind, rng):
    """want_dx=False (the local growth iterations) gives the same stresses and d/dG to the
    last bit and leaves d_dx alone."""
    op, u = random_state(kind, rng)
    for _, xe, c in _cells(op, u):
        sigma, _, d_dgrowth = _stress_derivatives(xe, c)
        sigma_g, d_dx_g, d_dg_g = _stress_derivatives(xe, c, want_dx=False)
        np.testing.assert_array_equal(sigma_g, sigma)
        np.testing.assert_array_equal(d_dg_g, d_dgrowth)
        assert np.all(d_dx_g == -7.0)


@pytest.mark.parametrize("kind", ["rectangle", "curved", "axisymmetric"])
def test_centre_stress_equals_operator_stress(kind, rng):
    op, u = random_state(kind, rng)
    stress = op.stress(op.positions(u))
    for cell, xe, c in _cells(op, u):
        sigma, _, _ = _stress_derivatives(xe, c)
        assert sigma[0] == pytest.approx(stress["rr"][cell], rel=1e-12, abs=1e-12)
        assert sigma[1] == pytest.approx(stress["tt"][cell], rel=1e-12, abs=1e-12)


def test_inverted_cell_gives_nan_derivatives(rng):
    op, u = random_state("rectangle", rng, amplitude=0.0)
    _, xe, c = next(_cells(op, u))
    xe = xe.copy()
    xe[2] = xe[0] - 0.05  # fold one corner through the cell
    mixed = np.empty((8, 2))
    energy = growth_derivatives.cell_gradient_growth_derivative(
        xe, c["cell_data"], *c["growth"], mixed
    )
    assert energy == np.inf
    assert np.all(np.isnan(mixed))
