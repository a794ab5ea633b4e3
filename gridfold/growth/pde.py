"""Stress-driven growth as a py-pde PDE: the state is (G_r, G_t) on the logical grid."""

from __future__ import annotations

import numpy as np
import pde
from pde import FieldCollection, PDEBase

from ..mechanics import (
    ConvergenceError,
    Dirichlet,
    HyperelasticOperator,
    NewtonSolver,
    SlabOperator,
)
from .model import GrowthModel


def equilibrium_operator(
    model: GrowthModel,
    conditions,
    parallel=False,
    cortex_growth="isotropic",
    grows_y=None,
    quadrature="2x2",
):
    """The hyperelastic operator of the model's grid: the 2D one (plane strain or
    axisymmetric, with the Gauss rule ``quadrature``), or the slab's
    (:class:`~gridfold.mechanics.operator3d.SlabOperator`, which takes ``cortex_growth`` and
    ``grows_y``, and has the rule ``"2x2x2"``)."""
    if model.grid.dimension == 3:
        if quadrature not in ("2x2", SlabOperator.quadrature):
            msg = (
                "grid.quadrature applies to 2D grids; the slab's hexahedra use 2x2x2, got "
                f"{quadrature!r}"
            )
            raise ValueError(msg)
        return SlabOperator(
            model.grid,
            model.material,
            conditions,
            cortex_growth=cortex_growth,
            grows_y=grows_y,
            parallel=parallel,
        )
    if cortex_growth != "isotropic" or grows_y is not None:
        msg = "cortex_growth and grows_y apply to the slab only (2D: 'isotropic', None)"
        raise ValueError(msg)
    return HyperelasticOperator(
        model.grid, model.material, conditions, parallel=parallel, quadrature=quadrature
    )


class StressDrivenGrowth(PDEBase):
    """dG/dtau of eqs 9-10 (and 13-16) for the current growth, at mechanical equilibrium.

    The state is a :class:`~pde.FieldCollection` of two :class:`~pde.ScalarField` on
    ``model.grid.logical``: G_r and G_t. :meth:`evolution_rate` solves equilibrium for the
    state's growth (warm-started from the last displacement) and returns the rates; any
    py-pde stepper can integrate it (``backend="numpy"``). The implicit route
    (:class:`~gridfold.growth.solver.ImplicitGrowthSolver`) uses the same object for the
    mechanics and the model.

    Parameters
    ----------
    model : GrowthModel
        Law and effects.
    conditions : list of Dirichlet
        Boundary conditions of the mechanics.
    newton : NewtonSolver, optional
        Equilibrium solver.
    parallel : bool
        Threaded assembly.
    cortex_growth : {"isotropic", "x"}
        On the slab, the cortex grows by eq 9 in both in-plane directions or along x only;
        the 2D grids have one direction along the surface (``"isotropic"`` only).
    grows_y : numpy.ndarray, optional
        The slab only: per cell whether G_t acts along y too (overrides ``cortex_growth``).
    quadrature : {"2x2", "1x2", "2x2x2"}
        The cells' Gauss rule (:data:`~gridfold.mechanics.geometry.QUADRATURES`; the slab's
        is ``"2x2x2"``).
    operator : HyperelasticOperator or SlabOperator, optional
        The mechanics, made by the caller (e.g. a :class:`~gridfold.mechanics.SlabOperator`
        with its own ``grows_y``); its grid must be ``model.grid``. Default:
        :func:`equilibrium_operator` of the model with ``conditions``, ``parallel``,
        ``cortex_growth``, ``grows_y`` and ``quadrature``.
    """

    check_implementation = False

    def __init__(
        self,
        model: GrowthModel,
        conditions: list[Dirichlet],
        *,
        newton: NewtonSolver | None = None,
        parallel: bool = False,
        cortex_growth: str = "isotropic",
        grows_y: np.ndarray | None = None,
        quadrature: str = "2x2",
        operator: HyperelasticOperator | SlabOperator | None = None,
    ):
        super().__init__()
        self.model = model
        if operator is None:
            operator = equilibrium_operator(
                model, conditions, parallel, cortex_growth, grows_y, quadrature
            )
        elif operator.grid is not model.grid:
            raise ValueError("operator.grid must be the growth model's grid")
        self.op = operator
        self.newton = newton or NewtonSolver()
        self.u = self.op.free_vector(self.op.reference_positions())
        self.velocity = np.zeros_like(self.u)  # du/dtau of the last step, for predictors
        self.counters = {"equilibrium_solves": 0, "newton_iterations": 0}

    @property
    def grid(self):
        return self.model.grid

    def initial_state(self) -> FieldCollection:
        """G_r = G_t = 1 everywhere (tau = 0)."""
        logical = self.grid.logical
        return FieldCollection(
            [pde.ScalarField(logical, 1.0, label="G_r"), pde.ScalarField(logical, 1.0, label="G_t")]
        )

    def growth_arrays(self, state: FieldCollection, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """Per-cell G_r, G_t of ``state``, with the prescribed cells set exactly at tau."""
        growth_r = state[0].data.ravel().copy()
        growth_t = state[1].data.ravel().copy()
        self.model.prescribed_growth(tau, growth_r, growth_t)
        return growth_r, growth_t

    def equilibrate(self, growth_r: np.ndarray, growth_t: np.ndarray) -> dict[str, np.ndarray]:
        """Solve equilibrium for the given growth (from the last displacement); stresses."""
        self.op.set_growth(growth_r, growth_t)
        self.u, report = self.newton.solve(self.op, self.u)
        self.counters["equilibrium_solves"] += 1
        self.counters["newton_iterations"] += report.iterations
        return self.op.stress(self.op.positions(self.u))

    def evolution_rate(self, state: FieldCollection, t: float = 0) -> FieldCollection:
        """:meth:`equilibrium_rate`, or NaN where equilibrium has no solution (a stage of an
        explicit step too large, a growth that is not positive), so that py-pde's adaptive
        steppers reject the step and retry a smaller one (they cut a step whose error
        estimate is NaN) instead of ending the run."""
        growth = state.data
        if np.all(growth > 0):  # NaN fails too
            try:
                return self.equilibrium_rate(state, t)
            except ConvergenceError:
                pass
        self.counters["failed_solves"] = self.counters.get("failed_solves", 0) + 1
        rate = state.copy()
        rate.data[...] = np.nan
        return rate

    def equilibrium_rate(self, state: FieldCollection, t: float = 0) -> FieldCollection:
        """dG/dtau at the equilibrium of ``state``'s growth.

        Raises
        ------
        ConvergenceError
            If Newton finds no equilibrium.
        """
        growth_r, growth_t = self.growth_arrays(state, t)
        stress = self.equilibrate(growth_r, growth_t)
        rate_r, rate_t = self.model.growth_rate(t, stress["rr"], stress["tt"], growth_r, growth_t)
        shape = self.grid.shape
        return FieldCollection(
            [
                pde.ScalarField(self.grid.logical, rate_r.reshape(shape)),
                pde.ScalarField(self.grid.logical, rate_t.reshape(shape)),
            ]
        )

    def log_growth_rate(self, growth_r, growth_t, tau, include_sources=True) -> np.ndarray:
        """d log G / dtau at the current equilibrium (n_cells, 2), with or without the
        additive sources of eqs 13, 15."""
        stress = self.op.stress(self.op.positions(self.u))
        rate_r, rate_t = self.model.growth_rate(
            tau, stress["rr"], stress["tt"], growth_r, growth_t, include_sources
        )
        return np.stack([rate_r / growth_r, rate_t / growth_t], axis=1)

    def positions(self) -> np.ndarray:
        """Current node positions (n_nodes, 2), a copy."""
        return self.op.positions(self.u).copy()
