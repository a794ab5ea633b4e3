"""Energy minimisation that handles negative curvature: modified Newton with inertia control.

At a limit point of the growth path (an elastic snap, a crease) the state of the last step is
no longer a minimum of the discrete energy E(u) (eqs 1-3) at the new growth: the Hessian K has
negative eigenvalues, and Newton's method (:class:`~gridfold.mechanics.NewtonSolver`) may
converge to the saddle or not at all. :class:`EnergyMinimizer` only ever goes downhill in E:

1. Modified Hessian. ``K + s D`` with ``D = |diag K|`` (Jacobi scaling, so that the shift
   acts alike on fine and coarse cells) is factorised with the smallest shift of the sequence
   ``0, s_0, 4 s_0, ...`` (searched from a quarter of the last shift) for which it is
   positive definite. Positive definiteness is read off the factorisation: SuperLU with
   diagonal pivoting only (``diag_pivot_thresh = 0``, symmetric mode, the grid's symmetric
   fill-reducing order) computes ``P A P^T = L U`` with ``U = D_U L^T``, so by Sylvester's
   law of inertia A is positive definite exactly when every pivot ``diag U`` is positive
   (and no off-diagonal pivot was taken).
2. Negative curvature. When ``s > 0`` the eigenvector v of the most negative eigenvalue
   of ``K v = lambda D v`` is found by shift-invert Lanczos around ``-s`` with that same
   factorisation (``scipy.sparse.linalg.eigsh``), oriented downhill (``R . v <= 0``) and added
   to the step with a length of a fraction of a cell. This nudge leaves a saddle (where the
   gradient R vanishes and the modified Newton step with it).
3. Step radius and line search. The step is scaled to at most a radius (max norm, a few
   cells, doubled after whole steps that the quadratic model predicted well, cut after
   backtracking), then halved until the Armijo condition
   ``E(u + a p) <= E(u) + 1e-4 a R . p`` holds, from the largest admissible fraction of the
   step (the problem's optional ``max_step_fraction(u, step)`` hook, e.g. a collision-free
   bound of a contact barrier). Near the minimum, where the energy difference is below its
   round-off, a step that lowers the residual norm is accepted while K is positive definite.

Converged when ``|R| <= residual_tol * force_scale`` at a positive definite K (a strict local
minimum, not a saddle).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .eigen import arpack_start_vector
from .newton import ConvergenceError, NewtonReport


@dataclass
class MinimizeReport(NewtonReport):
    """What one minimisation did: the :class:`NewtonReport` fields plus the energy drop and
    the curvature it met."""

    energy_start: float = np.nan
    energy_end: float = np.nan
    indefinite_iterations: int = 0
    shifts: list[float] = field(default_factory=list)
    smallest_eigenvalues: list[float] = field(default_factory=list)

    @property
    def energy_released(self) -> float:
        return self.energy_start - self.energy_end


class ShiftedFactorization:
    """``K + s D`` factorised by SuperLU without off-diagonal pivoting, and its inertia."""

    def __init__(self, matrix: sp.csr_matrix, ordering: np.ndarray | None):
        self.ordering = np.arange(matrix.shape[0]) if ordering is None else ordering
        a = matrix.tocsr()
        self.permuted = sp.csc_matrix(a[self.ordering][:, self.ordering])
        self.scale = np.abs(self.permuted.diagonal())  # D, in the permuted numbering
        self.scale[self.scale == 0] = 1.0
        self.lu = None

    def factorize(self, shift_matrix: sp.dia_matrix | None) -> bool:
        """Factorise ``A + shift_matrix`` (in the permuted numbering); True when it is
        positive definite."""
        a = self.permuted if shift_matrix is None else (self.permuted + shift_matrix).tocsc()
        try:
            lu = spla.splu(
                a,
                permc_spec="NATURAL",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
        except RuntimeError:  # an exactly singular pivot
            self.lu = None
            return False
        self.lu = lu
        if not np.array_equal(lu.perm_r, lu.perm_c):
            return False
        pivots = lu.U.diagonal()
        return bool(np.all(np.isfinite(pivots)) and np.all(pivots > 0))

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        x = np.empty_like(rhs)
        x[self.ordering] = self.lu.solve(rhs[self.ordering])
        return x


@dataclass
class EnergyMinimizer:
    """Modified-Newton minimisation of a problem's energy (see the module docstring).

    ``problem`` needs ``energy_residual(u)`` and ``linearize(u)`` returning the energy (not
    None), ``force_scale`` and ``min_cell_size``; ``fill_reducing_ordering`` and
    ``max_step_fraction(u, step)`` are used when present.

    Parameters
    ----------
    residual_tol : float
        Convergence: ``|R| <= residual_tol * force_scale`` (as :class:`NewtonSolver`).
    max_iterations : int
        Iterations before giving up.
    max_halvings : int
        Line-search halvings before giving up.
    shift_initial : float
        First nonzero shift s_0 (relative to ``|diag K|``).
    nudge_length : float
        Length of the negative-curvature nudge, in smallest cell sizes (max norm).
    max_step_length : float
        First step radius, in smallest cell sizes (max norm): longer modified-Newton steps
        are scaled down to the radius before the line search. The radius doubles (up to
        ``max_radius``) after a whole step whose energy drop is at least half the quadratic
        model's, and shrinks to the step taken after a backtracking one.
    max_radius : float
        Largest step radius, in smallest cell sizes.
    tight_shift : bool
        Refactorise with the shift just past the most negative eigenvalue (1.25 |lambda|)
        when the shift search overshot it by more than 2x.
    """

    residual_tol: float = 1e-9
    max_iterations: int = 200
    max_halvings: int = 30
    shift_initial: float = 1e-3
    nudge_length: float = 0.25
    max_step_length: float = 4.0
    tight_shift: bool = False
    max_radius: float = 64.0

    def minimize(self, problem, u0: np.ndarray) -> tuple[np.ndarray, MinimizeReport]:
        """A local minimiser of the energy, reached from ``u0`` (not modified) downhill.

        Raises
        ------
        ConvergenceError
            When the iteration limit is reached, the line search fails or the start has an
            inverted cell. Its ``report`` is a :class:`MinimizeReport`.
        """
        report = MinimizeReport()
        u = np.array(u0, dtype=float)
        atol = self.residual_tol * problem.force_scale
        energy, residual = problem.energy_residual(u)
        norm = float(np.linalg.norm(residual))
        report.energy_start = report.energy_end = energy
        report.residual_norms.append(norm)
        if energy is None:
            raise TypeError("EnergyMinimizer needs a problem with an energy")
        if not (np.isfinite(energy) and np.isfinite(norm)):
            report.reason = "initial state has an inverted cell"
            raise ConvergenceError(report.reason, report)
        ordering = getattr(problem, "fill_reducing_ordering", None)
        cell = problem.min_cell_size
        shift = 0.0
        radius = self.max_step_length * cell
        for iteration in range(1, self.max_iterations + 1):
            report.iterations = iteration
            t0 = time.perf_counter()
            energy, residual, matrix = problem.linearize(u)
            report.time_assembly += time.perf_counter() - t0
            t0 = time.perf_counter()
            factor, shift, scale = self._factorize(matrix, ordering, shift, report)
            if shift > 0:
                report.indefinite_iterations += 1
                value, mode = self._most_negative_mode(matrix, scale, shift, factor)
                report.smallest_eigenvalues.append(value)
                # the shift search overshoots by up to 4x: shift to just past -lambda_min,
                # so that the step follows the negative curvature (a trust-region step)
                tight = 1.25 * -value
                if self.tight_shift and value < 0 and tight < 0.5 * shift:
                    report.factorizations += 1
                    if factor.factorize(sp.diags(tight * factor.scale)):
                        shift = report.shifts[-1] = tight
                    else:
                        factor.factorize(sp.diags(shift * factor.scale))
            step = -factor.solve(residual)
            if shift > 0:
                if value < 0:
                    if residual @ mode > 0:
                        mode = -mode
                    step = step + self.nudge_length * cell * mode / np.max(np.abs(mode))
            elif norm <= atol:  # a minimum: gradient zero, Hessian positive definite
                report.converged = True
                report.reason = "residual"
                break
            report.time_linear_solve += time.perf_counter() - t0
            longest = float(np.max(np.abs(step)))
            capped = longest > radius
            if capped:
                step *= radius / longest
            predicted = -float(residual @ step + 0.5 * step @ (matrix @ step))
            energy_old = energy
            u, energy, residual, norm, alpha = self._line_search(
                problem, u, energy, residual, norm, step, shift == 0, report, iteration
            )
            if alpha < 1:
                radius = max(alpha * min(longest, radius), 0.25 * cell)
            elif capped and energy_old - energy >= 0.5 * predicted:
                radius = min(2 * radius, self.max_radius * cell)
            report.step_lengths.append(alpha)
            report.increment_norm = float(np.max(np.abs(alpha * step)))
            report.residual_norms.append(norm)
            report.energy_end = energy
        else:
            report.reason = (
                f"no minimum in {self.max_iterations} iterations "
                f"(|R| = {norm:.3e}, tolerance {atol:.3e})"
            )
            raise ConvergenceError(report.reason, report)
        report.energy_end = energy
        return u, report

    def _factorize(self, matrix, ordering, shift, report):
        """The factorisation of K + s D with the smallest positive definite s of the
        sequence 0, s_0, 4 s_0, ..., tried from a quarter of the last one (0 if that is below
        s_0), so that a Hessian that stays indefinite over iterations costs one or two
        factorisations each."""
        factor = ShiftedFactorization(matrix, ordering)
        scale = factor.scale
        trial = shift / 4 if shift / 4 >= self.shift_initial else 0.0
        while True:
            report.factorizations += 1
            if factor.factorize(None if trial == 0 else sp.diags(trial * scale)):
                break
            trial = self.shift_initial if trial == 0 else 4 * trial
            if trial > 1e12:
                msg = "no positive definite shift of the Hessian found"
                raise ConvergenceError(msg, report)
        report.shifts.append(trial)
        unpermuted = np.empty_like(scale)
        unpermuted[factor.ordering] = scale
        return factor, trial, unpermuted

    @staticmethod
    def _most_negative_mode(matrix, scale, shift, factor):
        """The most negative eigenpair of K v = lambda D v: shift-invert around -s, where
        K + s D is the positive definite matrix already factorised."""
        operator = spla.LinearOperator(matrix.shape, matvec=factor.solve, dtype=float)
        try:
            values, vectors = spla.eigsh(
                matrix,
                k=1,
                M=sp.diags(scale),
                sigma=-shift,
                which="LM",
                OPinv=operator,
                tol=1e-6,
                maxiter=200,
                v0=arpack_start_vector(matrix.shape[0]),
            )
        except spla.ArpackNoConvergence as err:
            if not len(err.eigenvalues):
                return 0.0, np.zeros(matrix.shape[0])
            values, vectors = err.eigenvalues, err.eigenvectors
        return float(values[0]), vectors[:, 0]

    def _line_search(self, problem, u, energy, residual, norm, step, definite, report, it):
        slope = float(residual @ step)
        alpha = 1.0
        bound = getattr(problem, "max_step_fraction", None)
        if bound is not None:
            alpha = min(1.0, float(bound(u, step)))
        for _ in range(self.max_halvings + 1):
            trial = u + alpha * step
            t0 = time.perf_counter()
            trial_energy, trial_residual = problem.energy_residual(trial)
            report.time_assembly += time.perf_counter() - t0
            trial_norm = float(np.linalg.norm(trial_residual))
            if np.isfinite(trial_energy) and np.isfinite(trial_norm):
                if slope < 0 and trial_energy <= energy + 1e-4 * alpha * slope:
                    return trial, trial_energy, trial_residual, trial_norm, alpha
                # below the energy's round-off: the residual decides, at a minimum only
                round_off = 1e-13 * max(abs(energy), 1.0)
                if (
                    definite
                    and trial_energy <= energy + round_off
                    and trial_norm <= (1 - 1e-4 * alpha) * norm
                ):
                    return trial, trial_energy, trial_residual, trial_norm, alpha
            alpha *= 0.5
        report.reason = f"line search failed after {self.max_halvings} halvings (|R| = {norm:.3e})"
        raise ConvergenceError(f"minimisation iteration {it}: {report.reason}", report)
