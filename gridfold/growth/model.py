"""The growth model: which cells grow how, and the effects a scene asked for."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..grids import CORTEX, MaterialGrid
from ..mechanics import Material
from .effects import Effect
from .law import GrowthLaw


class GrowthModel:
    """Cortex growth (eq 9 or 16), stress-driven core growth (eq 10) and effects (eqs 13-16).

    Parameters
    ----------
    grid : MaterialGrid
        The grid; its cortex cells grow as prescribed, its core cells by stress.
    material : Material
        Moduli; sigma_bar = sigma / (4 mu_f) uses ``material.core_shear_modulus``.
    law : GrowthLaw
        Gamma_G, core law and target stresses.
    effects : sequence of Effect
        The effects to include, each at most once.
    """

    def __init__(
        self, grid: MaterialGrid, material: Material, law: GrowthLaw, effects: Sequence[Effect] = ()
    ):
        self.grid = grid
        self.material = material
        self.law = law
        self.effects = list(effects)
        names = [e.type for e in self.effects]
        if len(set(names)) != len(names):
            msg = f"each effect may appear once, got {names}"
            raise ValueError(msg)
        for effect in self.effects:
            if effect.needs_core_growth and not law.grows_core:
                msg = f"effect {effect.type!r} acts on core growth, but growth.core is {law.core!r}"
                raise ValueError(msg)
            effect.bind(grid, law.gamma_g, material.beta)
        self.cortex = grid.cell_material == CORTEX
        self.growing = (~self.cortex) if law.grows_core else np.zeros(grid.n_cells, dtype=bool)
        self._sources = [
            e for e in self.effects if type(e).radial_source is not Effect.radial_source
        ]
        self._targets = [
            e for e in self.effects if type(e).tangential_target is not Effect.tangential_target
        ]
        patterns = [
            e
            for e in self.effects
            if type(e).cortex_tangential_growth is not Effect.cortex_tangential_growth
        ]
        if len(patterns) > 1:
            msg = f"at most one effect may set the cortex growth, got {[e.type for e in patterns]}"
            raise ValueError(msg)
        self._cortex_pattern = patterns[0] if patterns else None

    @property
    def stress_scale(self) -> float:
        """4 mu_f: sigma_bar = sigma / stress_scale (eq 8)."""
        return 4.0 * self.material.core_shear_modulus

    def breakpoints(self) -> list[float]:
        """Times where an effect switches off, sorted."""
        return sorted({t for e in self.effects for t in e.breakpoints()})

    def cortex_growth_t(self, tau: float) -> np.ndarray:
        """G_t of the cortex cells at tau (eq 9, or eq 16 with a growth pattern)."""
        if self._cortex_pattern is None:
            return np.full(int(self.cortex.sum()), 1.0 + tau)
        return self._cortex_pattern.cortex_tangential_growth(tau)[self.cortex]

    def prescribed_growth(self, tau: float, growth_r: np.ndarray, growth_t: np.ndarray):
        """Overwrite the growth of the cells that do not grow by stress: cortex (eq 9/16) and,
        with an elastic core, the core (G = 1)."""
        growth_r[self.cortex] = 1.0
        growth_t[self.cortex] = self.cortex_growth_t(tau)
        if not self.law.grows_core:
            growth_r[~self.cortex] = 1.0
            growth_t[~self.cortex] = 1.0

    def radial_source(self, tau: float) -> np.ndarray | None:
        """Sum of the additive sources S of dG_r/dtau (eqs 13, 15), or None."""
        total = None
        for effect in self._sources:
            source = effect.radial_source(tau)
            if source is not None:
                total = source if total is None else total + source
        return total

    def radial_source_integral(self, tau_start: float, tau_end: float) -> np.ndarray | None:
        """Sum of the sources integrated exactly over [tau_start, tau_end], or None."""
        total = None
        for effect in self._sources:
            source = effect.radial_source_integral(tau_start, tau_end)
            if source is not None:
                total = source if total is None else total + source
        return total

    def tangential_target(self, tau: float) -> np.ndarray | None:
        """Per-cell target sigma_bar_t0 (eq 14) added to the law's constant, or None."""
        if not self._targets:
            return None
        return self.law.target_tangential + sum(e.tangential_target(tau) for e in self._targets)

    def growth_rate(self, tau, sigma_rr, sigma_tt, growth_r, growth_t, include_sources=True):
        """dG_r/dtau, dG_t/dtau of every cell (eqs 9, 10, 13-16), for explicit steppers;
        without the additive sources S (eqs 13, 15) if ``include_sources`` is False."""
        rate_r = np.zeros(self.grid.n_cells)
        rate_t = np.zeros(self.grid.n_cells)
        if self._cortex_pattern is None:
            rate_t[self.cortex] = 1.0
        else:
            rate_t[self.cortex] = self._cortex_pattern.cortex_tangential_rate(tau)[self.cortex]
        if not self.law.grows_core:
            return rate_r, rate_t
        core = self.growing
        scale = self.stress_scale
        target_t = self.tangential_target(tau)
        target_t = self.law.target_tangential if target_t is None else target_t[core]
        rate_r[core] = (sigma_rr[core] / scale - self.law.target_radial) / self.law.gamma_g
        rate_r[core] *= growth_r[core]
        rate_t[core] = (sigma_tt[core] / scale - target_t) / self.law.gamma_g * growth_t[core]
        source = self.radial_source(tau) if include_sources else None
        if source is not None:
            rate_r[core] += source[core]
        return rate_r, rate_t
