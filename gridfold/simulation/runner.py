"""Run stress-driven growth to a final tau or a fold amplitude, with outputs and resume."""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np
import pde
from pde import Controller
from pde.solvers.base import SolverBase

from .._version import __version__
from ..analysis.surface import surface_deflection
from ..grids import MaterialGrid
from ..growth import (
    Effect,
    GrowthLaw,
    GrowthModel,
    ImplicitGrowthSolver,
    StepRecord,
    StressDrivenGrowth,
)
from ..growth.snap import SNAP_MODES, SnapStep
from ..io import write_json_atomic
from ..io.checkpoint import Checkpoint
from ..io.fields import SnapshotWriter
from ..mechanics import Dirichlet, Material, NewtonSolver
from ..mechanics.contact import ContactParameters, SurfaceContact
from ..mechanics.newton import ConvergenceError
from .interrupts import sigterm_as_interrupt
from .monitors import (
    Budget,
    Checkpointer,
    ContactStatistics,
    History,
    OnsetSpectrum,
    Progress,
    Stability,
)
from .resume import finished_at_start, initial_checkpoint, restore, snapshot_due
from .snapshots import SnapshotTracker, at_time


def _implicit_options(settings: RunSettings, setup: GrowthSetup) -> dict:
    return {
        "tolerance": settings.tolerance,
        "dt_max": settings.dt_max,
        "dt_min": settings.dt_min,
        "viscosity": settings.viscosity,
        "viscous_length": setup.cortex_thickness,
        # the BDF2 stepper also watches the node positions, in cortex thicknesses
        "displacement_scale": setup.cortex_thickness,
        "snap": None
        if settings.snap == "off"
        else SnapStep(
            settings.snap,
            settings.snap_below,
            settings.newton_tol,
            settings.snap_viscosity,
            setup.cortex_thickness,
        ),
    }


def _runge_kutta_options(settings: RunSettings, setup: GrowthSetup) -> dict:
    return {"backend": "numpy", "adaptive": True, "tolerance": settings.tolerance}


#: The steppers a run can use, by their name in py-pde's solver registry
#: (:meth:`pde.solvers.base.SolverBase.from_name`), with the constructor options each takes
#: from the settings.
STEPPER_OPTIONS = {
    "implicit-growth": _implicit_options,
    "implicit-bdf2": _implicit_options,
    "runge-kutta": _runge_kutta_options,
}
STEPPERS = tuple(STEPPER_OPTIONS)
#: The implicit steppers (gridfold.growth.solver): their monitors see each accepted state.
IMPLICIT_STEPPERS = ("implicit-growth", "implicit-bdf2")
#: The steppers whose runs are checkpointed and can be resumed.
RESUMABLE_STEPPERS = IMPLICIT_STEPPERS


@contextmanager
def _quiet_controller():
    """Silence py-pde's controller warnings for the run: a monitor that stops the run from
    inside the stepper bypasses the controller's solver timer, so it would warn that trackers
    took longer than the solver (the only warning its ``run`` logs)."""
    logger = logging.getLogger("pde.solvers.controller")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


@dataclass
class RunSettings:
    """How far and how accurately to integrate, and what to record.

    Parameters
    ----------
    tau_end : float
        Final scaled time.
    snapshots : tuple of float
        tau values at which fields are stored in ``fields.h5`` (the final state always is).
    stop_fold_amplitude : float, optional
        Stop once the fold amplitude reaches this many cortex thicknesses.
    stepper : {"implicit-growth", "implicit-bdf2", "runge-kutta"}
        The implicit backward-Euler solver (the default of these settings; stable for any
        Gamma_G), its second-order BDF2 variant (what every ``solver.preset`` of a scene
        chooses), or py-pde's adaptive explicit Runge-Kutta (for comparison: its step is
        bounded by Gamma_G).
    tolerance : float
        Local error per step (log G for the implicit stepper, py-pde's absolute error on G
        for Runge-Kutta).
    dt_initial, dt_max : float
        First and largest step.
    dt_min : float
        Smallest step: a step that fails below it ends the run (last converged state kept).
    fold_floor : float
        BDF2: the error estimate also holds the fold's deflection to a relative error of
        ``tolerance`` per step, relative to its amplitude or this many cortex thicknesses,
        whichever is larger (0: only the absolute error of the node positions, in cortex
        thicknesses). A small fold's relative error is what shifts the onset.
    checkpoint_every : int
        Accepted steps between checkpoints, counted over the whole run (across resumes); an
        interrupted run resumes from the last one, and each starts the modified Newton solver
        afresh (so that the resume is exact).
    stability_every : int
        Accepted steps between evaluations of the smallest tangent eigenvalue at frozen
        growth (the bifurcation estimate); 0: never (each costs about one factorisation).
    onset_spectrum : bool
        At the first accepted state past the onset (fold amplitude ``onset_threshold`` of
        :func:`run_growth`), the growth-rate spectrum of the stress-dependent core
        (:class:`~gridfold.simulation.monitors.OnsetSpectrum`); its fastest-growing mode is
        in :attr:`RunResult.onset_spectrum`. Implicit stepper only.
    viscosity : float
        Viscous regularisation of the implicit steps (0: none; see
        :class:`~gridfold.growth.implicit.ImplicitGrowthStep`), in tau per cortex thickness.
    snap : {"minimize", "viscous", "off"}
        How the implicit stepper passes a snap or a crease (:mod:`gridfold.growth.snap`);
        "off": the run stops there with a GrowthStepError.
    snap_below : float
        A step that would be cut below this is taken as a snap step.
    snap_viscosity : float
        The drag of the ``"viscous"`` snap, switched on for the snap only.
    newton_tol : float
        Relative residual tolerance of the equilibrium solves.
    reuse_factorization : bool
        Modified Newton: keep the tangent's factorisation while it contracts the residual
        (see :class:`~gridfold.mechanics.NewtonSolver`).
    linear_solver : str
        Sparse direct solver.
    parallel : bool
        Assemble on all cores (cell colouring: the same numbers as serial).
    progress : bool
        Show a progress bar.
    max_wall_time, max_cpu_time : float, optional
        Stop after the first accepted step past this many seconds of wall time, or of the
        process's CPU time (a runtime budget: the final state is stored and the run can be
        resumed).
    """

    tau_end: float
    snapshots: tuple[float, ...] = ()
    stop_fold_amplitude: float | None = None
    stepper: str = "implicit-growth"
    tolerance: float = 1e-3
    dt_initial: float = 1e-3
    dt_max: float = 0.05
    dt_min: float = 1e-6
    fold_floor: float = 0.01
    checkpoint_every: int = 10
    stability_every: int = 0
    onset_spectrum: bool = False
    viscosity: float = 0.0
    snap: str = "minimize"
    snap_below: float = 1e-4
    snap_viscosity: float = 1e-3
    parallel: bool = field(default=True, metadata={"runtime": True})
    newton_tol: float = 1e-9
    reuse_factorization: bool = True
    linear_solver: str = "auto"
    progress: bool = field(default=True, metadata={"runtime": True})
    max_wall_time: float | None = field(default=None, metadata={"runtime": True})
    max_cpu_time: float | None = field(default=None, metadata={"runtime": True})

    @classmethod
    def from_sections(cls, *sections, **runtime) -> RunSettings:
        """The settings held by ``sections`` (a scene's ``[solver]`` and ``[run]``): each
        field from the first section with an attribute of its name; ``runtime`` sets the
        options no scene holds (:data:`RUNTIME_OPTIONS`).

        Raises
        ------
        TypeError
            If no section holds a field that is not a runtime option.
        """
        values = dict(runtime)
        for f in fields(cls):
            holder = next((s for s in sections if hasattr(s, f.name)), None)
            if holder is not None and f.name not in values:
                values[f.name] = getattr(holder, f.name)
            elif holder is None and not f.metadata.get("runtime"):
                msg = f"no section holds the run setting {f.name!r}"
                raise TypeError(msg)
        return cls(**values)

    def __post_init__(self):
        if self.stepper not in STEPPERS:
            msg = f"stepper must be one of {STEPPERS}, got {self.stepper!r}"
            raise ValueError(msg)
        if not self.tau_end > 0:
            msg = f"tau_end must be > 0, got {self.tau_end!r}"
            raise ValueError(msg)
        if self.onset_spectrum and self.stepper not in RESUMABLE_STEPPERS:
            msg = (
                f"onset_spectrum needs a stepper in {RESUMABLE_STEPPERS} (its monitors see "
                f"each accepted state), got {self.stepper!r}"
            )
            raise ValueError(msg)
        if self.snap not in SNAP_MODES:
            msg = f"snap must be one of {SNAP_MODES}, got {self.snap!r}"
            raise ValueError(msg)
        self.snapshots = tuple(sorted(float(t) for t in self.snapshots))


#: RunSettings fields that belong to an invocation, not to a scene (not checked on resume)
RUNTIME_OPTIONS = tuple(f.name for f in fields(RunSettings) if f.metadata.get("runtime"))


@dataclass
class GrowthSetup:
    """What to simulate: grid, materials, growth law, effects, boundary conditions and the
    surface's self-contact."""

    grid: MaterialGrid
    material: Material
    law: GrowthLaw
    effects: list[Effect] = field(default_factory=list)
    conditions: list[Dirichlet] = field(default_factory=list)
    cortex_thickness: float = 0.05
    contact: ContactParameters | None = None
    """Self-contact barrier of the free surface (None: no contact term)."""
    cortex_growth: str = "isotropic"
    """The slab's cortex grows in both in-plane directions, or along x only (``"x"``)."""
    grows_y: np.ndarray | None = None
    """The slab only: per cell, whether G_t acts along y too; overrides ``cortex_growth``
    (all False on a slab one cell wide is the 2D plane-strain model, growth law included:
    the cross-check of ``scripts/slab_plane_strain.py``)."""
    quadrature: str = "2x2"
    """The cells' Gauss rule: ``"2x2"`` or ``"1x2"`` on the 2D grids
    (:data:`~gridfold.mechanics.geometry.QUADRATURES`), ``"2x2x2"`` on the slab. A scene
    (``grid.quadrature = "auto"``) gives ``"1x2"`` on the rectangle; a setup made
    by hand has the operator's default, 2x2, unless told."""


@dataclass
class RunResult:
    """How a run ended and what it cost."""

    tau_final: float
    converged: bool
    stop_reason: str
    counters: dict
    history: dict
    wall_time_s: float
    out_dir: Path
    cpu_time_s: float = 0.0
    stopped_by_budget: bool = False
    tau_onset: float | None = None
    interrupted: bool = False
    interrupted_by: str | None = None
    """``"SIGINT"`` (Ctrl-C) or ``"SIGTERM"`` for an interrupted run."""
    dofs: int = 0
    tau_bifurcation: float | None = None
    bifurcation_wavelength: float | None = None
    bifurcation_wavenumbers: list = field(default_factory=list)
    """Wavenumbers of the modes nearest zero at the refined crossing, critical first."""
    stability: dict = field(default_factory=dict)
    onset_spectrum: dict = field(default_factory=dict)
    """The fastest-growing mode at onset (``OnsetSpectrum.summary``) and ``rows``: one per
    mode (tau, rate, wavelength, leak); None values and no rows when not computed."""
    contact: dict = field(default_factory=dict)
    positions: np.ndarray | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        data = {k: v for k, v in asdict(self).items() if k != "positions"}
        data["out_dir"] = str(self.out_dir)
        return data


def checkpoint_records(
    setup: GrowthSetup, settings: RunSettings, scene_hash: str | None
) -> tuple[dict, dict]:
    """What a checkpoint of this run records to refuse a resume of another: its identity
    (scene hash, grid shape, gridfold version) and its settings (without the runtime
    options), as JSON stores them (tuples become lists)."""
    identity = {
        "scene_hash": scene_hash,
        "grid_shape": list(setup.grid.shape),
        "gridfold_version": __version__,
    }
    settings_record = json.loads(
        json.dumps({k: v for k, v in asdict(settings).items() if k not in RUNTIME_OPTIONS})
    )
    return identity, settings_record


def run_growth(
    setup: GrowthSetup,
    settings: RunSettings,
    out_dir,
    *,
    resume: bool = False,
    onset_threshold: float = 0.1,
    scene_hash: str | None = None,
    on_snapshot: Callable[[float], None] | None = None,
) -> RunResult:
    """Integrate the growth of ``setup`` and write ``fields.h5``, ``history.json``,
    ``checkpoint.npz`` into ``out_dir``.

    A checkpoint is written at tau = 0 and every ``settings.checkpoint_every`` accepted steps
    (counted over the whole run), and at the end of a run that is not interrupted. Each
    periodic checkpoint starts the equilibrium solver afresh (no factorisation is carried
    over it), so that with ``resume=True`` the run continues from ``out_dir/checkpoint.npz``
    and takes the same steps as an uninterrupted run, to round-off. Ctrl-C and SIGTERM stop
    cleanly (``interrupted``, ``interrupted_by``); the checkpoint then holds the last periodic
    one, from which a resume is exact.

    ``scene_hash`` identifies the scene the run belongs to; it is recorded in the checkpoint
    with the grid shape and the gridfold version, and a resume with another one, or other
    settings, raises :class:`~gridfold.io.checkpoint.CheckpointMismatchError`.

    ``on_snapshot(tau)`` is called once ``fields.h5`` holds a state at ``tau``, one of
    ``settings.snapshots`` (the final state too, if it falls on one), e.g. to draw it while
    the run goes on.

    Returns
    -------
    RunResult
        ``converged`` is False when the run stopped on an error (the last good state is in
        the checkpoint); ``tau_onset`` is the first tau where the fold amplitude passes
        ``onset_threshold`` cortex thicknesses.
    """
    with sigterm_as_interrupt() as signals:
        return _run_growth(
            setup,
            settings,
            Path(out_dir),
            resume,
            onset_threshold,
            scene_hash,
            signals,
            on_snapshot,
        )


def _run_growth(
    setup, settings, out_dir, resume, onset_threshold, scene_hash, signals, on_snapshot
):
    out_dir.mkdir(parents=True, exist_ok=True)
    start, cpu_start = time.perf_counter(), time.process_time()
    model = GrowthModel(setup.grid, setup.material, setup.law, setup.effects)
    if settings.onset_spectrum and not model.growing.any():
        msg = (
            "onset_spectrum is the growth-rate spectrum of the stress-dependent core, but no "
            f"cell grows by stress (growth law core = {setup.law.core!r})"
        )
        raise ValueError(msg)
    newton = NewtonSolver(
        residual_tol=settings.newton_tol,
        linear_solver=settings.linear_solver,
        reuse_factorization=settings.reuse_factorization,
    )
    eq = StressDrivenGrowth(
        model,
        setup.conditions,
        newton=newton,
        parallel=settings.parallel,
        cortex_growth=setup.cortex_growth,
        grows_y=setup.grows_y,
        quadrature=setup.quadrature,
    )
    if hasattr(newton.linear_solver, "set_geometry"):  # amg-krylov: the rigid-body modes
        newton.linear_solver.set_geometry(setup.grid.node_positions, eq.op.dofs.free_mask)
    contact = ContactStatistics(setup.cortex_thickness)
    if setup.contact is not None:
        eq.op.contact = SurfaceContact(
            setup.grid, eq.op.dofs, setup.material.cortex_shear_modulus, setup.contact
        )
    identity, settings_record = checkpoint_records(setup, settings, scene_hash)
    history = History(setup.cortex_thickness, settings.stop_fold_amplitude)
    stability = Stability(settings.stability_every)
    onset = OnsetSpectrum(settings.onset_spectrum, history, onset_threshold, setup.cortex_thickness)
    state = eq.initial_state()
    tau_start, offsets, dt = 0.0, {}, settings.dt_initial
    checkpoint = None
    if resume:
        checkpoint = Checkpoint.load(out_dir)
        checkpoint.check(identity, settings_record, out_dir)
        if checkpoint.initial:  # killed before the first step: start afresh
            checkpoint = None
    if checkpoint is not None:
        tau_start, offsets, dt = checkpoint.tau, checkpoint.counters, checkpoint.dt
        restore(checkpoint, eq, state, history, stability, onset)
        writer = SnapshotWriter.resume(out_dir / "fields.h5", setup.grid, tau_start)
    else:
        writer = SnapshotWriter(out_dir / "fields.h5", setup.grid)
        if settings.stepper in RESUMABLE_STEPPERS:  # a kill before the first step can resume
            initial = initial_checkpoint(eq, state, dt, settings_record, identity)
            initial.save(out_dir)

    # py-pde's explicit steppers leave the mechanics at their last stage, not at the state
    # they return: equilibrate the stored state's own growth (the implicit stepper's state is
    # its step end already)
    explicit = settings.stepper not in RESUMABLE_STEPPERS

    def store(field_state, t):
        growth_r, growth_t = eq.growth_arrays(field_state, t)
        if explicit:
            eq.equilibrate(growth_r, growth_t)
        positions = eq.positions()
        writer.add(
            t, growth_r, growth_t, eq.op.stress(positions), positions - setup.grid.node_positions
        )
        snapshot = next((s for s in settings.snapshots if at_time(t, s)), None)
        if on_snapshot is not None and snapshot is not None:
            on_snapshot(snapshot)

    if checkpoint is not None and snapshot_due(settings.snapshots, writer.times, tau_start):
        store(state, tau_start)
    elif not resume and 0.0 in settings.snapshots:  # the initial state, stored at tau = 0
        store(state, 0.0)
    snapshot_times = [t for t in settings.snapshots if tau_start < t < settings.tau_end]
    trackers = [SnapshotTracker(store, snapshot_times)] if snapshot_times else []
    progress = Progress(tau_start, settings.tau_end, history, settings.progress)
    budget = Budget(settings.max_wall_time, settings.max_cpu_time)
    converged, error = True, ""
    options = STEPPER_OPTIONS[settings.stepper](settings, setup)
    solver = SolverBase.from_name(settings.stepper, eq, **options)
    if isinstance(solver, ImplicitGrowthSolver):  # steps with monitors, checkpoints, resume
        if checkpoint is not None:
            steps = checkpoint.history.get("dtau") or [None]
            errors = checkpoint.history.get("error") or [None]
            # the uninterrupted run carried log G through this tau exactly, unless the stepper
            # returned here for a snapshot (it takes log G from the state's G again then)
            at_snapshot = any(at_time(checkpoint.tau, t) for t in settings.snapshots)
            solver.restore(
                checkpoint.tau,
                checkpoint.rate,
                steps[-1],
                errors[-1],
                checkpoint.multistep,
                None if at_snapshot else checkpoint.log_growth,
            )
        keeper = Checkpointer(
            out_dir,
            solver,
            history,
            settings_record,
            settings.checkpoint_every,
            offsets,
            stability,
            identity,
            onset,
        )
        solver.monitors = [history, stability, onset, contact, keeper, budget, progress]
        if settings.fold_floor > 0:  # BDF2 also holds the fold's relative error

            def fold(u):
                return surface_deflection(setup.grid, eq.op.positions(u))

            solver.fold = fold
            solver.fold_floor = settings.fold_floor * setup.cortex_thickness
    else:
        if resume:
            raise ValueError(f"resume is supported for the steppers {RESUMABLE_STEPPERS} only")
        solver.dt_max = settings.dt_max
        keeper = None

        def watch(field_state, t):
            record = StepRecord(t, np.nan, 0, np.nan)
            reason = history(eq, record)
            progress(eq, record)
            if reason:
                raise pde.trackers.base.FinishedSimulation(reason)

        trackers.append(pde.CallbackTracker(watch, interrupts=settings.dt_max / 10))
    done = finished_at_start(checkpoint, history, settings.tau_end, settings.stop_fold_amplitude)
    try:
        if done is not None:  # resumed from the checkpoint a finished run wrote at its end
            final, successful = state, True
            history.stop_message = done if done != "tau_end" else None
        else:
            controller = Controller(solver, t_range=(tau_start, settings.tau_end), tracker=trackers)
            with _quiet_controller():
                final = controller.run(state, dt=dt)
            successful = controller.info["successful"]
    except Exception as err:  # a failed solve is reported, the last good state is kept
        converged, error = False, f"{type(err).__name__}: {err}"
        final, successful = None, True
    finally:
        progress.close()
    interrupted = final is not None and not successful
    if keeper is not None and not interrupted:  # an interrupt keeps the last periodic one
        keeper.write()
    if final is not None:
        last_step = history.rows["tau"][-1] if history.rows["tau"] else tau_start
        if interrupted:  # Ctrl-C or SIGTERM (py-pde catches KeyboardInterrupt)
            # the state in the stepper may be mid-step: the checkpoint has the last good one
            name = signals.received or "SIGINT"
            stop_reason = f"interrupted by {name}" + (" (Ctrl-C)" if name == "SIGINT" else "")
            tau_final = last_step
        else:
            if (history.stop_message or budget.stop_message) is not None:
                # stopped by a monitor right after an accepted step
                stop_reason, tau_final = history.stop_message or budget.stop_message, last_step
            else:
                stop_reason, tau_final = "tau_end", settings.tau_end
            try:
                if writer.times[-1:] != [tau_final]:
                    store(final, tau_final)
            except ConvergenceError as err:  # an explicit stepper's state without equilibrium
                converged = False
                stop_reason = f"the final state has no equilibrium: {type(err).__name__}: {err}"
    else:
        tau_final = history.rows["tau"][-1] if history.rows["tau"] else tau_start
        stop_reason = error
        last = getattr(solver, "last_accepted", None)
        if last is not None and last[0] == tau_final and writer.times[-1:] != [tau_final]:
            # store the last converged state, where the run stopped (a failed step has left
            # its own growth in the operator)
            growth = np.exp(last[1])
            eq.op.set_growth(growth[:, 0], growth[:, 1])
            stopped = state.copy()
            stopped.data[...] = growth.T.reshape(state.data.shape)
            store(stopped, tau_final)
    counters = keeper.counters() if keeper is not None else dict(eq.counters)
    if keeper is None:
        counters["steps"] = int(solver.info.get("steps", 0))
    tau_bifurcation, bifurcation_wavelength = stability.bifurcation()
    result = RunResult(
        tau_final=tau_final,
        converged=converged,
        stop_reason=stop_reason,
        counters=counters,
        history={k: list(v) for k, v in history.rows.items()},
        wall_time_s=time.perf_counter() - start,
        cpu_time_s=time.process_time() - cpu_start,
        stopped_by_budget=final is not None and stop_reason == budget.stop_message,
        out_dir=out_dir,
        tau_onset=history.onset(onset_threshold),
        interrupted=interrupted,
        interrupted_by=(signals.received or "SIGINT") if interrupted else None,
        dofs=eq.op.n_free,
        tau_bifurcation=tau_bifurcation,
        bifurcation_wavelength=bifurcation_wavelength,
        bifurcation_wavenumbers=stability.wavenumbers(),
        stability={k: list(v) for k, v in stability.rows.items()},
        onset_spectrum={**onset.summary(), "rows": {k: list(v) for k, v in onset.rows.items()}},
        contact=contact.summary(),
        positions=eq.positions(),
    )
    write_json_atomic(
        out_dir / "history.json",
        {"gridfold_version": __version__, "snap_mode": settings.snap, **result.to_dict()},
    )
    return result
