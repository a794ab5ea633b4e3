"""Optional effects of the paper, each built only when a scene asks for it.

An effect contributes to at most one of three hooks of :class:`~gridfold.growth.model.GrowthModel`:
an additive radial source S of dG_r/dtau (eqs 13, 15), a per-cell target tangential stress
(eq 14), or the cortex growth (eq 16). An effect that is not requested has no object, no
array and no kernel work (the kernel receives an empty array and skips it once, outside its
loop).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..grids import CORTEX, MaterialGrid


class Effect:
    """Base class; subclasses register under :attr:`type`."""

    type: ClassVar[str] = ""
    registry: ClassVar[dict[str, type[Effect]]] = {}
    needs_core_growth: ClassVar[bool] = True

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.type:
            Effect.registry[cls.type] = cls

    @classmethod
    def from_dict(cls, data: dict) -> Effect:
        data = dict(data)
        name = data.pop("type", None)
        if name not in cls.registry:
            msg = f"unknown effect type {name!r}; choose one of {sorted(cls.registry)}"
            raise ValueError(msg)
        return cls.registry[name](**data)

    def bind(self, grid: MaterialGrid, gamma_g: float, beta: float) -> None:
        """Precompute per-cell data on ``grid``."""

    # hooks: return None when the effect does not act at tau
    def radial_source(self, tau: float) -> np.ndarray | None:
        return None

    def radial_source_integral(self, tau_start: float, tau_end: float) -> np.ndarray | None:
        """The integral of :meth:`radial_source` over [tau_start, tau_end], or None."""
        return None

    def tangential_target(self, tau: float) -> np.ndarray | None:
        return None

    def cortex_tangential_growth(self, tau: float) -> np.ndarray | None:
        return None

    def breakpoints(self) -> tuple[float, ...]:
        """Times at which the effect switches off (steps land on them)."""
        return ()


class RampedSource(Effect):
    """A source S = tau * shape per cell while tau < duration (eqs 13, 15).

    Subclasses set ``duration`` and, in :meth:`bind`, ``_shape`` (amplitude included).
    """

    duration: float

    def radial_source(self, tau):
        return tau * self._shape if tau < self.duration else None

    def radial_source_integral(self, tau_start, tau_end):
        # exact: a step that ends at tau_end does not see the ramp as the constant S(tau_end),
        # which would make the seed, and so the onset, depend on the step size
        start, end = min(tau_start, self.duration), min(tau_end, self.duration)
        if end <= start:
            return None
        return 0.5 * (end**2 - start**2) * self._shape

    def breakpoints(self):
        return (self.duration,)


@dataclass
class BandImperfection(RampedSource):
    """Eq 13: S = amplitude tau in the core band |x| < half_width while tau < duration.

    ``amplitude`` defaults to 1/Gamma_G as in eq 13; on curved grids the band is
    |theta| < half_width (radians).
    """

    type: ClassVar[str] = "band_imperfection"
    half_width: float = 0.05
    duration: float = 0.01
    amplitude: float | None = None

    def bind(self, grid, gamma_g, beta):
        t, _ = grid.cell_coordinates
        inside = np.abs(grid.mapping.band_coordinate(t)) < self.half_width
        amplitude = 1.0 / gamma_g if self.amplitude is None else self.amplitude
        self._shape = amplitude * (inside & (grid.cell_material != CORTEX))


@dataclass
class HarmonicPerturbation(RampedSource):
    """Eq 15: S = amplitude tau cos(mode theta) in the core while tau < duration."""

    type: ClassVar[str] = "harmonic_perturbation"
    amplitude: float = 10.0
    mode: int = 8
    duration: float = 0.1

    def bind(self, grid, gamma_g, beta):
        t, _ = grid.cell_coordinates
        core = grid.cell_material != CORTEX
        self._shape = self.amplitude * np.where(
            core, np.cos(self.mode * grid.mapping.angle(t)), 0.0
        )


@dataclass
class RandomPerturbation(RampedSource):
    """Eq 15: S = amplitude tau xi in the core while tau < duration.

    xi is uniform in [-1, 1], independent per cell, drawn from ``numpy.random.default_rng(seed)``
    in cell order, so a seed gives the same field on every run of the same grid (the field is
    cell-wise white noise: it changes with the resolution).
    """

    type: ClassVar[str] = "random_perturbation"
    amplitude: float = 50.0
    seed: int = 0
    duration: float = 0.1

    def bind(self, grid, gamma_g, beta):
        xi = np.random.default_rng(self.seed).uniform(-1.0, 1.0, grid.n_cells)
        self._shape = self.amplitude * np.where(grid.cell_material != CORTEX, xi, 0.0)


@dataclass
class TargetStressTracking(Effect):
    """Eq 14: the core's target tangential stress tracks the cortex's compression,

    sigma_t0 = -4 mu tau exp(-decay d), i.e. sigma_bar_t0 = -beta tau exp(-decay d),

    with d the reference depth below the cortex/core interface. The paper writes sigma_r0 in
    eq 14 but its text describes (and figure 5 shows) a tangential target; this is the
    tangential one.
    """

    type: ClassVar[str] = "target_stress_tracking"
    decay: float = 20.0

    def bind(self, grid, gamma_g, beta):
        _, r = grid.cell_coordinates
        depth = grid.interface_coordinate - r
        self._profile = np.where(
            grid.cell_material != CORTEX, -beta * np.exp(-self.decay * depth), 0.0
        )

    def tangential_target(self, tau):
        return tau * self._profile


@dataclass
class CortexGrowthPattern(Effect):
    """Eq 16: cortex G_t = 1 + tau (1 + amplitude cos(mode theta))."""

    type: ClassVar[str] = "cortex_growth_pattern"
    needs_core_growth: ClassVar[bool] = False
    amplitude: float = 0.1
    mode: int = 8

    def bind(self, grid, gamma_g, beta):
        t, _ = grid.cell_coordinates
        self._rate = 1.0 + self.amplitude * np.cos(self.mode * grid.mapping.angle(t))

    def cortex_tangential_growth(self, tau):
        return 1.0 + tau * self._rate


@dataclass
class CortexGrowthNoise(Effect):
    """A seed that works with an elastic core: cortex G_t = 1 + tau (1 + amplitude xi).

    xi is uniform in [-1, 1], independent per cortex cell, drawn from
    ``numpy.random.default_rng(seed)`` in cell order (the same field on every run of a grid;
    cell-wise white noise, so it changes with the resolution). Its variation across the
    cortex thickness makes small bending moments, which load every wrinkling mode, so a film
    on an elastic substrate wrinkles at the mode that loses stability first (the growth of
    eq 9 perturbed like eq 16, with no wavelength of its own). ``amplitude`` must be below 1
    so that the cortex grows everywhere.
    """

    type: ClassVar[str] = "cortex_growth_noise"
    needs_core_growth: ClassVar[bool] = False
    amplitude: float = 1e-3
    seed: int = 0

    def __post_init__(self):
        if not (0 <= self.amplitude < 1):
            msg = f"cortex_growth_noise.amplitude must be in [0, 1), got {self.amplitude!r}"
            raise ValueError(msg)

    def bind(self, grid, gamma_g, beta):
        xi = np.random.default_rng(self.seed).uniform(-1.0, 1.0, grid.n_cells)
        self._rate = 1.0 + self.amplitude * np.where(grid.cell_material == CORTEX, xi, 0.0)

    def cortex_tangential_growth(self, tau):
        return 1.0 + tau * self._rate
