"""Exact linear wrinkling theory of a compressed film bonded to a deep substrate.

Plane strain, both layers incompressible neo-Hookean (eq 3 with kappa -> inf), film shear
modulus beta mu_s on a half-space of modulus mu_s. The film grows tangentially by G_t (eq 9)
but its bottom is held by the substrate, so at the homogeneous state its elastic stretches
are lambda = 1/G_t along x and 1/lambda = G_t across it: a film of reference thickness h is
h/lambda thick. The substrate is unstressed.

Incremental equations (Biot 1965, *Mechanics of Incremental Deformations*, ch. 1 and 4;
Ogden 1984, *Non-linear Elastic Deformations*, sec. 6.3): an incremental displacement u and
pressure p* about principal stretches (lambda_1, lambda_2) obey, for the neo-Hookean law
(instantaneous moduli A_iiii = A_ijij = mu lambda_i^2, all others zero),

    mu (lambda_1^2 d_11 + lambda_2^2 d_22) u_i = d_i p*,    d_i u_i = 0,

so with the stream function u_1 = d_2 psi, u_2 = -d_1 psi and psi = phi(y) sin kx,

    (lambda_1^2 d_11 + lambda_2^2 d_22) nabla^2 psi = 0,  phi = e^{q y},
    q = +-k, +-eta k,  eta = lambda_1 / lambda_2 = lambda^2 in the film.

The increments of nominal traction on a plane y = const, with the base pressure fixed by the
traction-free film (sigma_22 = 0, so p = mu lambda_2^2), are

    t_1 = mu lambda_2^2 (phi'' + k^2 phi) sin kx,
    t_2 = mu (lambda_2^2 phi'''/k - (2 lambda_2^2 + lambda_1^2) k phi') cos kx.

The substrate (lambda_i = 1, double roots q = k) decays as A e^{ky} + B y e^{ky}; the film
(0 < y < h/lambda) carries four amplitudes. Continuity of phi, phi', t_1, t_2 at the
interface and t_1 = t_2 = 0 on top give a 6 x 6 homogeneous system; its determinant
D(lambda, k) = 0 is the dispersion relation, and the critical state is the largest lambda < 1
(smallest compression) over all k. This is the finite-deformation bilayer of Cao & Hutchinson
(2012, J. Appl. Mech. 79:031019, sec. 2) in its neo-Hookean special case; for beta >> 1 it
reduces to the plate-on-foundation result (Allen 1969; Hutchinson 2013, Phil. Trans. R. Soc.
A 371:20120422, eq 2.3 in plane strain)

    lambda_w / h = 2 pi (beta / 3)^{1/3},    eps_c = (1/4) (3 / beta)^{2/3},

and for short waves (k h -> inf) to Biot's surface instability of a compressed half-space,
the root eta = lambda^2 ~ 0.2956 of eta^3 + eta^2 + 3 eta - 1 = 0, i.e. eps = 1 - lambda ~
0.456 (Biot 1965, ch. 4, sec. 6), whatever beta.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

#: Biot's critical stretch of a compressed neo-Hookean half-space in plane strain.
BIOT_SURFACE_STRETCH = float(np.sqrt(np.real(np.roots([1.0, 1.0, 3.0, -1.0])).max()))


def _traction_rows(phi: np.ndarray, lam1: float, lam2: float, mu: float, k: float):
    """(phi, phi', t_1, t_2) of solutions given by their derivatives phi[n] = phi^(n)."""
    t1 = mu * lam2**2 * (phi[2] + k**2 * phi[0])
    t2 = mu * (lam2**2 * phi[3] / k - (2 * lam2**2 + lam1**2) * k * phi[1])
    return np.array([phi[0], phi[1], t1, t2])


def _film_solutions(k: float, eta: float, y: float, thickness: float) -> np.ndarray:
    """Derivatives 0..3 at y of the film's four solutions (4 derivatives x 4 solutions).

    e^{k(y-t)}, e^{-ky} and the divided differences (e^{eta k(y-t)} - e^{k(y-t)})/(eta - 1),
    (e^{-eta k y} - e^{-k y})/(eta - 1): bounded in the layer, and independent as eta -> 1
    (small strain), where e^{eta k y} and e^{k y} nearly coincide.
    """
    n = np.arange(4)[:, None]
    up = np.exp(np.array([k, eta * k]) * (y - thickness)) * np.array([k, eta * k]) ** n
    down = np.exp(-np.array([k, eta * k]) * y) * (-np.array([k, eta * k])) ** n
    d = eta - 1.0
    if abs(d) < 1e-7:  # the divided differences' limit: d/deta of e^{eta k s}
        s_up, s_down = y - thickness, -y
        ext_up = up[:, 0] * (k * s_up + n[:, 0] * 1.0)
        ext_down = down[:, 0] * (k * s_down + n[:, 0] * 1.0)
    else:
        ext_up = (up[:, 1] - up[:, 0]) / d
        ext_down = (down[:, 1] - down[:, 0]) / d
    return np.column_stack([up[:, 0], down[:, 0], ext_up, ext_down])


def determinant(stretch: float, kh: float, beta: float) -> float:
    """D(lambda, k) of the 6 x 6 interface/top system (units: mu_s = 1, reference h = 1).

    Parameters
    ----------
    stretch : float
        lambda = 1/G_t, the film's elastic stretch along x (< 1 in compression).
    kh : float
        Wavenumber times the film's *reference* thickness h (k is the same in the reference
        and current configurations: the substrate does not stretch along x).
    beta : float
        Film over substrate shear modulus.
    """
    k = float(kh)
    lam1, lam2 = stretch, 1.0 / stretch
    eta = lam1 / lam2
    thickness = 1.0 / stretch  # current film thickness h / lambda
    a = np.zeros((6, 6))
    film_bottom = _traction_rows(_film_solutions(k, eta, 0.0, thickness), lam1, lam2, beta, k)
    film_top = _traction_rows(_film_solutions(k, eta, thickness, thickness), lam1, lam2, beta, k)
    # substrate e^{ky}, y e^{ky} at y = 0: derivatives (1, k, k^2, k^3), (0, 1, 2k, 3k^2)
    substrate = np.array([[1.0, 0.0], [k, 1.0], [k**2, 2 * k], [k**3, 3 * k**2]])
    sub_rows = _traction_rows(substrate, 1.0, 1.0, 1.0, k)
    a[:4, :4] = film_bottom
    a[:4, 4:] = -sub_rows
    a[4:, :4] = film_top[2:]
    # scale rows so the determinant is O(1) whatever beta and k
    a /= np.abs(a).max(axis=1, keepdims=True)
    return float(np.linalg.det(a))


def critical_stretch(kh: float, beta: float, n_scan: int = 400) -> float:
    """Largest lambda < 1 with D(lambda, k) = 0: the onset stretch of mode k."""
    grid = 1.0 - np.geomspace(1e-6, 1.0 - 0.3, n_scan)
    values = np.array([determinant(s, kh, beta) for s in grid])
    change = np.flatnonzero(np.sign(values[1:]) != np.sign(values[:-1]))
    if change.size == 0:
        msg = f"no wrinkling root for kh = {kh:g}, beta = {beta:g} with lambda in [0.3, 1)"
        raise ValueError(msg)
    i = change[0]
    return float(brentq(determinant, grid[i + 1], grid[i], args=(kh, beta), xtol=1e-14, rtol=1e-13))


def critical_strain(kh: float, beta: float) -> float:
    """Onset strain eps = 1 - lambda of mode k (the film's elastic compressive strain)."""
    return 1.0 - critical_stretch(kh, beta)


@dataclass(frozen=True)
class Wrinkling:
    """The critical state of the bilayer, minimised over the wavenumber.

    Attributes
    ----------
    beta : float
        mu_film / mu_substrate.
    kh : float
        Critical wavenumber times the reference film thickness h.
    stretch : float
        Critical elastic stretch lambda_c of the film along x.
    """

    beta: float
    kh: float
    stretch: float

    @property
    def strain(self) -> float:
        """eps_c = 1 - lambda_c."""
        return 1.0 - self.stretch

    @property
    def growth(self) -> float:
        """The film's tangential growth at onset, G_t = 1/lambda_c (tau_c = G_t - 1, eq 9)."""
        return 1.0 / self.stretch

    @property
    def wavelength(self) -> float:
        """Critical wavelength over the reference film thickness, 2 pi / (k h)."""
        return 2 * np.pi / self.kh


def asymptotic_wrinkling(beta: float) -> tuple[float, float]:
    """Large-beta limits (wavelength / h, strain): 2 pi (beta/3)^{1/3}, (1/4)(3/beta)^{2/3}."""
    return 2 * np.pi * (beta / 3.0) ** (1.0 / 3.0), 0.25 * (3.0 / beta) ** (2.0 / 3.0)


def wrinkling(beta: float) -> Wrinkling:
    """Minimise the onset strain over k h for a film of stiffness ratio ``beta``.

    The search starts from the large-beta wavenumber (3/beta)^{1/3} and brackets a
    minimum of eps(kh) in log kh; a beta for which eps(kh) decreases all the way to short
    waves (the minimum is Biot's surface instability at kh -> inf) raises ValueError.
    """
    if not beta > 1:
        msg = f"beta must be > 1 for a film stiffer than its substrate, got {beta!r}"
        raise ValueError(msg)
    guess = np.log((3.0 / beta) ** (1.0 / 3.0))
    logs = guess + np.linspace(-2.0, 2.5, 46)
    strains = np.array([critical_strain(np.exp(x), beta) for x in logs])
    i = int(np.argmin(strains))
    if i == 0 or i == len(logs) - 1:
        msg = f"no interior minimum of the onset strain over kh for beta = {beta:g}"
        raise ValueError(msg)
    result = minimize_scalar(
        lambda x: critical_strain(np.exp(x), beta),
        bracket=(logs[i - 1], logs[i], logs[i + 1]),
        tol=1e-10,
    )
    kh = float(np.exp(result.x))
    return Wrinkling(float(beta), kh, critical_stretch(kh, beta))
