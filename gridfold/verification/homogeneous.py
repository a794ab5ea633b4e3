"""The exact homogeneous plane-strain state of a laterally confined, grown neo-Hookean layer
with a free top: the flat rectangle before folding."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq


def plane_strain_stress(stretch_x, stretch_y, growth_x, growth_y, mu, kappa) -> np.ndarray:
    """Cauchy stress (sigma_xx, sigma_yy, sigma_zz) of eq 2-3 for F = diag(stretch_x,
    stretch_y, 1) and G = diag(growth_x, growth_y, 1)."""
    b = np.array([(stretch_x / growth_x) ** 2, (stretch_y / growth_y) ** 2, 1.0])
    jac = stretch_x * stretch_y / (growth_x * growth_y)
    return mu * jac ** (-5 / 3) * (b - b.sum() / 3) + kappa * (jac - 1)


def confined_layer_stretch(growth_tangential, growth_radial, mu, kappa) -> float:
    """Vertical stretch of a layer held at u_x = 0 with zero vertical traction.

    With F = diag(1, lambda, 1) and G = diag(G_t, G_r, 1), solves sigma_yy(lambda) = 0 (the
    free top carries no load, and equilibrium makes sigma_yy uniform with depth).
    """

    def sigma_yy(stretch):
        return plane_strain_stress(1.0, stretch, growth_tangential, growth_radial, mu, kappa)[1]

    return brentq(sigma_yy, 1e-3, 1e3, xtol=1e-15, rtol=1e-15)
