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
kernels in :mod:`gridfold.mechanics.kernels` by ``tests/test_growth_derivatives.py``.
"""

import numpy as np

from .._jit import jit
from .kernels import cell_energy_mixed
from .primitives import centre_deformation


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
        Compute ``d_dx`` too (the 8 node-coordinate directions).

    Returns
    -------
    tuple of float
        ``(sigma_rr, sigma_tt)``; NaN (with NaN derivatives) for an inverted centre.

    Notes
    -----
    The stress is taken in closed form in the stretches along e_r and e_t
    (:func:`centre_stress_derivatives`), and differentiated by hand along the 8 node
    coordinates (``dF = B v``, linear in x; axisymmetric also ``dalpha``) and G_r, G_t.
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
    )


@jit(inline="always")
def centre_stress_derivatives(
    cell_data, f, b, alpha, dalpha_x, growth_r, growth_t, d_dx, d_dgrowth, want_dx
):
    """:func:`cell_centre_stress_derivatives` from the cell's centre deformation ``f``, ``b``,
    ``alpha``, ``dalpha_x`` (:func:`~gridfold.mechanics.primitives.centre_deformation`): the
    part that depends on the growth, repeated by the local growth iterations of one cell.

    Closed form in the stretches along the growth axes: with ``m_r = F e_r``,
    ``m_t = F e_t`` (e_r, e_t orthonormal), ``a = |m_r|^2``, ``c = m_r.m_t``, ``d = |m_t|^2``,
    ``u = G_r^-2``, ``v = G_t^-2`` and ``F* = alpha F G^-1``,

        b* = alpha^2 (u m_r m_r^T + v m_t m_t^T)  (in plane),   b*_33 = F*_33^2,
        J* = alpha^2 det(F) F*_33 / (G_r G_t),   tr b* = alpha^2 (a u + d v) + b*_33,
        sigma_rr = iso (alpha^2 (a u + c^2 v / a) - tr b*/3) + kappa (J* - 1),
        sigma_tt = iso (alpha^2 (d v + c^2 u / d) - tr b*/3) + kappa (J* - 1),

    ``iso = mu J*^(-5/3)`` (eq 2 projected on ``n_r = m_r/|m_r|``: ``m_r.b*.m_r = alpha^2
    (a^2 u + c^2 v)``). Its derivatives are those of these scalars: a few dozen operations
    per direction instead of the 3x3 products of the matrix form
    (:func:`~gridfold.mechanics.kernels.centre_stress`, which the tests compare it with)."""
    axisymmetric = cell_data.axisymmetric
    e_r = cell_data.radial_direction
    e_t = cell_data.tangential_direction
    mu = cell_data.shear_modulus
    kappa = cell_data.bulk_modulus
    if not alpha > 0.0:  # Jbar or J at the centre not positive (alpha is NaN)
        d_dx[:, :] = np.nan
        d_dgrowth[:, :] = np.nan
        return np.nan, np.nan
    mr0 = f[0] * e_r[0] + f[1] * e_r[1]
    mr1 = f[2] * e_r[0] + f[3] * e_r[1]
    mt0 = f[0] * e_t[0] + f[1] * e_t[1]
    mt1 = f[2] * e_t[0] + f[3] * e_t[1]
    a = mr0 * mr0 + mr1 * mr1
    c = mr0 * mt0 + mr1 * mt1
    d = mt0 * mt0 + mt1 * mt1
    det2 = f[0] * f[3] - f[1] * f[2]
    inv_gr = 1.0 / growth_r
    inv_gt = 1.0 / growth_t
    u = inv_gr * inv_gr
    v = inv_gt * inv_gt
    alpha2 = alpha * alpha
    fe33 = alpha * f[4] * inv_gt if axisymmetric else 1.0
    be33 = fe33 * fe33
    jac_plane = alpha2 * det2 * inv_gr * inv_gt  # det of the in-plane F*
    jac = jac_plane * fe33
    if not jac > 0.0:
        d_dx[:, :] = np.nan
        d_dgrowth[:, :] = np.nan
        return np.nan, np.nan
    iso = mu * jac ** (-5.0 / 3.0)
    trace = alpha2 * (a * u + d * v) + be33
    q_r = a * u + c * c * v / a
    q_t = d * v + c * c * u / d
    dev_r = alpha2 * q_r - trace / 3.0
    dev_t = alpha2 * q_t - trace / 3.0
    sigma_rr = iso * dev_r + kappa * (jac - 1.0)
    sigma_tt = iso * dev_t + kappa * (jac - 1.0)

    # growth directions: dJ*/dG_r = -J*/G_r, dJ*/dG_t = -J*/G_t (-2 J*/G_t axisymmetric)
    du = -2.0 * u * inv_gr
    dv = -2.0 * v * inv_gt
    djac_r = -jac * inv_gr
    djac_t = -jac * inv_gt * (2.0 if axisymmetric else 1.0)
    dbe33_t = -2.0 * be33 * inv_gt if axisymmetric else 0.0
    dtrace_r = alpha2 * a * du
    dtrace_t = alpha2 * d * dv + dbe33_t
    diso_r = -(5.0 / 3.0) * iso * djac_r / jac
    diso_t = -(5.0 / 3.0) * iso * djac_t / jac
    d_dgrowth[0, 0] = diso_r * dev_r + iso * (alpha2 * a * du - dtrace_r / 3.0) + kappa * djac_r
    d_dgrowth[0, 1] = (
        diso_t * dev_r + iso * (alpha2 * c * c / a * dv - dtrace_t / 3.0) + kappa * djac_t
    )
    d_dgrowth[1, 0] = (
        diso_r * dev_t + iso * (alpha2 * c * c / d * du - dtrace_r / 3.0) + kappa * djac_r
    )
    d_dgrowth[1, 1] = diso_t * dev_t + iso * (alpha2 * d * dv - dtrace_t / 3.0) + kappa * djac_t
    if not want_dx:
        return sigma_rr, sigma_tt
    # node-coordinate directions: df = b[:, k] (F is linear in x), dalpha = dalpha_x[k]; the
    # reciprocals once, not five divisions per direction
    plane = alpha2 * inv_gr * inv_gt
    inv_a = 1.0 / a
    inv_d = 1.0 / d
    diso_djac = -(5.0 / 3.0) * iso / jac
    for k in range(8):
        dmr0 = b[0, k] * e_r[0] + b[1, k] * e_r[1]
        dmr1 = b[2, k] * e_r[0] + b[3, k] * e_r[1]
        dmt0 = b[0, k] * e_t[0] + b[1, k] * e_t[1]
        dmt1 = b[2, k] * e_t[0] + b[3, k] * e_t[1]
        da = 2.0 * (mr0 * dmr0 + mr1 * dmr1)
        dc = mr0 * dmt0 + mr1 * dmt1 + mt0 * dmr0 + mt1 * dmr1
        dd = 2.0 * (mt0 * dmt0 + mt1 * dmt1)
        ddet2 = b[0, k] * f[3] + f[0] * b[3, k] - b[1, k] * f[2] - f[1] * b[2, k]
        if axisymmetric:
            dfe33 = (dalpha_x[k] * f[4] + alpha * b[4, k]) * inv_gt
            dalpha2 = 2.0 * alpha * dalpha_x[k]
        else:
            dfe33 = 0.0
            dalpha2 = 0.0
        djac = (dalpha2 * det2 * inv_gr * inv_gt + plane * ddet2) * fe33 + jac_plane * dfe33
        dtrace = dalpha2 * (a * u + d * v) + alpha2 * (u * da + v * dd) + 2.0 * fe33 * dfe33
        dq_r = u * da + v * (2.0 * c * dc - c * c * da * inv_a) * inv_a
        dq_t = v * dd + u * (2.0 * c * dc - c * c * dd * inv_d) * inv_d
        diso = diso_djac * djac
        d_dx[0, k] = (
            diso * dev_r + iso * (dalpha2 * q_r + alpha2 * dq_r - dtrace / 3.0) + kappa * djac
        )
        d_dx[1, k] = (
            diso * dev_t + iso * (dalpha2 * q_t + alpha2 * dq_t - dtrace / 3.0) + kappa * djac
        )
    return sigma_rr, sigma_tt
