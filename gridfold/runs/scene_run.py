"""Run a scene into a folder: the one path behind ``gridfold run`` and ``gridfold sweep``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import plots
from .._version import __version__
from ..analysis.folds import measure_folds
from ..analysis.stress_patterns import stress_pattern
from ..io import write_json_atomic
from ..io.atomic import remove_temporaries, write_text_atomic
from ..io.checkpoint import CHECKPOINT_NAME, Checkpoint
from ..io.fields import RunFields
from ..io.paraview import write_paraview
from ..scene.build import build_setup
from ..simulation import GrowthSetup, RunResult, RunSettings, run_growth
from ..simulation.interrupts import interrupt_name, sigterm_as_interrupt
from ..simulation.runner import checkpoint_records
from ..theory import predict
from .figure_workers import FigureWorkers, worker_count
from .folder import (
    SUMMARY_FILE,
    RunFolderError,
    check_new_run,
    finished_run,
    scene_hash,
)
from .lock import acquire, release
from .slab_outputs import slab_measures, write_slab_outputs


def run_scene(
    scene,
    out_dir,
    *,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    max_wall_time: float | None = None,
    max_cpu_time: float | None = None,
    announce: Callable[[GrowthSetup, RunSettings], None] | None = None,
) -> tuple[dict, RunResult | None, GrowthSetup, list[Path]]:
    """Build and run ``scene`` into ``out_dir``: ``scene.toml`` (unless resuming), the run's
    own files, ``summary.json`` and, unless it was interrupted (it can be resumed), the
    outputs the scene asks for (ParaView, figures, animation), of the last converged state
    for a run that failed.

    The folder is locked for the call (:mod:`gridfold.runs.lock`); temporary files a killed
    run left there are removed first. SIGTERM stops the run as Ctrl-C does.

    Parameters
    ----------
    scene : gridfold.scene.Scene
        A validated scene.
    out_dir : path
        The run folder.
    resume : bool
        Continue from the folder's checkpoint; a run that finished is not run again (its
        missing outputs are written, nothing else); a folder whose run was killed before its
        first checkpoint starts afresh.
    overwrite : bool
        For a new run into a folder holding another run: delete that run's outputs first
        (else refused).
    progress : bool
        Show the progress bar.
    max_wall_time, max_cpu_time : float, optional
        Stop after the first step past this many seconds of wall or CPU time (the run can
        be resumed).
    announce : callable, optional
        Called with the setup and settings before the run starts.

    Returns
    -------
    tuple
        (summary dict, RunResult or None for a run that had already finished, GrowthSetup,
        paths of the optional outputs written).

    Raises
    ------
    RunFolderError
        The folder is a file, holds another run (without ``overwrite``), or has nothing to
        resume.
    gridfold.runs.lock.FolderLockedError
        Another process is writing to the folder.
    gridfold.io.checkpoint.CheckpointMismatchError
        Resuming a checkpoint of another scene, grid, gridfold version or settings.
    KeyboardInterrupt
        Ctrl-C, or :class:`~gridfold.simulation.interrupts.Terminated` for SIGTERM, outside
        the stepping (which returns an interrupted result instead); the summary then says
        ``interrupted`` unless the run had finished (outputs being written).
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        msg = f"{out} is a file, not a run folder: choose another --out"
        raise RunFolderError(msg)
    with sigterm_as_interrupt():
        try:
            out.mkdir(parents=True, exist_ok=True)
            lock = acquire(out)
        except OSError as err:  # under a file, not writable
            msg = f"cannot write to the run folder {out}: {err.strerror or err}"
            raise RunFolderError(msg) from err
        try:
            remove_temporaries(out)
            budget = (max_wall_time, max_cpu_time)
            return _run_locked(scene, out, resume, overwrite, progress, budget, announce)
        finally:
            release(lock)


def _run_locked(scene, out: Path, resume, overwrite, progress, budget, announce):
    """:func:`run_scene` once the folder is locked; ``budget``: (max_wall_time,
    max_cpu_time)."""
    setup, settings = build_setup(scene)
    settings.progress = progress
    settings.max_wall_time, settings.max_cpu_time = budget
    if resume:
        summary = finished_run(out, scene.to_dict())
        # finished: no step, no snapshot, only missing outputs (a run its time budget
        # stopped goes on)
        if summary is not None and not summary.get("stopped_by_budget"):
            written = []
            if not summary.get("outputs_complete", True):
                with _figure_workers(scene, setup) as workers:
                    written = _outputs_and_summary(scene, setup, out, summary, workers)
            return summary, None, setup, written
        resume = _has_progress(out)
        if resume:  # refuse another run's checkpoint before announcing anything
            records = checkpoint_records(setup, settings, scene_hash(scene.to_dict()))
            Checkpoint.load(out).check(*records, out)
    else:
        check_new_run(out, overwrite)
    if not resume:
        write_text_atomic(out / "scene.toml", scene.to_toml())
    if announce is not None:
        announce(setup, settings)
    # forked before the stepping, so that they import matplotlib while it runs and draw
    # each snapshot as soon as it is stored
    with _figure_workers(scene, setup) as workers:
        drawn: list[float] = []  # the snapshots whose panels are drawn while stepping

        def draw_snapshot(tau: float) -> None:
            if workers.n_workers:  # none when the scene draws no figures
                workers.submit(_draw_panels, out, tau, _panels_path(out, tau))
                drawn.append(tau)

        try:
            result = run_growth(
                setup,
                settings,
                out,
                resume=resume,
                scene_hash=scene_hash(scene.to_dict()),
                on_snapshot=draw_snapshot,
            )
            summary = summarize(scene, setup, result)
        except KeyboardInterrupt as err:  # before or after the stepping: still resumable
            write_json_atomic(out / SUMMARY_FILE, interrupted_summary(scene, out, err))
            raise
        written = []
        if result.interrupted:
            summary["outputs_complete"] = False
            write_json_atomic(out / SUMMARY_FILE, summary)
        else:  # a failed run ends fields.h5 with its last converged state (none if it
            # failed on its first step)
            written = _outputs_and_summary(scene, setup, out, summary, workers, drawn)
    return summary, result, setup, written


def _has_progress(out: Path) -> bool:
    """Whether a folder to resume holds a checkpoint (False: the run was killed before its
    first one, it starts afresh).

    Raises
    ------
    RunFolderError
        If it holds snapshots but no checkpoint, or no scene.
    """
    if (out / CHECKPOINT_NAME).exists():
        return True
    if (out / "fields.h5").exists():
        msg = f"cannot resume {out}: it has fields.h5 but no {CHECKPOINT_NAME} (give --overwrite)"
        raise RunFolderError(msg)
    if not (out / "scene.toml").exists():
        msg = f"nothing to resume in {out}: no scene.toml (not a gridfold run folder)"
        raise RunFolderError(msg)
    return False


def _outputs_and_summary(
    scene, setup: GrowthSetup, out: Path, summary: dict, workers: FigureWorkers, drawn=()
) -> list[Path]:
    """``summary.json`` saying the outputs are pending, the outputs, then ``summary.json``
    saying they are complete (a kill in between leaves a run whose resume writes them)."""
    pending = scene.output.paraview or scene.output.figures or scene.output.animation
    pending = pending and stored_times(out).size > 0  # a run failed on its first step: none
    summary["outputs_complete"] = not pending
    write_json_atomic(out / SUMMARY_FILE, summary)
    if not pending:
        return []
    written = write_outputs(scene, setup, out, workers, drawn)
    summary["outputs_complete"] = True
    write_json_atomic(out / SUMMARY_FILE, summary)
    return written


def interrupted_summary(scene, out, err: BaseException) -> dict:
    """The summary of a run interrupted outside its stepping (``interrupted``, where its
    checkpoint stands)."""
    try:
        checkpoint = Checkpoint.load(out)
        tau = checkpoint.tau
    except (OSError, ValueError, KeyError):
        tau = 0.0
    name = interrupt_name(err)
    return {
        "gridfold_version": __version__,
        "scene": scene.to_dict(),
        "tau_final": tau,
        "converged": False,
        "interrupted": True,
        "interrupted_by": name,
        "stop_reason": f"interrupted by {name} outside the stepping",
        "outputs_complete": False,
    }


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
    measures = (
        slab_measures(scene, setup, result)
        if setup.grid.dimension == 3
        else _fold_measures(scene, setup, result)
    )
    return {
        "gridfold_version": __version__,
        "scene": scene.to_dict(),
        "tau_final": result.tau_final,
        "tau_onset": result.tau_onset,
        "onset_threshold_over_thickness": 0.1,
        **measures,
        "converged": result.converged,
        "interrupted": result.interrupted,
        "interrupted_by": result.interrupted_by,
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
        "cpu_time_s": result.cpu_time_s,
        "stopped_by_budget": result.stopped_by_budget,
    }


def _fold_measures(scene, setup: GrowthSetup, result: RunResult) -> dict:
    """The 2D grids' measures of the folds (:func:`~gridfold.analysis.folds.measure_folds`)."""
    folds = measure_folds(setup.grid, result.positions, setup.cortex_thickness)
    stress = last_stress(result.out_dir)
    wavelength = folds.wavelength_spacing
    h = setup.cortex_thickness
    prediction = predict(scene.growth.gamma_g, scene.material.beta)
    return {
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
        "bifurcation_wavenumbers": result.bifurcation_wavenumbers,
        **{k: v for k, v in result.onset_spectrum.items() if k != "rows"},
        "onset_fastest_growing_wavelength_over_thickness": None
        if result.onset_spectrum.get("onset_fastest_growing_wavelength") is None
        else result.onset_spectrum["onset_fastest_growing_wavelength"] / h,
        "n_folds": folds.n_folds,
        "folds_per_radian": None if setup.grid.mapping.is_flat else folds.n_folds / (2 * np.pi),
        "dominant_mode": folds.dominant_mode,
        "gyrification_index": folds.gyrification_index,
        "fold_amplitude": folds.fold_amplitude,
        "fold_amplitude_over_thickness": folds.fold_amplitude / h,
        "stress_pattern": None
        if stress is None
        else stress_pattern(setup.grid, result.positions, stress, setup.cortex_thickness),
    }


def last_stress(out_dir) -> dict | None:
    """Cell stresses of the last state stored in ``fields.h5`` (None if there is none)."""
    path = Path(out_dir) / "fields.h5"
    if not path.exists():
        return None
    stored = RunFields.read(path, allow_empty=True)
    return stored.stress(len(stored) - 1) if len(stored) else None


def _figure_workers(scene, setup: GrowthSetup) -> FigureWorkers:
    """The figure workers worth forking for the figures :func:`write_outputs` draws on a
    plane grid (none on the slab, whose figures
    :func:`~gridfold.runs.slab_outputs.write_slab_outputs` draws, or without figures)."""
    n_figures = 0
    if scene.output.figures and setup.grid.dimension == 2:
        n_figures = len(scene.run.snapshots) + 2 + int(setup.grid.axisymmetric)
    return FigureWorkers(worker_count(n_figures), setup.grid)


def _draw_panels(grid, out: Path, tau: float | None, path: Path) -> Path:
    plots.plot_panels(out, grid, tau=tau, path=path)
    return path


def _draw_profiles(grid, out: Path, path: Path) -> Path:
    plots.plot_surface_profiles(out, grid, path)
    return path


def _draw_section(grid, out: Path, description: str, path: Path) -> Path:
    """The whole section and the revolved body of an axisymmetric run (figs 8-11)."""
    rows = [plots.Row(out, grid, description[:40])]
    plots.plot_figure_rows(rows, ["G_r", "G_t", "sigma_rr", "sigma_rr@3d"], path)
    return path


def _panels_path(out: Path, tau: float | None) -> Path:
    return out / ("panels.png" if tau is None else f"panels_tau{tau:g}.png")


def write_outputs(
    scene, setup: GrowthSetup, out, workers: FigureWorkers | None = None, drawn=()
) -> list[Path]:
    """The optional outputs the scene asks for (ParaView, figures, animation).

    The figures go to ``workers`` (drawn in parallel while the ParaView files are written)
    or, with none, are drawn here; the panels of the snapshots in ``drawn`` were submitted
    to ``workers`` while the run stepped (their paths come with the others)."""
    out = Path(out)
    missing = unreached_snapshots(scene, out)
    # the stored snapshots (a tau the run did not reach is not drawn) and the last state
    figure_times = [
        (tau, "" if tau is None else f"_tau{tau:g}")
        for tau in (*(t for t in scene.run.snapshots if t not in missing), None)
    ]
    figure_times = [(tau, suffix) for tau, suffix in figure_times if tau not in drawn]
    if setup.grid.dimension == 3:
        return write_slab_outputs(scene, setup, out, figure_times)
    workers = FigureWorkers(0, setup.grid) if workers is None else workers
    if scene.output.figures:  # the panels first: they take longest
        for tau, _ in figure_times:
            workers.submit(_draw_panels, out, tau, _panels_path(out, tau))
        workers.submit(_draw_profiles, out, out / "surface_profiles.png")
        if setup.grid.axisymmetric:
            description = scene.meta.description
            workers.submit(_draw_section, out, description, out / "surface_3d.png")
    written = [write_paraview(out, setup.grid)] if scene.output.paraview else []
    written += workers.wait()
    if scene.output.animation:
        written.append(plots.animate(out, setup.grid, out / "folding.gif"))
    return written
