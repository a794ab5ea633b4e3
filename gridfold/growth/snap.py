"""Passing an elastic snap or a crease: the step the implicit growth stepper takes at a
limit point of the quasi-static path, where its own step would shrink towards ``dt_min``.

At a limit point the equilibrium branch the run follows ends: past it there is no nearby
equilibrium (Newton fails for any step), and before it the rates d log G/dtau diverge like
the inverse square root of the distance to it (the error estimate demands ever smaller steps).
The body then jumps, on the elastic time scale, which is zero in the quasi-static model, to
another branch. :class:`SnapStep` makes that jump one step of the run, in one of two ways:

``"minimize"``
    Growth is frozen at the step end (the prescribed growth of the cortex, and the additive
    sources, at tau + dtau; the stress-driven growth of the core at its last accepted value:
    it lags by one short step, which the L-stable implicit steps that follow make up), and
    the mechanical energy at that growth is minimised from the last state with
    :class:`~gridfold.mechanics.minimize.EnergyMinimizer` (modified Newton with a
    negative-curvature nudge and an energy line search: it only goes downhill, so it cannot
    stop at the saddle the branch ends in). This is the quasi-static limit of the snap: the
    state is the minimum the elastic dynamics would come to rest in.
    Freezing at the step end (not at the last accepted state) is what makes it a snap: at
    the last accepted growth the last state is still a (marginally) stable equilibrium, and
    a minimiser started there stays there.
``"viscous"``
    Pseudo-transient continuation: the viscous drag of
    :class:`~gridfold.growth.implicit.ImplicitGrowthStep` (``viscosity`` in tau per length
    ``viscous_length``) is switched on for the snap only. Growth goes on while the drag
    resolves the jump in time; once the drag force has fallen below ``settle`` times the
    force scale, the drag is switched off and the quasi-static equilibrium at the growth
    reached is solved by Newton from the viscous state. Only that equilibrium is accepted.

Either way the state the run continues from is an equilibrium of the quasi-static model (the
residual of the operator below the Newton tolerance), and a :class:`SnapRecord` says what the
jump did.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..mechanics import ConvergenceError, NewtonReport
from ..mechanics.minimize import EnergyMinimizer
from .implicit import ImplicitGrowthStep

SNAP_MODES = ("minimize", "viscous", "off")


@dataclass
class SnapRecord:
    """One snap, as recorded in ``history.json``.

    Attributes
    ----------
    tau : float
        tau after the snap (the step end).
    dtau : float
        Length of the snap step (of the viscous window for ``"viscous"``).
    energy_released : float
        E(state before) - E(state after) at the growth of the step end (units of
        mu_f x volume).
    iterations, factorizations : int
        Minimiser (or viscous plus final Newton) iterations and factorisations.
    indefinite_iterations : int
        Minimiser iterations at a Hessian with a negative eigenvalue (0 for ``"viscous"``).
    max_displacement : float
        Largest node displacement over the snap (length units).
    """

    tau: float
    dtau: float
    energy_released: float
    iterations: int
    factorizations: int
    indefinite_iterations: int
    max_displacement: float

    def row(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


class SnapError(ConvergenceError):
    """The snap step found no equilibrium to continue from."""


class SnapStep:
    """The snap step of :class:`~gridfold.growth.solver.ImplicitGrowthSolver`.

    Parameters
    ----------
    mode : {"minimize", "viscous"}
        How the snap is passed (module docstring).
    below : float
        The stepper takes a snap step instead of a step shorter than this.
    newton_tol : float
        Residual tolerance (relative to the force scale) of the final equilibrium.
    viscosity, viscous_length : float
        The drag of ``"viscous"`` (see :class:`ImplicitGrowthStep`).
    settle : float
        ``"viscous"``: drag force / force scale below which the drag is switched off.
    max_viscous_steps : int
        ``"viscous"``: steps before giving up.
    """

    def __init__(
        self,
        mode: str = "minimize",
        below: float = 1e-4,
        newton_tol: float = 1e-9,
        viscosity: float = 1e-3,
        viscous_length: float = 1.0,
        settle: float = 1e-3,
        max_viscous_steps: int = 400,
    ):
        if mode not in SNAP_MODES[:2]:
            msg = f"snap mode must be one of {SNAP_MODES[:2]}, got {mode!r}"
            raise ValueError(msg)
        if not below > 0:
            msg = f"snap_below must be > 0, got {below!r}"
            raise ValueError(msg)
        self.mode = mode
        self.below = float(below)
        self.minimizer = EnergyMinimizer(residual_tol=newton_tol)
        self.viscosity = float(viscosity)
        self.viscous_length = float(viscous_length)
        self.settle = float(settle)
        self.max_viscous_steps = int(max_viscous_steps)

    def __call__(self, pde, problem: ImplicitGrowthStep, g, tau, dtau, tau_limit):
        """Pass the snap from the accepted state (log G ``g`` at ``tau``, positions
        ``pde.u``) over ``dtau`` (the step that failed; the viscous window may be longer,
        up to ``tau_limit``).

        Returns
        -------
        (tau_new, g_new, u_new, record, counters)
            ``counters``: Newton iterations and factorisations spent.
        """
        if self.mode == "minimize":
            return self._minimize(pde, problem, g, tau, dtau)
        return self._viscous(pde, problem, g, tau, dtau, tau_limit)

    def _minimize(self, pde, problem, g, tau, dtau):
        op = pde.op
        problem.prepare(g, tau + dtau, dtau, pde.u)
        g_end = problem.log_growth.copy()  # prescribed cells at tau + dtau, core as at tau
        if problem.source_increment.size:
            grow = problem.growing
            g_end[grow, 0] = np.log(np.exp(g_end[grow, 0]) + problem.source_increment[grow])
        op.set_growth(np.exp(g_end[:, 0]), np.exp(g_end[:, 1]))
        energy_before = op.energy(pde.u)
        try:
            u_new, report = self.minimizer.minimize(op, pde.u)
        except ConvergenceError as err:
            msg = f"snap step at tau={tau:.6g} (dtau={dtau:.3g}): {err}"
            raise SnapError(msg, err.report) from err
        record = SnapRecord(
            tau + dtau,
            dtau,
            energy_before - report.energy_end,
            report.iterations,
            report.factorizations,
            report.indefinite_iterations,
            _max_move(op, pde.u, u_new),
        )
        return tau + dtau, g_end, u_new, record, (report.iterations, report.factorizations)

    def _viscous(self, pde, problem, g, tau, dtau, tau_limit):
        op, newton = pde.op, pde.newton
        viscous = ImplicitGrowthStep(op, problem.model, self.viscosity, self.viscous_length)
        u, t, h = pde.u.copy(), tau, dtau
        iterations = factorizations = 0
        atol = newton.residual_tol * op.force_scale
        for _ in range(self.max_viscous_steps):
            h = min(h, tau_limit - t)
            viscous.prepare(g, t + h, h, u)
            try:
                u_next, report = newton.solve(viscous, u, give_up_stalled=True)
            except ConvergenceError as err:
                iterations += err.report.iterations
                factorizations += err.report.factorizations
                h /= 4
                if h < 1e-3 * dtau:
                    msg = f"viscous snap at tau={t:.6g}: {err}"
                    raise SnapError(msg, err.report) from err
                continue
            iterations += report.iterations
            factorizations += report.factorizations
            g, u, t = viscous.log_growth.copy(), u_next, t + h
            op.set_growth(np.exp(g[:, 0]), np.exp(g[:, 1]))
            drag = float(np.linalg.norm(op.residual(u))) / op.force_scale
            at_limit = t >= tau_limit * (1 - 1e-14) - 1e-15
            if drag <= self.settle or at_limit:
                try:  # drag off: the quasi-static equilibrium at this growth
                    u_eq, report = newton.solve(op, u)
                except ConvergenceError as err:
                    iterations += err.report.iterations
                    factorizations += err.report.factorizations
                    if at_limit:
                        msg = f"viscous snap reached tau={t:.6g} without settling: {err}"
                        raise SnapError(msg, err.report) from err
                else:
                    iterations += report.iterations
                    factorizations += report.factorizations
                    if np.linalg.norm(op.residual(u_eq)) <= atol * 1e3:
                        energy_released = op.energy(pde.u) - op.energy(u_eq)
                        record = SnapRecord(
                            t,
                            t - tau,
                            energy_released,
                            iterations,
                            factorizations,
                            0,
                            _max_move(op, pde.u, u_eq),
                        )
                        return t, g, u_eq, record, (iterations, factorizations)
            h *= 2
        msg = f"viscous snap from tau={tau:.6g} did not settle in {self.max_viscous_steps} steps"
        raise SnapError(msg, NewtonReport(iterations=iterations, reason=msg))


def _max_move(op, u_before, u_after) -> float:
    moved = op.positions(u_after).copy() - op.positions(u_before)
    return float(np.max(np.linalg.norm(moved, axis=1)))
