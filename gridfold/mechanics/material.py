"""Neo-Hookean material parameters of cortex and core (paper eq 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..grids import CORTEX, MaterialGrid


@dataclass(frozen=True)
class Material:
    """Two neo-Hookean materials with the same bulk-to-shear ratio.

    Stresses are measured in units of the core shear modulus ``core_shear_modulus``
    (mu_f); the paper's dimensionless stress is sigma / (4 mu_f) (eq 8).

    Parameters
    ----------
    beta : float
        mu / mu_f, cortex over core shear modulus (eq 11).
    bulk_ratio : float
        kappa / mu of both materials (eq 3); 10 to 1e4 for nearly incompressible tissue.
    core_shear_modulus : float
        mu_f.
    """

    beta: float = 1.0
    bulk_ratio: float = 100.0
    core_shear_modulus: float = 1.0

    def __post_init__(self):
        for name in ("beta", "bulk_ratio", "core_shear_modulus"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                msg = f"Material.{name} must be a positive number, got {value!r}"
                raise ValueError(msg)

    @property
    def cortex_shear_modulus(self) -> float:
        return self.beta * self.core_shear_modulus

    def cell_moduli(self, grid: MaterialGrid) -> tuple[np.ndarray, np.ndarray]:
        """Shear and bulk modulus of every cell."""
        mu = np.where(
            grid.cell_material == CORTEX, self.cortex_shear_modulus, self.core_shear_modulus
        ).astype(float)
        return mu, self.bulk_ratio * mu
