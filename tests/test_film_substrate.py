"""The exact wrinkling theory of a film on a deep substrate (gridfold.linearized.film_substrate)."""

import numpy as np
import pytest

from gridfold.linearized import film_substrate as fs


def test_biot_root_solves_the_half_space_cubic():
    # eta = lambda^2 solves eta^3 + eta^2 + 3 eta - 1 = 0 (Biot 1965); eps = 0.456
    eta = fs.BIOT_SURFACE_STRETCH**2
    assert eta**3 + eta**2 + 3 * eta - 1 == pytest.approx(0.0, abs=1e-12)
    assert 1 - fs.BIOT_SURFACE_STRETCH == pytest.approx(0.4563, abs=1e-4)


@pytest.mark.parametrize("beta", [1.0, 1.5])
def test_short_waves_are_biot_surface_instability(beta):
    # kh -> inf: the mode lives at the film's free top, a compressed half-space, whatever
    # the substrate; beta = 1 is the homogeneous limit
    assert fs.critical_strain(40.0, beta) == pytest.approx(1 - fs.BIOT_SURFACE_STRETCH, rel=1e-8)


def test_no_interior_minimum_without_a_stiff_film():
    with pytest.raises(ValueError, match="beta must be > 1"):
        fs.wrinkling(1.0)


def test_plate_on_foundation_limit_of_the_dispersion_relation():
    # beta >> 1 and kh << 1: eps(kh) = (kh)^2/12 + 1/(2 beta kh) (Allen 1969) up to O(eps)
    beta = 1e5
    for kh in (0.02, 0.031, 0.05):
        plate = kh**2 / 12 + 1 / (2 * beta * kh)
        assert fs.critical_strain(kh, beta) == pytest.approx(plate, rel=3 * plate)


@pytest.mark.parametrize("beta", [1e3, 1e4, 1e5])
def test_large_beta_limits(beta):
    # the relative corrections are O(eps_c) ~ beta^(-2/3): 1 % at 1e3, 0.05 % at 1e5
    exact = fs.wrinkling(beta)
    wavelength, strain = fs.asymptotic_wrinkling(beta)
    tol = 3 * 0.25 * (3 / beta) ** (2 / 3)
    assert exact.wavelength == pytest.approx(wavelength, rel=tol)
    assert exact.strain == pytest.approx(strain, rel=tol)


def test_the_critical_mode_is_a_minimum_and_a_root():
    w = fs.wrinkling(10.0)
    for factor in (0.9, 1.1):
        assert fs.critical_strain(w.kh * factor, 10.0) > w.strain
    # D changes sign at the critical stretch
    below, above = (fs.determinant(w.stretch * f, w.kh, 10.0) for f in (1 - 1e-6, 1 + 1e-6))
    assert below * above < 0
    assert w.growth == pytest.approx(1 / w.stretch)
    assert np.isclose(w.wavelength, 2 * np.pi / w.kh)
