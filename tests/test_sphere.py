"""The grown sphere: the 1D boundary-value reference and the axisymmetric operator against it."""

import numpy as np
import pytest

from gridfold.verification.sphere import (
    SphereProblem,
    convergence_table,
    principal_stresses,
    solve_sphere,
)

PROBLEM = SphereProblem(inner_radius=0.5, shell_thickness=0.2, growth_tangential=1.1)
RESOLUTIONS = (2, 4, 8)


# the reference itself ----------------------------------------------------------------------
def test_no_growth_is_the_reference_state():
    """G_t = G_r = 1: r(R) = R and no stress (shooting converges to the identity, 1e-10)."""
    solution = solve_sphere(SphereProblem(growth_tangential=1.0))
    big_r = np.linspace(0.5, 1.0, 51)
    np.testing.assert_allclose(solution.radius(big_r), big_r, atol=1e-10)
    for stress in solution.stress(big_r):
        assert np.abs(stress).max() < 1e-8


@pytest.mark.parametrize("inner_radius", [0.0, 0.5])
@pytest.mark.parametrize("growth", [0.9, 1.1])
def test_boundary_interface_and_equilibrium(inner_radius, growth):
    """sigma_rr = 0 on the free surfaces, r and sigma_rr continuous across the interface while
    sigma_tt jumps, and d sigma_rr/dR = -2 r' (sigma_rr - sigma_tt)/r between (central
    differences of the dense output with step 1e-5: error ~1e-9 relative to max |sigma|; the
    ODE tolerance 1e-12 and kappa = 100 leave ~1e-10)."""
    problem = SphereProblem(inner_radius=inner_radius, growth_tangential=growth)
    solution = solve_sphere(problem)
    scale = np.abs(solution.stress(np.linspace(inner_radius, 1, 101))[1]).max()
    s_rr_out = solution.stress(1.0)[0]
    assert abs(s_rr_out[0]) < 1e-9 * scale
    if inner_radius > 0:
        assert abs(solution.stress(inner_radius)[0][0]) < 1e-9 * scale
    below, above = problem.interface - 1e-12, problem.interface + 1e-12
    assert solution.radius(below)[0] == pytest.approx(solution.radius(above)[0], abs=1e-10)
    s_below, s_above = solution.stress(below), solution.stress(above)
    assert s_below[0][0] == pytest.approx(s_above[0][0], abs=1e-8 * scale)
    assert abs(s_below[1][0] - s_above[1][0]) > 0.1 * scale
    eps = 1e-5
    big_r = np.concatenate([np.linspace(0.55, 0.78, 7), np.linspace(0.82, 0.98, 5)])
    big_r = big_r[big_r > inner_radius + 2 * eps]
    ds = (solution.stress(big_r + eps)[0] - solution.stress(big_r - eps)[0]) / (2 * eps)
    dr = (solution.radius(big_r + eps) - solution.radius(big_r - eps)) / (2 * eps)
    s_rr, s_tt = solution.stress(big_r)
    np.testing.assert_allclose(
        ds, -2 * dr * (s_rr - s_tt) / solution.radius(big_r), atol=1e-7 * scale
    )


def test_solid_core_is_homogeneous():
    """Without a cavity the core deforms homogeneously (x = lambda X): sigma_rr = sigma_tt
    uniform in R < 1 - h (the Lamé solution regular at the centre), to 1e-8."""
    solution = solve_sphere(SphereProblem(inner_radius=0.0))
    big_r = np.linspace(0.0, 0.79, 40)
    s_rr, s_tt = solution.stress(big_r)
    np.testing.assert_allclose(s_rr, s_rr[0], atol=1e-8)
    np.testing.assert_allclose(s_tt, s_rr[0], atol=1e-8)
    assert s_rr[0] > 0  # the grown shell pulls the core outward
    l1, l2 = solution.stretches(big_r)
    np.testing.assert_allclose(l1, l2, atol=1e-9)
    assert principal_stresses(l1[0], l2[0], 1.0, 100.0)[0] == pytest.approx(s_rr[0])


# the operator against the reference ---------------------------------------------------------
@pytest.fixture(scope="module")
def table():
    return convergence_table(PROBLEM, RESOLUTIONS)


@pytest.fixture(scope="module")
def interpolation_constants():
    """max |f''| / (8 max |f|) of u and of the stresses from the BVP (one-sided around the
    interface, where f'' is not defined): the Q1 interpolation error of f is about this
    times h^2 (relative)."""
    solution = solve_sphere(PROBLEM)
    big_r = np.linspace(PROBLEM.inner_radius, 1.0, 20001)
    smooth = np.abs(big_r - PROBLEM.interface) > 2e-3

    def constant(values, scale):
        second = np.gradient(np.gradient(values, big_r), big_r)
        return np.abs(second[smooth]).max() / (8 * scale)

    u = solution.displacement(big_r)
    s_rr, s_tt = solution.stress(big_r)
    s_scale = max(np.abs(s_rr).max(), np.abs(s_tt).max())
    return {
        "u": constant(u, np.abs(u).max()),
        "stress": max(constant(s_rr, s_scale), constant(s_tt, s_scale)),
    }


@pytest.mark.parametrize("level", range(len(RESOLUTIONS)))
@pytest.mark.parametrize(
    "key, kind",
    [
        ("rms_u", "u"),
        ("u_far", "u"),
        ("rms_rr", "stress"),
        ("rms_tt", "stress"),
        ("rms_phi", "stress"),
        ("rr_far", "stress"),
        ("tt_far", "stress"),
        ("phi_far", "stress"),
    ],
)
def test_agreement_within_interpolation_bound(table, interpolation_constants, level, key, kind):
    """G_t = 1.1 in the shell, kappa/mu = 100: displacement (nodes) and sigma_rr, sigma_tt,
    sigma_phiphi (cell centres) within twice the Q1 interpolation error (h^2/8) max|f''|,
    relative to max|f| (about 2 h^2 for u and 2.3 h^2 for the stresses; observed at most 0.3
    and 1.1 h^2), everywhere in rms and pointwise outside the axis layer (polar angle in
    [0.3, pi - 0.3])."""
    rows, _ = table
    row = rows[level]
    assert row[key] <= 2 * interpolation_constants[kind] * row["h"] ** 2


@pytest.mark.parametrize(
    "key, minimum",
    [
        ("rms_u", 1.8),  # observed 2.04
        ("u_far", 1.8),  # 1.93
        ("rr_far", 1.6),  # 2.00
        ("tt_far", 1.6),  # 1.88
        ("phi_far", 1.6),  # 1.91
        ("rms_rr", 1.8),  # 2.02
        ("rms_tt", 1.8),  # 2.04
        ("rms_phi", 1.8),  # 2.04
        ("u", 1.4),  # 1.69: the max over all nodes is on the axis
        ("rr_axis", 0.9),  # 1.08: first order on the cells touching the axis
        ("tt_axis", 0.9),  # 1.11
        ("phi_axis", 0.9),  # 1.07
    ],
)
def test_observed_order(table, key, minimum):
    """Least-squares order over cells_per_thickness 2, 4, 8 (h = 0.1, 0.05, 0.025): second
    order for displacement and for stress away from the axis and in rms, first order for
    the stress on the axis cells."""
    _, orders = table
    assert orders[key] >= minimum


@pytest.mark.parametrize("level", range(len(RESOLUTIONS)))
@pytest.mark.parametrize("key", ["rr_axis", "tt_axis", "phi_axis"])
def test_axis_cell_stress_converges(table, key, level):
    """On the two cell columns touching the axis the stress error falls under refinement:
    below 0.2 h (relative to max|sigma|; observed 0.14 h - 0.17 h) and at least by a factor
    0.6 per halving of h (observed 0.46-0.48). With J0 sampled at the cell centre instead
    of the mean dilatation it stayed at 6-13 % (docs/curved-grids.md)."""
    rows, _ = table
    row = rows[level]
    assert row[key] <= 0.2 * row["h"]
    if level > 0:
        assert row[key] <= 0.6 * rows[level - 1][key]


def test_solution_stays_spherical(table):
    """The tangential displacement (zero for the exact solution) is below 3 % of max|u| and
    falls at least linearly (observed 2.2e-3, 5.9e-4, 1.5e-4)."""
    rows, _ = table
    errors = [row["u_t"] for row in rows]
    assert errors[0] < 0.03
    assert errors[-1] < errors[0] * 0.5 ** (len(rows) - 1)
