"""Tests of gridfold.theory: the closed-form predictions of eqs 11-12 and A.7-A.17.

Tolerances are stated where used. "eps" is float64 machine epsilon (2.2e-16).
"""

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq, minimize_scalar

from gridfold import theory

EPS = np.finfo(np.float64).eps
GAMMA_G_GRID = np.logspace(-8.0, 4.0, 25)
BETA_GRID = (0.05, 0.5, 1.0, 2.0, 20.0)
GRID = [(float(g), b) for g in GAMMA_G_GRID for b in BETA_GRID]


def coefficient(gamma_g, beta):
    """c of eq 12, computed here directly in linear space (independent of the module)."""
    return 64.0 / 9.0 * beta**2 * gamma_g**3


def positive_real_roots_numpy(c):
    """All positive real roots of Γ^5 - c(Γ² + 2Γ + 1) via the companion matrix (numpy.roots).

    A root counts as real if |Im z| <= 1e-8 |z|: the non-real roots of this quintic have
    |Im z| / |z| >= sin(2π/5 - small) ~ 0.5 at small c and ~ 0.3 at large c, far above 1e-8,
    while round-off in the real root's imaginary part is ~1e-16.
    """
    roots = np.roots([1.0, 0.0, 0.0, -c, -2.0 * c, -c])
    real = roots[np.abs(roots.imag) <= 1e-8 * np.abs(roots)].real
    return np.sort(real[real > 0.0])


def root_brentq(c):
    """The positive root by bracketing (f(0) = -c < 0, expand hi until f(hi) > 0)."""

    def f(x):
        return x**5 - c * (x * x + 2.0 * x + 1.0)

    hi = 1.0
    while f(hi) <= 0.0:
        hi *= 2.0
    return brentq(f, 0.0, hi, xtol=1e-300, rtol=4.0 * EPS, maxiter=500)


# --------------------------------------------------------------------------------------
# the root of eq 12 / A.15
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize(("gamma_g", "beta"), GRID)
def test_root_satisfies_quintic_to_relative_1e12(gamma_g, beta):
    gamma = float(theory.growth_operator_ratio(gamma_g, beta))
    c = coefficient(gamma_g, beta)
    # At the root both terms are equal, so |f| / Γ^5 is the relative residual. Γ is found to a
    # few ulp in log Γ, and f's two terms scale like Γ^5 and Γ^2..Γ^0, so the residual is
    # <= ~5 * (relative error of Γ) + evaluation round-off ~ 1e-14; 1e-12 leaves 100x margin.
    residual = abs(gamma**5 - c * (gamma**2 + 2.0 * gamma + 1.0)) / gamma**5
    assert residual <= 1e-12


@pytest.mark.parametrize(("gamma_g", "beta"), GRID)
def test_root_is_the_largest_positive_real_root_of_numpy_roots(gamma_g, beta):
    c = coefficient(gamma_g, beta)
    positive = positive_real_roots_numpy(c)
    # The uniqueness proof in theory.quintic_positive_root predicts exactly one.
    assert positive.size == 1
    gamma = theory.growth_operator_ratio(gamma_g, beta)
    # numpy.roots (balanced companion-matrix eigenvalues) resolves this simple, well separated
    # root to ~1e-15 relative on this grid (measured worst 4e-15); 1e-11 allows for LAPACK
    # differences while still catching any wrong branch or unconverged iteration.
    np.testing.assert_allclose(gamma, positive[-1], rtol=1e-11, atol=0.0)


@pytest.mark.parametrize(("gamma_g", "beta"), GRID[::7])
def test_root_matches_independent_bracketed_solve(gamma_g, beta):
    # brentq with rtol = 4 eps: two independent methods agree to ~1e-15; 1e-13 is the bound.
    expected = root_brentq(coefficient(gamma_g, beta))
    np.testing.assert_allclose(theory.growth_operator_ratio(gamma_g, beta), expected, rtol=1e-13)


@pytest.mark.parametrize("c", [1e-30, 1e-6, 0.3, 1.0, 7.0, 1e6, 1e30])
def test_quintic_positive_root_of_coefficient(c):
    gamma = float(theory.quintic_positive_root(c))
    # Γ^5 = c(Γ+1)² >= c and Γ³ = c(1 + 1/Γ)² >= c: lower bounds from the equation itself.
    assert gamma >= max(c ** (1.0 / 5.0), c ** (1.0 / 3.0)) * (1.0 - 4.0 * EPS)
    np.testing.assert_allclose(gamma, root_brentq(c), rtol=1e-13)


@pytest.mark.parametrize("c", [0.0, -1e-12, -1.0, -1e6])
def test_no_positive_root_gives_nan_not_a_number(c):
    # For c <= 0, Γ^5 - c(Γ+1)² > 0 for all Γ > 0; numpy.roots agrees there is none.
    assert positive_real_roots_numpy(c).size == 0
    assert math.isnan(theory.quintic_positive_root(c))


def test_quintic_positive_root_is_vectorised_with_mixed_signs():
    out = theory.quintic_positive_root(np.array([[1.0, 0.0], [-2.0, 1e3]]))
    assert out.shape == (2, 2)
    assert np.isnan(out[0, 1]) and np.isnan(out[1, 0])
    np.testing.assert_allclose(out[[0, 1], [0, 1]], [root_brentq(1.0), root_brentq(1e3)], 1e-13)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, "x", 1 + 2j])
def test_quintic_positive_root_rejects_invalid_coefficient(bad):
    with pytest.raises(ValueError, match=r"\bc\b"):
        theory.quintic_positive_root(bad)


@pytest.mark.parametrize(("gamma_g", "beta"), [(1e-300, 1e-3), (1e-100, 1.0), (1e200, 1e100)])
def test_root_extreme_parameters_do_not_overflow_or_underflow(gamma_g, beta):
    # c = (64/9) β² Γ_G³ under/overflows here, but the log-space solve must not. Compare with
    # the leading asymptotics Γ ~ c^{1/5} (c -> 0) and Γ ~ c^{1/3} (c -> inf), evaluated in
    # logs. Relative corrections are ~(2/5)Γ and ~2/(3Γ), i.e. < 1e-20 here, so the only
    # error is the ~|log c| * eps round-off of log c: rtol 1e-12.
    log_c = math.log(64.0 / 9.0) + 2.0 * math.log(beta) + 3.0 * math.log(gamma_g)
    expected_log = log_c / 5.0 if log_c < 0.0 else log_c / 3.0
    gamma = float(theory.growth_operator_ratio(gamma_g, beta))
    assert 0.0 < gamma < np.inf
    np.testing.assert_allclose(math.log(gamma), expected_log, rtol=1e-12)
    assert np.isfinite(theory.wavelength_over_thickness(gamma_g, beta))


@settings(max_examples=200, deadline=None)
@given(
    log_gamma_g=st.floats(min_value=-12.0, max_value=8.0),
    log_beta=st.floats(min_value=-3.0, max_value=3.0),
)
def test_root_property_residual_and_uniqueness(log_gamma_g, log_beta):
    gamma_g, beta = 10.0**log_gamma_g, 10.0**log_beta
    gamma = float(theory.growth_operator_ratio(gamma_g, beta))
    c = coefficient(gamma_g, beta)
    # Same 1e-12 residual bound as above (reason given there).
    assert abs(gamma**5 - c * (gamma + 1.0) ** 2) <= 1e-12 * gamma**5
    # g(Γ) = Γ^5/(Γ+1)² is increasing, so f < 0 just below the root and > 0 just above.
    lo, hi = gamma * (1.0 - 1e-9), gamma * (1.0 + 1e-9)
    assert lo**5 < c * (lo + 1.0) ** 2
    assert hi**5 > c * (hi + 1.0) ** 2


# --------------------------------------------------------------------------------------
# wavelength, critical stress (eq 11 / A.17, A.16)
# --------------------------------------------------------------------------------------
def test_wavelength_reference_value_beta1_gamma_g_2p5e3_numpy_roots():
    gamma_g, beta = 2.5e-3, 1.0
    (gamma,) = positive_real_roots_numpy(coefficient(gamma_g, beta))
    expected = 2.0 * np.pi * (beta * (gamma + 1.0) / (3.0 * gamma)) ** (1.0 / 3.0)
    # λ/h ∝ ((Γ+1)/Γ)^{1/3} has condition number < 1/3 in Γ, and numpy's Γ is good to ~1e-15:
    # rtol 1e-12 is a safe bound.
    got = theory.wavelength_over_thickness(gamma_g, beta)
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    # Regression anchor (value printed by `python -m gridfold.theory`), 9 significant digits.
    np.testing.assert_allclose(got, 12.7724044, rtol=1e-8)


@pytest.mark.parametrize("beta", [0.5, 1.0, 2.0])
def test_wavelength_decreases_with_gamma_g_figure_4a(beta):
    gamma_g = np.logspace(-6.0, 3.0, 200)
    lam = theory.wavelength_over_thickness(gamma_g, beta)
    # Strictly decreasing: the smallest relative step here is ~ Δlog Γ_G / (3Γ + 5) ~ 1e-5,
    # far above round-off, so a strict inequality is a meaningful test.
    assert np.all(np.diff(lam) < 0.0)
    # And bounded below by the elastic limit A.9, approached from above.
    assert np.all(lam > theory.elastic_wavelength_over_thickness(beta))


def test_wavelength_increases_with_beta_figure_4a_curve_order():
    gamma_g = np.logspace(-6.0, 3.0, 50)
    lam = theory.wavelength_over_thickness(gamma_g[:, None], np.array([0.5, 1.0, 2.0]))
    # d log(λ³)/d log β = 1 - 2/(3Γ+5) >= 3/5 > 0: curves are ordered at every Γ_G.
    assert np.all(np.diff(lam, axis=1) > 0.0)


@pytest.mark.parametrize("beta", [0.5, 1.0, 2.0])
@pytest.mark.parametrize("gamma_g", [1e-6, 2.5e-3, 0.5, 1e3])
def test_wavelength_log_slope_equals_minus_one_over_3gamma_plus_5(gamma_g, beta):
    # Implicit differentiation of eq 12 and eq 11: d log λ / d log Γ_G = -1/(3Γ + 5).
    # Central difference with step d = 1e-4 in log Γ_G: truncation ~ d² |third derivative| ~
    # 1e-8 * O(1), round-off ~ eps / d ~ 2e-12. Tolerance 1e-6 absolute on a slope in (-0.2, 0).
    d = 1e-4
    hi = theory.wavelength_over_thickness(gamma_g * math.exp(d), beta)
    lo = theory.wavelength_over_thickness(gamma_g * math.exp(-d), beta)
    slope = (math.log(hi) - math.log(lo)) / (2.0 * d)
    gamma = theory.growth_operator_ratio(gamma_g, beta)
    assert slope == pytest.approx(-1.0 / (3.0 * gamma + 5.0), abs=1e-6)


@pytest.mark.parametrize("beta", [0.5, 1.0, 2.0])
@pytest.mark.parametrize("gamma_g", [1e1, 1e2, 1e3, 1e4, 1e6])
def test_large_gamma_g_tends_to_elastic_wavelength_a9(gamma_g, beta):
    # λ/h / A.9 = (1 + x)^{1/3} with x = 1/Γ, and (1+x)^{1/3} - 1 lies in [x/3 - x²/9, x/3].
    # From eq 12, Γ³ = c(1 + 1/Γ)² gives c^{1/3} <= Γ <= c^{1/3} + 2/3, so with c of the
    # parameters alone the excess lies in [x_lo/3 - x_lo²/9, 1/(3 c^{1/3})],
    # x_lo = 1/(c^{1/3} + 2/3): an O(1/Γ_G) bracket whose width is O(1/Γ_G²).
    ratio = theory.wavelength_over_thickness(gamma_g, beta) / (
        2.0 * np.pi * (beta / 3.0) ** (1.0 / 3.0)
    )
    excess = ratio - 1.0
    c13 = coefficient(gamma_g, beta) ** (1.0 / 3.0)
    x_lo = 1.0 / (c13 + 2.0 / 3.0)
    slack = 8.0 * EPS  # round-off of the ratio of two O(1) numbers
    assert x_lo / 3.0 - x_lo**2 / 9.0 - slack <= excess <= 1.0 / (3.0 * c13) + slack


def test_gamma_g_to_infinity_equals_a9_at_large_value():
    beta = np.array([0.5, 1.0, 2.0])
    got = theory.wavelength_over_thickness(1e12, beta)
    # Excess <= 1/(3 c^{1/3}) ~ 2e-13 (see previous test) plus round-off.
    np.testing.assert_allclose(got, 2.0 * np.pi * (beta / 3.0) ** (1.0 / 3.0), rtol=1e-12)
    np.testing.assert_allclose(got, theory.elastic_wavelength_over_thickness(beta), rtol=1e-12)


@pytest.mark.parametrize(("gamma_g", "beta"), GRID[::3])
def test_critical_stress_a16_consistent_with_closure_and_a12(gamma_g, beta):
    sigma = theory.critical_stress_over_mu(gamma_g, beta)
    gamma = theory.growth_operator_ratio(gamma_g, beta)
    s = beta * (gamma + 1.0) / (3.0 * gamma)
    # A.16 as printed, evaluated literally (a few roundings: rtol 1e-13).
    np.testing.assert_allclose(sigma, (3.0 * gamma / (beta * (gamma + 1.0))) * s ** (1 / 3), 1e-13)
    # The closure σ_P = 4 μ G0 / R behind A.14: σ/μ = 4 Γ_G / Γ at the root. Both sides carry
    # the ~1e-15 root error: rtol 1e-12.
    np.testing.assert_allclose(sigma, 4.0 * gamma_g / gamma, rtol=1e-12)
    # A.12 with R/R_f = Γ and μ_f = μ/β.
    np.testing.assert_allclose(sigma, theory.maxwell_critical_stress(gamma, 1.0, 1.0 / beta), 1e-13)


# --------------------------------------------------------------------------------------
# elastic limits (A.7 - A.9) and Maxwell forms (A.12 - A.13)
# --------------------------------------------------------------------------------------
def minimise_plate_stress(mu, mu_f):
    """Numerical minimum of A.7 over hγ (bounded Brent on a bracket around the analytic x*)."""
    x_star = (3.0 * mu_f / mu) ** (1.0 / 3.0)
    res = minimize_scalar(
        lambda x: float(theory.plate_critical_stress(x, mu, mu_f)),
        bounds=(x_star / 10.0, x_star * 10.0),
        method="bounded",
        options={"xatol": 1e-12 * x_star},
    )
    assert res.success
    return res.x, res.fun


@pytest.mark.parametrize(("mu", "mu_f"), [(1.0, 1.0), (2.0, 1.0), (1.0, 4.0), (30.0, 0.7)])
def test_elastic_critical_stress_is_minimum_of_a7(mu, mu_f):
    x_min, sigma_min = minimise_plate_stress(mu, mu_f)
    # The minimum value is quadratic in the location error (~sqrt(eps) for a flat minimum),
    # so the value is good to ~eps: rtol 1e-10. The location only to ~sqrt(eps): rtol 1e-6.
    np.testing.assert_allclose(theory.elastic_critical_stress(mu, mu_f), sigma_min, rtol=1e-10)
    np.testing.assert_allclose(theory.elastic_critical_wavenumber(mu / mu_f), x_min, rtol=1e-6)
    # A.9: λ/h = 2π / (hγ)* (location-limited: rtol 1e-6).
    np.testing.assert_allclose(
        theory.elastic_wavelength_over_thickness(mu / mu_f), 2.0 * np.pi / x_min, rtol=1e-6
    )
    # The closed form 3^{2/3} μ^{1/3} μ_f^{2/3} (a few roundings: rtol 1e-14).
    np.testing.assert_allclose(
        theory.elastic_critical_stress(mu, mu_f), np.cbrt(9.0 * mu * mu_f**2), rtol=1e-14
    )


@pytest.mark.parametrize(("mu", "mu_f"), [(2.0, 1.0), (1.0, 4.0), (30.0, 0.7)])
def test_printed_a8_is_not_the_minimum_of_a7_unless_beta_is_one(mu, mu_f):
    printed_a8 = 3.0 * mu * (mu / (3.0 * mu_f)) ** (1.0 / 3.0)
    correct = theory.elastic_critical_stress(mu, mu_f)
    # Documented discrepancy: printed A.8 = β × (true minimum). rtol 1e-14 (roundings only).
    np.testing.assert_allclose(printed_a8 / correct, mu / mu_f, rtol=1e-14)
    # For β < 1 the printed value is below the minimum of A.7, i.e. not attainable by any mode.
    _, sigma_min = minimise_plate_stress(mu, mu_f)
    assert not math.isclose(printed_a8, sigma_min, rel_tol=1e-3)


def test_printed_a8_agrees_at_beta_one():
    # rtol 1e-14: identical up to rounding when μ = μ_f.
    np.testing.assert_allclose(
        theory.elastic_critical_stress(1.7, 1.7), 3.0 * 1.7 / 3 ** (1 / 3), rtol=1e-14
    )


@pytest.mark.parametrize("beta", [0.3, 1.0, 5.0])
def test_maxwell_forms_at_infinite_rate_ratio_are_the_elastic_forms(beta):
    mu, mu_f = beta * 2.0, 2.0
    # ρ = 1 exactly at R/R_f = inf: identical formulas up to rounding (rtol 1e-15).
    np.testing.assert_allclose(
        theory.maxwell_critical_stress(np.inf, mu, mu_f),
        theory.elastic_critical_stress(mu, mu_f),
        rtol=1e-15,
    )
    np.testing.assert_allclose(
        theory.maxwell_wavelength_over_thickness(np.inf, beta),
        theory.elastic_wavelength_over_thickness(beta),
        rtol=1e-15,
    )


@pytest.mark.parametrize("rate_ratio", [1e1, 1e3, 1e5, 1e8])
@pytest.mark.parametrize("beta", [0.3, 1.0, 5.0])
def test_maxwell_forms_converge_to_elastic_at_the_asymptotic_rate(rate_ratio, beta):
    mu, mu_f = beta * 2.0, 2.0
    x = 1.0 / rate_ratio
    slack = 8.0 * EPS
    # σ_M / σ_E = ρ^{2/3}, ρ = 1/(1 + x); 1 - ρ^{2/3} lies in [(2/3)(1 - ρ), 1 - ρ] because
    # ρ <= ρ^{2/3} <= 1 - (2/3)(1 - ρ) on (0, 1] (concavity of t^{2/3}).
    deficit = 1.0 - theory.maxwell_critical_stress(rate_ratio, mu, mu_f) / (
        theory.elastic_critical_stress(mu, mu_f)
    )
    one_minus_rho = x / (1.0 + x)
    assert (2.0 / 3.0) * one_minus_rho - slack <= deficit <= one_minus_rho + slack
    # λ_M / λ_E = (1 + x)^{1/3}; excess in [x/3 - x²/9, x/3].
    excess = (
        theory.maxwell_wavelength_over_thickness(rate_ratio, beta)
        / (theory.elastic_wavelength_over_thickness(beta))
        - 1.0
    )
    assert x / 3.0 - x**2 / 9.0 - slack <= excess <= x / 3.0 + slack


@pytest.mark.parametrize("rate_ratio", [0.01, 0.5, 1.0, 20.0])
@pytest.mark.parametrize(("mu", "mu_f"), [(1.0, 1.0), (3.0, 0.5)])
def test_printed_a12_equals_minimum_of_a7_with_relaxed_foundation(rate_ratio, mu, mu_f):
    rho = rate_ratio / (rate_ratio + 1.0)
    _, sigma_min = minimise_plate_stress(mu, mu_f * rho)
    got = theory.maxwell_critical_stress(rate_ratio, mu, mu_f)
    # Same numerical-minimum tolerance as for A.8 (rtol 1e-10).
    np.testing.assert_allclose(got, sigma_min, rtol=1e-10)
    # The printed A.12, evaluated literally.
    printed = 3.0 * mu_f * rho * (mu * (rate_ratio + 1.0) / (3.0 * mu_f * rate_ratio)) ** (1 / 3)
    np.testing.assert_allclose(got, printed, rtol=1e-14)


@pytest.mark.parametrize(("gamma_g", "beta"), GRID[1::4])
def test_maxwell_wavelength_a13_at_gamma_is_eq_11(gamma_g, beta):
    gamma = theory.growth_operator_ratio(gamma_g, beta)
    np.testing.assert_allclose(
        theory.maxwell_wavelength_over_thickness(gamma, beta),
        theory.wavelength_over_thickness(gamma_g, beta),
        rtol=1e-13,  # two algebraically identical forms, different roundings
    )


# --------------------------------------------------------------------------------------
# vectorisation
# --------------------------------------------------------------------------------------
VECTOR_FUNCS = [
    theory.growth_operator_ratio,
    theory.wavelength_over_thickness,
    theory.critical_stress_over_mu,
    theory.folding_predicted,
    theory.quintic_coefficient,
    theory.maxwell_wavelength_over_thickness,
]


@pytest.mark.parametrize("func", VECTOR_FUNCS, ids=lambda f: f.__name__)
def test_broadcasting_and_elementwise_agreement(func):
    first = np.array([[1e-5], [2.5e-3], [0.4]])  # (3, 1)
    second = np.array([0.5, 1.0, 2.0, 7.0])  # (4,)
    out = np.asarray(func(first, second))
    assert out.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            scalar = func(float(first[i, 0]), float(second[j]))
            assert np.ndim(scalar) == 0
            # The vectorised Newton loop may take one more (converged) step for some elements
            # than a scalar call: agreement to a few ulp, rtol 1e-14.
            np.testing.assert_allclose(out[i, j], scalar, rtol=1e-14)


@pytest.mark.parametrize("func", VECTOR_FUNCS, ids=lambda f: f.__name__)
def test_same_shape_out_and_list_input(func):
    g = np.full((2, 3, 2), 1e-3)
    assert np.asarray(func(g, 1.0)).shape == (2, 3, 2)
    assert np.asarray(func([1e-3, 1e-2], [1.0, 2.0])).shape == (2,)
    assert np.asarray(func(np.empty((0, 3)), 1.0)).shape == (0, 3)


def test_scalar_input_returns_numpy_scalar():
    out = theory.growth_operator_ratio(2.5e-3, 1.0)
    assert isinstance(out, np.floating)
    assert isinstance(theory.folding_predicted(2.5e-3, 1.0), np.bool_)


def test_folding_predicted_everywhere_on_grid():
    # Proved: a unique positive root exists for all Γ_G, β > 0; the flag must say so.
    g, b = np.meshgrid(GAMMA_G_GRID, BETA_GRID)
    assert np.all(theory.folding_predicted(g, b))
    assert np.all(np.isfinite(theory.growth_operator_ratio(g, b)))


# --------------------------------------------------------------------------------------
# invalid input
# --------------------------------------------------------------------------------------
BAD_POSITIVE = [0.0, -1.0, -1e-300, np.nan, np.inf, "abc", 1 + 1j, [1.0, 0.0], [[1.0, np.nan]]]

TWO_ARG = [
    theory.growth_operator_ratio,
    theory.wavelength_over_thickness,
    theory.critical_stress_over_mu,
    theory.folding_predicted,
    theory.quintic_coefficient,
    theory.predict,
]


@pytest.mark.parametrize("bad", BAD_POSITIVE, ids=repr)
@pytest.mark.parametrize("func", TWO_ARG, ids=lambda f: f.__name__)
@pytest.mark.parametrize("position", ["gamma_g", "beta"])
def test_bad_gamma_g_or_beta_raises_value_error_naming_argument(func, position, bad):
    args = {"gamma_g": 2.5e-3, "beta": 1.0}
    args[position] = bad
    with pytest.raises(ValueError, match=position):
        func(args["gamma_g"], args["beta"])


@pytest.mark.parametrize("bad", [0.0, -2.0, np.nan, np.inf])
def test_error_message_states_allowed_range(bad):
    with pytest.raises(ValueError, match=r"0 < gamma_g < inf"):
        theory.growth_operator_ratio(bad, 1.0)


@pytest.mark.parametrize(
    ("func", "args", "index", "name"),
    [
        (theory.plate_critical_stress, (1.0, 1.0, 1.0), 0, "h_gamma"),
        (theory.plate_critical_stress, (1.0, 1.0, 1.0), 1, "mu"),
        (theory.plate_critical_stress, (1.0, 1.0, 1.0), 2, "mu_f"),
        (theory.elastic_critical_stress, (1.0, 1.0), 0, "mu"),
        (theory.elastic_critical_stress, (1.0, 1.0), 1, "mu_f"),
        (theory.elastic_wavelength_over_thickness, (1.0,), 0, "beta"),
        (theory.elastic_critical_wavenumber, (1.0,), 0, "beta"),
        (theory.maxwell_critical_stress, (1.0, 1.0, 1.0), 0, "rate_ratio"),
        (theory.maxwell_critical_stress, (1.0, 1.0, 1.0), 1, "mu"),
        (theory.maxwell_critical_stress, (1.0, 1.0, 1.0), 2, "mu_f"),
        (theory.maxwell_wavelength_over_thickness, (1.0, 1.0), 0, "rate_ratio"),
        (theory.maxwell_wavelength_over_thickness, (1.0, 1.0), 1, "beta"),
    ],
)
@pytest.mark.parametrize("bad", [0.0, -3.0, np.nan, "abc"], ids=repr)
def test_other_functions_reject_bad_arguments(func, args, index, name, bad):
    args = list(args)
    args[index] = bad
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        func(*args)


def test_rate_ratio_allows_inf_but_moduli_do_not():
    assert np.isfinite(theory.maxwell_critical_stress(np.inf, 1.0, 1.0))
    with pytest.raises(ValueError, match="mu_f"):
        theory.maxwell_critical_stress(np.inf, 1.0, np.inf)


# --------------------------------------------------------------------------------------
# JSON-friendly prediction
# --------------------------------------------------------------------------------------
def test_predict_returns_json_safe_dict_matching_functions():
    p = theory.predict(2.5e-3, 1.0)
    assert set(p) == {
        "gamma_g",
        "beta",
        "gamma",
        "wavelength_over_thickness",
        "critical_stress_over_mu",
        "folds",
    }
    assert p["folds"] is True
    assert all(type(p[k]) is float for k in p if k != "folds")
    json.dumps(p, allow_nan=False)  # raises if any NaN/inf slipped through
    assert p["gamma"] == float(theory.growth_operator_ratio(2.5e-3, 1.0))
    assert p["wavelength_over_thickness"] == float(theory.wavelength_over_thickness(2.5e-3, 1.0))
    assert p["critical_stress_over_mu"] == float(theory.critical_stress_over_mu(2.5e-3, 1.0))


def test_prediction_without_root_serialises_none():
    pred = theory.TheoryPrediction(
        gamma_g=1.0,
        beta=1.0,
        gamma=float(theory.quintic_positive_root(0.0)),  # NaN: no positive root
        wavelength_over_thickness=math.nan,
        critical_stress_over_mu=math.nan,
        folds=False,
    )
    d = pred.to_dict()
    assert d["gamma"] is None
    assert d["wavelength_over_thickness"] is None
    assert d["critical_stress_over_mu"] is None
    assert d["folds"] is False
    assert json.loads(json.dumps(d, allow_nan=False))["gamma"] is None


def test_theory_prediction_is_frozen_and_scalar_only():
    pred = theory.TheoryPrediction.compute(0.1, 2.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        pred.gamma = 1.0
    with pytest.raises(ValueError, match="scalar"):
        theory.predict([0.1, 0.2], 1.0)
