"""Numba kernels of the discrete hyperelastic energy (paper eqs 1-3) and its derivatives.

Orchestration (which cells, which degrees of freedom, where in the CSR pattern) lives in
:mod:`gridfold.mechanics.operator`; this module only computes.

Per cell the energy is ``sum_q w_q det(G) W(Fbar_q G^-1)`` over the 2x2 Gauss points ``q`` of
the bilinear cell, with the F-bar deformation gradient ``Fbar_q = (J_0/J_q)^(1/d) F_q``
(``d`` the number of stretched directions: 2 in plane strain, 3 axisymmetric). ``J_0`` is
the value at the cell centre in plane strain and the mean dilatation
``Jbar = sum_q w_q J_q / sum_q w_q`` (current over reference volume of the cell, the weights
w_q including the distance to the axis) axisymmetric, :func:`mean_dilatation`. Full
quadrature leaves no zero-energy mode; the volumetric energy sees only ``J_0``, one
constraint per cell, so near-incompressibility does not lock. Residual and
tangent are the exact first and second derivatives of this discrete energy, so the tangent is
symmetric (unlike the classical F-bar tangent, which differentiates the virtual work instead).

Why the mean axisymmetric: with ``J_0`` sampled at one point, ``V_cell J_0`` is not the
current volume of the cell, so a uniform pressure is not in equilibrium (its nodal forces do
not cancel). On a meridian grid the cells touching the axis (rho = 0 on one side) make that
an O(p) force density in the z equation of the axis nodes, which gave O(1) stress errors in
those cells, not falling under refinement (docs/curved-grids.md). ``V_cell Jbar`` is the
current volume exactly (2x2 Gauss integrates it), so ``sum_cells p V Jbar`` is stationary at
interior nodes for uniform p.

With ``s = |F G^-1|^2`` over the stretched directions, ``e`` the passive part of ``I1``
(``F_zz = G_zz = 1`` in plane strain, so ``e = 1``; ``e = 0`` axisymmetric, where the hoop
stretch is active), ``J_G = det G`` (``det_growth`` in the code), ``p = 2/d`` and
``a = p - 2/3``, eq 3 becomes

    phi(s, J, J0) = (mu/2) J_G^(5/3) (s J0^a J^-p + e J0^(-2/3)) - 3 J_G mu / 2
                    + kappa/(2 J_G) (J0 - J_G)^2,

whose derivatives in (s, J, J0) are closed forms; the chain rule through the linear maps
``f_q = B_q x_e`` (f = F11, F12, F21, F22, F33) gives the cell's gradient and Hessian.
"""

import numpy as np
from numba import prange

from .._jit import jit, renamed
from .kernel_data import CellKernelData
from .primitives import (
    add_btab,
    bt_vector,
    cauchy_stress,
    elastic_deformation,
    growth_constants,
    invariant_derivatives,
    planar_tensor,
    point_operator,
)

N_POINTS = 5  # 4 Gauss points + the cell centre (index 4)
CENTRE = 4


@jit
def potential_derivatives(s, jac, jac0, mu, kappa, det_growth, p, a, e):
    """phi(s, J, J0) and its first and second derivatives (see module docstring).

    Returns
    -------
    tuple
        (phi, dphi (3,), d2phi (3, 3)) in the variable order (s, J, J0).
    """
    c = 0.5 * mu * det_growth ** (5.0 / 3.0)
    j0a = jac0**a
    jp = jac ** (-p)
    t1 = c * s * j0a * jp
    phi = (
        t1
        + c * e * jac0 ** (-2.0 / 3.0)
        - 1.5 * det_growth * mu
        + 0.5 * kappa / det_growth * (jac0 - det_growth) ** 2
    )
    dphi = np.empty(3)
    d2phi = np.zeros((3, 3))
    dphi[0] = c * j0a * jp
    dphi[1] = -p * t1 / jac
    dphi[2] = (
        a * t1 / jac0
        - (2.0 / 3.0) * c * e * jac0 ** (-5.0 / 3.0)
        + kappa / det_growth * (jac0 - det_growth)
    )
    d2phi[0, 1] = d2phi[1, 0] = -p * dphi[0] / jac
    d2phi[0, 2] = d2phi[2, 0] = a * dphi[0] / jac0
    d2phi[1, 1] = p * (p + 1.0) * t1 / jac**2
    d2phi[1, 2] = d2phi[2, 1] = -p * a * t1 / (jac * jac0)
    d2phi[2, 2] = (
        a * (a - 1.0) * t1 / jac0**2
        + (10.0 / 9.0) * c * e * jac0 ** (-8.0 / 3.0)
        + kappa / det_growth
    )
    return phi, dphi, d2phi


@jit(inline="always")
def cell_view(grid_data, cell):
    """The :class:`~gridfold.mechanics.kernel_data.CellKernelData` of ``cell`` (views)."""
    return CellKernelData(
        grid_data.shape_gradients[cell],
        grid_data.shape_values,
        grid_data.weights[cell],
        grid_data.inverse_radius[cell],
        grid_data.radial_direction[cell],
        grid_data.tangential_direction[cell],
        grid_data.shear_modulus[cell],
        grid_data.bulk_modulus[cell],
        grid_data.axisymmetric,
    )


@jit
def mean_dilatation(xe, cell_data, bq, hjq, djbar_x):
    """The weighted mean ``Jbar = sum_q w_q J_q / sum_q w_q`` over the 4 Gauss points of a cell
    (its current over its reference volume, exactly: 2x2 Gauss integrates both) and its
    x-derivative ``djbar_x`` (8,). ``bq`` (4, 5, 8) and ``hjq`` (4, 5, 5) receive ``B_q`` and
    ``d2J_q/df2`` for the second derivative (:func:`add_mean_dilatation_hessian`).

    Axisymmetric grids only. Returns 0 if some ``J_q <= 0`` (an inverted cell).
    """
    ds = np.empty(5)
    hs = np.empty((5, 5))
    dj = np.empty(5)
    dj_x = np.empty(8)
    m = np.zeros((2, 2))  # J does not depend on the growth
    dndx = cell_data.shape_gradients
    n_pts = cell_data.shape_values
    inv_radius = cell_data.inverse_radius
    weights = cell_data.weights
    total = weights[0] + weights[1] + weights[2] + weights[3]
    jbar = 0.0
    djbar_x[:] = 0.0
    for q in range(4):
        f = point_operator(bq[q], xe, dndx[q], n_pts[q], inv_radius[q], True)
        _, jac = invariant_derivatives(f, m, 1.0, True, ds, hs, dj, hjq[q])
        if not jac > 0.0:
            return 0.0
        wq = weights[q] / total
        jbar += wq * jac
        bt_vector(bq[q], dj, dj_x)
        for r in range(8):
            djbar_x[r] += wq * dj_x[r]
    return jbar


@jit
def add_mean_dilatation_hessian(bq, hjq, weights, scale, out):
    """out += scale * d2Jbar/dx2 (8, 8) from the data filled by :func:`mean_dilatation`
    (``weights`` (4,): the cell's Gauss weights)."""
    total = weights[0] + weights[1] + weights[2] + weights[3]
    for q in range(4):
        add_btab(bq[q], hjq[q], scale * weights[q] / total, out)


@jit
def cell_energy(xe, cell_data, growth_r, growth_t, want_grad, want_hess, grad, hess):
    """Energy of one cell; fills ``grad`` (8,) and ``hess`` (8, 8) when asked.

    Parameters
    ----------
    xe : numpy.ndarray
        Current node positions of the cell, (4, 2).
    cell_data : CellKernelData
        The cell's inputs (:func:`cell_view`).
    growth_r, growth_t : float
        The cell's growth stretches G_r, G_t (eq 4).
    want_grad, want_hess : bool
        Fill ``grad`` (8,) and ``hess`` (8, 8), node-major ``x0, y0, x1, ...``.

    Returns
    -------
    float
        The energy; ``inf`` for an inverted cell (J <= 0 at a Gauss point or, in plane
        strain, at the centre).
    """
    axisymmetric = cell_data.axisymmetric
    e_r = cell_data.radial_direction
    e_t = cell_data.tangential_direction
    mu = cell_data.shear_modulus
    kappa = cell_data.bulk_modulus
    weights = cell_data.weights
    dndx = cell_data.shape_gradients
    n_pts = cell_data.shape_values
    inv_radius = cell_data.inverse_radius
    inv_gr = 1.0 / growth_r
    inv_gt = 1.0 / growth_t
    m = np.empty((2, 2))  # the metric G^-T G^-1
    planar_tensor(inv_gr**2, inv_gt**2, e_r, e_t, m)
    det_growth, g33_inv2, p, a, e = growth_constants(growth_r, growth_t, axisymmetric)

    b = np.empty((5, 8))
    ds = np.empty(5)
    hs = np.empty((5, 5))
    dj = np.empty(5)
    hj = np.empty((5, 5))
    ds_x = np.empty(8)
    dj_x = np.empty(8)
    dj0_x = np.empty(8)
    # J0 and its x-derivatives, shared by all Gauss points: the centre value in plane
    # strain, the mean dilatation axisymmetric
    b0 = np.empty((5, 8))
    hj0 = np.empty((5, 5))
    bq = np.empty((4, 5, 8))
    hjq = np.empty((4, 5, 5))
    if axisymmetric:
        jac0 = mean_dilatation(xe, cell_data, bq, hjq, dj0_x)
    else:
        f0 = point_operator(b0, xe, dndx[CENTRE], n_pts[CENTRE], inv_radius[CENTRE], False)
        _, jac0 = invariant_derivatives(f0, m, g33_inv2, False, ds, hs, dj, hj0)
        bt_vector(b0, dj, dj0_x)
    if not jac0 > 0.0:
        return np.inf

    energy = 0.0
    if want_grad:
        grad[:] = 0.0
    if want_hess:
        hess[:, :] = 0.0
    htot = np.empty((5, 5))
    weight_dphi_dj0 = 0.0
    for q in range(4):
        f = point_operator(b, xe, dndx[q], n_pts[q], inv_radius[q], axisymmetric)
        s, jac = invariant_derivatives(f, m, g33_inv2, axisymmetric, ds, hs, dj, hj)
        if not jac > 0.0:
            return np.inf
        phi, dphi, d2phi = potential_derivatives(s, jac, jac0, mu, kappa, det_growth, p, a, e)
        w = weights[q]
        energy += w * phi
        if not (want_grad or want_hess):
            continue
        bt_vector(b, ds, ds_x)
        bt_vector(b, dj, dj_x)
        if want_grad:
            for r in range(8):
                grad[r] += w * (dphi[0] * ds_x[r] + dphi[1] * dj_x[r] + dphi[2] * dj0_x[r])
        if want_hess:
            weight_dphi_dj0 += w * dphi[2]
            for i in range(5):
                for j in range(5):
                    htot[i, j] = dphi[0] * hs[i, j] + dphi[1] * hj[i, j]
            add_btab(b, htot, w, hess)
            for r in range(8):
                v0, v1, v2 = ds_x[r], dj_x[r], dj0_x[r]
                for c in range(8):
                    u0, u1, u2 = ds_x[c], dj_x[c], dj0_x[c]
                    hess[r, c] += w * (
                        d2phi[0, 1] * (v0 * u1 + v1 * u0)
                        + d2phi[0, 2] * (v0 * u2 + v2 * u0)
                        + d2phi[1, 1] * v1 * u1
                        + d2phi[1, 2] * (v1 * u2 + v2 * u1)
                        + d2phi[2, 2] * v2 * u2
                    )
    if want_hess:
        if axisymmetric:
            add_mean_dilatation_hessian(bq, hjq, weights, weight_dphi_dj0, hess)
        else:
            add_btab(b0, hj0, weight_dphi_dj0, hess)
    return energy


@jit
def gather_cell(x, connectivity, cell):
    """The four node positions of ``cell``, (4, 2)."""
    xe = np.empty((4, 2))
    for node in range(4):
        xe[node, 0] = x[connectivity[cell, node], 0]
        xe[node, 1] = x[connectivity[cell, node], 1]
    return xe


@jit
def scatter_cell(
    cell, connectivity, free_index, csr_positions, grad, hess, want_hess, residual, csr_values
):
    """Add a cell's gradient (8,) to the residual and, if asked, its (8, 8) matrix into the
    CSR values at the precomputed positions; prescribed dofs are skipped (the arrays are
    those of :class:`~gridfold.mechanics.kernel_data.GridKernelData`)."""
    for r in range(8):
        dof = free_index[2 * connectivity[cell, r // 2] + r % 2]
        if dof >= 0:
            residual[dof] += grad[r]
    if want_hess:
        for r in range(8):
            for c in range(8):
                pos = csr_positions[cell, r, c]
                if pos >= 0:
                    csr_values[pos] += hess[r, c]


def _assemble(cells, x, growth_r, growth_t, grid_data, want_grad, want_hess, residual, csr_values):
    """Add the energy, residual and tangent of ``cells`` (cells of one colour when parallel:
    no two share a node, so the scatter has no race).

    ``x`` (n_nodes, 2) are the node positions, ``growth_r``/``growth_t`` (n_cells,) the growth
    stretches; ``residual`` (n_free,) and ``csr_values`` (nnz,) are added to.
    """
    connectivity = grid_data.connectivity
    free_index = grid_data.free_index
    csr_positions = grid_data.csr_positions
    energy = 0.0
    for idx in prange(cells.shape[0]):
        cell = cells[idx]
        xe = gather_cell(x, connectivity, cell)
        grad = np.empty(8)
        hess = np.empty((8, 8))
        energy += cell_energy(
            xe,
            cell_view(grid_data, cell),
            growth_r[cell],
            growth_t[cell],
            want_grad,
            want_hess,
            grad,
            hess,
        )
        if want_grad:
            scatter_cell(
                cell,
                connectivity,
                free_index,
                csr_positions,
                grad,
                hess,
                want_hess,
                residual,
                csr_values,
            )
    return energy


assemble_serial = jit(renamed(_assemble, "assemble_serial"))
assemble_parallel = jit(renamed(_assemble, "assemble_parallel"), parallel=True)


@jit
def centre_stress(xe, cell_data, growth_r, growth_t, out):
    """Cauchy stress (eq 2) at the centre of one cell and its normal/shear parts along the
    material directions carried by the deformation.

    The stress is that of the F-bar deformation at the centre: ``Fbar = F`` in plane strain,
    ``Fbar = (Jbar/J)^(1/3) F`` axisymmetric (:func:`mean_dilatation`), so the volumetric
    stress is that of the energy's ``J_0``.

    ``out`` (7,) receives sigma_xx, sigma_yy, sigma_xy, sigma_zz (out-of-plane in plane
    strain, hoop when axisymmetric), sigma_rr = n_r.sigma.n_r, sigma_tt = n_t.sigma.n_t
    and sigma_rt = n_r.sigma.n_t with n_r = F e_r/|F e_r|, n_t = F e_t/|F e_t|.
    """
    axisymmetric = cell_data.axisymmetric
    b = np.empty((5, 8))
    f = point_operator(
        b,
        xe,
        cell_data.shape_gradients[CENTRE],
        cell_data.shape_values[CENTRE],
        cell_data.inverse_radius[CENTRE],
        axisymmetric,
    )
    fbar = 1.0
    if axisymmetric:
        bq = np.empty((4, 5, 8))
        hjq = np.empty((4, 5, 5))
        djx = np.empty(8)
        jbar = mean_dilatation(xe, cell_data, bq, hjq, djx)
        fbar = (jbar / ((f[0] * f[3] - f[1] * f[2]) * f[4])) ** (1.0 / 3.0)
    er = cell_data.radial_direction
    et = cell_data.tangential_direction
    inv_gt = 1.0 / growth_t
    ginv = np.empty((2, 2))
    planar_tensor(1.0 / growth_r, inv_gt, er, et, ginv)
    fe = np.empty((3, 3))
    elastic_deformation(f, ginv, inv_gt, axisymmetric, fe)
    if axisymmetric:
        for i in range(3):
            for k in range(3):
                fe[i, k] *= fbar
    bl = np.empty((3, 3))
    sig = np.empty((3, 3))
    cauchy_stress(fe, cell_data.shear_modulus, cell_data.bulk_modulus, bl, sig)
    nr0 = f[0] * er[0] + f[1] * er[1]
    nr1 = f[2] * er[0] + f[3] * er[1]
    nt0 = f[0] * et[0] + f[1] * et[1]
    nt1 = f[2] * et[0] + f[3] * et[1]
    lr = np.sqrt(nr0 * nr0 + nr1 * nr1)
    lt = np.sqrt(nt0 * nt0 + nt1 * nt1)
    nr0, nr1, nt0, nt1 = nr0 / lr, nr1 / lr, nt0 / lt, nt1 / lt
    out[0] = sig[0, 0]
    out[1] = sig[1, 1]
    out[2] = sig[0, 1]
    out[3] = sig[2, 2]
    out[4] = sig[0, 0] * nr0 * nr0 + 2 * sig[0, 1] * nr0 * nr1 + sig[1, 1] * nr1 * nr1
    out[5] = sig[0, 0] * nt0 * nt0 + 2 * sig[0, 1] * nt0 * nt1 + sig[1, 1] * nt1 * nt1
    out[6] = sig[0, 0] * nr0 * nt0 + sig[0, 1] * (nr0 * nt1 + nr1 * nt0) + sig[1, 1] * nr1 * nt1


@jit
def cell_stress(x, growth_r, growth_t, grid_data, out):
    """:func:`centre_stress` of every cell: ``out`` (n_cells, 7) from the node positions
    ``x`` (n_nodes, 2) and the growth stretches ``growth_r``, ``growth_t`` (n_cells,)."""
    connectivity = grid_data.connectivity
    for cell in range(connectivity.shape[0]):
        xe = gather_cell(x, connectivity, cell)
        centre_stress(xe, cell_view(grid_data, cell), growth_r[cell], growth_t[cell], out[cell])
