"""gridfold: cortical folding by stress-dependent growth on structured grids.

The package mirrors the model: :mod:`gridfold.grids` (material grid and its mapping to the
reference domain) → :mod:`gridfold.mechanics` (discrete hyperelastic energy, kernels, Newton)
→ growth → analysis, io, plots → simulation → scene → the application layer (scene runs,
sweeps, comparisons) → :mod:`gridfold.cli`. ``lint-imports`` holds this order.
"""

from ._version import __version__

__all__ = ["__version__"]
