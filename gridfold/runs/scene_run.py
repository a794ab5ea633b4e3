"""Run a scene into a folder: the one path behind ``gridfold run`` and ``gridfold sweep``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from .._version import __version__
from ..analysis.folds import measure_folds
from ..analysis.stress_patterns import stress_pattern
from ..io import write_json_atomic
from ..io.atomic import write_text_atomic
from ..io.fields import RunFields
from ..io.paraview import write_paraview
from ..plots import animate, plot_panels, plot_surface_profiles
from ..plots.figure_rows import Row, plot_figure_rows
from ..scene.build import build_setup
from ..simulation import GrowthSetup, RunResult, RunSettings, run_growth
from ..theory import predict


def run_scene(
    scene,
    out_dir,
    *,
    resume: bool = False,
    progress: bool = True,
    announce: Callable[[GrowthSetup, RunSettings], None] | None = None,
) -> tuple[dict, RunResult, GrowthSetup, list[Path]]:
    """Build and run ``scene`` into ``out_dir``: ``scene.toml`` (unless resuming), the run's
    own files, ``summary.json`` and, unless it was interrupted (it can be resumed), the
    outputs the scene asks for (ParaView, figures, animation), of the last converged state
    for a run that failed.

    Parameters
    ----------
    scene : gridfold.scene.Scene
        A validated scene.
    out_dir : path
        The run folder.
    resume : bool
        Continue from the folder's checkpoint.
    progress : bool
        Show the progress bar.
    announce : callable, optional
        Called with the setup and settings before the run starts.

    Returns
    -------
    tuple
        (summary dict, RunResult, GrowthSetup, paths of the optional outputs written).
    """
    out = Path(out_dir)
    setup, settings = build_setup(scene)
    settings.progress = progress
    if not resume:
        write_text_atomic(out / "scene.toml", scene.to_toml())
    if announce is not None:
        announce(setup, settings)
    result = run_growth(setup, settings, out, resume=resume)
    summary = summarize(scene, setup, result)
    write_json_atomic(out / "summary.json", summary)
    written = []
    # a failed run ends fields.h5 with its last converged state; one that failed on its
    # first step has none, and no outputs
    if not result.interrupted and stored_times(out).size:
        written = write_outputs(scene, setup, out)
    return summary, result, setup, written


def stored_times(out_dir) -> np.ndarray:
    """The tau of the states stored in ``fields.h5`` (empty if there is none)."""
    path = Path(out_dir) / "fields.h5"
    if not path.is_file():
        return np.zeros(0)
    return RunFields.read(path, allow_empty=True).times


def _stored(tau: float, times: np.ndarray) -> bool:
    return bool(times.size) and bool(np.min(np.abs(times - tau)) <= 1e-9 * max(1.0, abs(tau)))


def unreached_snapshots(scene, out_dir) -> list[float]:
    """The ``run.snapshots`` that ``fields.h5`` does not hold (the run stopped before)."""
    times = stored_times(out_dir)
    return [tau for tau in scene.run.snapshots if not _stored(tau, times)]


def summarize(scene, setup: GrowthSetup, result: RunResult) -> dict:
    """The numbers of ``summary.json`` (see the README for each key)."""
    folds = measure_folds(setup.grid, result.positions, setup.cortex_thickness)
    stress = last_stress(result.out_dir)
    wavelength = folds.wavelength_spacing
    h = setup.cortex_thickness
    prediction = predict(scene.growth.gamma_g, scene.material.beta)
    return {
        "gridfold_version": __version__,
        "scene": scene.to_dict(),
        "tau_final": result.tau_final,
        "tau_onset": result.tau_onset,
        "onset_threshold_over_thickness": 0.1,
        "wavelength": wavelength,
        "wavelength_source": "spacing of the two sulci nearest the centre",
        "wavelength_spacing": folds.wavelength_spacing,
        "wavelength_fft": folds.wavelength_fft,
        "wavelength_mean": folds.wavelength_mean,
        "wavelength_over_thickness": None if wavelength is None else wavelength / h,
        "wavelength_mean_over_thickness": None
        if folds.wavelength_mean is None
        else folds.wavelength_mean / h,
        "predicted_wavelength_over_thickness": prediction["wavelength_over_thickness"],
        "tau_bifurcation": result.tau_bifurcation,
        "bifurcation_wavelength": result.bifurcation_wavelength,
        "n_folds": folds.n_folds,
        "folds_per_radian": None if setup.grid.mapping.is_flat else folds.n_folds / (2 * np.pi),
        "dominant_mode": folds.dominant_mode,
        "gyrification_index": folds.gyrification_index,
        "fold_amplitude": folds.fold_amplitude,
        "fold_amplitude_over_thickness": folds.fold_amplitude / h,
        "stress_pattern": None
        if stress is None
        else stress_pattern(setup.grid, result.positions, stress, setup.cortex_thickness),
        "converged": result.converged,
        "interrupted": result.interrupted,
        "stop_reason": result.stop_reason,
        "n_equilibrium_solves": result.counters.get("equilibrium_solves"),
        "n_newton_iterations": result.counters.get("newton_iterations"),
        "n_factorizations": result.counters.get("factorizations"),
        "n_steps": result.counters.get("steps"),
        "n_rejected_steps": result.counters.get("rejected"),
        "contact": scene.contact.enabled,
        "contact_pairs": result.contact.get("contact_pairs") if scene.contact.enabled else None,
        "min_gap": result.contact.get("min_gap") if scene.contact.enabled else None,
        "n_snaps": len(result.history.get("snap_tau", ())),
        "snapshots_not_reached": unreached_snapshots(scene, result.out_dir),
        "dofs": result.dofs,
        "wall_time_s": result.wall_time_s,
    }


def last_stress(out_dir) -> dict | None:
    """Cell stresses of the last state stored in ``fields.h5`` (None if there is none)."""
    path = Path(out_dir) / "fields.h5"
    if not path.exists():
        return None
    stored = RunFields.read(path, allow_empty=True)
    return stored.stress(len(stored) - 1) if len(stored) else None


def write_outputs(scene, setup: GrowthSetup, out) -> list[Path]:
    """The optional outputs the scene asks for (ParaView, figures, animation)."""
    out = Path(out)
    written = []
    if scene.output.paraview:
        written.append(write_paraview(out, setup.grid))
    if scene.output.figures:
        missing = unreached_snapshots(scene, out)
        # the stored snapshots (a tau the run did not reach is not drawn) and the last state
        for tau in (*(t for t in scene.run.snapshots if t not in missing), None):
            suffix = "" if tau is None else f"_tau{tau:g}"
            path = out / f"panels{suffix}.png"
            plot_panels(out, setup.grid, tau=tau, path=path)
            written.append(path)
        plot_surface_profiles(out, setup.grid, out / "surface_profiles.png")
        written.append(out / "surface_profiles.png")
        if setup.grid.axisymmetric:  # the whole section and the revolved body (figs 8-11)
            path = out / "surface_3d.png"
            columns = ["G_r", "G_t", "sigma_rr", "sigma_rr@3d"]
            plot_figure_rows([Row(out, setup.grid, scene.meta.description[:40])], columns, path)
            written.append(path)
    if scene.output.animation:
        written.append(animate(out, setup.grid, out / "folding.gif"))
    return written
