"""Sparse Newton with a backtracking line search for the equilibrium dE/du = 0."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .linear_solvers import LinearSolver
from .operator import HyperelasticOperator

ROUND_OFF_FACTOR = 100.0
"""How far above the residual tolerance a state without descent counts as converged."""


class ConvergenceError(RuntimeError):
    """Newton did not reach equilibrium.

    Attributes
    ----------
    report : NewtonReport
        How far it got (iterations, residual history, reason). The caller's state is left
        as it was before the solve.
    """

    def __init__(self, msg: str, report: NewtonReport):
        super().__init__(msg)
        self.report = report


@dataclass
class NewtonReport:
    """What one equilibrium solve did."""

    converged: bool = False
    iterations: int = 0
    residual_norms: list[float] = field(default_factory=list)
    step_lengths: list[float] = field(default_factory=list)
    increment_norm: float = np.inf
    reason: str = ""
    time_assembly: float = 0.0
    time_linear_solve: float = 0.0
    factorizations: int = 0


@dataclass
class NewtonSolver:
    """Newton's method on the discrete energy of a :class:`HyperelasticOperator`.

    Converged when ``|R| <= residual_tol * force_scale`` (see
    :attr:`HyperelasticOperator.force_scale`), or when the last full increment is below
    ``increment_tol`` times the smallest cell size while ``|R|`` is within 1e3 of that
    tolerance (round-off floor on large grids).

    The line search starts from the whole step, or, for a problem with self-contact
    (``max_step_fraction(u, step)``, continuous collision detection), from 0.9 times the
    collision-free fraction of it, so that no iterate interpenetrates. It halves the step
    until the energy decreases by the Armijo condition (when the Newton step is a descent
    direction) or the residual norm decreases by the factor ``1 - 1e-4 alpha``; a step that
    inverts a cell is cut as well.

    With ``reuse_factorization`` the solver is a modified Newton method, as in stiff ODE
    codes: the last LU factorisation of the tangent is kept, across iterations and across
    solves of the same problem (unless the caller calls :meth:`forget_factorization`, as the
    growth stepper does at the start of each step), and a step with it is taken whole if it
    shrinks the residual by at least ``reuse_contraction``; otherwise the tangent is
    assembled and factorised afresh and the iteration is a full Newton one with line search.
    A factorisation costs tens of back-substitutions, and near a converged path the stale
    tangent contracts the residual by orders of magnitude per step. The converged state is
    the same (the residual test does not change), only the route to it.

    Without ``reuse_factorization`` every iteration needs the tangent at its start, so the
    initial state and the whole-step trial of the line search are evaluated with
    ``linearize`` (residual and tangent in one kernel pass): an accepted whole step then
    brings the next iteration's tangent along, instead of a residual evaluation followed by
    a second pass for the tangent at the same point. Only the tangent of the last, converged
    trial and of a rejected whole step go unused. With ``reuse_factorization`` but no kept
    factorisation of this problem (the first solve, or after :meth:`forget_factorization`)
    the initial state is evaluated with its tangent in the same way, as the first iteration
    factorises it.

    Parameters
    ----------
    residual_tol, increment_tol : float
        Relative tolerances on residual and increment.
    max_iterations : int
        Newton iterations before giving up.
    max_halvings : int
        Line-search halvings before giving up.
    linear_solver : str or LinearSolver
        Name from :meth:`LinearSolver.registered` or an instance.
    reuse_factorization : bool
        Keep the tangent's factorisation while it contracts the residual (modified Newton).
    reuse_contraction : float
        Largest accepted ratio of residual norms after a step with a kept factorisation.
    stall_iterations : int
        With ``solve(..., give_up_stalled=True)``: give up when the residual norm has
        fallen by less than a factor 2 over this many iterations.
    """

    residual_tol: float = 1e-9
    increment_tol: float = 1e-10
    max_iterations: int = 25
    max_halvings: int = 12
    linear_solver: str | LinearSolver = "auto"
    reuse_factorization: bool = False
    reuse_contraction: float = 0.25
    stall_iterations: int = 3

    def __post_init__(self):
        if isinstance(self.linear_solver, str):
            self.linear_solver = LinearSolver.from_name(self.linear_solver)
        self._factorized_for = None  # the problem whose tangent the linear solver holds
        self._tangent_at_u = None  # the tangent at the current iterate, when evaluated with it

    def forget_factorization(self) -> None:
        """Factorise afresh at the next iteration (e.g. after the problem changed)."""
        self._factorized_for = None

    def _stale_step(self, op, u, residual, norm, report):
        """A whole step with the kept factorisation: (u, energy, residual, norm) if it
        contracts the residual enough, else None."""
        t0 = time.perf_counter()
        step = -self.linear_solver.solve(residual)
        report.time_linear_solve += time.perf_counter() - t0
        if not np.all(np.isfinite(step)):
            return None
        if _step_limit(op, u, step) < 1.0:  # the whole step would cross the surface
            return None
        trial = u + step
        t0 = time.perf_counter()
        trial_energy, trial_residual = op.energy_residual(trial)
        report.time_assembly += time.perf_counter() - t0
        trial_norm = float(np.linalg.norm(trial_residual))
        if not (_valid(trial_energy, trial_norm) and trial_norm <= self.reuse_contraction * norm):
            return None
        report.increment_norm = float(np.max(np.abs(step)))
        return trial, trial_energy, trial_residual, trial_norm

    def solve(
        self, op: HyperelasticOperator, u0: np.ndarray, *, give_up_stalled: bool = False
    ) -> tuple[np.ndarray, NewtonReport]:
        """Equilibrium positions starting from ``u0`` (not modified).

        With ``give_up_stalled`` a solve whose residual creeps (less than a halving over
        ``stall_iterations`` iterations) is given up at once: damped Newton that creeps like
        this is the signature of a state with no equilibrium nearby (a growth step past a
        limit point), where the iteration limit would be reached at the same residual. A
        caller that can shorten its step (the growth stepper) does better to do so; a
        caller that cannot (a fixed load) leaves it off, as a creeping solve may still
        converge.

        ``op`` is a :class:`HyperelasticOperator` or any problem with the same interface
        (``energy_residual``, ``linearize``, ``force_scale``, ``min_cell_size`` and
        ``symmetric``, optionally ``fill_reducing_ordering``); a problem without an energy
        returns ``None`` for it, and the line search then uses the residual norm alone.

        Raises
        ------
        ConvergenceError
            When the iteration limit is reached, the line search fails, or the state becomes
            non-finite.
        """
        report = NewtonReport()
        u = np.array(u0, dtype=float)
        atol = self.residual_tol * op.force_scale
        t0 = time.perf_counter()
        if self._fuse_start(op):
            energy, residual, self._tangent_at_u = op.linearize(u)
        else:
            energy, residual = op.energy_residual(u)
        report.time_assembly += time.perf_counter() - t0
        norm = float(np.linalg.norm(residual))
        report.residual_norms.append(norm)
        if not _valid(energy, norm):
            report.reason = "initial state has an inverted cell"
            raise ConvergenceError(report.reason, report)
        try:
            return self._iterate(op, u, energy, residual, norm, atol, report, give_up_stalled)
        except ConvergenceError:
            self.forget_factorization()
            raise
        finally:
            self._tangent_at_u = None

    def _fuse_start(self, op) -> bool:
        """Whether the initial state is evaluated with its tangent: when the first iteration
        factorises one (full Newton, or a modified Newton that keeps no factorisation of
        ``op``'s tangent), which it then takes from that same kernel pass."""
        return self._fuse_tangent or self._factorized_for is not op

    @property
    def _fuse_tangent(self) -> bool:
        """Whether whole-step trials are evaluated with their tangent (full Newton: every
        iteration starts with a tangent)."""
        return not self.reuse_factorization

    def _iterate(self, op, u, energy, residual, norm, atol, report, give_up_stalled):
        for iteration in range(1, self.max_iterations + 1):
            if norm <= atol:
                report.converged = True
                report.reason = "residual"
                return u, report
            if self.reuse_factorization and self._factorized_for is op:
                stale = self._stale_step(op, u, residual, norm, report)
                if stale is not None:
                    u, energy, residual, norm = stale
                    report.iterations = iteration
                    report.step_lengths.append(1.0)
                    report.residual_norms.append(norm)
                    if report.increment_norm <= self.increment_tol * op.min_cell_size and (
                        norm <= 1e3 * atol
                    ):
                        report.converged = True
                        report.reason = "increment"
                        return u, report
                    continue
            matrix, self._tangent_at_u = self._tangent_at_u, None
            if matrix is None:
                t0 = time.perf_counter()
                matrix = op.linearize(u)[2]
                report.time_assembly += time.perf_counter() - t0
            t0 = time.perf_counter()
            try:
                self.linear_solver.factorize(
                    matrix,
                    symmetric=op.symmetric,
                    ordering=self.linear_solver.ordering_for(op),
                )
                self._factorized_for = op
                report.factorizations += 1
                step = -self.linear_solver.solve(residual)
            except RuntimeError as err:  # singular factorisation
                self.forget_factorization()
                report.reason = f"linear solve failed: {err}"
                msg = f"Newton iteration {iteration}: {report.reason}"
                raise ConvergenceError(msg, report) from err
            report.time_linear_solve += time.perf_counter() - t0
            if not np.all(np.isfinite(step)):
                report.reason = "non-finite Newton step"
                raise ConvergenceError(f"Newton iteration {iteration}: {report.reason}", report)
            # descent direction (positive definite tangent): Armijo on the energy, the
            # natural merit function of a minimisation; otherwise (past a bifurcation, at a
            # saddle) Armijo on the residual norm
            slope = float(residual @ step) if energy is not None else 0.0
            alpha = _step_limit(op, u, step)
            for _ in range(self.max_halvings + 1):
                trial = u + alpha * step
                t0 = time.perf_counter()
                if self._fuse_tangent and alpha == 1.0:
                    # its tangent is the next iteration's if the whole step is accepted
                    trial_energy, trial_residual, self._tangent_at_u = op.linearize(trial)
                else:
                    self._tangent_at_u = None  # the kernels' tangent buffer holds another
                    trial_energy, trial_residual = op.energy_residual(trial)
                report.time_assembly += time.perf_counter() - t0
                trial_norm = float(np.linalg.norm(trial_residual))
                if _valid(trial_energy, trial_norm) and (
                    (slope < 0 and trial_energy <= energy + 1e-4 * alpha * slope)
                    or trial_norm <= (1 - 1e-4 * alpha) * norm
                ):
                    break
                alpha *= 0.5
            else:
                report.iterations = iteration
                if (
                    norm <= ROUND_OFF_FACTOR * atol
                    and np.max(np.abs(step)) <= self.increment_tol * op.min_cell_size * 1e3
                ):
                    # no descent left, a vanishing Newton step and a residual within a small
                    # factor of the tolerance: the residual's own round-off floor
                    report.converged = True
                    report.reason = "round-off floor"
                    return u, report
                report.reason = (
                    f"line search failed after {self.max_halvings} halvings "
                    f"(|R| = {norm:.3e}, tolerance {atol:.3e})"
                )
                raise ConvergenceError(f"Newton iteration {iteration}: {report.reason}", report)
            u, energy, residual, norm = trial, trial_energy, trial_residual, trial_norm
            report.iterations = iteration
            report.step_lengths.append(alpha)
            report.increment_norm = float(np.max(np.abs(alpha * step)))
            report.residual_norms.append(norm)
            if (
                alpha == 1.0
                and report.increment_norm <= self.increment_tol * op.min_cell_size
                and norm <= 1e3 * atol
            ):
                report.converged = True
                report.reason = "increment"
                return u, report
            if give_up_stalled and self._stalled(report.residual_norms, atol):
                report.reason = (
                    f"stalled: |R| fell by less than 2x in {self.stall_iterations} iterations "
                    f"(|R| = {norm:.3e}, tolerance {atol:.3e})"
                )
                raise ConvergenceError(f"Newton iteration {iteration}: {report.reason}", report)
        if norm <= atol:
            report.converged = True
            report.reason = "residual"
            return u, report
        report.reason = (
            f"no convergence in {self.max_iterations} iterations "
            f"(|R| = {norm:.3e}, tolerance {atol:.3e})"
        )
        raise ConvergenceError(report.reason, report)

    def _stalled(self, norms: list[float], atol: float) -> bool:
        """Whether the last ``stall_iterations`` iterations shrank |R| by less than 2x
        (above the round-off floor, where slow progress is expected)."""
        n = self.stall_iterations
        if n <= 0 or len(norms) <= n or norms[-1] <= ROUND_OFF_FACTOR * atol:
            return False
        return norms[-1] > 0.5 * norms[-1 - n]


def _step_limit(op, u, step) -> float:
    """First step length of the line search: 1, or 0.9 times the collision-free fraction
    of ``step`` when the problem has self-contact (``max_step_fraction``) and the whole
    step would make its surface pass through itself."""
    limit = getattr(op, "max_step_fraction", None)
    if limit is None:
        return 1.0
    fraction = limit(u, step)
    return 1.0 if fraction >= 1.0 else 0.9 * fraction


def _valid(energy, norm) -> bool:
    """A state is usable when no cell is inverted (finite energy, or finite residual for a
    problem without an energy)."""
    return bool(np.isfinite(norm) and (energy is None or np.isfinite(energy)))
