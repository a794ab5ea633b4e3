"""Readable NumPy reference of the discrete energy, for testing the compiled kernels.

It builds the 3x3 elastic deformation F* = Fbar G^-1 explicitly and evaluates eq 3 on it,
whereas :mod:`gridfold.mechanics.kernels` uses the scalar potential phi(s, J, J0); the two
agreeing checks the algebra of the kernels.
"""

from __future__ import annotations

import numpy as np

from .operator import HyperelasticOperator


def neo_hookean_energy_density(f_elastic: np.ndarray, mu, kappa) -> np.ndarray:
    """W of eq 3 for elastic deformation gradients (..., 3, 3)."""
    jac = np.linalg.det(f_elastic)
    i1 = np.einsum("...ij,...ij->...", f_elastic, f_elastic)
    return 0.5 * mu * (i1 * jac ** (-2.0 / 3.0) - 3.0) + 0.5 * kappa * (jac - 1.0) ** 2


def deformation_gradients(op: HyperelasticOperator, positions: np.ndarray) -> np.ndarray:
    """3x3 deformation gradient at the Gauss points and the centre (last) of every cell,
    (n_cells, n_gauss + 1, 3, 3)."""
    geo = op.geometry
    xe = positions[op.grid.connectivity]  # (c, a, i)
    f = np.zeros((op.grid.n_cells, geo.n_gauss + 1, 3, 3))
    f[..., :2, :2] = np.einsum("cai,cqak->cqik", xe, geo.shape_gradients)
    if op.grid.axisymmetric:
        radius = np.einsum("qa,ca->cq", geo.shape_values, xe[..., 0])
        f[..., 2, 2] = radius * geo.inverse_radius
    else:
        f[..., 2, 2] = 1.0
    return f


def growth_tensors(op: HyperelasticOperator) -> np.ndarray:
    """G = G_r e_r e_r + G_t e_t e_t (+ G_t e_phi e_phi axisymmetric), (n_cells, 3, 3), eq 4-5."""
    e_r, e_t = op.grid.radial_direction, op.grid.tangential_direction
    growth_tensor = np.zeros((op.grid.n_cells, 3, 3))
    growth_tensor[:, :2, :2] = (
        op.growth_r[:, None, None] * e_r[:, :, None] * e_r[:, None, :]
        + op.growth_t[:, None, None] * e_t[:, :, None] * e_t[:, None, :]
    )
    growth_tensor[:, 2, 2] = op.growth_t if op.grid.axisymmetric else 1.0
    return growth_tensor


def reference_energy(op: HyperelasticOperator, positions: np.ndarray) -> float:
    """Sum over cells and Gauss points of w det(G) W(Fbar G^-1)."""
    f = deformation_gradients(op, positions)
    jac = np.linalg.det(f)
    n = op.geometry.n_gauss
    if op.grid.axisymmetric:  # J0: the weighted mean over the Gauss points
        w = op.geometry.weights
        jac0 = np.sum(w * jac[:, :n], axis=1, keepdims=True) / w.sum(axis=1, keepdims=True)
    else:  # J0 at the centre
        jac0 = jac[:, n:]
    ratio = jac0 / jac[:, :n]  # J0 / J_q
    fbar = f[:, :n].copy()
    if op.grid.axisymmetric:
        fbar *= ratio[..., None, None] ** (1.0 / 3.0)
    else:
        fbar[..., :2, :2] *= np.sqrt(ratio)[..., None, None]
    growth_tensor = growth_tensors(op)
    f_elastic = fbar @ np.linalg.inv(growth_tensor)[:, None]
    w = neo_hookean_energy_density(f_elastic, op.shear_modulus[:, None], op.bulk_modulus[:, None])
    return float(np.sum(op.geometry.weights * np.linalg.det(growth_tensor)[:, None] * w))
