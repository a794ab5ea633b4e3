"""Verification problems with closed-form or semi-analytic answers, shared by tests, examples
and benchmarks.

- :mod:`~gridfold.verification.homogeneous`: the confined grown layer (flat rectangle).
- :mod:`~gridfold.verification.beams`: the cantilever against Timoshenko beam theory.
"""

from .beams import (
    cantilever_clamp_displacement,
    cantilever_tip_deflection,
    timoshenko_tip_deflection,
)
from .homogeneous import confined_layer_stretch, plane_strain_stress

__all__ = [
    "cantilever_clamp_displacement",
    "cantilever_tip_deflection",
    "confined_layer_stretch",
    "plane_strain_stress",
    "timoshenko_tip_deflection",
]
