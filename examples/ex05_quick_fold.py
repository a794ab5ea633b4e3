"""Example 5: a quick fold with the Python API, against the closed-form wavelength.

A short rectangle of the paper's model (Fig 2 row 2 at a coarse resolution): the cortex grows
(eq 9), the core grows by stress (eq 10), and a small imperfection (eq 13) picks where the
first sulcus forms. The run stops once the fold amplitude reaches one cortex thickness; the
measured wavelength is compared with eq 11.

Run: python examples/ex05_quick_fold.py [OUT]
"""

import sys
import tempfile

import gridfold

OVERRIDES = {
    "grid.cells_per_thickness": 2,
    "run.stop_fold_amplitude": 1.0,
    "output.paraview": False,
    "output.figures": False,
}


def main(out=None) -> gridfold.RunOutput:
    """Run the quick fold into ``out`` (default: a temporary folder) and return the run."""
    scene = gridfold.load_scene("default", overrides=OVERRIDES)
    return gridfold.run(scene, out=out or tempfile.mkdtemp(prefix="gridfold-ex05-"))


if __name__ == "__main__":
    run = main(sys.argv[1] if len(sys.argv) > 1 else None)
    s = run.summary
    lam = s["wavelength_over_thickness"]
    print(f"stopped at tau = {s['tau_final']:.4g}: {s['stop_reason']}")
    print(
        f"lambda/h = {'-' if lam is None else f'{lam:.3g}'} measured, "
        f"{s['predicted_wavelength_over_thickness']:.3g} by eq 11; {s['n_folds']} folds"
    )
    run.plot_surface_profiles("ex05_profiles.png")
    print(f"outputs in {run.path}/, surface profiles in ex05_profiles.png")
