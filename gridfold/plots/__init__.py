"""Figures of a run's ``fields.h5``: field panels, surface profiles and animations.

All figures are built on an Agg canvas with :class:`matplotlib.figure.Figure` (not pyplot),
so they work headless and leave no figure open.
"""

from ._data import RunFields
from .animation import animate
from .panels import plot_panels
from .profiles import plot_surface_profiles, surface_profiles

__all__ = ["RunFields", "animate", "plot_panels", "plot_surface_profiles", "surface_profiles"]
