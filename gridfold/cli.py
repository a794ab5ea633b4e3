"""The ``gridfold`` command."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__


def _run(args: argparse.Namespace) -> int:
    from .grids import CORTEX, rectangle_grid
    from .io import write_json_atomic, write_npz_atomic
    from .mechanics import HyperelasticOperator, Material, NewtonSolver, rectangle_conditions
    from .mechanics.continuation import grow_cortex_elastic_core
    from .theory import elastic_wavelength_over_thickness
    from .verification import confined_layer_stretch, plane_strain_stress

    out = Path(args.out)
    start = time.perf_counter()
    grid = rectangle_grid(2.0, 1.0, args.cortex_thickness, args.cells_per_thickness, args.grading)
    material = Material(beta=args.beta, bulk_ratio=args.bulk_ratio)
    op = HyperelasticOperator(grid, material, rectangle_conditions())
    print(
        f"gridfold {__version__}: paper's rectangle (L = 2, H = 1, h = {args.cortex_thickness})"
        f", beta = {args.beta}, kappa/mu = {args.bulk_ratio}, elastic core, "
        f"{op.n_free} unknowns"
    )
    surface = grid.surface_nodes

    def progress(step):
        deflection = step.positions[surface, 1]
        amplitude = (deflection.max() - deflection.min()) / args.cortex_thickness
        print(
            f"  tau = {step.tau:.4f}  dtau = {step.dtau:.4f}  Newton iterations = "
            f"{step.iterations}  surface relief / h = {amplitude:.2e}",
            flush=True,
        )

    result = grow_cortex_elastic_core(
        op,
        args.tau_end,
        args.dtau,
        solver=NewtonSolver(linear_solver=args.linear_solver),
        callback=progress,
    )
    cortex = grid.cell_material == CORTEX
    stress = op.stress(result.positions)
    tau = result.tau
    stretch = confined_layer_stretch(
        1 + tau, 1.0, material.beta, material.bulk_ratio * material.beta
    )
    exact = plane_strain_stress(
        1.0, stretch, 1 + tau, 1.0, material.beta, material.bulk_ratio * material.beta
    )[0]
    deviation = float(np.max(np.abs(stress["xx"][cortex] - exact)) / abs(exact)) if tau else 0.0
    summary = {
        "gridfold_version": __version__,
        "case": "rectangle, cortex growth (eq 9), elastic core",
        "beta": material.beta,
        "bulk_ratio": material.bulk_ratio,
        "cortex_thickness": args.cortex_thickness,
        "cells_per_thickness": args.cells_per_thickness,
        "dofs": op.n_free,
        "tau_final": tau,
        "reached_tau_end": result.reached_end,
        "stop_reason": result.reason,
        "n_equilibrium_solves": len(result.steps) + result.rejected_steps,
        "n_newton_iterations": result.newton_iterations,
        "cortex_sigma_xx": float(stress["xx"][cortex].mean()),
        "cortex_sigma_xx_exact_flat": float(exact),
        "cortex_sigma_xx_max_relative_deviation": deviation,
        "elastic_wavelength_over_thickness_A9": float(
            elastic_wavelength_over_thickness(material.beta)
        ),
        "wall_time_s": time.perf_counter() - start,
    }
    write_npz_atomic(
        out / "state.npz",
        reference=grid.node_positions,
        positions=result.positions,
        growth_r=op.growth_r,
        growth_t=op.growth_t,
        **{f"sigma_{k}": v for k, v in stress.items()},
    )
    write_json_atomic(out / "summary.json", summary)
    print(
        f"reached tau = {tau:.4f} ({result.reason}); cortex sigma_xx = "
        f"{summary['cortex_sigma_xx']:.5f} mu_f, exact flat state {exact:.5f} "
        f"(max relative deviation {deviation:.1e})"
    )
    print(f"wrote {out / 'summary.json'} and {out / 'state.npz'} ({summary['wall_time_s']:.1f} s)")
    return 0 if result.reached_end else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gridfold", description=__doc__)
    parser.add_argument("--version", action="version", version=f"gridfold {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser(
        "run",
        help="grow the cortex of the paper's rectangle on an elastic core (built-in default)",
    )
    run.add_argument("--out", default="gridfold-run", help="output folder")
    run.add_argument("--tau-end", type=float, default=0.3, help="final scaled time tau")
    run.add_argument("--dtau", type=float, default=0.02, help="first continuation step")
    run.add_argument("--beta", type=float, default=1.0, help="mu / mu_f")
    run.add_argument("--bulk-ratio", type=float, default=100.0, help="kappa / mu")
    run.add_argument("--cortex-thickness", type=float, default=0.05)
    run.add_argument("--cells-per-thickness", type=int, default=4)
    run.add_argument("--grading", type=float, default=1.1)
    run.add_argument("--linear-solver", default="superlu")
    run.set_defaults(func=_run)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
