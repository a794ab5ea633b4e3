"""One backward-Euler step of stress-driven growth as an equilibrium problem for Newton."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..mechanics import HyperelasticOperator
from ..mechanics.operator3d import SlabOperator
from . import step_kernel, step_kernel3d
from .model import GrowthModel

_EMPTY = np.zeros(0)


def bdf2_start(current: np.ndarray, previous: np.ndarray, omega: float):
    """The variable-step BDF2 step as a backward-Euler one: ``(L*, weight)`` such that
    ``L_n+1 = L* + weight dtau f(L_n+1)`` is BDF2 from ``previous`` (tau_n-1) and
    ``current`` (tau_n) with the step ratio ``omega = dtau / (tau_n - tau_n-1)``:
    ``L* = ((1+w)^2 L_n - w^2 L_n-1) / (1+2w)``, ``weight = (1+w) / (1+2w)``."""
    start = ((1 + omega) ** 2 * current - omega**2 * previous) / (1 + 2 * omega)
    return start, (1 + omega) / (1 + 2 * omega)


def bdf2_source_history(omega: float, previous_integral: np.ndarray) -> np.ndarray:
    """What a variable-step BDF2 step subtracts from the exact integral ``I_n+1`` of an
    additive source over the step: ``w^2/(1+2w) I_n``, with ``I_n`` its integral over the
    step before (``previous_integral``). The source's share of the step,
    ``I_n+1 - w^2/(1+2w) I_n``, is then what BDF2 gives the source alone from the exact
    history (``S_n+1 - L*`` for ``L = S``, the source's antiderivative): it equals
    ``dtau (1+w)/(1+2w) s(tau_n+1)`` for a source linear in tau (eqs 13, 15). The exact
    integral times the BDF2 weight, ``(1+w)/(1+2w) I_n+1``, is off by O(dtau^2 ds/dtau)
    per step: first order."""
    return omega**2 / (1 + 2 * omega) * np.asarray(previous_integral, dtype=float)


def step_assemblers(op: HyperelasticOperator | SlabOperator):
    """The (serial, parallel) kernels of the implicit step for ``op``'s cells: the bilinear
    quads' (:mod:`~gridfold.growth.step_kernel`) or the slab's hexahedra
    (:mod:`~gridfold.growth.step_kernel3d`). Chosen here, not by the operator, because the
    step kernels belong to the growth layer, above the mechanics."""
    if isinstance(op, SlabOperator):
        return step_kernel3d.assemble_step3d_serial, step_kernel3d.assemble_step3d_parallel
    return step_kernel.assemble_step_serial, step_kernel.assemble_step_parallel


class ImplicitGrowthStep:
    """Equilibrium of the step tau_n -> tau_n + dtau with the core growth condensed out.

    The unknowns are the free node positions, as for :class:`HyperelasticOperator`; every
    evaluation first solves the local growth update of each core cell
    (:mod:`gridfold.growth.step_kernel`). The tangent is the consistent condensed one, so Newton
    converges quadratically for any dtau / Gamma_G; it is unsymmetric and there is no energy,
    so the line search uses the residual norm.

    Parameters
    ----------
    op : HyperelasticOperator or SlabOperator
        The mechanics of the grid (2D, or the 3D slab); its ``growth_r``/``growth_t`` are
        overwritten.
    model : GrowthModel
        Growth law and effects.
    viscosity : float
        Optional regularisation (0: off): a viscous drag on the nodes,
        ``viscosity * mu_max * A_node / length**2 * (x - x_n) / dtau``, i.e. displacements
        of the scale ``length`` relax on the time scale ``viscosity`` (in tau). It makes a
        step well posed where the quasi-static equilibrium has a limit point (an elastic
        snap into a fold or crease), at the price of resolving that snap in time; it changes
        nothing in the limit viscosity -> 0. A scene chooses it explicitly.
    length : float
        The length of the viscous regularisation (the cortex thickness).

    Attributes
    ----------
    source_increment : numpy.ndarray
        After :meth:`prepare`: the integral of the additive sources (eqs 13, 15) over the
        step per cell, or an empty array when none acts.
    target_tangential_cells : numpy.ndarray
        After :meth:`prepare`: the per-cell target sigma_bar_t0 at the end of the step
        (eq 14), or an empty array when no effect sets one.
    """

    symmetric = False

    def __init__(
        self,
        op: HyperelasticOperator | SlabOperator,
        model: GrowthModel,
        viscosity: float = 0.0,
        length: float = 1.0,
    ):
        self.op = op
        self.model = model
        self.viscosity = float(viscosity)
        if self.viscosity < 0:
            msg = f"viscosity must be >= 0, got {viscosity!r}"
            raise ValueError(msg)
        if self.viscosity:
            # lumped node areas (an equal share of each cell's reference volume per corner),
            # free dofs only
            corners = op.grid.connectivity.shape[1]
            dimension = op.dofs.prescribed_displacement.shape[1]
            area = np.zeros(op.grid.n_nodes)
            np.add.at(
                area,
                op.grid.connectivity.ravel(),
                np.repeat(op.geometry.volume / corners, corners),
            )
            per_dof = np.repeat(area, dimension)[op.dofs.free_mask]
            self._drag = self.viscosity * op.shear_modulus.max() * per_dof / length**2
            self._diagonal = op.pattern.diagonal_positions
        self.growing = model.growing.astype(np.bool_)
        self._assemblers = step_assemblers(op)
        self.status = np.zeros(op.grid.n_cells, dtype=np.int64)

    @property
    def n_free(self) -> int:
        return self.op.n_free

    @property
    def force_scale(self) -> float:
        return self.op.force_scale

    @property
    def min_cell_size(self) -> float:
        return self.op.min_cell_size

    @property
    def fill_reducing_ordering(self) -> np.ndarray:
        return self.op.fill_reducing_ordering

    @property
    def band_ordering(self) -> np.ndarray:
        return self.op.band_ordering

    def max_step_fraction(self, u: np.ndarray, step: np.ndarray) -> float:
        """Collision-free fraction of ``step`` (see :class:`HyperelasticOperator`)."""
        return self.op.max_step_fraction(u, step)

    def prepare(
        self,
        log_growth_start: np.ndarray,
        tau_next: float,
        dtau: float,
        u_start: np.ndarray | None = None,
        previous: tuple[np.ndarray, float] | None = None,
    ) -> None:
        """Set up the step from log G at tau_n (n_cells, 2) to tau_next = tau_n + dtau;
        ``u_start`` (the positions at tau_n) is needed with a viscosity.

        With ``previous`` = (log G at tau_n-1, tau_n - tau_n-1) the step is the variable-step
        BDF2 one instead of backward Euler. With omega = dtau / (tau_n - tau_n-1), BDF2

            (1+2w)/(1+w) L_n+1 - (1+w) L_n + w^2/(1+w) L_n-1 = dtau f(L_n+1)

        is backward Euler from the start ``L* = ((1+w)^2 L_n - w^2 L_n-1) / (1+2w)`` with the
        step ``dtau (1+w)/(1+2w)`` (:attr:`log_growth_start`, :attr:`dtau_effective`), so
        the same local update and condensed tangent solve it. The additive sources enter
        as the exact integral over the step less :func:`bdf2_source_history` (BDF2 applied
        to the source alone, from its exact history).
        """
        model = self.model
        if self.viscosity and u_start is None:
            raise ValueError("a viscous step needs the positions at the start of the step")
        self.u_start = None if u_start is None else np.array(u_start, dtype=float)
        start = np.array(log_growth_start, dtype=float)
        weight = 1.0  # dtau_effective / dtau
        if previous is not None:
            grow = self.growing
            start[grow], weight = bdf2_start(start[grow], previous[0][grow], dtau / previous[1])
        self.log_growth_start = np.ascontiguousarray(start)
        self._log_growth_local = self.log_growth_start.copy()
        self.dtau = dtau
        self.dtau_effective = weight * dtau
        self.tau_next = tau_next
        growth_r = np.exp(self.log_growth_start[:, 0])
        growth_t = np.exp(self.log_growth_start[:, 1])
        model.prescribed_growth(tau_next, growth_r, growth_t)
        self._log_growth_local[~self.growing, 0] = np.log(growth_r[~self.growing])
        self._log_growth_local[~self.growing, 1] = np.log(growth_t[~self.growing])
        self.op.growth_r, self.op.growth_t = growth_r, growth_t
        target_t = model.tangential_target(tau_next)
        tau_n = tau_next - dtau
        source = model.radial_source_integral(tau_n, tau_next)
        if source is not None:
            source = np.asarray(source, dtype=float)
            if previous is not None:
                source = source - bdf2_source_history(
                    dtau / previous[1], model.radial_source_integral(tau_n - previous[1], tau_n)
                )
        self.source_increment = _EMPTY if source is None else np.ascontiguousarray(source)
        self.target_tangential_cells = (
            _EMPTY if target_t is None else np.ascontiguousarray(target_t, dtype=float)
        )
        self._step_data = step_kernel.GrowthStepData(
            growing=self.growing,
            log_growth_start=self.log_growth_start,
            dtau_gamma=float(self.dtau_effective / model.law.gamma_g),
            inv_stress_scale=float(1.0 / model.stress_scale),
            target_radial=float(model.law.target_radial),
            target_tangential=float(model.law.target_tangential),
            target_tangential_cells=self.target_tangential_cells,
            source_increment=self.source_increment,
        )

    def _run(self, u, want_hess):
        op = self.op
        x = op.positions(u)
        residual = np.zeros(op.n_free)
        if want_hess:
            op.assembly.zero()
        self.status[:] = step_kernel.OK
        args = (
            x,
            op.growth_r,
            op.growth_t,
            self._log_growth_local,
            op.kernel_data,
            self._step_data,
            want_hess,
            residual,
            op.assembly.values,
            self.status,
        )
        assemble = self._assemblers[1] if op.parallel else self._assemblers[0]
        for cells in op.assembly.cell_sets:  # cells of one set share no node: no race
            assemble(cells, *args)
        if op.contact is not None:  # self-contact of the surface: its gradient and Hessian
            op.contact.evaluate(x, residual, want_hess)
        if np.any(self.status != step_kernel.OK):
            residual[:] = np.nan  # an inverted cell or a failed local update: cut the step
        if self.viscosity:
            drag = self._drag / self.dtau
            residual += drag * (u - self.u_start)
            if want_hess:
                op.assembly.values[self._diagonal] += drag
        return residual

    def energy_residual(self, u):
        self.op.counters["residual"] += 1
        return None, self._run(u, False)

    def linearize(self, u) -> tuple[None, np.ndarray, sp.csr_matrix]:
        self.op.counters["tangent"] += 1
        residual = self._run(u, True)
        return None, residual, self.op.tangent_matrix()

    @property
    def log_growth(self) -> np.ndarray:
        """log(G_r, G_t) of every cell after the last evaluation, (n_cells, 2)."""
        return self._log_growth_local
