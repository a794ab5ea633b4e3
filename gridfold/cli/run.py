"""``gridfold run [SCENE | NAME] [--out DIR] [--set key=value ...]``, ``gridfold run --resume
DIR``: run a scene into a folder, through the Python API (:func:`gridfold.run`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._version import __version__
from ..io.checkpoint import Checkpoint, CheckpointMismatchError
from ..io.writable import output_folder_problem
from ..runs.api import run
from ..runs.figure_workers import workers_limit
from ..runs.folder import RunFolderError
from ..runs.lock import FolderLockedError
from ..runs.scene_run import stored_times
from ..scene import SceneError, load_scene
from ..scene.build import build_setup
from ..scene.size import available_memory, check_memory, format_bytes, grid_size
from ..simulation.interrupts import EXIT_CODES, interrupt_name, sigterm_as_interrupt
from .common import DEFAULT_SCENE, RUNS_FOLDER, fail, scene_name


def _pattern(summary: dict) -> str:
    """``'12 folds'`` in 2D, the surface pattern's label on the slab."""
    if "pattern" in summary:
        return f"{summary['pattern']} pattern"
    return f"{summary['n_folds']} folds"


def run_command(args: argparse.Namespace) -> int:
    """Run the scene of ``args``; exit code 0 done (or finished before, with --resume), 1
    failed, 130 interrupted by Ctrl-C, 143 by SIGTERM, 2 usage (bad scene, a folder that
    holds another run or is in use, a checkpoint of another run)."""
    if args.resume:
        out = Path(args.resume)
        if args.scene or args.set:
            return fail("--resume continues DIR with its own scene.toml: give no SCENE or --set")
        if args.overwrite:
            return fail("--resume continues the run in DIR, --overwrite replaces it: not both")
        if not (out / "scene.toml").exists():
            return fail(f"--resume {out}: no scene.toml there (not a gridfold run folder)")
    try:
        if args.resume:
            scene, name = load_scene(out / "scene.toml"), out.name
        else:
            name = scene_name(args.scene or DEFAULT_SCENE)
            scene = load_scene(args.scene or DEFAULT_SCENE, args.set)
            out = Path(args.out) if args.out else Path(RUNS_FOLDER) / name
        # before anything is built: a grid this machine cannot hold is refused in microseconds
        size = grid_size(scene.geometry, scene.grid)
        available = available_memory()
        check_memory(size, available)
        build_setup(scene)  # a scene that cannot be built fails here, before any output
    except SceneError as err:
        return fail(str(err))
    try:
        workers_limit()
    except ValueError as err:  # the environment's GRIDFOLD_FIGURE_WORKERS
        return fail(str(err))
    problem = output_folder_problem(out)
    if problem is not None:
        return fail(f"--out: {problem}" if not args.resume else f"--resume: {problem}")

    def announce(setup, settings):
        description = " ".join(scene.meta.description.split())  # one line
        print(f"gridfold {__version__}: scene {name!r} — {description}")
        memory = "" if available is None else f" of {format_bytes(available)} available"
        print(f"  {size.describe()}{memory}")
        print(f"  tau_end = {settings.tau_end}, stepper {settings.stepper}; outputs in {out}/")
        for note in scene.notes:
            print(f"  note: {note}")

    try:
        output = run(
            scene,
            out,
            resume=args.resume is not None,
            overwrite=args.overwrite,
            progress=not args.no_progress,
            max_wall_time=args.max_wall_time,
            max_cpu_time=args.max_cpu_time,
            announce=announce,
        )
    except (RunFolderError, FolderLockedError, CheckpointMismatchError) as err:
        return fail(str(err))
    except KeyboardInterrupt as err:  # outside the stepping (setup, outputs)
        name = interrupt_name(err)
        print(f"interrupted by {name}; continue with: gridfold run --resume {out}")
        return EXIT_CODES[name]
    except OSError as err:  # the disk filled up, the folder went away, ...
        print(f"gridfold: error: writing the run in {out}/ failed: {err}", file=sys.stderr)
        return 1
    summary, result, written = output.summary, output.result, output.written
    if output.already_finished:
        return _report_finished(out, summary, written)
    if result.interrupted:
        print(
            f"stopped at tau = {result.tau_final:.5g} ({result.stop_reason}); continue with: "
            f"gridfold run --resume {out} (from its checkpoint at tau = "
            f"{Checkpoint.load(out).tau:.5g})"
        )
        return EXIT_CODES[result.interrupted_by or "SIGINT"]
    if not result.converged:
        print(_failure(result, out, written), file=sys.stderr)
        return 1
    lam = summary["wavelength_over_thickness"]
    print(
        f"reached tau = {result.tau_final:.5g} ({result.stop_reason}); {summary['dofs']} "
        f"unknowns, fold amplitude {summary['fold_amplitude_over_thickness']:.3g} h, "
        f"{_pattern(summary)}, lambda/h = {'-' if lam is None else f'{lam:.3g}'} "
        f"(closed form eq 11: {summary['predicted_wavelength_over_thickness']:.3g}); "
        f"{summary['n_newton_iterations']} Newton iterations, {result.wall_time_s:.1f} s"
    )
    files = ("summary.json", "fields.h5", "history.json", "checkpoint.npz", "scene.toml")
    present = [name for name in files if (out / name).exists()] + [p.name for p in written]
    print(f"outputs in {out}/: " + ", ".join(present))
    if summary.get("snapshots_not_reached"):
        taus = ", ".join(f"{t:g}" for t in summary["snapshots_not_reached"])
        print(f"snapshots not reached (the run stopped at tau = {result.tau_final:.5g}): {taus}")
    return 0


def positive_seconds(text: str) -> float:
    """A positive number of seconds (argparse type)."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        msg = f"expected a positive number of seconds, got {text!r}"
        raise argparse.ArgumentTypeError(msg)
    return value


def run_interruptible(args: argparse.Namespace) -> int:
    """:func:`run_command` with SIGTERM handled as Ctrl-C from the start: an interrupt while
    the scene loads is one line and exit code 130 (Ctrl-C) or 143 (SIGTERM), no traceback."""
    with sigterm_as_interrupt():
        try:
            return run_command(args)
        except KeyboardInterrupt as err:
            name = interrupt_name(err)
            print(f"interrupted by {name} before the run started", file=sys.stderr)
            return EXIT_CODES[name]


def _report_finished(out: Path, summary: dict, written: list[Path]) -> int:
    """``--resume`` of a run that had finished: say so; exit 0 (1 if it had failed)."""
    outputs = "; wrote its missing outputs " + ", ".join(p.name for p in written) if written else ""
    state = "finished" if summary["converged"] else "failed"
    print(
        f"{out}: the run {state} at tau = {summary['tau_final']:.5g} "
        f"({summary['stop_reason']}); nothing to resume{outputs}"
    )
    return 0 if summary["converged"] else 1


def _failure(result, out: Path, written: list[Path]) -> str:
    """What a failed run says: the error, and what is left of it."""
    head = f"run failed at tau = {result.tau_final:.5g}: {result.stop_reason}"
    if not stored_times(out).size:
        return (
            f"{head}\nit failed on its first step: no state was stored (see "
            f"{out / 'history.json'}); a smaller solver.dt_initial, or a scene closer to a "
            "preset, may run"
        )
    kept = "fields.h5" + "".join(f", {p.name}" for p in written)
    checkpoint = out / "checkpoint.npz"
    where = f"{checkpoint} and ends " if checkpoint.exists() else ""
    return f"{head}\nthe last good state is in {where}{kept}"


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``gridfold run`` on an argparse subparsers object."""
    run = subparsers.add_parser("run", help="run a scene (default: the figure 2 row 2 rectangle)")
    run.add_argument("scene", nargs="?", help="a scene file or a built-in name (gridfold scenes)")
    run.add_argument("--out", help=f"output folder (default: {RUNS_FOLDER}/NAME)")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a scene value (repeatable), e.g. growth.gamma_g=2.5e-4",
    )
    run.add_argument("--resume", metavar="DIR", help="continue the stopped run in DIR")
    run.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run the output folder holds (its outputs are deleted first)",
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.add_argument(
        "--max-wall-time",
        type=positive_seconds,
        metavar="SECONDS",
        help="stop after the first step past this budget (resumable with --resume)",
    )
    run.add_argument(
        "--max-cpu-time",
        type=positive_seconds,
        metavar="SECONDS",
        help="the same in CPU seconds of the process (all its threads)",
    )
    run.set_defaults(func=run_interruptible)
    return run
