"""Cost of one equilibrium solve on the paper's rectangle, by grid size and linear solver.

For each size: time of one residual, one tangent assembly (``linearize``), one factorisation
plus solve per linear solver, and a full Newton solve from the reference state of a grown
body (cortex G_t = 1.1, core 1): its iterations, its cost per iteration and the share of
assembly (residuals and tangents) in it. Times are medians of ``--repeats`` runs after an
untimed one; Numba kernels are compiled on a tiny grid first.

    python benchmarks/newton.py --sizes 10k 50k --solvers superlu --json out.json

OpenBLAS (numpy, SuperLU) is kept to one thread unless OPENBLAS_NUM_THREADS is set: its
threads spin on after each call and, on a 2-core machine, starve MKL's OpenMP threads, which
made PARDISO up to 20 times slower and its timings erratic.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported

import argparse
import json
import platform
import resource
import statistics
import time

import numba
import numpy as np

from gridfold.grids import CORTEX, rectangle_grid
from gridfold.mechanics import (
    HyperelasticOperator,
    LinearSolver,
    Material,
    NewtonSolver,
    rectangle_conditions,
)

# rectangle_grid arguments (L = 2, H = 1, h = 0.05, core grading 1.2) for about 10k, 50k
# and 200k unknowns (10000, 48000 and 205920 exactly)
SIZES = {
    "tiny": {"length": 0.5, "core_depth": 0.3, "cells_per_thickness": 2},
    "10k": {"cells_per_thickness": 5, "grading": 1.2},
    "50k": {"cells_per_thickness": 12, "grading": 1.2},
    "200k": {"cells_per_thickness": 26, "grading": 1.2},
}


def grown_rectangle(size: str, parallel: bool) -> tuple[HyperelasticOperator, np.ndarray]:
    """The operator of a rectangle with a grown cortex, and its reference state."""
    grid = rectangle_grid(**SIZES[size])
    op = HyperelasticOperator(
        grid, Material(beta=1, bulk_ratio=100), rectangle_conditions(), parallel=parallel
    )
    op.set_growth(1.0, np.where(grid.cell_material == CORTEX, 1.1, 1.0))
    return op, op.free_vector(op.reference_positions())


def median_time(func, repeats: int) -> tuple[float, float]:
    """Time of a first call, and the median time of ``repeats`` calls after it."""
    t0 = time.perf_counter()
    func()
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return first, statistics.median(times)


def peak_memory_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux


def benchmark(size: str, solvers: list[str], parallel: bool, repeats: int) -> dict:
    op, u0 = grown_rectangle(size, parallel)
    residual = op.residual(u0)
    result = {
        "size": size,
        "unknowns": op.n_free,
        "cells": op.grid.n_cells,
        "residual": median_time(lambda: op.residual(u0), repeats)[1],
        "tangent": median_time(lambda: op.linearize(u0), repeats)[1],
        "solvers": {},
    }
    matrix = op.linearize(u0)[2].copy()
    for name in solvers:
        linear = LinearSolver.from_name(name)

        def factor_solve(linear=linear):
            linear.factorize(matrix, ordering=linear.ordering_for(op))
            return linear.solve(residual)

        first, factor = median_time(factor_solve, repeats)
        newton = NewtonSolver(linear_solver=LinearSolver.from_name(name))
        _, report = newton.solve(op, u0)
        total = report.time_assembly + report.time_linear_solve
        result["solvers"][name] = {
            "factor_solve": factor,
            "factor_solve_first": first,
            "iterations": report.iterations,
            "residual_norms": report.residual_norms,
            "per_iteration": total / max(report.iterations, 1),
            "assembly_share": report.time_assembly / total,
        }
    result["peak_memory_mb"] = peak_memory_mb()
    return result


def print_table(results: list[dict]) -> None:
    print(
        f"{'unknowns':>9} {'cells':>7} {'residual':>9} {'tangent':>8} {'solver':>8} "
        f"{'fact+solve':>10} {'(first)':>8} {'newton':>6} {'s/iter':>7} {'assembly':>8} "
        f"{'peak MB':>8}"
    )
    for r in results:
        head = f"{r['unknowns']:>9} {r['cells']:>7} {r['residual']:>9.4f} {r['tangent']:>8.4f}"
        for name, s in r["solvers"].items():
            print(
                f"{head} {name:>8} {s['factor_solve']:>10.4f} {s['factor_solve_first']:>8.4f} "
                f"{s['iterations']:>6} {s['per_iteration']:>7.3f} "
                f"{s['assembly_share']:>8.0%} {r['peak_memory_mb']:>8.0f}"
            )
            head = " " * len(head)


def plot(results: list[dict], path: str, parallel: bool) -> None:
    import matplotlib

    matplotlib.use("agg")
    import matplotlib.pyplot as plt

    n = np.array([r["unknowns"] for r in results], dtype=float)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.loglog(n, [r["residual"] for r in results], "o--", label="residual")
    ax.loglog(n, [r["tangent"] for r in results], "s--", label="tangent assembly")
    for k, name in enumerate(results[0]["solvers"]):
        colour = f"C{k + 2}"
        ax.loglog(
            n,
            [r["solvers"][name]["factor_solve"] for r in results],
            "^:",
            color=colour,
            label=f"factorise + solve, {name}",
        )
        cost = np.array([r["solvers"][name]["per_iteration"] for r in results])
        label = f"Newton iteration, {name}"
        if len(n) > 1:
            exponent = np.polyfit(np.log(n), np.log(cost), 1)[0]
            label += f" (~ N^{exponent:.2f})"
        ax.loglog(n, cost, "D-", lw=2, color=colour, label=label)
    ax.set_xlabel("unknowns N")
    ax.set_ylabel("time [s]")
    ax.set_title(f"gridfold Newton cost ({'parallel' if parallel else 'serial'} assembly)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", choices=list(SIZES), default=["10k", "50k", "200k"])
    parser.add_argument(
        "--solvers",
        nargs="+",
        default=None,
        help=f"linear solvers (default: all installed of {LinearSolver.registered()})",
    )
    parser.add_argument("--parallel", action="store_true", help="parallel (coloured) assembly")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per median")
    parser.add_argument("--json", metavar="FILE", help="write the results to FILE")
    parser.add_argument("--plot", metavar="FILE", help="plot time vs unknowns to FILE")
    args = parser.parse_args()

    solvers = []
    default = sorted(LinearSolver.registered(), key=lambda name: name != "superlu")
    for name in args.solvers or default:
        try:
            LinearSolver.from_name(name)
        except ValueError as err:
            parser.error(str(err))
        except ImportError as err:
            print(f"skipping {name}: {err}")
            continue
        solvers.append(name)
    print(
        f"numba {numba.__version__}, {numba.get_num_threads()} threads, "
        f"{'parallel' if args.parallel else 'serial'} assembly, solvers {solvers}, "
        f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}"
    )
    benchmark("tiny", solvers, args.parallel, 1)  # compile the kernels, load the libraries
    sizes = sorted(args.sizes, key=lambda s: SIZES[s]["cells_per_thickness"])
    results = [benchmark(size, solvers, args.parallel, args.repeats) for size in sizes]
    print_table(results)
    print(
        "times in s; fact+solve: median of repeated factorisations of one matrix (pardiso\n"
        "reuses its analysis), (first): the first one; newton: iterations from the reference\n"
        "state, s/iter and assembly share from that solve; peak MB: ru_maxrss so far"
    )
    if args.json:
        meta = {
            "parallel": args.parallel,
            "repeats": args.repeats,
            "numba_threads": numba.get_num_threads(),
            "openblas_threads": os.environ["OPENBLAS_NUM_THREADS"],
            "cpus": os.cpu_count(),
            "machine": platform.platform(),
            "python": platform.python_version(),
        }
        with open(args.json, "w") as f:
            json.dump({**meta, "results": results}, f, indent=1)
    if args.plot:
        plot(results, args.plot, args.parallel)


if __name__ == "__main__":
    main()
