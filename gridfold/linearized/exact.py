"""Exact growth rates of one Fourier mode of the linearized problem (frozen prestress).

For a mode u_x = U(y) sin kx', u_y = W(y) cos kx' growing as e^{sτ}, the linearized growth
law of eq 10 gives ln G = S / (4 μ_f Γ_G s) for the normal stresses S, so by the
correspondence principle the core is an elastic layer whose normal block is
C_eff(s) = C (I + C / (4 μ_f Γ_G s))⁻¹ (shear unchanged). The cortex (thickness λ_y h) has the
incremental moduli of eq 3 about its flat grown state (:mod:`gridfold.linearized.moduli`).
In each homogeneous layer the state Y = (U, W, S21, S22) obeys Y' = M Y with constant M,
propagated exactly (matrix exponentials, re-orthonormalised) from the fixed bottom
(U = W = 0) to the free top (S21 = S22 = 0). The growth rate s(k) is the largest positive
root of the 2 x 2 top-traction determinant D(s). This is the discretization-free reference
for :class:`~gridfold.linearized.model.ModalSolver` (same equations).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from .model import LinearizedProblem
from .moduli import IncrementalModuli


def layer_matrix(k: float, m: IncrementalModuli) -> np.ndarray:
    """M of Y' = M Y for Y = (U, W, S21, S22) in a layer with moduli ``m``.

    From S21 = a2121 U' - a2112 kW, S22 = a1122 kU + a2222 W' and the equilibrium
    S21' = k (a1111 kU + a1122 W'), S22' = -k (a2112 U' - a1212 kW).
    """
    du = np.array([0.0, m.a2112 * k, 1.0, 0.0]) / m.a2121  # U' as a row acting on Y
    dw = np.array([-m.a1122 * k, 0.0, 0.0, 1.0]) / m.a2222  # W'
    ds21 = k * (np.array([m.a1111 * k, 0.0, 0.0, 0.0]) + m.a1122 * dw)
    ds22 = -k * (m.a2112 * du - np.array([0.0, m.a1212 * k, 0.0, 0.0]))
    return np.vstack([du, dw, ds21, ds22])


def _propagate(basis: np.ndarray, M: np.ndarray, length: float, k: float) -> np.ndarray:
    n = max(1, int(np.ceil(length * k / 0.5)))
    step = expm(M * (length / n))
    for _ in range(n):
        basis = step @ basis
        q, r = np.linalg.qr(basis)
        basis = q * np.sign(np.diag(r))  # keeps the orientation (sign of the determinant)
    return basis


def determinant(problem: LinearizedProblem, k: float, s: float, tau: float) -> float:
    """Sign-faithful top-traction determinant D(s) of mode k at prestress time ``tau``."""
    core = problem.core_moduli(1.0 / (4.0 * problem.gamma_g * s) if np.isfinite(s) else 0.0)
    basis = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    basis = _propagate(basis, layer_matrix(k, core), problem.core_depth, k)
    stretch, _sigma, cortex = problem.cortex_state(tau)
    basis = _propagate(basis, layer_matrix(k, cortex), problem.cortex_thickness * stretch, k)
    return float(np.linalg.det(basis[2:, :]))


def growth_rate(
    problem: LinearizedProblem, k: float, tau: float, s_min=1e-2, s_max=1e5, n_scan=60
) -> float:
    """Largest positive growth rate s (per unit τ) of mode k at frozen prestress σ0(τ).

    Returns NaN when no positive root lies in [s_min, s_max] (the mode decays).
    """
    grid = np.geomspace(s_max, s_min, n_scan)
    values = [determinant(problem, k, s, tau) for s in grid]
    for i in range(n_scan - 1):
        if values[i] == 0.0:
            return float(grid[i])
        if values[i] * values[i + 1] < 0:
            lo, hi = np.log(grid[i + 1]), np.log(grid[i])
            root = brentq(lambda x: determinant(problem, k, np.exp(x), tau), lo, hi, xtol=1e-10)
            return float(np.exp(root))
    return float("nan")
