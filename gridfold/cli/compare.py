"""``gridfold compare DIR REFERENCE [--tau T] [--out FOLDER] [--rtol R] [--field NAME=REFNAME]``:
a run against an FEM reference (:mod:`gridfold.compare`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import compare
from ..compare import CELL_FIELDS, CompareError, compare_run, write_report
from ..scene import SceneError
from .common import fail


def compare_command(args: argparse.Namespace) -> int:
    """Compare as ``args`` say; exit code 0 agree, 1 differ, 2 a usage error."""
    names = {}
    for item in args.field:
        if "=" not in item:
            return fail(f"bad --field {item!r}: expected GRIDFOLD_NAME=REFERENCE_NAME")
        ours, theirs = (s.strip() for s in item.split("=", 1))
        if ours not in ("displacement", *CELL_FIELDS):
            return fail(
                f"--field {item!r}: {ours!r} is not one of displacement, " + ", ".join(CELL_FIELDS)
            )
        names[ours] = theirs
    try:
        comparison = compare_run(args.dir, args.reference, args.tau, args.rtol, args.points, names)
    except (CompareError, SceneError) as err:
        return fail(str(err))
    out = Path(args.out) if args.out else Path(args.dir) / "compare"
    written = write_report(comparison, out, plot=not args.no_plot)
    when = f"gridfold τ = {comparison.tau:.5g}"
    if comparison.reference_tau is not None:
        when += f", reference τ = {comparison.reference_tau:.5g}"
    print(
        f"gridfold compare: {args.dir} vs {args.reference} ({when}; reference points: "
        f"{comparison.points}; coverage {100 * comparison.coverage:.1f} %)"
    )
    print(comparison.table())
    if comparison.missing:
        print(f"not in the reference: {', '.join(comparison.missing)}")
    verdict = "agree" if comparison.agree else "DIFFER"
    print(f"{verdict} (rtol {comparison.rtol:g}); wrote " + ", ".join(str(p) for p in written))
    return 0 if comparison.agree else 1


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``gridfold compare`` on an argparse subparsers object.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The compare parser; its ``func`` default is the handler (parsed args -> exit code:
        0 agree, 1 differ, 2 a usage error).
    """
    parser = subparsers.add_parser(
        "compare",
        help="compare a run with an FEM reference (VTU/XDMF via meshio, or a CSV profile)",
        description=compare.__doc__.split("\n\n")[0],
    )
    parser.add_argument("dir", help="a gridfold run folder")
    parser.add_argument("reference", help="VTU/XDMF/... (meshio), .pvd, or CSV surface profile")
    parser.add_argument("--tau", type=float, help="compare the snapshot nearest tau (default last)")
    parser.add_argument("--out", help="report folder (default: DIR/compare)")
    parser.add_argument(
        "--rtol", type=float, default=0.05, help="relative difference that still agrees (0.05)"
    )
    parser.add_argument(
        "--points",
        choices=("auto", "reference", "deformed"),
        default="auto",
        help="the reference mesh points are the reference or deformed configuration (auto)",
    )
    parser.add_argument(
        "--field",
        action="append",
        default=[],
        metavar="NAME=REFNAME",
        help="the reference's name for a gridfold field, e.g. sigma_rr=S_yy (repeatable)",
    )
    parser.add_argument("--no-plot", action="store_true", help="no overlay plot")
    parser.set_defaults(func=compare_command)
    return parser
