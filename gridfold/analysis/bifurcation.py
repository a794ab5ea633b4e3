"""Locate the elastic bifurcation of a growth run and report its critical modes.

At frozen growth the equilibrium is stable while the tangent K = d2E/du2 is positive
definite (:mod:`gridfold.analysis.stability`). Here the modes are ordered by the generalized
problem

    K v = lambda M v,

with M the lumped (row-sum) mass matrix of the free degrees of freedom for unit density,
M_ii = sum of the reference volumes of the cells around the node / 4. The Rayleigh quotient
v.K v / v.M v is then a discrete approximation of the continuum quotient
int (incremental energy density) / int |v|^2, so the eigenvalues, and the order of the
modes, converge under refinement (the plain eigenvalues of K scale with the cell size).

Between two accepted states that bracket a sign change of the smallest eigenvalue the
crossing is refined in tau: each trial state is re-equilibrated from the earlier state with
the growth laws frozen, log G interpolated linearly in tau between the two states and the
prescribed cells (cortex, an elastic core) set exactly at the trial tau by the growth model
(eq 9). For an elastic core that is the exact state at tau. A safeguarded secant (Illinois)
iteration on lambda_min(tau) stops when the bracket is shorter than ``rtol * tau``. The null
vector at the crossing is the critical mode; its wavelength is fitted to its surface
deflection (:func:`fitted_wavelength`), not read off zero crossings.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import minimize_scalar

from ..grids import MaterialGrid
from ..growth import StressDrivenGrowth
from ..mechanics import HyperelasticOperator
from ..mechanics.eigen import arpack_start_vector
from .surface import surface_coordinate, surface_deflection
from .surface_spectrum import measure_surface_pattern


def lumped_mass(op: HyperelasticOperator) -> np.ndarray:
    """Diagonal of the lumped mass matrix of the free dofs (unit density): an equal share of
    the reference volume of every cell at each of its nodes (a quarter on the 2D grids, an
    eighth on the slab's hexahedra), in every component."""
    corners = op.grid.connectivity.shape[1]
    nodal = np.zeros(op.grid.n_nodes)
    np.add.at(nodal, op.grid.connectivity.ravel(), np.repeat(op.geometry.volume / corners, corners))
    return np.repeat(nodal, op.grid.dimension)[op.dofs.free_mask]


@dataclass
class Mode:
    """One eigenpair of K v = lambda M v.

    Attributes
    ----------
    eigenvalue : float
        lambda of K v = lambda M v: a stress per squared length, grid independent.
    displacement : numpy.ndarray
        The mode as node displacements (n_nodes, 2), M-normalised.
    wavelength : float or None
        Fitted wavelength of its surface deflection (None if the surface does not move).
    """

    eigenvalue: float
    displacement: np.ndarray = field(repr=False)
    wavelength: float | None

    @property
    def wavenumber(self) -> float | None:
        return None if self.wavelength is None else 2 * np.pi / self.wavelength


class ShiftedFactor:
    """LDL^T-like factorisation of K - sigma M, with its inertia.

    SuperLU in symmetric mode with no pivoting off the diagonal (``diag_pivot_thresh=0``)
    and the grid's nested-dissection order P: P (K - sigma M) P^T = L U with U = D L^T, so by
    Sylvester's law of inertia the negative entries of diag U count the eigenvalues of
    K v = lambda M v below sigma. A row interchange (a zero pivot) would void that count;
    it is checked.
    """

    def __init__(self, matrix: sp.csr_matrix, mass: np.ndarray, sigma: float, ordering):
        shifted = (matrix - sigma * sp.diags(mass)).tocsr()[ordering][:, ordering]
        self.lu = spla.splu(
            shifted.tocsc(),
            permc_spec="NATURAL",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        self.ordering = ordering
        n = matrix.shape[0]
        if not (np.array_equal(self.lu.perm_r, np.arange(n))):
            raise np.linalg.LinAlgError("K - sigma M needed pivoting: inertia unknown")
        self.negative = int(np.count_nonzero(self.lu.U.diagonal() < 0))

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        x = np.empty_like(rhs)
        x[self.ordering] = self.lu.solve(rhs[self.ordering])
        return x


@dataclass
class Spectrum:
    """The eigenpairs of K v = lambda M v nearest zero and the count below zero.

    Attributes
    ----------
    modes : list of Mode
        Ascending.
    negative : int
        Number of eigenvalues below the (tiny negative) shift, from the factor's inertia:
        0 while the equilibrium is stable, whichever modes Lanczos returned.
    """

    modes: list[Mode]
    negative: int

    @property
    def indicator(self) -> float:
        """lambda_min if it was computed, else minus the smallest |lambda| computed: a
        function of tau whose sign is exact and which equals lambda_min near the crossing."""
        lowest = self.modes[0].eigenvalue
        if self.negative == 0 or lowest < 0:
            return lowest
        return -min(abs(m.eigenvalue) for m in self.modes)


KRYLOV_DIMENSION = 40
"""Lanczos vectors kept between restarts (at least 2 count + 1). The eigenvalues near zero
of a soft core under a stiff cortex are clustered; 40 instead of 20 took 23 % fewer solves
(881 against 1 146; beta = 1000, 13 624 cells)."""

WARM_START_WEIGHT = 1e-2
"""Weight of the fixed start vector added to earlier modes (:func:`spectrum`'s ``start``),
so that no direction is missing from the start."""


def spectrum(
    op: HyperelasticOperator, u: np.ndarray, count: int = 6, start: list[Mode] | None = None
) -> Spectrum:
    """The ``count`` eigenpairs of K v = lambda M v nearest zero at ``u`` and the inertia.

    With the diagonal M the problem is the standard one for K~ = M^-1/2 K M^-1/2
    (v = M^-1/2 y), solved by shift-invert Lanczos about a small negative shift (so that
    K - sigma M is not singular at the crossing itself), factorised once
    (:class:`ShiftedFactor`). Lanczos stops at a relative residual of 1e-10: the
    eigenvalues near zero are clustered (neighbouring wavenumbers) and the default
    machine-precision tolerance costs several times more restarts for nothing.

    ``start``: modes of a nearby state (the previous trial of :func:`locate_bifurcation`);
    Lanczos then starts from their sum (scaled to y) plus :data:`WARM_START_WEIGHT` times the
    fixed start vector, instead of the fixed vector alone: near a crossing 226 instead of
    374 solves (beta = 1000, 13 624 cells), the same eigenpairs to the tolerance.
    """
    matrix = op.tangent(u).astype(float)
    mass = lumped_mass(op)
    root = np.sqrt(mass)
    sigma = -1e-8 * float(np.abs(matrix.diagonal() / mass).max())
    factor = ShiftedFactor(matrix, mass, sigma, op.fill_reducing_ordering)
    n = matrix.shape[0]
    scaled = sp.diags(1.0 / root) @ matrix @ sp.diags(1.0 / root)
    inverse = spla.LinearOperator((n, n), matvec=lambda y: root * factor.solve(root * y))
    count = max(1, min(count, n - 2))
    values, vectors = spla.eigsh(
        scaled,
        k=count,
        sigma=sigma,
        which="LM",
        OPinv=inverse,
        ncv=min(n - 1, max(2 * count + 1, KRYLOV_DIMENSION)),
        tol=1e-10,
        v0=_start_vector(op, root, start),
    )
    modes = []
    for k in np.argsort(values):
        dim = op.grid.dimension
        full = np.zeros(op.grid.n_nodes * dim)
        full[op.dofs.free_mask] = vectors[:, k] / root
        full = full.reshape(-1, dim)
        modes.append(Mode(float(values[k]), full, fitted_wavelength(op.grid, full)))
    return Spectrum(modes, factor.negative)


def _start_vector(op: HyperelasticOperator, root: np.ndarray, start: list[Mode] | None):
    """Lanczos's start in y = M^1/2 v (:func:`spectrum`): the fixed vector, or the sum of
    the unit-scaled ``start`` modes plus a little of it."""
    fixed = arpack_start_vector(len(root))
    if not start:
        return fixed
    warm = np.zeros(len(root))
    for mode in start:
        y = root * mode.displacement.reshape(-1)[op.dofs.free_mask]
        warm += y / np.linalg.norm(y)
    return warm / np.linalg.norm(warm) + WARM_START_WEIGHT * fixed / np.linalg.norm(fixed)


def critical_modes(op: HyperelasticOperator, u: np.ndarray, count: int = 6) -> list[Mode]:
    """The ``count`` eigenpairs of K v = lambda M v nearest zero at ``u``, ascending
    (:func:`spectrum`)."""
    return spectrum(op, u, count).modes


def _sinusoid_residual(x: np.ndarray, w: np.ndarray, k: float) -> float:
    basis = np.column_stack([np.cos(k * x), np.sin(k * x), np.ones_like(x)])
    coefficients, *_ = np.linalg.lstsq(basis, w, rcond=None)
    return float(np.sum((w - basis @ coefficients) ** 2))


def fitted_wavelength(grid: MaterialGrid, mode: np.ndarray) -> float | None:
    """Wavelength of a mode's outward surface deflection by a least-squares sinusoid.

    The deflection w(x) along the reference surface is fitted by a cos kx + b sin kx + c;
    k minimises the residual (variable projection), started from the peak of a
    zero-padded periodogram (8x padding) and refined by Brent's method inside the
    neighbouring padded bins. For a pure sinusoid this is exact whatever the number of
    periods in the domain; for a localised mode it is the dominant wavenumber. None if the
    surface does not move. On the slab: the wavelength of the strongest wavevector of the
    2D spectrum of the top deflection (:mod:`~gridfold.analysis.surface_spectrum`; a mode
    of the box is one of its wavevectors, so that is exact).
    """
    w = surface_deflection(grid, grid.node_positions + mode)
    if not np.any(np.abs(w) > 1e-12 * max(1.0, np.abs(mode).max())):
        return None
    if grid.dimension == 3:
        dx, dy = grid.x_nodes[1] - grid.x_nodes[0], grid.y_nodes[1] - grid.y_nodes[0]
        sides = "periodic" if grid.periodic else "symmetric"
        return measure_surface_pattern(w, dx, dy, sides, flat_rms=0.0).wavelength_peak
    x = surface_coordinate(grid, grid.node_positions)
    length = float(x[-1] - x[0])
    spacing = length / (len(x) - 1)
    n_pad = 8 * len(x)
    k = 2 * np.pi * np.fft.rfftfreq(n_pad, spacing)
    uniform = np.interp(np.linspace(x[0], x[0] + spacing * (len(x) - 1), len(x)), x, w)
    power = np.abs(np.fft.rfft(uniform - uniform.mean(), n_pad))
    power[0] = 0.0
    i = int(np.argmax(power))
    dk = k[1] - k[0]
    lo, hi = max(k[i] - dk, 0.5 * dk), k[i] + dk
    result = minimize_scalar(
        lambda kk: _sinusoid_residual(x, w, kk),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-10 * k[i]},
    )
    return float(2 * np.pi / result.x)


@dataclass
class BracketState:
    """An accepted state of a run: tau, log G per cell (n_cells, 2), free displacement u."""

    tau: float
    log_growth: np.ndarray
    u: np.ndarray


@dataclass
class Bifurcation:
    """Where the smallest eigenvalue of K v = lambda M v crosses zero, and its modes.

    Attributes
    ----------
    tau : float
        The crossing, known to within ``tau_error``.
    tau_error : float
        Length of the final bracket.
    modes : list of Mode
        The eigenpairs nearest zero at ``tau``, ascending: ``modes[0]`` is the null vector.
    evaluations : int
        Equilibrium solves plus eigen-solves made by the refinement.
    """

    tau: float
    tau_error: float
    modes: list[Mode]
    evaluations: int

    @property
    def wavelength(self) -> float | None:
        """The critical (null) mode's fitted wavelength."""
        return self.modes[0].wavelength

    def wavenumbers(self) -> list[float | None]:
        """Fitted wavenumbers of the modes, in the order of their eigenvalues."""
        return [m.wavenumber for m in self.modes]


class FrozenGrowthPath:
    """Equilibria at trial tau between two accepted states, with the growth laws frozen.

    Parameters
    ----------
    pde : StressDrivenGrowth
        Model and operator of the run; its ``u`` and the operator's growth are changed.
    before, after : BracketState
        The accepted states around the crossing (before.tau < after.tau).
    count : int
        Eigenpairs computed per trial state.
    """

    def __init__(
        self, pde: StressDrivenGrowth, before: BracketState, after: BracketState, count: int = 6
    ):
        if not after.tau > before.tau:
            msg = f"the bracket needs after.tau > before.tau, got {before.tau!r}, {after.tau!r}"
            raise ValueError(msg)
        self.pde, self.before, self.after, self.count = pde, before, after, int(count)
        self.evaluations = 0
        self._last_modes: list[Mode] | None = None  # the start of the next trial's Lanczos

    def growth(self, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """G_r, G_t at tau: log G interpolated, prescribed cells set exactly (eq 9)."""
        fraction = (tau - self.before.tau) / (self.after.tau - self.before.tau)
        log_g = self.before.log_growth + fraction * (self.after.log_growth - self.before.log_growth)
        growth_r, growth_t = np.exp(log_g[:, 0]), np.exp(log_g[:, 1])
        self.pde.model.prescribed_growth(tau, growth_r, growth_t)
        return growth_r, growth_t

    def spectrum(self, tau: float, count: int | None = None) -> Spectrum:
        """Equilibrate at tau from the earlier state, then the ``count`` (default: the
        path's) modes nearest zero and the inertia, Lanczos started from the previous
        trial's modes (:func:`spectrum`)."""
        self.pde.u = self.before.u.copy()
        self.pde.equilibrate(*self.growth(tau))
        self.evaluations += 1
        found = spectrum(self.pde.op, self.pde.u, count or self.count, start=self._last_modes)
        self._last_modes = found.modes
        return found


TRIAL_MODES = 3
"""Eigenpairs per trial state of the refinement (a few converge faster than one)."""


def locate_bifurcation(path: FrozenGrowthPath, rtol: float = 1e-4) -> Bifurcation:
    """Refine the zero of lambda_min(tau) in [before.tau, after.tau] to ``rtol * tau``.

    Illinois (safeguarded regula falsi) iteration: superlinear on the smooth lowest branch,
    and never leaving the bracket. Raises ValueError if the end states do not bracket a
    sign change.
    """
    a, b = path.before.tau, path.after.tau
    fa, fb = (path.spectrum(t, TRIAL_MODES).indicator for t in (a, b))
    if not (fa > 0 >= fb):
        msg = (
            f"the states at tau = {a:g}, {b:g} do not bracket a loss of stability "
            f"(smallest eigenvalues {fa:.4g}, {fb:.4g})"
        )
        raise ValueError(msg)
    side = 0
    while b - a > rtol * b:
        c = b - fb * (b - a) / (fb - fa)
        # keep the trial inside the bracket, away from its ends
        c = float(np.clip(c, a + 0.01 * (b - a), b - 0.01 * (b - a)))
        fc = path.spectrum(c, TRIAL_MODES).indicator
        if fc > 0:
            a, fa = c, fc
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            b, fb = c, fc
            if side == 1:
                fa *= 0.5
            side = 1
    tau = b - fb * (b - a) / (fb - fa)
    modes = path.spectrum(tau).modes
    return Bifurcation(float(tau), float(b - a), modes, path.evaluations)


def scan_stability(
    pde: StressDrivenGrowth, taus, count: int = 1
) -> tuple[list[BracketState], list[float]]:
    """Equilibrate a run with prescribed growth only (no stress-driven cells) at each tau in
    turn, warm-started, and record the states and the smallest eigenvalues (the cheap
    counterpart of a run's ``stability_every`` monitor, for an elastic core)."""
    if pde.model.growing.any():
        raise ValueError("scan_stability needs a model without stress-driven growth")
    states, values = [], []
    n = pde.grid.n_cells
    for tau in taus:
        growth_r, growth_t = np.ones(n), np.ones(n)
        pde.model.prescribed_growth(float(tau), growth_r, growth_t)
        pde.equilibrate(growth_r, growth_t)
        states.append(
            BracketState(float(tau), np.log(np.column_stack([growth_r, growth_t])), pde.u.copy())
        )
        values.append(spectrum(pde.op, pde.u, max(count, TRIAL_MODES)).indicator)
    return states, values
