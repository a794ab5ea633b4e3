"""``gridfold stability SCENE --tau T ... [--out DIR]``: the growth-rate spectrum of a scene's
grid (:mod:`gridfold.runs.stability`), written as ``stability.json`` (one row per tau and mode:
rate or eigenvalue, wavelength, wavenumber) and ``stability.png`` (rate against wavenumber)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import plots
from ..io.atomic import write_json_atomic
from ..io.writable import output_folder_problem
from ..runs.stability import spectrum_rows
from ..scene import SceneError, load_scene
from .common import fail


def stability_command(args: argparse.Namespace) -> int:
    try:
        scene = load_scene(args.scene, args.set)
    except SceneError as err:
        return fail(str(err))
    if any(not t >= 0 for t in args.tau):
        return fail(f"--tau values must be >= 0, got {args.tau}")
    out = Path(args.out)
    problem = output_folder_problem(out)
    if problem is not None:
        return fail(f"--out: {problem}")
    try:
        rows = spectrum_rows(scene, args.tau, args.count)
    except SceneError as err:  # a grid too large, a linear solver not installed
        return fail(str(err))
    write_json_atomic(out / "stability.json", {"scene": args.scene, "rows": rows})
    plots.plot_spectrum_rows(rows, out / "stability.png")
    for r in rows:
        wl = "-" if r["wavelength_over_h"] is None else f"{r['wavelength_over_h']:.4g}"
        print(f"tau {r['tau']:<8g} mode {r['rank']}  {r['kind']} {r['value']:.6g}  lambda/h {wl}")
    print(f"wrote {out / 'stability.json'} and {out / 'stability.png'}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``gridfold stability``."""
    parser = subparsers.add_parser("stability", help="growth-rate spectrum / critical modes at tau")
    parser.add_argument("scene", help="a scene file or a built-in name")
    parser.add_argument("--tau", type=float, nargs="+", required=True, help="tau values")
    parser.add_argument(
        "--count", type=int, default=6, help="modes per tau on curved grids or elastic cores"
    )
    parser.add_argument("--out", default="stability", help="output folder")
    parser.add_argument(
        "--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override"
    )
    parser.set_defaults(func=stability_command)
    return parser
