"""Numba kernel of one backward-Euler growth step with local condensation (eq 10).

For every growing (core) cell and given node positions x, the log growth L = log(G_r, G_t)
at the end of the step solves the two local equations

    r(L) = L - L_n - (dtau / Gamma_G) (sigma(x, G) / (4 mu_f) - sigma_bar_0) - dtau (S / G_r, 0)

(S: the additive source of eqs 13/15), by a 2x2 Newton iteration, like the return map of
plasticity. The equilibrium residual R(x) = dE/dx at G(x) then has the consistent tangent

    dR/dx = d2E/dx2 + (d2E/dx dG) diag(G) (dr/dL)^-1 (dtau / (4 mu_f Gamma_G)) dsigma/dx,

cell by cell, with the pattern of the plain tangent (but unsymmetric). Cells that do not grow
by stress (the cortex, or every cell of an elastic core) keep their prescribed G.
"""

from typing import NamedTuple

import numpy as np
from numba import prange

from .._jit import jit, stack_empty, unowned
from ..mechanics.growth_derivatives import centre_stress_derivatives
from ..mechanics.kernels import (
    buffer_row,
    cell_energy_mixed,
    cell_view,
    gather_cell_into,
    scatter_cell,
)
from ..mechanics.primitives import centre_deformation_into

LOCAL_TOLERANCE = 1e-12
LOCAL_MAX_ITERATIONS = 40

OK = 0
LOCAL_FAILURE = 1
INVERTED = 2


class GrowthStepData(NamedTuple):
    """The inputs of one implicit growth step that are constant during its Newton solve.

    Attributes
    ----------
    growing : numpy.ndarray
        Which cells grow by stress (eq 10), (n_cells,) bool.
    log_growth_start : numpy.ndarray
        log(G_r, G_t) of every cell at tau_n, (n_cells, 2).
    dtau_gamma : float
        dtau / Gamma_G.
    inv_stress_scale : float
        1 / (4 mu_f): sigma_bar = sigma / (4 mu_f) (eq 8).
    target_radial, target_tangential : float
        The law's target stresses sigma_bar_r0, sigma_bar_t0 (eq 10).
    target_tangential_cells : numpy.ndarray
        Per-cell sigma_bar_t0 at tau_n+1 (eq 14), (n_cells,), or empty when no effect sets it.
    source_increment : numpy.ndarray
        The additive source S of eqs 13/15 integrated over the step, (n_cells,), or empty.
    """

    growing: np.ndarray
    log_growth_start: np.ndarray
    dtau_gamma: float
    inv_stress_scale: float
    target_radial: float
    target_tangential: float
    target_tangential_cells: np.ndarray
    source_increment: np.ndarray


@jit(inline="always")
def local_residual_jacobian(
    log_growth,
    log_growth_start,
    gr,
    gt,
    srr,
    stt,
    d_dgrowth,
    step,
    target_t,
    source_dtau,
    local_residual,
    jac_inv,
):
    """The local equations r(L) (module docstring) of one cell into ``local_residual`` (2,)
    and ``jac_inv`` = (dr/dL)^-1 (2, 2), from its growth ``(gr, gt) = exp(log_growth)``, its
    centre stresses ``srr``, ``stt`` and their growth derivatives ``d_dgrowth`` (2, 2)
    (d(sigma_rr, sigma_tt)/d(G_r, G_t)). Shared by the 2D and the 3D (slab) local updates.

    Returns
    -------
    float
        max |r|.
    """
    dtau_gamma = step.dtau_gamma
    inv_4muf = step.inv_stress_scale
    target_r = step.target_radial
    local_residual[0] = (
        log_growth[0]
        - log_growth_start[0]
        - dtau_gamma * (srr * inv_4muf - target_r)
        - source_dtau / gr
    )
    local_residual[1] = (
        log_growth[1] - log_growth_start[1] - dtau_gamma * (stt * inv_4muf - target_t)
    )
    # dr/dL: the stress depends on G = exp(log_growth)
    a00 = 1.0 - dtau_gamma * inv_4muf * d_dgrowth[0, 0] * gr + source_dtau / gr
    a01 = -dtau_gamma * inv_4muf * d_dgrowth[0, 1] * gt
    a10 = -dtau_gamma * inv_4muf * d_dgrowth[1, 0] * gr
    a11 = 1.0 - dtau_gamma * inv_4muf * d_dgrowth[1, 1] * gt
    inv_det = 1.0 / (a00 * a11 - a01 * a10)
    jac_inv[0, 0] = a11 * inv_det
    jac_inv[0, 1] = -a01 * inv_det
    jac_inv[1, 0] = -a10 * inv_det
    jac_inv[1, 1] = a00 * inv_det
    return max(abs(local_residual[0]), abs(local_residual[1]))


@jit(inline="always")
def damped_local_step(log_growth, jac_inv, local_residual):
    """The Newton update of the local equations, damped to |d log G| <= 0.5, in place."""
    delta0 = -(jac_inv[0, 0] * local_residual[0] + jac_inv[0, 1] * local_residual[1])
    delta1 = -(jac_inv[1, 0] * local_residual[0] + jac_inv[1, 1] * local_residual[1])
    scale = min(1.0, 0.5 / max(abs(delta0), abs(delta1), 1e-300))  # |dlog G| <= 0.5
    log_growth[0] += scale * delta0
    log_growth[1] += scale * delta1


@jit(inline="always")
def add_condensed_growth(jac_inv, d_dx, step, growth_r, growth_t, mixed, hess, dgdx):
    """``hess`` (n, n) += (d2E/dx dG) dG/dx, the condensed part of the tangent of a growing
    cell, with ``dG/dx = diag(G) (dr/dL)^-1 (dtau / (4 mu_f Gamma)) dsigma/dx``; ``mixed``
    (n, 2) is d grad / d(G_r, G_t), ``d_dx`` (2, n) d(sigma_rr, sigma_tt)/dx; ``dgdx`` (2, n)
    is scratch (the caller's stack)."""
    n = hess.shape[0]
    scale = step.dtau_gamma * step.inv_stress_scale
    for c in range(n):
        v0 = scale * (jac_inv[0, 0] * d_dx[0, c] + jac_inv[0, 1] * d_dx[1, c])
        v1 = scale * (jac_inv[1, 0] * d_dx[0, c] + jac_inv[1, 1] * d_dx[1, c])
        dgdx[0, c] = growth_r * v0
        dgdx[1, c] = growth_t * v1
    for r in range(n):
        for c in range(n):
            hess[r, c] += mixed[r, 0] * dgdx[0, c] + mixed[r, 1] * dgdx[1, c]


@jit(inline="always")
def local_growth_update(
    xe, cell_data, log_growth_start, step, target_t, source_dtau, log_growth, jac_inv, d_dx, want_dx
):
    """Solve the local equations r(L) = 0 (module docstring) in place for one cell.

    ``cell_data`` are the cell's inputs, ``log_growth_start`` (2,) its L at tau_n, ``step``
    the :class:`GrowthStepData`, ``target_t`` and ``source_dtau`` the cell's sigma_bar_t0 and
    integrated source. Fills ``jac_inv`` = (dr/dL)^-1 and, if ``want_dx`` (for the tangent),
    ``d_dx`` = dsigma/dx at the solution. Returns a status code (OK, LOCAL_FAILURE,
    INVERTED).

    The centre deformation (F at the centre, the F-bar factor of the stress) depends on ``xe``
    only, so it is computed once for all iterations."""
    b = stack_empty((5, 8))
    dalpha_x = stack_empty(8)
    f = stack_empty(5)
    alpha = centre_deformation_into(f, xe, cell_data, b, dalpha_x, want_dx)
    d_dgrowth = stack_empty((2, 2))
    local_residual = stack_empty(2)
    norm_old = np.inf
    for _ in range(LOCAL_MAX_ITERATIONS):
        gr, gt = np.exp(log_growth[0]), np.exp(log_growth[1])
        srr, stt = centre_stress_derivatives(
            cell_data, f, b, alpha, dalpha_x, gr, gt, d_dx, d_dgrowth, False
        )
        if not np.isfinite(srr):
            return INVERTED
        norm = local_residual_jacobian(
            log_growth,
            log_growth_start,
            gr,
            gt,
            srr,
            stt,
            d_dgrowth,
            step,
            target_t,
            source_dtau,
            local_residual,
            jac_inv,
        )
        if norm < LOCAL_TOLERANCE:
            if want_dx:  # dsigma/dx at the solution, once
                centre_stress_derivatives(
                    cell_data, f, b, alpha, dalpha_x, gr, gt, d_dx, d_dgrowth, True
                )
            return OK
        if norm > norm_old and norm > 1e3 * LOCAL_TOLERANCE:
            return LOCAL_FAILURE
        norm_old = norm
        damped_local_step(log_growth, jac_inv, local_residual)
    return LOCAL_FAILURE


@jit
def step_cell_contribution(
    cell,
    x,
    growth_r,
    growth_t,
    log_growth_local,
    grid_data,
    step,
    want_hess,
    grad,
    hess,
    status,
):
    """One cell of :func:`assemble_step_serial` (the same arguments, for ``cell``) up to its
    scatter: the local growth update, then its residual into ``grad`` (8,) and its condensed
    tangent into ``hess`` (8, 8) if ``want_hess``. Returns whether they are to be added (no
    failed local update, no inverted cell). Its temporaries are on its stack
    (:func:`~gridfold._jit.stack_empty`, which needs a function of its own: a parallel loop's
    body loses the literal shapes)."""
    has_target_field = step.target_tangential_cells.shape[0] > 0
    has_source = step.source_increment.shape[0] > 0
    growing = step.growing
    xe = gather_cell_into(stack_empty((4, 2)), x, grid_data.connectivity, cell)
    cell_data = cell_view(grid_data, cell)
    jac_inv = stack_empty((2, 2))
    d_dx = stack_empty((2, 8))
    if growing[cell]:
        tt = step.target_tangential_cells[cell] if has_target_field else step.target_tangential
        src = step.source_increment[cell] if has_source else 0.0
        code = local_growth_update(
            xe,
            cell_data,
            step.log_growth_start[cell],
            step,
            tt,
            src,
            log_growth_local[cell],
            jac_inv,
            d_dx,
            want_hess,
        )
        status[cell] = code
        if code != OK:
            return False
        growth_r[cell] = np.exp(log_growth_local[cell, 0])
        growth_t[cell] = np.exp(log_growth_local[cell, 1])
    # with the tangent, d2E/dx dG of a growing cell comes from the same Gauss loop
    condense = want_hess and growing[cell]
    mixed = stack_empty((8, 2))  # written only if condense
    energy = cell_energy_mixed(
        xe,
        cell_data,
        growth_r[cell],
        growth_t[cell],
        True,
        want_hess,
        grad,
        hess,
        condense,
        mixed,
    )
    if not np.isfinite(energy):
        status[cell] = INVERTED
        return False
    if condense:
        add_condensed_growth(
            jac_inv, d_dx, step, growth_r[cell], growth_t[cell], mixed, hess, stack_empty((2, 8))
        )
    return True


@jit
def step_cell(
    cell,
    x,
    growth_r,
    growth_t,
    log_growth_local,
    grid_data,
    step,
    want_hess,
    residual,
    csr_values,
    status,
):
    """One cell of :func:`assemble_step_serial` (the same arguments, for ``cell``):
    :func:`step_cell_contribution`, then its scatter."""
    grad = stack_empty(8)
    hess = stack_empty((8, 8))
    if step_cell_contribution(
        cell,
        x,
        growth_r,
        growth_t,
        log_growth_local,
        grid_data,
        step,
        want_hess,
        grad,
        hess,
        status,
    ):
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


@jit
def assemble_step_serial(
    cells,
    x,
    growth_r,
    growth_t,
    log_growth_local,
    grid_data,
    step,
    want_hess,
    residual,
    csr_values,
    status,
):
    """Residual (and condensed tangent) of one implicit growth step over ``cells``, cell by
    cell on one thread.

    ``growth_r``/``growth_t`` hold the prescribed growth of non-growing cells and receive the
    local solution of growing ones; ``log_growth_local`` (n_cells, 2) is the local start and
    solution.
    ``step`` is the :class:`GrowthStepData`; ``residual`` and ``csr_values`` are added to.
    ``status[cell]`` receives the local status. The arrays are passed on without reference
    counts (:func:`~gridfold._jit.unowned`).
    """
    cells, x, growth_r, growth_t = unowned((cells, x, growth_r, growth_t))
    log_growth_local, grid_data, step = unowned((log_growth_local, grid_data, step))
    residual, csr_values, status = unowned((residual, csr_values, status))
    for idx in range(cells.shape[0]):
        step_cell(
            cells[idx],
            x,
            growth_r,
            growth_t,
            log_growth_local,
            grid_data,
            step,
            want_hess,
            residual,
            csr_values,
            status,
        )


@jit(parallel=True)
def step_cell_contributions(
    cells,
    x,
    growth_r,
    growth_t,
    log_growth_local,
    grid_data,
    step,
    want_hess,
    added,
    grads,
    hessians,
    status,
):
    """:func:`step_cell_contribution` of every cell of ``cells`` over Numba's threads, into
    ``added`` (n,) bool, ``grads`` (n, 8) and ``hessians`` (n, 8, 8) (one row, unused,
    without ``want_hess``)."""
    for idx in prange(cells.shape[0]):
        added[idx] = step_cell_contribution(
            cells[idx],
            x,
            growth_r,
            growth_t,
            log_growth_local,
            grid_data,
            step,
            want_hess,
            grads[idx],
            hessians[buffer_row(idx, want_hess)],
            status,
        )


@jit
def assemble_step_parallel(
    cells,
    x,
    growth_r,
    growth_t,
    log_growth_local,
    grid_data,
    step,
    want_hess,
    residual,
    csr_values,
    status,
):
    """:func:`assemble_step_serial` with the cells computed over Numba's threads: every
    cell's residual and tangent go to buffers in one parallel loop, then one thread adds them
    in the order of ``cells``, as the serial kernel does (the same numbers to the last bit,
    on any number of threads; one parallel region per evaluation)."""
    cells, x, growth_r, growth_t = unowned((cells, x, growth_r, growth_t))
    log_growth_local, grid_data, step = unowned((log_growth_local, grid_data, step))
    residual, csr_values, status = unowned((residual, csr_values, status))
    n = cells.shape[0]
    added = np.empty(n, dtype=np.bool_)
    grads = np.empty((n, 8))
    hessians = np.empty((n if want_hess else 1, 8, 8))
    step_cell_contributions(
        cells,
        x,
        growth_r,
        growth_t,
        log_growth_local,
        grid_data,
        step,
        want_hess,
        added,
        grads,
        hessians,
        status,
    )
    for idx in range(n):
        if added[idx]:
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
