"""``gridfold theory --gamma-g G [--beta B] [--json] [--plot FILE]``: the closed forms of the
paper (eqs 11-12, A.16) and figure 4a."""

from __future__ import annotations

import argparse
import json

from .. import plots
from ..theory import predict
from .common import fail


def theory_command(args: argparse.Namespace) -> int:
    if args.plot:
        plots.plot_wavelength_curves(args.plot)
        print(f"wrote {args.plot}")
        if args.gamma_g is None:
            return 0
    if args.gamma_g is None:
        return fail("theory needs --gamma-g (and optionally --beta), or --plot FILE")
    try:
        prediction = predict(args.gamma_g, args.beta)
    except ValueError as err:
        return fail(str(err))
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


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``gridfold theory``."""
    theory = subparsers.add_parser("theory", help="closed-form wavelength and critical stress")
    theory.add_argument("--gamma-g", type=float, help="Gamma_G = G0 / R_f")
    theory.add_argument("--beta", type=float, default=1.0, help="mu / mu_f (default 1)")
    theory.add_argument("--json", action="store_true", help="print JSON")
    theory.add_argument("--plot", metavar="FILE", help="draw figure 4a into FILE")
    theory.set_defaults(func=theory_command)
    return theory
