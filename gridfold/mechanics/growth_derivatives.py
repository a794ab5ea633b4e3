"""Numba kernels of the growth derivatives needed by implicit stress-driven core growth (eq 10).

Backward Euler on the log growth ``L = log G`` per core cell,

    L_{n+1} = L_n + (dtau / Gamma_G) (sigma_bar(x, G_{n+1}) - sigma_bar_0),
    sigma_bar = (sigma_rr, sigma_tt) / (4 mu_f)                      (eqs 8-10),

is solved locally per cell for given positions ``x`` (2x2 Newton), and the global tangent is
condensed, ``dR/dx = K + (dR/dG)(dG/dx)``. That needs per cell

* :func:`cell_gradient_growth_derivative`: ``d2E_cell / dx dG``, the mixed second derivative of
  the discrete energy of :func:`gridfold.mechanics.kernels.cell_energy` (eqs 1-5), i.e.
  ``dR/dG`` cell by cell;
* :func:`cell_centre_stress_derivatives`: ``sigma_rr``, ``sigma_tt`` at the cell centre, exactly
  as :func:`gridfold.mechanics.kernels.cell_stress` defines them (eq 2; F-bar with the mean
  dilatation axisymmetric), with their derivatives
  with respect to the 8 node coordinates and to ``(G_r, G_t)``; they give the Jacobian of the
  local update and ``dG/dx`` by the implicit function theorem.

Both are exact (analytic) derivatives, checked against central finite differences of the
kernels in :mod:`gridfold.mechanics.kernels` by ``tests/test_growth_kernels.py``.
"""

from typing import NamedTuple

import numpy as np

from .._jit import jit
from .kernels import cell_energy_mixed
from .primitives import (
    cauchy_stress,
    centre_deformation,
    elastic_deformation,
    planar_tensor,
)


class StressScratch(NamedTuple):
    """Temporaries of :func:`centre_stress_derivatives` (:func:`new_stress_scratch`), made once
    per cell by the local growth iterations instead of once per iteration (an allocation costs
    more than much of the arithmetic)."""

    ginv: np.ndarray  # (2, 2)
    fe: np.ndarray  # (3, 3)
    fe_u: np.ndarray  # (3, 3)
    bl: np.ndarray  # (3, 3)
    sig: np.ndarray  # (3, 3)
    mv: np.ndarray  # (2, 2)
    sigma: np.ndarray  # (2,)
    msq: np.ndarray  # (2,)
    df: np.ndarray  # (5,)
    dginv: np.ndarray  # (2, 2)
    dfe: np.ndarray  # (3, 3)
    dbl: np.ndarray  # (3, 3)
    dsig: np.ndarray  # (2, 2)
    dmv: np.ndarray  # (2, 2)


@jit
def new_stress_scratch() -> StressScratch:
    """A fresh :class:`StressScratch` (uninitialised)."""
    return StressScratch(
        np.empty((2, 2)),
        np.empty((3, 3)),
        np.empty((3, 3)),
        np.empty((3, 3)),
        np.empty((3, 3)),
        np.empty((2, 2)),
        np.empty(2),
        np.empty(2),
        np.empty(5),
        np.empty((2, 2)),
        np.empty((3, 3)),
        np.empty((3, 3)),
        np.empty((2, 2)),
        np.empty((2, 2)),
    )


@jit
def cell_gradient_growth_derivative(xe, cell_data, growth_r, growth_t, out):
    """Mixed second derivative ``d2E_cell / dx dG`` of the discrete cell energy (eqs 1-5).

    Parameters
    ----------
    xe, cell_data, growth_r, growth_t
        As for :func:`~gridfold.mechanics.kernels.cell_energy`: the cell's node positions
        (4, 2), its :class:`~gridfold.mechanics.kernel_data.CellKernelData` and its growth
        stretches.
    out : numpy.ndarray
        (8, 2), receives ``d grad_r / d G_c`` with ``grad`` the (8,) energy gradient of
        ``cell_energy`` (node-major ``x0, y0, x1, ...``) and ``c = 0`` for G_r, ``1`` for G_t.

    Returns
    -------
    float
        The cell energy; ``inf`` for an inverted cell, when ``out`` is filled with NaN.

    Notes
    -----
    The cell gradient is (module docstring of :mod:`~gridfold.mechanics.kernels`)

        grad = sum_q w_q (phi_s ds_x + phi_J dJ_x + phi_J0 dJ0_x),   ds_x = B_q^T ds/df,

    with ``phi(s, J, J0; J_G)``, ``s = f^T M f (+ f_33^2 G_33^-2)``, ``M = G^-T G^-1`` (eq 4),
    ``J_G = det G``. ``J``, ``J0``, ``B_q`` and ``w_q`` do not depend on G, so

        d grad / dG_c = sum_q w_q [ (dphi_s/dG_c) ds_x + phi_s d(ds_x)/dG_c
                                    + (dphi_J/dG_c) dJ_x + (dphi_J0/dG_c) dJ0_x ],

        dphi_k/dG_c = (dphi_k/dJ_G) dJ_G/dG_c + phi_{k s} ds/dG_c      (phi_ss = 0).

    ``s`` and ``ds/df`` are linear in ``(M, G_33^-2)``, so ``ds/dG_c`` and ``d(ds/df)/dG_c`` are
    the same expressions evaluated with ``(dM/dG_c, dG_33^-2/dG_c)``:
    ``dM/dG_r = -2 G_r^-3 e_r e_r^T``, ``dM/dG_t = -2 G_t^-3 e_t e_t^T``; axisymmetric
    ``G_33 = G_t`` so ``dG_33^-2/dG_t = -2 G_t^-3`` (zero in plane strain, where ``G_33 = 1``).
    ``J_G = G_r G_t`` (plane strain) or ``G_r G_t^2`` (axisymmetric);
    ``dphi/dJ_G`` is :func:`~gridfold.mechanics.kernels.potential_growth_derivatives`; the
    sums are taken in the Gauss loop of the energy itself
    (:func:`~gridfold.mechanics.kernels.cell_energy_mixed`).
    """
    grad = np.empty(8)
    hess = np.empty((8, 8))
    energy = cell_energy_mixed(
        xe, cell_data, growth_r, growth_t, False, False, grad, hess, True, out
    )
    if not np.isfinite(energy):
        out[:, :] = np.nan
    return energy


@jit
def cell_centre_stress_derivatives(xe, cell_data, growth_r, growth_t, d_dx, d_dgrowth, want_dx):
    """``sigma_rr``, ``sigma_tt`` at the cell centre (eq 2) and their exact derivatives.

    The definition is that of :func:`~gridfold.mechanics.kernels.cell_stress`: with
    ``F* = F G^-1`` (eq 1; ``F*_33 = F_33/G_t`` axisymmetric, 1 in plane strain),
    ``J* = det F*``, ``b = F* F*^T``,

        sigma = mu J*^(-5/3) (b - tr(b)/3 I) + kappa (J* - 1) I,
        sigma_rr = n_r.sigma.n_r,  n_r = F e_r / |F e_r|   (likewise tt).

    Parameters
    ----------
    xe : numpy.ndarray
        Node positions of the cell, (4, 2).
    cell_data : CellKernelData
        The cell's inputs (:func:`~gridfold.mechanics.kernels.cell_view`). The stress is
        taken at its centre (point
        :data:`~gridfold.mechanics.kernels.CENTRE`); axisymmetric of ``Fbar = (Jbar/J)^(1/3) F``
        with the mean dilatation Jbar of the Gauss points (``F*`` below is then
        ``Fbar G^-1``, and ``dF*`` gains ``dalpha F G^-1``, ``alpha = (Jbar/J)^(1/3)``).
    growth_r, growth_t : float
        The cell's growth stretches.
    d_dx : numpy.ndarray
        (2, 8), receives ``d(sigma_rr, sigma_tt) / d(x0, y0, x1, ..., y3)`` if ``want_dx``
        (else left as it is: the local growth iterations need only ``d_dgrowth``).
    d_dgrowth : numpy.ndarray
        (2, 2), receives ``d(sigma_rr, sigma_tt) / d(G_r, G_t)``.
    want_dx : bool
        Compute ``d_dx`` too (8 of the 10 forward-mode directions).

    Returns
    -------
    tuple of float
        ``(sigma_rr, sigma_tt)``; NaN (with NaN derivatives) for an inverted centre.

    Notes
    -----
    Forward-mode differentiation by hand along 10 seed directions (8 node coordinates, then
    G_r, G_t). For a direction ``v``: ``df = B v_x`` (the centre operator, linear in x), and
    ``dG^-1 = -(v_r/G_r^2) e_r e_r^T - (v_t/G_t^2) e_t e_t^T``; then

        dF* = dF G^-1 + F dG^-1,  dF*_33 = dF_33/G_t - F_33 v_t/G_t^2 (axisymmetric),
        dJ* = d(det2) F*_33 + det2 dF*_33,  db = dF* F*^T + F* dF*^T,
        dsigma = d(iso) b + iso db + (kappa dJ* - (d(iso) tr b + iso tr db)/3) I,
                 iso = mu J*^(-5/3),  d(iso) = -(5/3) iso dJ*/J*,
        dsigma_rr = (2 dm.sigma.m + m.dsigma.m)/|m|^2 - 2 sigma_rr (m.dm)/|m|^2,  m = F e_r,

    where ``dm = dF e_r`` is zero along the growth directions.
    """
    b = np.empty((5, 8))
    dalpha_x = np.empty(8)
    f, alpha = centre_deformation(xe, cell_data, b, dalpha_x, True)
    return centre_stress_derivatives(
        cell_data,
        f,
        b,
        alpha,
        dalpha_x,
        growth_r,
        growth_t,
        d_dx,
        d_dgrowth,
        want_dx,
        new_stress_scratch(),
    )


@jit(inline="always")  # its scratch tuple passed without reference counting per call
def centre_stress_derivatives(
    cell_data, f, b, alpha, dalpha_x, growth_r, growth_t, d_dx, d_dgrowth, want_dx, scratch
):
    """:func:`cell_centre_stress_derivatives` from the cell's centre deformation ``f``, ``b``,
    ``alpha``, ``dalpha_x`` (:func:`~gridfold.mechanics.primitives.centre_deformation`): the
    part that depends on the growth, repeated by the local growth iterations of one cell;
    ``scratch`` is a :class:`StressScratch`."""
    axisymmetric = cell_data.axisymmetric
    e_r = cell_data.radial_direction
    e_t = cell_data.tangential_direction
    mu = cell_data.shear_modulus
    kappa = cell_data.bulk_modulus
    if not alpha > 0.0:  # Jbar or J at the centre not positive (alpha is NaN)
        d_dx[:, :] = np.nan
        d_dgrowth[:, :] = np.nan
        return np.nan, np.nan
    inv_gr = 1.0 / growth_r
    inv_gt = 1.0 / growth_t
    ginv = scratch.ginv
    planar_tensor(inv_gr, inv_gt, e_r, e_t, ginv)
    fe = scratch.fe
    elastic_deformation(f, ginv, inv_gt, axisymmetric, fe)
    fe_u = scratch.fe_u  # F G^-1 before the F-bar scaling
    fe_u[:, :] = fe
    if axisymmetric:
        for i in range(3):
            for k in range(3):
                fe[i, k] *= alpha
    det2 = fe[0, 0] * fe[1, 1] - fe[0, 1] * fe[1, 0]
    jac = det2 * fe[2, 2]
    if not jac > 0.0:
        d_dx[:, :] = np.nan
        d_dgrowth[:, :] = np.nan
        return np.nan, np.nan
    bl = scratch.bl
    sig = scratch.sig
    _, iso, i1 = cauchy_stress(fe, mu, kappa, bl, sig)
    # unnormalised directions m = F e (columns: r, t)
    mv = scratch.mv
    for i in range(2):
        mv[i, 0] = f[2 * i] * e_r[0] + f[2 * i + 1] * e_r[1]
        mv[i, 1] = f[2 * i] * e_t[0] + f[2 * i + 1] * e_t[1]
    sigma = scratch.sigma
    msq = scratch.msq
    for c in range(2):
        msq[c] = mv[0, c] ** 2 + mv[1, c] ** 2
        acc = 0.0
        for i in range(2):
            for j in range(2):
                acc += mv[i, c] * sig[i, j] * mv[j, c]
        sigma[c] = acc / msq[c]

    df = scratch.df
    dginv = scratch.dginv
    dfe = scratch.dfe
    dfe[:, :] = 0.0
    dbl = scratch.dbl
    dsig = scratch.dsig
    dmv = scratch.dmv
    for v in range(0 if want_dx else 8, 10):
        # seed: node coordinate v (< 8), G_r (8) or G_t (9)
        vr = 1.0 if v == 8 else 0.0
        vt = 1.0 if v == 9 else 0.0
        for i in range(5):
            df[i] = b[i, v] if v < 8 else 0.0
        planar_tensor(-vr * inv_gr * inv_gr, -vt * inv_gt * inv_gt, e_r, e_t, dginv)
        for i in range(2):
            for k in range(2):
                dfe[i, k] = (
                    df[2 * i] * ginv[0, k]
                    + df[2 * i + 1] * ginv[1, k]
                    + f[2 * i] * dginv[0, k]
                    + f[2 * i + 1] * dginv[1, k]
                )
        if axisymmetric:
            dfe[2, 2] = df[4] * inv_gt - vt * f[4] * inv_gt * inv_gt
            da = dalpha_x[v] if v < 8 else 0.0
            for i in range(3):
                for k in range(3):
                    dfe[i, k] = alpha * dfe[i, k] + da * fe_u[i, k]
        ddet2 = (
            dfe[0, 0] * fe[1, 1]
            + fe[0, 0] * dfe[1, 1]
            - dfe[0, 1] * fe[1, 0]
            - fe[0, 1] * dfe[1, 0]
        )
        djac = ddet2 * fe[2, 2] + det2 * dfe[2, 2]
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for k in range(3):
                    acc += dfe[i, k] * fe[j, k] + fe[i, k] * dfe[j, k]
                dbl[i, j] = acc
        di1 = dbl[0, 0] + dbl[1, 1] + dbl[2, 2]
        diso = -(5.0 / 3.0) * iso * djac / jac
        for i in range(2):
            for j in range(2):
                dsig[i, j] = diso * bl[i, j] + iso * dbl[i, j]
            dsig[i, i] += kappa * djac - (diso * i1 + iso * di1) / 3.0
        for i in range(2):
            dmv[i, 0] = df[2 * i] * e_r[0] + df[2 * i + 1] * e_r[1]
            dmv[i, 1] = df[2 * i] * e_t[0] + df[2 * i + 1] * e_t[1]
        for c in range(2):
            acc = 0.0
            mdm = 0.0
            for i in range(2):
                mdm += mv[i, c] * dmv[i, c]
                for j in range(2):
                    acc += 2.0 * dmv[i, c] * sig[i, j] * mv[j, c]
                    acc += mv[i, c] * dsig[i, j] * mv[j, c]
            deriv = (acc - 2.0 * sigma[c] * mdm) / msq[c]
            if v < 8:
                d_dx[c, v] = deriv
            else:
                d_dgrowth[c, v - 8] = deriv
    return sigma[0], sigma[1]
