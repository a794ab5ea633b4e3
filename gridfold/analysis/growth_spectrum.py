"""Growth-rate spectrum of the stress-dependent core (eq 10) at a state of a run.

With the core growing by eq 10 the folds appear before the elastic tangent loses
definiteness: perturbations of log G grow at a rate, like a Maxwell fluid under a compressed
plate (the setting of the paper's closed form, eqs 11-12). At a state (u*, g*) in
equilibrium, R(u*, g*) = 0, a perturbation g = g* + dg of the growing cells' log G moves the
equilibrium by du = -K^-1 (dR/dg) dg (K the elastic tangent at frozen growth), so

    d(dg)/dtau = J dg,   J = (df/dsigma) (dsigma/du du/dg + dsigma/dg),

with f the right-hand side of eq 10 for log G, d log G_i/dtau = (sigma_ii/(4 mu_f) -
sigma_bar_i0)/Gamma_G (plus sources that do not depend on the state). The eigenvalues of J
are the growth rates per unit tau, its eigenvectors the modes of log G. J is applied
matrix-free through the public operator: ``J v`` is a central difference over +-eps v of
the rates after one Newton correction with the factorised K (the correction is exact to
O(eps^2), so the difference is exact to O(eps^2)), and Arnoldi (ARPACK, largest real part)
gives the fastest-growing modes. The cortex's growth is prescribed (eq 9): it is not
perturbed. Each mode's wavelength is fitted to the surface deflection it causes
(:func:`gridfold.analysis.bifurcation.fitted_wavelength`).

This is the discrete counterpart of :func:`gridfold.linearized.exact.growth_rate` (the
same linearized physics, solved mode by mode on the continuum).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from ..growth import StressDrivenGrowth
from ..mechanics.linear_solvers import LinearSolver
from .bifurcation import fitted_wavelength

EPSILON = 1e-6
"""Size of the log G perturbation of the central difference (relative to |v| = 1 per cell
rms): large enough against the Newton tolerance, small against O(1) nonlinearity."""


@dataclass
class GrowthMode:
    """One eigenpair of J.

    Attributes
    ----------
    rate : float
        Real part of the eigenvalue, per unit tau (> 0: grows).
    imaginary : float
        Imaginary part (0 for the real modes of a flat state).
    log_growth : numpy.ndarray
        The mode of log(G_r, G_t) on every cell (n_cells, 2), zero on the prescribed cells.
    displacement : numpy.ndarray
        The equilibrium displacement it causes (n_nodes, 2).
    wavelength : float or None
        Fitted wavelength of the surface deflection of ``displacement``.
    """

    rate: float
    imaginary: float
    log_growth: np.ndarray = field(repr=False)
    displacement: np.ndarray = field(repr=False)
    wavelength: float | None

    @property
    def wavenumber(self) -> float | None:
        return None if self.wavelength is None else 2 * np.pi / self.wavelength


class GrowthJacobian:
    """The linear map dg -> d(dg)/dtau at the current equilibrium of ``pde`` at ``tau``.

    Parameters
    ----------
    pde : StressDrivenGrowth
        In equilibrium (``pde.u``) for the operator's current growth.
    tau : float
        The time of the state (targets of eq 14 depend on it).
    """

    def __init__(self, pde: StressDrivenGrowth, tau: float):
        self.pde, self.tau = pde, float(tau)
        op = pde.op
        self.growing = np.flatnonzero(pde.model.growing)
        if self.growing.size == 0:
            raise ValueError("no cell grows by stress (growth.core must be 'stress')")
        self.u = pde.u.copy()
        self.growth_r, self.growth_t = op.growth_r.copy(), op.growth_t.copy()
        self.log_growth = np.log(np.column_stack([self.growth_r, self.growth_t]))
        self.solver = LinearSolver.from_name("superlu")
        self.solver.factorize(op.tangent(self.u), ordering=op.fill_reducing_ordering)
        self.n = 2 * self.growing.size
        self.matvecs = 0

    def full(self, v: np.ndarray) -> np.ndarray:
        """A vector on the growing cells' (log G_r, log G_t) as an (n_cells, 2) field."""
        out = np.zeros((self.pde.grid.n_cells, 2))
        out[self.growing] = np.asarray(v, dtype=float).reshape(-1, 2)
        return out

    def response(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(d log G/dtau on the growing cells, free displacement) at log G = g* + v,
        after one Newton correction from u*."""
        op, model = self.pde.op, self.pde.model
        growth = np.exp(self.log_growth + self.full(v))
        op.set_growth(growth[:, 0], growth[:, 1])
        u = self.u - self.solver.solve(op.residual(self.u))
        stress = op.stress(op.positions(u))
        rate_r, rate_t = model.growth_rate(
            self.tau, stress["rr"], stress["tt"], growth[:, 0], growth[:, 1], False
        )
        rates = np.column_stack([rate_r / growth[:, 0], rate_t / growth[:, 1]])
        return rates[self.growing].reshape(-1), u

    def matvec(self, v: np.ndarray) -> np.ndarray:
        """J v by a central difference of :meth:`response`."""
        self.matvecs += 1
        v = np.asarray(v, dtype=float)
        size = np.linalg.norm(v) / np.sqrt(v.size)
        if size == 0:
            return np.zeros_like(v)
        eps = EPSILON / size
        plus, _ = self.response(eps * v)
        minus, _ = self.response(-eps * v)
        return (plus - minus) / (2 * eps)

    def displacement(self, v: np.ndarray) -> np.ndarray:
        """du/dg v, node displacements (n_nodes, 2), by the same central difference."""
        v = np.asarray(v, dtype=float)
        eps = EPSILON / max(np.linalg.norm(v) / np.sqrt(v.size), 1e-300)
        _, plus = self.response(eps * v)
        _, minus = self.response(-eps * v)
        op = self.pde.op
        du = np.zeros(op.grid.n_nodes * 2)
        du[op.dofs.free_mask] = (plus - minus) / (2 * eps)
        return du.reshape(-1, 2)

    def restore(self) -> None:
        """Put the operator's growth back as it was."""
        self.pde.op.set_growth(self.growth_r, self.growth_t)


DENSE_LIMIT = 6000
"""Up to this many unknowns (2 x growing cells) J is assembled column by column and solved
densely; above it, Arnoldi."""


def growth_spectrum(
    pde: StressDrivenGrowth, tau: float, count: int = 6, method: str | None = None
) -> list[GrowthMode]:
    """The ``count`` fastest-growing modes of log G at the current equilibrium, by rate.

    ``method`` "dense" assembles J (one matvec per column) and uses LAPACK; "arnoldi" runs
    ARPACK on the matrix-free J (largest real part). The spectrum of J has a cluster of
    thousands of eigenvalues at zero (growth fields that are compatible, so cause no
    stress, do not feed back) and a long negative tail (a cell's growth relaxes its own
    stress at rates ~ modulus / Gamma_G), so Arnoldi converges slowly to the few positive
    rates; the default is dense up to :data:`DENSE_LIMIT` unknowns. The operator's growth
    and ``pde.u`` are left as they were.
    """
    jac = GrowthJacobian(pde, tau)
    method = method or ("dense" if jac.n <= DENSE_LIMIT else "arnoldi")
    if method not in ("dense", "arnoldi"):
        msg = f"method must be 'dense' or 'arnoldi', got {method!r}"
        raise ValueError(msg)
    try:
        count = max(1, min(count, jac.n - 2))
        if method == "dense":
            matrix = np.column_stack([jac.matvec(e) for e in np.eye(jac.n)])
            values, vectors = np.linalg.eig(matrix)
            keep = np.argsort(-values.real)[:count]
            values, vectors = values[keep], vectors[:, keep]
        else:
            operator = spla.LinearOperator((jac.n, jac.n), matvec=jac.matvec, dtype=float)
            values, vectors = spla.eigs(
                operator,
                k=count,
                which="LR",
                ncv=min(jac.n - 1, max(2 * count + 1, 30)),
                tol=1e-8,
            )
        modes = []
        for k in np.argsort(-values.real):
            vector = np.real(vectors[:, k])
            vector = vector / np.linalg.norm(vector)
            displacement = jac.displacement(vector)
            modes.append(
                GrowthMode(
                    float(values[k].real),
                    float(values[k].imag),
                    jac.full(vector),
                    displacement,
                    fitted_wavelength(pde.grid, displacement),
                )
            )
    finally:
        jac.restore()
    return modes


def equilibrium_at(pde: StressDrivenGrowth, tau: float, log_growth: np.ndarray | None = None):
    """Equilibrate ``pde`` at tau with log G (n_cells, 2) (default: all zero, the unfolded
    state of a run without imperfection), the prescribed cells set by the model (eq 9)."""
    n = pde.grid.n_cells
    log_growth = np.zeros((n, 2)) if log_growth is None else np.asarray(log_growth, dtype=float)
    growth_r, growth_t = np.exp(log_growth[:, 0]), np.exp(log_growth[:, 1])
    pde.model.prescribed_growth(float(tau), growth_r, growth_t)
    pde.equilibrate(growth_r, growth_t)
    return pde


@dataclass
class ModalRate:
    """The fastest rate of one Fourier mode n of the rectangle (k = n pi / L).

    Attributes
    ----------
    n : int
        Mode number: log G ~ cos(n pi (x + L/2) / L) in every cell row.
    wavenumber : float
        n pi / L.
    rate : float
        Largest real eigenvalue of J restricted to the mode.
    leak : float
        ||J B - B J_n|| / ||J B|| for the mode's basis B: 0 when the mode is an invariant
        subspace of J (the side conditions are mirror planes, so it is up to round-off).
    """

    n: int
    wavenumber: float
    rate: float
    leak: float


def modal_growth_rates(pde: StressDrivenGrowth, tau: float, modes) -> list[ModalRate]:
    """Growth rates of the rectangle's Fourier modes, mode by mode.

    On the rectangle (sides u_x = 0, sigma_xy = 0: mirror planes) a perturbation
    dg = a(row) cos(k x'), x' = x + L/2, k = n pi / L, stays in that form under J, so J
    restricted to mode n is a matrix on the growing rows' (log G_r, log G_t) amplitudes:
    2 x (core rows) matvecs per mode instead of the whole space. Each basis vector is one
    row's cosine in one component; the columns are disjoint, and the Galerkin projection
    J_n = B^T J B (B^T B)^-1 is exact when the leak (reported) vanishes.
    """
    grid = pde.grid
    if not grid.mapping.is_flat:
        raise ValueError("modal_growth_rates needs the rectangle (a flat grid)")
    jac = GrowthJacobian(pde, tau)
    try:
        x, y = grid.cell_coordinates
        x, y = x[jac.growing], y[jac.growing]
        length = float(grid.node_positions[:, 0].max() - grid.node_positions[:, 0].min())
        x0 = float(grid.node_positions[:, 0].min())
        rows = np.unique(np.round(y, 12))
        row_of = np.searchsorted(rows, np.round(y, 12))
        out = []
        for n in modes:
            k = n * np.pi / length
            shape = np.cos(k * (x - x0))
            basis = np.zeros((jac.n, 2 * rows.size))
            for j in range(rows.size):
                cells = np.flatnonzero(row_of == j)
                for c in (0, 1):
                    basis[2 * cells + c, 2 * j + c] = shape[cells]
            applied = np.column_stack([jac.matvec(b) for b in basis.T])
            gram = basis.T @ basis
            reduced = np.linalg.solve(gram, basis.T @ applied)
            leak = np.linalg.norm(applied - basis @ reduced) / np.linalg.norm(applied)
            values = np.linalg.eigvals(reduced)
            out.append(ModalRate(int(n), float(k), float(values.real.max()), float(leak)))
    finally:
        jac.restore()
    return out


def rectangle_mode_numbers(grid, cortex_thickness: float) -> range:
    """The rectangle's Fourier modes n = 1 .. L/(2h): wavelengths 2L/n down to 4h (shorter
    ones are not resolved by the fold and grow slower)."""
    length = float(np.ptp(grid.node_positions[:, 0]))
    return range(1, max(2, int(length / (2 * cortex_thickness) + 1e-9)) + 1)


@dataclass
class RateSpectrum:
    """Growth rates per unit tau of the modes of log G at one state.

    Attributes
    ----------
    tau : float
        The state's tau.
    rates : numpy.ndarray
        One rate per mode.
    wavelengths : numpy.ndarray
        The modes' wavelengths (NaN for a mode that does not move the surface).
    leaks : numpy.ndarray or None
        On the rectangle each mode's :attr:`ModalRate.leak` (0 up to round-off on a flat
        state; a folded state couples the Fourier modes); None for the modes of the whole J,
        which are exact eigenvectors.
    """

    tau: float
    rates: np.ndarray
    wavelengths: np.ndarray
    leaks: np.ndarray | None

    @property
    def fastest(self) -> int:
        """Index of the fastest-growing mode."""
        return int(np.argmax(self.rates))

    @property
    def fastest_rate(self) -> float:
        return float(self.rates[self.fastest])

    @property
    def fastest_wavelength(self) -> float | None:
        wavelength = float(self.wavelengths[self.fastest])
        return None if np.isnan(wavelength) else wavelength


def rate_spectrum(
    pde: StressDrivenGrowth, tau: float, cortex_thickness: float, count: int = 6
) -> RateSpectrum:
    """The growth-rate spectrum at the current equilibrium of ``pde`` (stress-dependent core).

    On the rectangle the rate of every Fourier mode of :func:`rectangle_mode_numbers`
    (:func:`modal_growth_rates`, wavelength 2L/n); on a curved grid the ``count``
    fastest-growing modes of the whole J (:func:`growth_spectrum`) with their fitted
    wavelengths. The operator's growth and ``pde.u`` are left as they were.
    """
    if pde.grid.mapping.is_flat:
        numbers = rectangle_mode_numbers(pde.grid, cortex_thickness)
        modal = modal_growth_rates(pde, tau, numbers)
        rates = np.array([r.rate for r in modal])
        wavelengths = np.array([2 * np.pi / r.wavenumber for r in modal])
        leaks = np.array([r.leak for r in modal])
        return RateSpectrum(float(tau), rates, wavelengths, leaks)
    modes = growth_spectrum(pde, tau, count)
    rates = np.array([m.rate for m in modes])
    wavelengths = np.array([np.nan if m.wavelength is None else m.wavelength for m in modes])
    return RateSpectrum(float(tau), rates, wavelengths, None)
