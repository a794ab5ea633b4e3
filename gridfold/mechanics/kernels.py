"""Numba kernels of the discrete hyperelastic energy (paper eqs 1-3) and its derivatives.

Orchestration (which cells, which degrees of freedom, where in the CSR pattern) lives in
:mod:`gridfold.mechanics.operator`; this module only computes.

Per cell the energy is ``sum_q w_q det(G) W(Fbar_q G^-1)`` over the Gauss points ``q`` of the
bilinear cell (the 2x2 rule, or in plane strain the 1x2 rule that does not lock in bending:
:data:`~gridfold.mechanics.geometry.QUADRATURES`), with the F-bar deformation gradient
``Fbar_q = (J_0/J_q)^(1/d) F_q``
(``d`` the number of stretched directions: 2 in plane strain, 3 axisymmetric). ``J_0`` is
the value at the cell centre in plane strain and the mean dilatation
``Jbar = sum_q w_q J_q / sum_q w_q`` (current over reference volume of the cell, the weights
w_q including the distance to the axis) axisymmetric, :func:`mean_dilatation`. Either rule
leaves no zero-energy mode; the volumetric energy sees only ``J_0``, one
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

from .._jit import jit, stack_empty, unowned
from .kernel_data import CellKernelData
from .primitives import (  # mean_dilatation: part of this module's interface too
    CENTRE,
    add_btab,
    add_mean_dilatation_hessian,
    add_plane_strain_blocks,
    add_plane_strain_curvature,
    bt_vector,
    cauchy_stress,
    centre_deformation,
    centre_dilatation,
    elastic_deformation,
    growth_constants,
    invariant_derivatives,
    mean_dilatation,  # noqa: F401
    planar_tensor,
    point_operator_into,
)


@jit(inline="always")
def negative_power(x, p):
    """``x^-p``; a division where ``p = 1`` (plane strain), else a ``pow`` (which costs
    about eight divisions)."""
    if p == 1.0:
        return 1.0 / x
    return x ** (-p)


@jit(inline="always")
def cell_powers(jac0, mu, det_growth, a):
    """The powers of the potential that are constant over a cell: ``(c, J0^a, J0^(-2/3),
    J0^(-5/3), J0^(-8/3))`` with ``c = (mu/2) det(G)^(5/3)`` (module docstring). Computed once
    per cell, not at each Gauss point, and from two ``pow`` calls (``J0^(-1/3)`` and
    ``det(G)^(2/3)``; a ``pow`` costs more than the rest of the potential): ``a`` is 1/3 in
    plane strain and 0 otherwise, both powers of ``J0^(-1/3)``."""
    third = jac0 ** (-1.0 / 3.0)
    j0_23 = third * third
    j0_53 = j0_23 * j0_23 * third
    if a == 0.0:
        j0a = 1.0
    elif a == 1.0 / 3.0:
        j0a = 1.0 / third
    else:
        j0a = jac0**a
    return (
        0.5 * mu * det_growth * det_growth ** (2.0 / 3.0),
        j0a,
        j0_23,
        j0_53,
        j0_53 * j0_23 * third,
    )


@jit(inline="always")
def potential_terms(s, jac, jac0, mu, kappa, det_growth, p, a, e, powers):
    """phi(s, J, J0) and its first and second derivatives (see module docstring) as scalars,
    with the cell's :func:`cell_powers` ``powers`` (only ``J^-p`` is taken here).

    Returns
    -------
    tuple of float
        ``(phi, phi_s, phi_J, phi_J0, phi_sJ, phi_sJ0, phi_JJ, phi_JJ0, phi_J0J0)``
        (``phi_ss = 0``: phi is linear in s).
    """
    c, j0a, j0_23, j0_53, j0_83 = powers
    jp = negative_power(jac, p)
    t1 = c * s * j0a * jp
    phi = (
        t1
        + c * e * j0_23
        - 1.5 * det_growth * mu
        + 0.5 * kappa / det_growth * (jac0 - det_growth) ** 2
    )
    d_s = c * j0a * jp
    d_j = -p * t1 / jac
    d_j0 = a * t1 / jac0 - (2.0 / 3.0) * c * e * j0_53 + kappa / det_growth * (jac0 - det_growth)
    h_sj = -p * d_s / jac
    h_sj0 = a * d_s / jac0
    h_jj = p * (p + 1.0) * t1 / jac**2
    h_jj0 = -p * a * t1 / (jac * jac0)
    h_j0j0 = a * (a - 1.0) * t1 / jac0**2 + (10.0 / 9.0) * c * e * j0_83 + kappa / det_growth
    return phi, d_s, d_j, d_j0, h_sj, h_sj0, h_jj, h_jj0, h_j0j0


@jit
def potential_derivatives(s, jac, jac0, mu, kappa, det_growth, p, a, e):
    """phi(s, J, J0) and its first and second derivatives (see module docstring).

    Returns
    -------
    tuple
        (phi, dphi (3,), d2phi (3, 3)) in the variable order (s, J, J0).
    """
    phi, d_s, d_j, d_j0, h_sj, h_sj0, h_jj, h_jj0, h_j0j0 = potential_terms(
        s, jac, jac0, mu, kappa, det_growth, p, a, e, cell_powers(jac0, mu, det_growth, a)
    )
    dphi = np.empty(3)
    d2phi = np.zeros((3, 3))
    dphi[0], dphi[1], dphi[2] = d_s, d_j, d_j0
    d2phi[0, 1] = d2phi[1, 0] = h_sj
    d2phi[0, 2] = d2phi[2, 0] = h_sj0
    d2phi[1, 1] = h_jj
    d2phi[1, 2] = d2phi[2, 1] = h_jj0
    d2phi[2, 2] = h_j0j0
    return phi, dphi, d2phi


@jit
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
def potential_growth_derivatives(s, jac, jac0, kappa, det_growth, p, a, e, powers):
    """Derivatives of ``dphi = (phi_s, phi_J, phi_J0)`` with respect to ``J_G = det G``
    (``det_growth``) at fixed
    ``(s, J, J0)``, for the potential of :func:`potential_derivatives`
    (eq 3 in the variables of :mod:`gridfold.mechanics.kernels`).

    With ``c = (mu/2) J_G^(5/3)`` and ``t1 = c s J0^a J^-p`` (both ``~ J_G^(5/3)``)::

        phi_s  = c J0^a J^-p                                   -> (5/3) phi_s / J_G
        phi_J  = -p t1 / J                                     -> (5/3) phi_J / J_G
        phi_J0 = a t1/J0 - (2/3) c e J0^(-5/3) + kappa (J0/J_G - 1)
                                -> (5/3)(a t1/J0 - (2/3) c e J0^(-5/3)) / J_G - kappa J0/J_G^2

    ``powers`` are the cell's :func:`cell_powers` (``c`` and the
    powers of ``J0``).

    Returns
    -------
    tuple of float
        ``d phi_{s, J, J0} / d J_G``.
    """
    c, j0a, _, j0_53, _ = powers
    jp = negative_power(jac, p)
    t1 = c * s * j0a * jp
    d_s = (5.0 / 3.0) * c * j0a * jp / det_growth
    d_j = -(5.0 / 3.0) * p * t1 / (jac * det_growth)
    d_j0 = (5.0 / 3.0) * (
        a * t1 / jac0 - (2.0 / 3.0) * c * e * j0_53
    ) / det_growth - kappa * jac0 / (det_growth * det_growth)
    return d_s, d_j, d_j0


@jit
def growth_metric_derivatives(growth_r, growth_t, e_r, e_t, axisymmetric, dm, dg33_inv2, d_det):
    """The derivatives in (G_r, G_t) of the growth data of the energy: ``dm`` (2, 2, 2) of the
    metric ``M = G^-T G^-1`` (last index: G_r, G_t), ``dg33_inv2`` (2,) of ``G_33^-2`` (zero
    in plane strain, where ``G_33 = 1``) and ``d_det`` (2,) of ``det G``."""
    inv_gr = 1.0 / growth_r
    inv_gt = 1.0 / growth_t
    planar_tensor(-2.0 * inv_gr**3, 0.0, e_r, e_t, dm[:, :, 0])
    planar_tensor(0.0, -2.0 * inv_gt**3, e_r, e_t, dm[:, :, 1])
    dg33_inv2[:] = 0.0
    if axisymmetric:
        d_det[0] = growth_t * growth_t
        d_det[1] = 2.0 * growth_r * growth_t
        dg33_inv2[1] = -2.0 * inv_gt**3
    else:
        d_det[0] = growth_t
        d_det[1] = growth_r


@jit
def cell_energy(xe, cell_data, growth_r, growth_t, want_grad, want_hess, grad, hess):
    """Energy of one cell; fills ``grad`` (8,) and ``hess`` (8, 8) when asked
    (:func:`cell_energy_mixed` without the growth derivative)."""
    return cell_energy_mixed(
        xe, cell_data, growth_r, growth_t, want_grad, want_hess, grad, hess, False, hess
    )


@jit
def cell_energy_mixed(
    xe, cell_data, growth_r, growth_t, want_grad, want_hess, grad, hess, want_mixed, mixed
):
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
    want_mixed : bool
        Fill ``mixed`` (8, 2) with ``d grad / d(G_r, G_t)``, the mixed second derivative
        ``d2E/dx dG`` of
        :func:`gridfold.mechanics.growth_derivatives.cell_gradient_growth_derivative` (whose
        notes derive it), in the same Gauss loop (the implicit growth step needs it
        with the tangent of every growing cell). ``mixed`` is not touched otherwise (any 2-d
        array can stand in for it).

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
    m = stack_empty((2, 2))  # the metric G^-T G^-1
    planar_tensor(inv_gr**2, inv_gt**2, e_r, e_t, m)
    det_growth, g33_inv2, p, a, e = growth_constants(growth_r, growth_t, axisymmetric)

    b = stack_empty((5, 8))
    ds = stack_empty(5)
    hs = stack_empty((5, 5))
    dj = stack_empty(5)
    hj = stack_empty((5, 5))
    ds_x = stack_empty(8)
    dj_x = stack_empty(8)
    dj0_x = stack_empty(8)
    # J0 and its x-derivatives, shared by all Gauss points: the centre value in plane
    # strain, the mean dilatation axisymmetric
    b0 = stack_empty((5, 8))
    hj0 = stack_empty((5, 5))
    bq = stack_empty((4, 5, 8))
    hjq = stack_empty((4, 5, 5))
    jac0 = centre_dilatation(xe, cell_data, m, g33_inv2, b0, hj0, bq, hjq, dj0_x, ds, hs, dj)
    if not jac0 > 0.0:
        return np.inf

    energy = 0.0
    if want_grad:
        grad[:] = 0.0
    if want_hess:
        hess[:, :] = 0.0
    if want_mixed:
        mixed[:, :] = 0.0
        dm = stack_empty((2, 2, 2))
        dg33_inv2 = stack_empty(2)
        d_det = stack_empty(2)
        growth_metric_derivatives(growth_r, growth_t, e_r, e_t, axisymmetric, dm, dg33_inv2, d_det)
        m_c = stack_empty((2, 2))
        ds_c = stack_empty(5)  # d(ds/df)/dG_c
        hs_c = stack_empty((5, 5))
        dj_c = stack_empty(5)
        hj_c = stack_empty((5, 5))
        ds_cx = stack_empty(8)
    htot = stack_empty((5, 5))
    rank_u = stack_empty(8)
    rank_v = stack_empty(8)
    blocks_s = stack_empty((4, 4))  # plane strain: phi_s d2s/dx2, phi_J d2J/dx2 in node blocks
    blocks_j = stack_empty((4, 4))
    f = stack_empty(5)
    weight_dphi_dj0 = 0.0
    weight_h_j0j0 = 0.0
    cross_j0 = stack_empty(8)  # sum_q w_q (phi_sJ0 ds_x + phi_JJ0 dJ_x)
    if want_hess:
        cross_j0[:] = 0.0
        blocks_s[:, :] = 0.0
        blocks_j[:, :] = 0.0
    powers = cell_powers(jac0, mu, det_growth, a)
    for q in range(weights.shape[0]):
        point_operator_into(f, b, xe, dndx[q], n_pts[q], inv_radius[q], axisymmetric)
        s, jac = invariant_derivatives(f, m, g33_inv2, axisymmetric, ds, hs, dj, hj)
        if not jac > 0.0:
            return np.inf
        phi, d_s, d_j, d_j0, h_sj, h_sj0, h_jj, h_jj0, h_j0j0 = potential_terms(
            s, jac, jac0, mu, kappa, det_growth, p, a, e, powers
        )
        w = weights[q]
        energy += w * phi
        if not (want_grad or want_hess or want_mixed):
            continue
        bt_vector(b, ds, ds_x)
        bt_vector(b, dj, dj_x)
        if want_mixed:
            ddet_s, ddet_j, ddet_j0 = potential_growth_derivatives(
                s, jac, jac0, kappa, det_growth, p, a, e, powers
            )
            for c in range(2):
                for k in range(2):
                    for n in range(2):
                        m_c[k, n] = dm[k, n, c]
                s_c, _ = invariant_derivatives(
                    f, m_c, dg33_inv2[c], axisymmetric, ds_c, hs_c, dj_c, hj_c
                )
                bt_vector(b, ds_c, ds_cx)
                dphi_s = ddet_s * d_det[c]  # phi_ss = 0: phi is linear in s
                dphi_j = ddet_j * d_det[c] + h_sj * s_c
                dphi_j0 = ddet_j0 * d_det[c] + h_sj0 * s_c
                for r in range(8):
                    mixed[r, c] += w * (
                        dphi_s * ds_x[r] + d_s * ds_cx[r] + dphi_j * dj_x[r] + dphi_j0 * dj0_x[r]
                    )
        if want_grad:
            for r in range(8):
                grad[r] += w * (d_s * ds_x[r] + d_j * dj_x[r] + d_j0 * dj0_x[r])
        if want_hess:
            # the terms with J0 are the same x-vector dJ0/dx at every point, summed over the
            # points below
            weight_dphi_dj0 += w * d_j0
            weight_h_j0j0 += w * h_j0j0
            for r in range(8):
                cross_j0[r] += w * (h_sj0 * ds_x[r] + h_jj0 * dj_x[r])
            if axisymmetric:  # the (s, J) terms through f-space: B^T H B
                for i in range(5):
                    for j in range(5):
                        htot[i, j] = (
                            d_s * hs[i, j]
                            + d_j * hj[i, j]
                            + h_sj * (ds[i] * dj[j] + dj[i] * ds[j])
                            + h_jj * dj[i] * dj[j]
                        )
                add_btab(b, htot, w, hess)
            else:
                # plane strain: phi's second derivatives are rank-2 terms in the x-vectors
                # ds_x = B^T ds and dj_x, w (phi_sJ (ds_x dj_x^T + dj_x ds_x^T) + phi_JJ dj_x
                # dj_x^T); phi_s d2s/dx2 + phi_J d2J/dx2 go to node blocks, summed over the
                # points and spread once below
                for r in range(8):
                    rank_u[r] = w * h_sj * ds_x[r]
                    rank_v[r] = rank_u[r] + w * h_jj * dj_x[r]
                for r in range(8):
                    for c in range(8):
                        hess[r, c] += dj_x[r] * rank_v[c] + rank_u[r] * dj_x[c]
                add_plane_strain_curvature(dndx[q], m, 2.0 * w * d_s, w * d_j, blocks_s, blocks_j)
    if want_hess:
        for r in range(8):
            v = dj0_x[r]
            z = cross_j0[r]
            for c in range(8):
                hess[r, c] += z * dj0_x[c] + v * (cross_j0[c] + weight_h_j0j0 * dj0_x[c])
        if axisymmetric:
            add_mean_dilatation_hessian(bq, hjq, weights, weight_dphi_dj0, hess)
        else:  # J0 = J at the centre: its d2J/dx2 in the same blocks
            add_plane_strain_curvature(dndx[CENTRE], m, 0.0, weight_dphi_dj0, blocks_s, blocks_j)
            add_plane_strain_blocks(blocks_s, blocks_j, hess)
    return energy


@jit
def gather_cell(x, connectivity, cell):
    """The four node positions of ``cell``, (4, 2)."""
    return gather_cell_into(np.empty((4, 2)), x, connectivity, cell)


@jit
def gather_cell_into(xe, x, connectivity, cell):
    """:func:`gather_cell` into ``xe`` (4, 2); returns ``xe``."""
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


@jit
def cell_contribution(cell, x, growth_r, growth_t, grid_data, want_grad, want_hess, grad, hess):
    """The energy of one ``cell`` (arguments as for :func:`_assemble`), its gradient into
    ``grad`` (8,) and its Hessian into ``hess`` (8, 8) when asked."""
    xe = gather_cell_into(stack_empty((4, 2)), x, grid_data.connectivity, cell)
    return cell_energy(
        xe,
        cell_view(grid_data, cell),
        growth_r[cell],
        growth_t[cell],
        want_grad,
        want_hess,
        grad,
        hess,
    )


@jit
def assemble_cell(
    cell, x, growth_r, growth_t, grid_data, want_grad, want_hess, residual, csr_values
):
    """Add the residual and tangent of one ``cell`` (arguments as for :func:`_assemble`) and
    return its energy. Its temporaries are on its stack (:func:`~gridfold._jit.stack_empty`,
    which needs a function of its own: a parallel loop's body loses the literal shapes)."""
    grad = stack_empty(8)
    hess = stack_empty((8, 8))
    energy = cell_contribution(
        cell, x, growth_r, growth_t, grid_data, want_grad, want_hess, grad, hess
    )
    if want_grad:
        scatter_cell(
            cell,
            grid_data.connectivity,
            grid_data.free_index,
            grid_data.csr_positions,
            grad,
            hess,
            want_hess,
            residual,
            csr_values,
        )
    return energy


@jit
def assemble_serial(
    cells, x, growth_r, growth_t, grid_data, want_grad, want_hess, residual, csr_values
):
    """Add the energy, residual and tangent of ``cells`` on one thread, cell by cell.

    ``x`` (n_nodes, 2) are the node positions, ``growth_r``/``growth_t`` (n_cells,) the growth
    stretches; ``residual`` (n_free,) and ``csr_values`` (nnz,) are added to. The arrays are
    passed on without reference counts (:func:`~gridfold._jit.unowned`).
    """
    cells, x, growth_r, growth_t = unowned((cells, x, growth_r, growth_t))
    grid_data, residual, csr_values = unowned((grid_data, residual, csr_values))
    energy = 0.0
    for idx in range(cells.shape[0]):
        energy += assemble_cell(
            cells[idx], x, growth_r, growth_t, grid_data, want_grad, want_hess, residual, csr_values
        )
    return energy


@jit
def buffer_row(idx, wanted):
    """Row ``idx`` of a per-cell buffer, or its only row 0 where the buffer is not
    ``wanted`` (as an int64: a parallel loop's index is unsigned)."""
    return np.int64(idx) if wanted else np.int64(0)


@jit(parallel=True)
def cell_contributions(
    cells, x, growth_r, growth_t, grid_data, want_grad, want_hess, energies, grads, hessians
):
    """:func:`cell_contribution` of every cell of ``cells`` over Numba's threads, into
    ``energies`` (n,), ``grads`` (n, 8) and ``hessians`` (n, 8, 8) (one row each, unused,
    without ``want_grad`` or ``want_hess``)."""
    for idx in prange(cells.shape[0]):
        energies[idx] = cell_contribution(
            cells[idx],
            x,
            growth_r,
            growth_t,
            grid_data,
            want_grad,
            want_hess,
            grads[buffer_row(idx, want_grad)],
            hessians[buffer_row(idx, want_hess)],
        )


@jit
def scatter_contributions(
    cells, grid_data, want_grad, want_hess, grads, hessians, residual, csr_values
):
    """Add the contributions of :func:`cell_contributions` in the order of ``cells``, as
    :func:`assemble_serial` adds them."""
    if not want_grad:
        return
    for idx in range(cells.shape[0]):
        scatter_cell(
            cells[idx],
            grid_data.connectivity,
            grid_data.free_index,
            grid_data.csr_positions,
            grads[idx],
            hessians[buffer_row(idx, want_hess)],
            want_hess,
            residual,
            csr_values,
        )


@jit
def assemble_parallel(
    cells, x, growth_r, growth_t, grid_data, want_grad, want_hess, residual, csr_values
):
    """:func:`assemble_serial` with the cells computed over Numba's threads.

    Every cell's energy, gradient and Hessian go to buffers in one parallel loop, then one
    thread adds them in the order of ``cells``: the same sums in the same order as
    :func:`assemble_serial`, so the same numbers to the last bit, on any number of threads,
    and one parallel region per evaluation (no colours, no barrier between them).
    """
    cells, x, growth_r, growth_t = unowned((cells, x, growth_r, growth_t))
    grid_data, residual, csr_values = unowned((grid_data, residual, csr_values))
    n = cells.shape[0]
    energies = np.empty(n)
    grads = np.empty((n if want_grad else 1, 8))
    hessians = np.empty((n if want_hess else 1, 8, 8))
    cell_contributions(
        cells, x, growth_r, growth_t, grid_data, want_grad, want_hess, energies, grads, hessians
    )
    scatter_contributions(
        cells, grid_data, want_grad, want_hess, grads, hessians, residual, csr_values
    )
    energy = 0.0
    for idx in range(n):
        energy += energies[idx]
    return energy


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
    dalpha_x = np.empty(8)
    f, fbar = centre_deformation(xe, cell_data, b, dalpha_x, False)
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
