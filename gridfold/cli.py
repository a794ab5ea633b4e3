"""The ``gridfold`` command: run scenes, list and show them, print the closed forms.

``gridfold run [SCENE | NAME] [--out DIR] [--set key=value ...]``, ``gridfold run --resume
DIR``, ``gridfold scenes``, ``gridfold show NAME``, ``gridfold theory --beta B --gamma-g G``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

# SuperLU and the kernels do not use BLAS threads; idle OpenBLAS threads spinning on both
# cores slow the sparse solves (measured in benchmarks/README.md). Set before numpy loads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from . import __version__

DEFAULT_SCENE = "default"
RUNS_FOLDER = "gridfold-runs"


def _fail(message: str) -> int:
    print(f"gridfold: error: {message}", file=sys.stderr)
    return 2


def _scene_name(scene: str) -> str:
    return Path(scene).stem if scene.endswith(".toml") else scene


def _run(args: argparse.Namespace) -> int:
    from .scene import SceneError, load_scene
    from .simulation.scene_run import run_scene

    if args.resume:
        out = Path(args.resume)
        if args.scene or args.set:
            return _fail("--resume continues DIR with its own scene.toml: give no SCENE or --set")
        if not (out / "scene.toml").exists():
            return _fail(f"--resume {out}: no scene.toml there (not a gridfold run folder)")
    try:
        if args.resume:
            scene, name = load_scene(out / "scene.toml"), out.name
        else:
            name = _scene_name(args.scene or DEFAULT_SCENE)
            scene = load_scene(args.scene or DEFAULT_SCENE, args.set)
            out = Path(args.out) if args.out else Path(RUNS_FOLDER) / name
        from .scene.build import build_setup

        build_setup(scene)  # a scene that cannot be built fails here, before any output
    except SceneError as err:
        return _fail(str(err))

    def announce(setup, settings):
        print(f"gridfold {__version__}: scene {name!r} — {scene.meta.description}")
        print(
            f"  {setup.grid.shape[0]} x {setup.grid.shape[1]} cells, tau_end = "
            f"{settings.tau_end}, stepper {settings.stepper}; outputs in {out}/"
        )

    summary, result, _, written = run_scene(
        scene,
        out,
        resume=args.resume is not None,
        progress=not args.no_progress,
        announce=announce,
    )
    if result.interrupted:
        print(
            f"stopped at tau = {result.tau_final:.5g}; continue with: gridfold run --resume {out}"
        )
        return 130
    if not result.converged:
        print(
            f"run failed at tau = {result.tau_final:.5g}: {result.stop_reason}\n"
            f"the last good state is in {out / 'checkpoint.npz'} and ends fields.h5"
            + "".join(f", {p.name}" for p in written),
            file=sys.stderr,
        )
        return 1
    lam = summary["wavelength_over_thickness"]
    print(
        f"reached tau = {result.tau_final:.5g} ({result.stop_reason}); {summary['dofs']} "
        f"unknowns, fold amplitude {summary['fold_amplitude_over_thickness']:.3g} h, "
        f"{summary['n_folds']} folds, lambda/h = {'-' if lam is None else f'{lam:.3g}'} "
        f"(closed form eq 11: {summary['predicted_wavelength_over_thickness']:.3g}); "
        f"{summary['n_newton_iterations']} Newton iterations, {result.wall_time_s:.1f} s"
    )
    print(
        f"outputs in {out}/: summary.json, fields.h5, history.json, checkpoint.npz, "
        f"scene.toml" + "".join(f", {p.name}" for p in written)
    )
    return 0


def _scenes(args: argparse.Namespace) -> int:
    from .scene import list_presets

    presets = list_presets()
    width = max(map(len, presets))
    for name, description in presets.items():
        print(f"{name:<{width}}  {description}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from .scene import SceneError, preset_text

    try:
        print(preset_text(args.name), end="")
    except SceneError as err:
        return _fail(str(err))
    return 0


def _theory(args: argparse.Namespace) -> int:
    from .theory import predict

    if args.plot:
        from .plots.theory import plot_wavelength_curves

        plot_wavelength_curves(args.plot)
        print(f"wrote {args.plot}")
        if args.gamma_g is None:
            return 0
    if args.gamma_g is None:
        return _fail("theory needs --gamma-g (and optionally --beta), or --plot FILE")
    try:
        prediction = predict(args.gamma_g, args.beta)
    except ValueError as err:
        return _fail(str(err))
    if args.json:
        print(json.dumps({"gamma_g": args.gamma_g, "beta": args.beta, **prediction}, indent=2))
        return 0
    print(f"Gamma_G = {args.gamma_g:g}, beta = {args.beta:g}")
    if not prediction["folds"]:
        print("  no positive root of eq 12: no folding predicted")
        return 0
    print(f"  Gamma (largest positive root of eq 12) = {prediction['gamma']:.6g}")
    print(
        f"  lambda / h (eq 11)                     = {prediction['wavelength_over_thickness']:.6g}"
    )
    print(f"  sigma_cr / mu (A.16)                   = {prediction['critical_stress_over_mu']:.6g}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gridfold", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"gridfold {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scene (default: the figure 2 row 2 rectangle)")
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
    run.set_defaults(func=_run)

    scenes = sub.add_parser("scenes", help="list the built-in scenes")
    scenes.set_defaults(func=_scenes)
    show = sub.add_parser("show", help="print a built-in scene's TOML")
    show.add_argument("name")
    show.set_defaults(func=_show)

    theory = sub.add_parser("theory", help="closed-form wavelength and critical stress")
    theory.add_argument("--gamma-g", type=float, help="Gamma_G = G0 / R_f")
    theory.add_argument("--beta", type=float, default=1.0, help="mu / mu_f (default 1)")
    theory.add_argument("--json", action="store_true", help="print JSON")
    theory.add_argument("--plot", metavar="FILE", help="draw figure 4a into FILE")
    theory.set_defaults(func=_theory)

    from . import compare, stability_command, sweep

    sweep.add_parser(sub)
    compare.add_parser(sub)
    stability_command.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
