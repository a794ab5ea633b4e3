"""The growth-rate spectrum of a scene's grid at given tau (``gridfold stability``).

At each requested tau the scene's grid is equilibrated in its unfolded state (cortex growth
of eq 9 or 16, core log G = 0; effects that seed the core are not applied) and linearized:
with a stress-dependent core (eq 10) the fastest-growing modes of log G
(:mod:`gridfold.analysis.growth_spectrum`; on the rectangle the rate of every Fourier mode
n = 1 .. L/(2h), i.e. wavelengths >= 4h), with an elastic core the modes of
K v = lambda M v nearest zero (:mod:`gridfold.analysis.bifurcation`).
"""

from __future__ import annotations

import numpy as np

from ..analysis.bifurcation import spectrum
from ..analysis.growth_spectrum import equilibrium_at, rate_spectrum
from ..growth import GrowthModel, StressDrivenGrowth
from ..scene import SceneError
from ..scene.build import build_setup


def spectrum_rows(scene, taus, count: int = 6) -> list[dict]:
    """One row per tau and mode (see the module docstring).

    Raises
    ------
    SceneError
        For a slab (the spectra are measured on 2D surfaces).
    """
    if scene.geometry.kind == "slab":
        msg = (
            "gridfold stability measures the modes of a 2D surface; geometry.kind = 'slab' "
            "has none (for a slab's onset: gridfold.analysis.bifurcation on its operator, "
            "docs/three-dimensions.md)"
        )
        raise SceneError(msg, "geometry.kind", "slab")
    setup, _settings = build_setup(scene)
    cortex_effects = [e for e in setup.effects if not e.needs_core_growth]
    model = GrowthModel(setup.grid, setup.material, setup.law, cortex_effects)
    pde = StressDrivenGrowth(model, setup.conditions, quadrature=setup.quadrature)
    h = setup.cortex_thickness
    rows = []
    for tau in taus:
        equilibrium_at(pde, tau)
        if model.growing.any():
            found = rate_spectrum(pde, tau, h, count)
            modes = [
                (rate, None if np.isnan(wl) else wl)
                for rate, wl in zip(found.rates, found.wavelengths, strict=True)
            ]
            kind = "growth_rate"
        else:
            eigen = spectrum(pde.op, pde.u, count).modes
            modes = [(m.eigenvalue, m.wavelength) for m in eigen]
            kind = "tangent_eigenvalue"
        for rank, (value, wavelength) in enumerate(modes):
            rows.append(
                {
                    "tau": float(tau),
                    "rank": rank,
                    "kind": kind,
                    "value": float(value),
                    "wavelength": None if wavelength is None else float(wavelength),
                    "wavelength_over_h": None if wavelength is None else float(wavelength / h),
                    "wavenumber": None if wavelength is None else float(2 * np.pi / wavelength),
                }
            )
    return rows
