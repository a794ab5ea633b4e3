"""``gridfold sweep SCENE --grid key=v1,v2,... [--set key=value ...] [--out DIR]
[--scheduler ADDRESS] [--workers N] [--force]``: a parameter sweep (:mod:`gridfold.sweep`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import sweep
from ..scene import SceneError
from ..sweep import parse_axis, plan_sweep, run_sweep
from .common import DEFAULT_SCENE, RUNS_FOLDER, fail, scene_name


def sweep_command(args: argparse.Namespace) -> int:
    """Run the sweep of ``args``; exit code 0 all runs ok, 1 some failed, 2 a usage error."""
    scene = args.scene or DEFAULT_SCENE
    try:
        axes = [parse_axis(text) for text in args.grid]
        tasks = plan_sweep(scene, axes, args.set, ".")
    except (SceneError, ValueError) as err:
        return fail(str(err))
    if all(t.error is not None for t in tasks):
        return fail(f"no valid scene in the sweep; the first: {tasks[0].error}")
    if args.workers is not None and args.workers < 1:
        return fail("--workers must be at least 1")
    out = Path(args.out) if args.out else Path(RUNS_FOLDER) / f"{scene_name(scene)}-sweep"
    try:
        result = run_sweep(
            scene, axes, args.set, out, args.scheduler, args.workers, force=args.force
        )
    except ImportError as err:
        return fail(str(err))
    written = ", ".join(p.name for p in [result.table, *result.plots])
    print(
        f"{len(result.rows) - result.n_failed} ok, {result.n_failed} failed; in {out}/: {written}"
    )
    return 1 if result.n_failed else 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``gridfold sweep`` on an argparse subparsers object.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The sweep parser; its ``func`` default is the handler (parsed args -> exit code:
        0 all runs ok, 1 some failed, 2 a usage error).
    """
    parser = subparsers.add_parser(
        "sweep",
        help="run the Cartesian product of scene values on Dask (needs gridfold[dist])",
        description=" ".join(sweep.__doc__.split("\n\n")[i] for i in (0, 2)),
    )
    parser.add_argument("scene", nargs="?", help="a scene file or a built-in name")
    parser.add_argument(
        "--grid",
        action="append",
        required=True,
        metavar="SECTION.KEY=V1,V2,...",
        help="a swept key and its values (repeatable: the runs are the Cartesian product)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a scene value in every run (repeatable)",
    )
    parser.add_argument("--out", help="sweep folder (default: gridfold-runs/NAME-sweep)")
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running dask.distributed scheduler, e.g. tcp://10.0.0.5:8786 "
        "(default: a local cluster of processes)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local worker processes (default: CPU count); with --scheduler: wait for N workers",
    )
    parser.add_argument("--force", action="store_true", help="rerun finished runs too")
    parser.set_defaults(func=sweep_command)
    return parser
