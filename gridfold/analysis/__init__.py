"""Measurements on runs: surface deflection, fold amplitude."""

from .surface import fold_amplitude, surface_deflection

__all__ = ["fold_amplitude", "surface_deflection"]
