"""Quasi-static continuation in the cortex growth G_t = 1 + tau (eq 9) with an elastic core."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..grids import CORTEX
from .newton import ConvergenceError, NewtonSolver
from .operator import HyperelasticOperator


@dataclass
class ContinuationStep:
    """One accepted continuation step."""

    tau: float
    dtau: float
    iterations: int
    positions: np.ndarray = field(repr=False)


@dataclass
class ContinuationResult:
    """Accepted steps, and why the continuation ended."""

    steps: list[ContinuationStep]
    reached_end: bool
    reason: str
    rejected_steps: int = 0
    newton_iterations: int = 0

    @property
    def tau(self) -> float:
        return self.steps[-1].tau if self.steps else 0.0

    @property
    def positions(self) -> np.ndarray:
        return self.steps[-1].positions


def grow_cortex_elastic_core(
    op: HyperelasticOperator,
    tau_end: float,
    dtau: float = 0.01,
    *,
    solver: NewtonSolver | None = None,
    min_dtau: float = 1e-6,
    max_dtau: float | None = None,
    callback: Callable[[ContinuationStep], None] | None = None,
) -> ContinuationResult:
    """Advance the cortex growth G_t = 1 + tau, G_r = 1 (eq 9) with no core growth.

    Each step re-solves equilibrium starting from the previous solution, extrapolated
    linearly in tau; a step whose Newton solve fails is halved (down to ``min_dtau``), and
    after an easy step (<= 4 iterations) the step grows by 1.5 up to ``max_dtau``.

    Parameters
    ----------
    op : HyperelasticOperator
        The operator; its core growth is left at 1 and its cortex growth is overwritten.
    tau_end : float
        Final scaled time tau = G0 t.
    dtau : float
        First step.
    solver : NewtonSolver, optional
        Equilibrium solver.
    min_dtau, max_dtau : float
        Step bounds.
    callback : callable, optional
        Called with every accepted step.

    Returns
    -------
    ContinuationResult
        The accepted steps; ``reached_end`` is False when the step fell below ``min_dtau``
        (the last good state is the last step).
    """
    solver = solver or NewtonSolver()
    max_dtau = max_dtau or 4 * dtau
    cortex = op.grid.cell_material == CORTEX
    growth_r = np.ones(op.grid.n_cells)

    def growth_t(tau):
        return np.where(cortex, 1.0 + tau, 1.0)

    op.set_growth(growth_r, growth_t(0.0))
    u = op.free_vector(op.reference_positions())
    u, report = solver.solve(op, u)
    steps = [ContinuationStep(0.0, 0.0, report.iterations, op.positions(u).copy())]
    result = ContinuationResult(steps, False, "", newton_iterations=report.iterations)
    velocity = np.zeros_like(u)
    tau = 0.0
    while tau < tau_end * (1 - 1e-12):
        step = min(dtau, tau_end - tau)
        op.set_growth(growth_r, growth_t(tau + step))
        try:
            u_new, report = solver.solve(op, u + step * velocity)
        except ConvergenceError as err:
            result.rejected_steps += 1
            result.newton_iterations += err.report.iterations
            dtau = 0.5 * step
            if dtau < min_dtau:
                op.set_growth(growth_r, growth_t(tau))
                result.reason = f"step fell below min_dtau={min_dtau:g} at tau={tau:.6g}: {err}"
                return result
            continue
        result.newton_iterations += report.iterations
        velocity = (u_new - u) / step
        u, tau = u_new, tau + step
        accepted = ContinuationStep(tau, step, report.iterations, op.positions(u).copy())
        steps.append(accepted)
        if callback is not None:
            callback(accepted)
        if report.iterations <= 4:
            dtau = min(1.5 * step, max_dtau)
    result.reached_end = True
    result.reason = "tau_end"
    return result
