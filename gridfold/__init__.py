"""gridfold: cortical folding by stress-dependent growth on structured grids.

The package mirrors the model: :mod:`gridfold.grids` (material grid and its mapping to the
reference domain) → :mod:`gridfold.mechanics` (discrete hyperelastic energy, kernels, Newton)
→ growth → scene → simulation → analysis, io, plots → :mod:`gridfold.cli`.
"""

__version__ = "0.1.0"
