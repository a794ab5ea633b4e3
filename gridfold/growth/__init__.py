"""Growth: cortex (eq 9), stress-driven core (eq 10), the paper's effects (eqs 13-16), and
their time integration through py-pde (explicit steppers, or the implicit solver
``"implicit-growth"`` and its BDF2 variant ``"implicit-bdf2"``, registered on import)."""

from .effects import (
    BandImperfection,
    CortexGrowthNoise,
    CortexGrowthPattern,
    Effect,
    HarmonicPerturbation,
    RandomPerturbation,
    TargetStressTracking,
)
from .implicit import ImplicitGrowthStep
from .law import GrowthLaw
from .model import GrowthModel
from .pde import StressDrivenGrowth
from .solver import GrowthStepError, ImplicitBDF2GrowthSolver, ImplicitGrowthSolver, StepRecord

__all__ = [
    "BandImperfection",
    "CortexGrowthNoise",
    "CortexGrowthPattern",
    "Effect",
    "GrowthLaw",
    "GrowthModel",
    "GrowthStepError",
    "HarmonicPerturbation",
    "ImplicitBDF2GrowthSolver",
    "ImplicitGrowthSolver",
    "ImplicitGrowthStep",
    "RandomPerturbation",
    "StepRecord",
    "StressDrivenGrowth",
    "TargetStressTracking",
]
