"""Incremental (linearized) moduli of the neo-Hookean law of eq 3 about a homogeneous state.

Small perturbations u of a prestressed state obey, in the current configuration,
∂_p s_pi = 0 with the incremental nominal stress s_pi = 𝒜_piqj ∂_q u_j and the
instantaneous moduli (push-forward of the second derivative of W, eq 3)

    𝒜_piqj = J*⁻¹ F*_pα F*_qβ ∂²W / ∂F*_iα ∂F*_jβ,

evaluated at the *elastic* deformation F* = F G⁻¹ (eq 1). Growth G is frozen during the
increment, so only F* enters. About F* = I this is the isotropic small-strain tensor; about
the compressed cortex it carries both the initial stress and the change of stiffness with
stretch (using the crude σ0 ∂²u/∂x² instead overstates the destabilisation and makes short
waves unstable once |σ0| > μ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq


def first_piola(F: np.ndarray, mu: float, kappa: float) -> np.ndarray:
    """First Piola-Kirchhoff stress ∂W/∂F of eq 3 (3 x 3, plane strain has F_33 = 1)."""
    J = np.linalg.det(F)
    Finv_t = np.linalg.inv(F).T
    i1 = np.sum(F * F)
    return mu * J ** (-2.0 / 3.0) * (F - i1 / 3.0 * Finv_t) + kappa * (J - 1.0) * J * Finv_t


def cauchy_stress(F: np.ndarray, mu: float, kappa: float) -> np.ndarray:
    """Cauchy stress σ = J⁻¹ P Fᵀ of eq 2."""
    return first_piola(F, mu, kappa) @ F.T / np.linalg.det(F)


@dataclass(frozen=True)
class IncrementalModuli:
    """The in-plane components of 𝒜 for a state with principal axes x (1) and y (2).

    With u_x = U sin kx, u_y = W cos kx the incremental stresses are
    S11 = a1111 kU + a1122 W', S22 = a1122 kU + a2222 W', S21 = a2121 U' - a2112 kW,
    S12 = a2112 U' - a1212 kW, and equilibrium reads S21' - k S11 = 0, S22' + k S12 = 0.
    """

    a1111: float
    a2222: float
    a1122: float
    a1212: float
    a2121: float
    a2112: float

    @classmethod
    def isotropic(cls, lam: float, mu: float) -> IncrementalModuli:
        """Small-strain moduli (F* = I): Lamé λ, μ."""
        return cls(lam + 2 * mu, lam + 2 * mu, lam, mu, mu, mu)


def incremental_moduli(stretch_x: float, stretch_y: float, mu: float, kappa: float):
    """𝒜 of eq 3 at F* = diag(stretch_x, stretch_y, 1), by central differences of P.

    Returns
    -------
    IncrementalModuli
    """
    F = np.diag([stretch_x, stretch_y, 1.0])
    J = np.linalg.det(F)
    eps = 1e-6
    L = np.zeros((3, 3, 3, 3))  # L[i, a, j, b] = ∂P_ia / ∂F_jb
    for j in range(2):
        for b in range(2):
            dF = np.zeros((3, 3))
            dF[j, b] = eps
            L[:, :, j, b] = (first_piola(F + dF, mu, kappa) - first_piola(F - dF, mu, kappa)) / (
                2 * eps
            )
    A = np.einsum("pa,qb,iajb->piqj", F, F, L) / J

    def c(p, i, q, j):
        return float(A[p - 1, i - 1, q - 1, j - 1])

    return IncrementalModuli(
        a1111=c(1, 1, 1, 1),
        a2222=c(2, 2, 2, 2),
        a1122=c(1, 1, 2, 2),
        a1212=c(1, 2, 1, 2),
        a2121=c(2, 1, 2, 1),
        a2112=c(2, 1, 1, 2),
    )


def flat_cortex_state(tau: float, mu: float, kappa: float):
    """Flat grown cortex at time τ: G = diag(1 + τ, 1) (eq 9), F = diag(1, λ_y) (sides fixed).

    λ_y follows from the free top, σ_yy = 0. Returns (λ_y, σ_xx, moduli 𝒜 at
    F* = diag(1/(1+τ), λ_y)).
    """
    sx = 1.0 / (1.0 + tau)

    def syy(ly):
        return cauchy_stress(np.diag([sx, ly, 1.0]), mu, kappa)[1, 1]

    ly = brentq(syy, 0.3, 3.0, xtol=1e-14)
    sigma = cauchy_stress(np.diag([sx, ly, 1.0]), mu, kappa)
    return ly, float(sigma[0, 0]), incremental_moduli(sx, ly, mu, kappa)
