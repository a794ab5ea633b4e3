"""gridfold: cortical folding by stress-dependent growth on structured grids.

The model is that of Bayly P.V., Okamoto R.J., Xu G., Shi Y., Taber L.A., "A cortical folding
model incorporating stress-dependent growth explains gyral wavelengths and stress patterns in
the developing brain", Physical Biology 10(1):016005 (2013), doi:10.1088/1478-3975/10/1/016005;
equation numbers in the docstrings are the paper's.

The Python API::

    import gridfold

    scene = gridfold.load_scene("default", overrides={"grid.preset": "quick"})
    run = gridfold.run(scene, out="runs/default")
    run.summary["wavelength_over_thickness"], run.fields[-1], run.surface_profile()
    run.plot_panels("panels.png")
    gridfold.open_run("runs/default")

The package mirrors the model: :mod:`gridfold.grids` (material grid and its mapping to the
reference domain) → :mod:`gridfold.mechanics` (discrete hyperelastic energy, kernels, Newton)
→ growth → analysis, io, plots → simulation → scene → the application layer (scene runs,
sweeps, comparisons) → :mod:`gridfold.cli`. ``lint-imports`` holds this order.
"""

from ._version import __version__

__all__ = ["RunOutput", "__version__", "load_scene", "open_run", "run"]

_API = ("RunOutput", "load_scene", "open_run", "run")


def __getattr__(name: str):
    # The API is imported on first use, not with the package: ``import gridfold`` stays cheap
    # (no numba, py-pde or matplotlib), and the ``gridfold`` command can set its BLAS threads
    # before numpy loads (gridfold.cli).
    if name in _API:
        from .runs import api

        return getattr(api, name)
    msg = f"module 'gridfold' has no attribute {name!r}"
    raise AttributeError(msg)
