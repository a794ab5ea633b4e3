"""Small jitted building blocks shared by the kernels of the energy
(:mod:`~gridfold.mechanics.kernels`), its growth derivatives
(:mod:`~gridfold.mechanics.growth_derivatives`) and the growth step
(:mod:`~gridfold.growth.step_kernel`), each written once.

* :func:`point_operator`: ``f = (F11, F12, F21, F22, F33)`` at one point and ``B = df/dx_e``;
* :func:`invariant_derivatives`: ``s = |F G^-1|^2`` and ``J = det F`` with their
  f-derivatives;
* :func:`bt_vector`, :func:`add_btab`: ``B^T v`` and ``B^T A B`` in plain loops;
* :func:`add_plane_strain_curvature`, :func:`add_plane_strain_blocks`: the curvature terms
  of a plane-strain point's Hessian in node blocks, without ``B``;
* :func:`planar_tensor`: ``G^-1`` and the metric ``G^-T G^-1`` (eq 4), and their
  derivatives;
* :func:`growth_constants`: ``det G``, ``G_33^-2`` and the exponents of the potential;
* :func:`elastic_deformation`: ``F* = F G^-1`` (eq 1);
* :func:`cauchy_stress`: the Cauchy stress of eq 2 for ``F*``;
* the F-bar preamble of a cell, written once for the energy, its growth derivatives, the
  stress and the growth step: :func:`mean_dilatation` (and its Hessian,
  :func:`add_mean_dilatation_hessian`), :func:`centre_dilatation` (``J0`` of the energy) and
  :func:`centre_deformation` (``F`` at the centre and the F-bar factor of the stress).

The helpers called at every Gauss point, and :func:`centre_deformation_into` (repeated by
the local growth update of every core cell), are inlined into their callers by Numba
(``inline="always"``): a call passes each array as a dozen scalars and checks the owner of
each, which cost more than the helper's arithmetic (the energy kernel took 1.7 times as long
with them called, benchmarks/kernels.py; the local update of a cell 1.4 times as long).
The larger per-cell helpers stay calls: inlined into every kernel they made the test suite's
compilation 20-30 % longer for no gain that stood out of this machine's noise.
"""

import numpy as np

from .._jit import jit, stack_empty

CENTRE = -1
"""Index of the cell centre among the points of a cell (its Gauss points, then the centre;
:class:`~gridfold.mechanics.geometry.CellGeometry`)."""


@jit
def point_operator(b, xe, dndx, n_q, inv_radius, axisymmetric):
    """Fill b (5, 8) with df/dx_e at one point of a cell and return f (5,).

    ``f = (F11, F12, F21, F22, F33)`` is linear in the node positions ``xe`` (4, 2): the
    in-plane gradient from the shape gradients ``dndx`` (4, 2) at the point, ``F33 = rho / P``
    axisymmetric (shape values ``n_q`` (4,), ``inv_radius`` = 1/P), 1 in plane strain.
    ``f`` is a new array; :func:`point_operator_into` writes it into one given.
    """
    return point_operator_into(np.empty(5), b, xe, dndx, n_q, inv_radius, axisymmetric)


@jit(inline="always")
def point_operator_into(f, b, xe, dndx, n_q, inv_radius, axisymmetric):
    """:func:`point_operator` into ``f`` (5,); returns ``f``."""
    f[:] = 0.0
    b[:, :] = 0.0
    for node in range(4):
        for i in range(2):
            for k in range(2):
                f[2 * i + k] += xe[node, i] * dndx[node, k]
                b[2 * i + k, 2 * node + i] = dndx[node, k]
    if axisymmetric:
        for node in range(4):
            f[4] += n_q[node] * xe[node, 0] * inv_radius
            b[4, 2 * node] = n_q[node] * inv_radius
    else:
        f[4] = 1.0
    return f


@jit(inline="always")
def invariant_derivatives(f, m, g33_inv2, axisymmetric, ds, hs, dj, hj):
    """s = |F G^-1|^2 (stretched part) and J = det F with their f-derivatives."""
    f11, f12, f21, f22, f33 = f[0], f[1], f[2], f[3], f[4]
    s = 0.0
    ds[:] = 0.0
    hs[:, :] = 0.0
    for i in range(2):
        for k in range(2):
            fm = f[2 * i] * m[0, k] + f[2 * i + 1] * m[1, k]
            s += fm * f[2 * i + k]
            ds[2 * i + k] = 2.0 * fm
            for n in range(2):
                hs[2 * i + k, 2 * i + n] = 2.0 * m[k, n]
    det2 = f11 * f22 - f12 * f21
    jac = det2 * f33
    dj[0] = f22 * f33
    dj[1] = -f21 * f33
    dj[2] = -f12 * f33
    dj[3] = f11 * f33
    dj[4] = det2
    hj[:, :] = 0.0
    hj[0, 3] = hj[3, 0] = f33
    hj[1, 2] = hj[2, 1] = -f33
    if axisymmetric:
        s += f33 * f33 * g33_inv2
        ds[4] = 2.0 * f33 * g33_inv2
        hs[4, 4] = 2.0 * g33_inv2
        hj[0, 4] = hj[4, 0] = f22
        hj[3, 4] = hj[4, 3] = f11
        hj[1, 4] = hj[4, 1] = -f21
        hj[2, 4] = hj[4, 2] = -f12
    return s, jac


@jit(inline="always")
def add_btab(b, mat, scale, out):
    """out += scale * b.T @ mat @ b for b (5, 8), mat (5, 5), in plain loops (no BLAS call)."""
    mat_b = stack_empty((5, 8))
    mat_b[:, :] = 0.0
    for i in range(5):
        for j in range(5):
            mat_ij = mat[i, j]
            if mat_ij != 0.0:
                for c in range(8):
                    mat_b[i, c] += mat_ij * b[j, c]
    for i in range(5):
        for r in range(8):
            bir = b[i, r] * scale
            if bir != 0.0:
                for c in range(8):
                    out[r, c] += bir * mat_b[i, c]


@jit(inline="always")
def add_plane_strain_curvature(dndx, m, scale_s, scale_j, blocks_s, blocks_j):
    """The parts ``phi_s d2s/dx2`` and ``phi_J d2J/dx2`` of a plane-strain point's Hessian in
    node blocks, without ``B``: with ``D = dndx`` (4, 2), ``s = |F G^-1|^2`` gives
    ``d2s/dx_ai dx_bj = 2 delta_ij (D M D^T)_ab`` and ``J = det F`` gives
    ``d2J/dx_a dy_b = A_ab = D_a0 D_b1 - D_a1 D_b0`` (``-A_ab`` for ``y_a, x_b``, 0 within
    x or y). ``blocks_s`` (4, 4) += ``scale_s D M D^T``, ``blocks_j`` (4, 4) +=
    ``scale_j A``; :func:`add_plane_strain_blocks` spreads them over the (8, 8) Hessian once
    per cell (168 flops a point; ``B^T H B`` over the non-zeros of ``B`` took 696)."""
    for a in range(4):
        dm0 = scale_s * (dndx[a, 0] * m[0, 0] + dndx[a, 1] * m[1, 0])
        dm1 = scale_s * (dndx[a, 0] * m[0, 1] + dndx[a, 1] * m[1, 1])
        da0 = scale_j * dndx[a, 0]
        da1 = scale_j * dndx[a, 1]
        for b in range(4):
            blocks_s[a, b] += dm0 * dndx[b, 0] + dm1 * dndx[b, 1]
            blocks_j[a, b] += da0 * dndx[b, 1] - da1 * dndx[b, 0]


@jit(inline="always")
def add_plane_strain_blocks(blocks_s, blocks_j, out):
    """``out`` (8, 8) += the node blocks of :func:`add_plane_strain_curvature`: ``blocks_s``
    on the x-x and y-y entries, ``blocks_j`` on x-y and its negative on y-x."""
    for a in range(4):
        for b in range(4):
            out[2 * a, 2 * b] += blocks_s[a, b]
            out[2 * a + 1, 2 * b + 1] += blocks_s[a, b]
            out[2 * a, 2 * b + 1] += blocks_j[a, b]
            out[2 * a + 1, 2 * b] -= blocks_j[a, b]


@jit(inline="always")
def bt_vector(b, v, out):
    """out = b.T @ v for b (5, 8)."""
    for r in range(8):
        acc = 0.0
        for i in range(5):
            acc += b[i, r] * v[i]
        out[r] = acc


@jit(inline="always")
def planar_tensor(c_r, c_t, e_r, e_t, out):
    """``out`` (2, 2) = c_r e_r e_r^T + c_t e_t e_t^T in the x-y basis.

    With ``(1/G_r, 1/G_t)`` this is G^-1 (eq 4), with ``(G_r^-2, G_t^-2)`` the metric
    ``M = G^-T G^-1`` of the energy, with their derivatives in (G_r, G_t) their derivatives.
    """
    for k in range(2):
        for n in range(2):
            out[k, n] = c_r * e_r[k] * e_r[n] + c_t * e_t[k] * e_t[n]


@jit(inline="always")
def growth_constants(growth_r, growth_t, axisymmetric):
    """The growth-dependent scalars of :func:`~gridfold.mechanics.kernels.potential_derivatives`.

    Returns
    -------
    tuple
        ``(det_growth, g33_inv2, p, a, e)``: ``det G`` (``G_r G_t`` in plane strain,
        ``G_r G_t^2`` axisymmetric), ``G_33^-2`` (1 in plane strain) and the exponents of the
        docstring of :mod:`~gridfold.mechanics.kernels`.
    """
    if axisymmetric:
        inv_gt = 1.0 / growth_t
        return growth_r * growth_t * growth_t, inv_gt * inv_gt, 2.0 / 3.0, 0.0, 0.0
    return growth_r * growth_t, 1.0, 1.0, 1.0 / 3.0, 1.0


@jit
def elastic_deformation(f, ginv, inv_gt, axisymmetric, fe):
    """``fe`` (3, 3) = F* = F G^-1 (eq 1) from ``f`` (5,) of :func:`point_operator` and
    ``ginv`` = G^-1 (2, 2); ``F*_33 = F_33 / G_t`` axisymmetric (``inv_gt`` = 1/G_t), 1 in
    plane strain."""
    fe[:, :] = 0.0
    for i in range(2):
        for k in range(2):
            fe[i, k] = f[2 * i] * ginv[0, k] + f[2 * i + 1] * ginv[1, k]
    fe[2, 2] = f[4] * inv_gt if axisymmetric else 1.0


@jit
def cauchy_stress(fe, mu, kappa, bl, sig):
    """The Cauchy stress of the neo-Hookean energy (eqs 2-3) for the elastic deformation F*.

    ``sigma = mu J*^(-5/3) (b - tr(b)/3 I) + kappa (J* - 1) I`` with ``b = F* F*^T``.
    ``fe`` (3, 3) is F* (``J* > 0`` is the caller's to check); ``bl`` (3, 3) receives b and
    ``sig`` (3, 3) sigma.

    Returns
    -------
    tuple of float
        ``(J*, iso, tr b)`` with ``iso = mu J*^(-5/3)``, for derivatives of sigma.
    """
    jac = (fe[0, 0] * fe[1, 1] - fe[0, 1] * fe[1, 0]) * fe[2, 2]
    bl[:, :] = 0.0
    for i in range(3):
        for j in range(3):
            for k in range(3):
                bl[i, j] += fe[i, k] * fe[j, k]
    i1 = bl[0, 0] + bl[1, 1] + bl[2, 2]
    iso = mu * jac ** (-5.0 / 3.0)
    vol = kappa * (jac - 1.0)
    for i in range(3):
        for j in range(3):
            sig[i, j] = iso * bl[i, j]
        sig[i, i] += vol - iso * i1 / 3.0
    return jac, iso, i1


@jit
def mean_dilatation(xe, cell_data, bq, hjq, djbar_x):
    """The weighted mean ``Jbar = sum_q w_q J_q / sum_q w_q`` over the Gauss points of a cell
    (its current over its reference volume; exactly with the 2x2 rule, which integrates
    both) and its x-derivative ``djbar_x`` (8,). ``bq`` (4, 5, 8) and ``hjq`` (4, 5, 5)
    receive ``B_q`` and ``d2J_q/df2`` (first ``n_gauss`` rows) for the second derivative
    (:func:`add_mean_dilatation_hessian`).

    Axisymmetric grids only. Returns 0 if some ``J_q <= 0`` (an inverted cell).
    """
    ds = stack_empty(5)
    hs = stack_empty((5, 5))
    dj = stack_empty(5)
    dj_x = stack_empty(8)
    f = stack_empty(5)
    m = stack_empty((2, 2))
    m[:, :] = 0.0  # J does not depend on the growth
    dndx = cell_data.shape_gradients
    n_pts = cell_data.shape_values
    inv_radius = cell_data.inverse_radius
    weights = cell_data.weights
    total = weights.sum()
    jbar = 0.0
    djbar_x[:] = 0.0
    for q in range(weights.shape[0]):
        point_operator_into(f, bq[q], xe, dndx[q], n_pts[q], inv_radius[q], True)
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
    (``weights`` (n_gauss,): the cell's Gauss weights)."""
    total = weights.sum()
    for q in range(weights.shape[0]):
        add_btab(bq[q], hjq[q], scale * weights[q] / total, out)


@jit
def centre_dilatation(xe, cell_data, m, g33_inv2, b0, hj0, bq, hjq, dj0_x, ds, hs, dj):
    """``J0`` of the F-bar energy of a cell and ``dJ0/dx`` into ``dj0_x`` (8,).

    Plane strain: ``J`` at the cell centre, with ``B`` and ``d2J/df2`` there into ``b0``
    (5, 8) and ``hj0`` (5, 5) for the Hessian; axisymmetric: the mean dilatation
    (:func:`mean_dilatation`, into ``bq``, ``hjq``). ``m``, ``g33_inv2`` are the metric of the
    energy (``J`` does not depend on them); ``ds`` (5,), ``hs`` (5, 5), ``dj`` (5,) are
    scratch. Returns ``J0`` (not positive for an inverted cell).
    """
    if cell_data.axisymmetric:
        return mean_dilatation(xe, cell_data, bq, hjq, dj0_x)
    f0 = point_operator_into(
        stack_empty(5),
        b0,
        xe,
        cell_data.shape_gradients[CENTRE],
        cell_data.shape_values[CENTRE],
        cell_data.inverse_radius[CENTRE],
        False,
    )
    _, jac0 = invariant_derivatives(f0, m, g33_inv2, False, ds, hs, dj, hj0)
    bt_vector(b0, dj, dj0_x)
    return jac0


@jit
def centre_deformation(xe, cell_data, b, dalpha_x, want_dalpha):
    """``f`` of ``F`` at the cell centre (its ``B`` into ``b`` (5, 8)) and the F-bar factor of
    the stress there, ``alpha = (Jbar / J_c)^(1/3)`` axisymmetric (1 in plane strain), with
    ``dalpha/dx`` into ``dalpha_x`` (8,) if ``want_dalpha`` (zero in plane strain).

    They depend on the node positions only: the local growth iterations of a cell
    (:mod:`gridfold.growth.step_kernel`) compute them once, with
    :func:`centre_deformation_into`.

    Returns
    -------
    tuple
        ``(f (5,), alpha)``; ``alpha`` is NaN for an inverted cell (``Jbar`` or ``J_c`` not
        positive).
    """
    f = np.empty(5)
    return f, centre_deformation_into(f, xe, cell_data, b, dalpha_x, want_dalpha)


@jit(inline="always")
def centre_deformation_into(f, xe, cell_data, b, dalpha_x, want_dalpha):
    """:func:`centre_deformation` with ``f`` (5,) given: returns ``alpha``."""
    axisymmetric = cell_data.axisymmetric
    point_operator_into(
        f,
        b,
        xe,
        cell_data.shape_gradients[CENTRE],
        cell_data.shape_values[CENTRE],
        cell_data.inverse_radius[CENTRE],
        axisymmetric,
    )
    dalpha_x[:] = 0.0
    if not axisymmetric:
        return 1.0
    bq = stack_empty((4, 5, 8))
    hjq = stack_empty((4, 5, 5))
    jbar = mean_dilatation(xe, cell_data, bq, hjq, dalpha_x)
    jc = (f[0] * f[3] - f[1] * f[2]) * f[4]
    if not (jbar > 0.0 and jc > 0.0):
        return np.nan
    alpha = (jbar / jc) ** (1.0 / 3.0)
    if want_dalpha:
        djc = stack_empty(5)
        djc[0] = f[3] * f[4]
        djc[1] = -f[2] * f[4]
        djc[2] = -f[1] * f[4]
        djc[3] = f[0] * f[4]
        djc[4] = f[0] * f[3] - f[1] * f[2]
        djc_x = stack_empty(8)
        bt_vector(b, djc, djc_x)
        for r in range(8):
            dalpha_x[r] = alpha / 3.0 * (dalpha_x[r] / jbar - djc_x[r] / jc)
    return alpha
