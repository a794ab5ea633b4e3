"""``gridfold run [SCENE | NAME] [--out DIR] [--set key=value ...]``, ``gridfold run --resume
DIR``: run a scene into a folder, through the Python API (:func:`gridfold.run`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._version import __version__
from ..io.writable import output_folder_problem
from ..runs.api import run
from ..runs.scene_run import stored_times
from ..scene import SceneError, load_scene
from ..scene.build import build_setup
from ..scene.size import available_memory, check_memory, format_bytes, grid_size
from .common import DEFAULT_SCENE, RUNS_FOLDER, fail, scene_name


def run_command(args: argparse.Namespace) -> int:
    """Run the scene of ``args``; exit code 0 done, 1 failed, 130 interrupted, 2 usage."""
    if args.resume:
        out = Path(args.resume)
        if args.scene or args.set:
            return fail("--resume continues DIR with its own scene.toml: give no SCENE or --set")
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
            progress=not args.no_progress,
            announce=announce,
        )
    except OSError as err:  # the disk filled up, the folder went away, ...
        print(f"gridfold: error: writing the run in {out}/ failed: {err}", file=sys.stderr)
        return 1
    summary, result, written = output.summary, output.result, output.written
    if result.interrupted:
        print(
            f"stopped at tau = {result.tau_final:.5g}; continue with: gridfold run --resume {out}"
        )
        return 130
    if not result.converged:
        print(_failure(result, out, written), file=sys.stderr)
        return 1
    lam = summary["wavelength_over_thickness"]
    print(
        f"reached tau = {result.tau_final:.5g} ({result.stop_reason}); {summary['dofs']} "
        f"unknowns, fold amplitude {summary['fold_amplitude_over_thickness']:.3g} h, "
        f"{summary['n_folds']} folds, lambda/h = {'-' if lam is None else f'{lam:.3g}'} "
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
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.set_defaults(func=run_command)
    return run
