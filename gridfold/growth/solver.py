"""Implicit (backward-Euler) stepping of stress-driven growth under py-pde's Controller."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from pde.solvers.base import SolverBase
from pde.trackers.base import FinishedSimulation

from ..mechanics import ConvergenceError
from .implicit import ImplicitGrowthStep
from .pde import StressDrivenGrowth
from .snap import SnapRecord, SnapStep


@dataclass
class StepRecord:
    """One accepted step, as seen by step monitors."""

    tau: float
    dtau: float
    newton_iterations: int
    error: float
    snap: SnapRecord | None = None


class GrowthStepError(RuntimeError):
    """The implicit stepper could not continue (the step it needs is below its minimum)."""


class ImplicitGrowthSolver(SolverBase):
    """Backward Euler in log G with the core growth condensed into the equilibrium Newton.

    Each step from tau_n to tau_n + dtau solves, by Newton on the node positions, the
    equilibrium with every core cell's growth given by the implicit local update of eq 10
    (:class:`~gridfold.growth.implicit.ImplicitGrowthStep`). Backward Euler is L-stable, so
    the step is limited by accuracy, not by Gamma_G: after the fast initial relaxation
    (time scale Gamma_G) the growth follows the slow cortical loading and steps grow.

    The local error of a step is estimated as dtau/2 * max |d log G/dtau (end) - (start)|
    over the growing cells (the leading backward-Euler error term) of the stress-driven rate
    (the additive sources are integrated exactly), against ``tolerance``;
    the next step is dtau * clip(0.9 sqrt(tolerance / error), 0.2, 2), at most ``dt_max``.
    A step whose Newton solve fails is cut by 4. A step that would have to be cut below
    ``dt_min`` (a failed solve, or the error estimate) raises :class:`GrowthStepError`: at an
    elastic snap or a crease the rates diverge and no step size is accurate. With a
    ``snap`` (:class:`~gridfold.growth.snap.SnapStep`) a step that would be cut below
    ``snap.below`` is taken as a snap step instead, and stepping resumes after it. Steps land on
    the effects' breakpoints (e.g. the end of the eq 13 imperfection) and on the
    Controller's interrupt times.

    ``monitors`` are called after every accepted step with the PDE and a
    :class:`StepRecord`; one that returns a string stops the run
    (:class:`~pde.trackers.base.FinishedSimulation` with that reason).

    Registered in py-pde as ``"implicit-growth"``.
    """

    name = "implicit-growth"

    def __init__(
        self,
        pde: StressDrivenGrowth,
        *,
        backend: str = "numpy",
        tolerance: float = 1e-3,
        dt_max: float = 0.05,
        dt_min: float = 1e-6,
        monitors: Sequence[Callable] = (),
        viscosity: float = 0.0,
        viscous_length: float = 1.0,
        snap: SnapStep | None = None,
    ):
        super().__init__(pde, backend=backend)
        if not tolerance > 0:
            msg = f"tolerance must be > 0, got {tolerance!r}"
            raise ValueError(msg)
        self.tolerance = tolerance
        self.dt_max = dt_max
        self.dt_min = dt_min
        self.monitors = list(monitors)
        self.viscosity = viscosity
        self.viscous_length = viscous_length
        self.snap = snap
        self._rate = None  # d log G / dtau at the end of the last step, and its tau
        self.last_accepted = None  # (tau, log G, d log G / dtau) of the last accepted step

    def restore(self, tau: float, rate: np.ndarray) -> None:
        """Continue from a checkpoint: the last step's d log G / dtau at tau, so that the
        resumed run takes the same steps as an uninterrupted one."""
        self._rate = (float(tau), np.asarray(rate, dtype=float))

    def _equilibrium(self, problem, pde, h):
        """Newton from the linear extrapolation of the last step, or, if that fails (the
        extrapolation of a step cut very short can invert cells), from the last state."""
        try:
            return pde.newton.solve(problem, pde.u + h * pde.velocity)
        except ConvergenceError as first:
            if not np.any(pde.velocity):
                raise
            try:
                u_new, report = pde.newton.solve(problem, pde.u)
            except ConvergenceError:
                raise first from None
            report.iterations += first.report.iterations
            report.factorizations += first.report.factorizations
            return u_new, report

    def _snap_step(self, problem, g, t, h, t_end, accepted):
        """A snap step over ``h`` from the accepted (g, t), taken as an accepted step (the
        viscous window stops at ``t_end`` or the next breakpoint): (t, g, rate, stop reason
        of the monitors)."""
        pde = self.pde
        breakpoints = np.array(pde.model.breakpoints())
        t_limit = min([t_end, *breakpoints[breakpoints > t + 1e-14]])
        t_new, g_new, u_new, record, (iterations, factorizations) = self.snap(
            pde, problem, g, t, h, t_limit
        )
        self.info["snaps"] += 1
        self.info["newton_iterations"] += iterations
        self.info["factorizations"] += factorizations
        pde.newton.forget_factorization()
        pde.velocity = np.zeros_like(pde.u)  # no predictor across a jump
        pde.u = u_new
        growth_r, growth_t = np.exp(g_new[:, 0]), np.exp(g_new[:, 1])
        pde.op.set_growth(growth_r, growth_t)
        rate = pde.log_growth_rate(growth_r, growth_t, t_new, include_sources=False)
        self.last_accepted = (t_new, g_new, rate)
        self.info["dt_current"] = max(h, self.snap.below)
        stop_reason = accepted(StepRecord(t_new, record.dtau, record.iterations, 0.0, record))
        return t_new, g_new, rate, stop_reason

    def make_stepper(self, state, dt=None):
        self._select_backend(state)
        pde = self.pde
        model = pde.model
        problem = ImplicitGrowthStep(pde.op, model, self.viscosity, self.viscous_length)
        growing = model.growing
        breakpoints = np.array(model.breakpoints())
        # info["dt"] stays None: the Controller then fires trackers exactly on their times
        self.info.update(
            dt=None,
            dt_current=float(dt or 1e-3),
            steps=0,
            rejected=0,
            newton_iterations=0,
            factorizations=0,
            equilibrium_solves=0,
            snaps=0,
        )
        n_cells = pde.grid.n_cells
        shape = state.data.shape

        def stepper(field, t_start, t_end):
            t = float(t_start)
            g = np.log(field.data.reshape(2, n_cells).T.copy())
            if self._rate is not None and np.isclose(self._rate[0], t, rtol=0, atol=1e-14):
                rate = self._rate[1]
            else:  # start of a run or a resume: the rate of eq 10 at the equilibrium of t
                growth_r, growth_t = np.exp(g[:, 0]), np.exp(g[:, 1])
                model.prescribed_growth(t, growth_r, growth_t)
                pde.equilibrate(growth_r, growth_t)
                self.info["equilibrium_solves"] += 1
                rate = pde.log_growth_rate(growth_r, growth_t, t, include_sources=False)
            stop_reason = None

            def accepted(record):
                self.info["steps"] += 1
                reasons = [monitor(pde, record) for monitor in self.monitors]
                return next((r for r in reasons if r), None)

            while t < t_end * (1 - 1e-14) - 1e-15 and stop_reason is None:
                h_opt = self.info["dt_current"]
                h = min(h_opt, t_end - t)
                ahead = breakpoints[(breakpoints > t + 1e-14) & (breakpoints < t + h)]
                if ahead.size:
                    h = ahead[0] - t
                problem.prepare(g, t + h, h, pde.u)
                self.info["equilibrium_solves"] += 1
                try:
                    u_new, report = self._equilibrium(problem, pde, h)
                except ConvergenceError as err:
                    self.info["rejected"] += 1
                    self.info["newton_iterations"] += err.report.iterations
                    self.info["factorizations"] += err.report.factorizations
                    self.info["dt_current"] = h / 4
                    if self.snap is not None and h / 4 < self.snap.below:
                        t, g, rate, stop_reason = self._snap_step(problem, g, t, h, t_end, accepted)
                        continue
                    if h / 4 < self.dt_min:
                        msg = (
                            f"implicit growth step fell below dt_min={self.dt_min:g} at "
                            f"tau={t:.6g}: {err}"
                        )
                        raise GrowthStepError(msg) from err
                    continue
                self.info["newton_iterations"] += report.iterations
                self.info["factorizations"] += report.factorizations
                g_new = problem.log_growth.copy()
                # the error is that of the stress-driven rate: the sources (eqs 13, 15) are
                # integrated exactly and switch off at breakpoints, where the rate jumps
                rate_new = (g_new - g) / h
                if problem.source_increment.size:
                    rate_new[:, 0] -= problem.source_increment / np.exp(g_new[:, 0]) / h
                error = (
                    0.5 * h * float(np.max(np.abs(rate_new[growing] - rate[growing])))
                    if growing.any()
                    else 0.0
                )
                factor = min(2.0, max(0.2, 0.9 * np.sqrt(self.tolerance / max(error, 1e-300))))
                if error > self.tolerance:
                    self.info["rejected"] += 1
                    if self.snap is not None and h * factor < self.snap.below:
                        t, g, rate, stop_reason = self._snap_step(problem, g, t, h, t_end, accepted)
                        continue
                    if h * factor < self.dt_min:
                        # the rates blow up: an elastic snap or a crease, not a step problem
                        msg = (
                            f"the step needed for tolerance {self.tolerance:g} fell below "
                            f"dt_min={self.dt_min:g} at tau={t:.6g} (d log G/dtau is blowing "
                            "up: an elastic snap or a crease; solver.viscosity regularises it)"
                        )
                        raise GrowthStepError(msg)
                    self.info["dt_current"] = h * factor
                    continue
                pde.velocity = (u_new - pde.u) / h
                pde.u = u_new
                g, rate, t = g_new, rate_new, t + h
                self.last_accepted = (t, g, rate)
                # a step cut short (interrupt, breakpoint) may shrink but not grow dt
                grown = h * factor if h >= h_opt * (1 - 1e-12) else min(h_opt, h * factor)
                self.info["dt_current"] = min(self.dt_max, max(grown, self.dt_min))
                stop_reason = accepted(StepRecord(t, h, report.iterations, error))
            self._rate = (t, rate)
            pde.op.set_growth(np.exp(g[:, 0]), np.exp(g[:, 1]))
            field.data[...] = np.exp(g).T.reshape(shape)
            if stop_reason is not None:
                raise FinishedSimulation(stop_reason)
            return t

        return stepper
