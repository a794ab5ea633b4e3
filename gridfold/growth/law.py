"""The growth law: cortex growth (eq 9) and stress-driven core growth (eq 10)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CORE_LAWS = ("stress", "elastic")


@dataclass(frozen=True)
class GrowthLaw:
    """Parameters of eq 10 in scaled time tau = G0 t.

    dG_r/dtau = (1/Gamma_G) (sigma_bar_rr - sigma_bar_r0) G_r and likewise for G_t, with
    sigma_bar = sigma / (4 mu_f) (eq 8); the cortex grows as G_t = 1 + tau, G_r = 1 (eq 9).

    Parameters
    ----------
    gamma_g : float
        Gamma_G = G0 / R_f, cortical growth rate over the rate constant of the core (eq 11).
    core : {"stress", "elastic"}
        "stress": the core grows by eq 10; "elastic": it does not grow at all (purely
        elastic buckling, for comparison).
    target_radial, target_tangential : float
        The target stresses sigma_bar_r0, sigma_bar_t0 of eq 10 (dimensionless).
    """

    gamma_g: float
    core: str = "stress"
    target_radial: float = 0.0
    target_tangential: float = 0.0

    def __post_init__(self):
        if not (np.isfinite(self.gamma_g) and self.gamma_g > 0):
            msg = f"gamma_g must be a positive number, got {self.gamma_g!r}"
            raise ValueError(msg)
        if self.core not in CORE_LAWS:
            msg = f"core must be one of {CORE_LAWS}, got {self.core!r}"
            raise ValueError(msg)

    @property
    def grows_core(self) -> bool:
        return self.core == "stress"
