"""The ``gridfold`` command: one module per subcommand, each a thin layer over the package.

``gridfold run [SCENE | NAME] [--out DIR] [--set key=value ...]``, ``gridfold run --resume
DIR``, ``gridfold scenes``, ``gridfold show NAME``, ``gridfold theory --beta B --gamma-g G``,
``gridfold sweep ...``, ``gridfold compare ...``, ``gridfold stability SCENE --tau ...``.
"""

from __future__ import annotations

import argparse
import os

# SuperLU and the kernels do not use BLAS threads; idle OpenBLAS threads spinning on both
# cores slow the sparse solves (measured in benchmarks/README.md). Set before numpy loads:
# the command sets it, importing gridfold as a library does not.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .._version import __version__
from . import compare, run, scenes, stability, sweep, theory
from .common import DEFAULT_SCENE, RUNS_FOLDER, fail, scene_name

__all__ = ["DEFAULT_SCENE", "RUNS_FOLDER", "build_parser", "fail", "main", "scene_name"]


def build_parser() -> argparse.ArgumentParser:
    """The ``gridfold`` argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="gridfold", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"gridfold {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    run.add_parser(sub)
    scenes.add_parsers(sub)
    theory.add_parser(sub)
    sweep.add_parser(sub)
    compare.add_parser(sub)
    stability.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``gridfold`` with ``argv`` (default: the command line); return the exit code."""
    args = build_parser().parse_args(argv)
    return args.func(args)
