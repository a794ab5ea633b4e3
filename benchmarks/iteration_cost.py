"""Where the Newton iterations of a growth run spend their time: assembly against the sparse
factorisation and solves, serial and on several Numba threads.

Each repeat is a fresh process running ``gridfold run SCENE`` (default: the default scene at
``grid.cells_per_thickness = 10``, 56 000 unknowns, stopped by ``--max-cpu-time``) with these
calls wrapped and timed (count, CPU seconds of the process and wall seconds):

- ``residual``: the implicit growth step's residual (:meth:`ImplicitGrowthStep.energy_residual`:
  the local growth update of every core cell, then dE/dx), the evaluation of every modified
  Newton iteration and line-search trial;
- ``tangent``: its residual and condensed tangent (:meth:`ImplicitGrowthStep.linearize`), once
  per fresh factorisation;
- ``factorize``, ``solve``: the sparse LU of that tangent and a solve with it (SuperLU, or
  the scene's ``solver.linear_solver``);
- ``contact``: the surface self-contact's energy, gradient and Hessian
  (:meth:`SurfaceContact.evaluate`, ipctk; part of ``residual`` and ``tangent``) and, as
  ``ccd``, its collision-free step fraction (:meth:`SurfaceContact.max_step_fraction`,
  called by the Newton line search), on scenes with contact;
- ``newton``: the equilibrium solves in total, and their iterations; what it holds beyond
  assembly, factorisation, solves and the step fraction is printed as ``other`` (the Newton
  loop's own Python, vector norms, the matrix's CSR wrapper).

Two shares of assembly (residual + tangent) are printed. The *full iteration* is one Newton
iteration with a fresh tangent as the run takes it: a tangent, a factorisation, a solve and
the trial's residual (the mean cost of each call). The *run* share is all assembly over all
assembly, factorisation and solves of the run (modified Newton: most iterations reuse a
factorisation and cost a residual and a solve). Serial runs are timed in CPU seconds; runs on
N > 1 threads in wall seconds (the CPU time of N threads is not the time waited), on a
shared machine only as good as its load allows (printed).

    OPENBLAS_NUM_THREADS=1 python benchmarks/iteration_cost.py --threads 1 2 --repeats 3
    python benchmarks/iteration_cost.py --threads 1 -- --set grid.cells_per_thickness=12
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

KINDS = ("residual", "tangent", "factorize", "solve", "contact", "ccd", "newton")


def _child(out_dir: str, run_args: list[str]) -> None:
    """One run in this process; prints the timings as JSON on the last line."""
    import time

    from gridfold.cli import main as gridfold_main
    from gridfold.growth.implicit import ImplicitGrowthStep
    from gridfold.mechanics import ConvergenceError, LinearSolver, NewtonSolver
    from gridfold.mechanics.contact import SurfaceContact

    stats = {kind: [0, 0.0, 0.0] for kind in KINDS}
    unknowns = []
    iterations = [0]

    running = set()  # kinds being timed: a nested call (auto -> banded) counts once

    def timed(cls, name, kind):
        original = getattr(cls, name)

        def wrapper(*args, **kwargs):
            if kind in running:
                return original(*args, **kwargs)
            running.add(kind)
            c0, w0 = time.process_time(), time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                running.discard(kind)
                entry = stats[kind]
                entry[0] += 1
                entry[1] += time.process_time() - c0
                entry[2] += time.perf_counter() - w0

        setattr(cls, name, wrapper)

    timed(ImplicitGrowthStep, "energy_residual", "residual")
    timed(ImplicitGrowthStep, "linearize", "tangent")
    for solver in LinearSolver._registry.values():
        for name in ("factorize", "solve"):
            if name in vars(solver):  # each method once, where it is defined
                timed(solver, name, name)
    timed(SurfaceContact, "evaluate", "contact")
    timed(SurfaceContact, "max_step_fraction", "ccd")
    original_solve = NewtonSolver.solve

    def newton_solve(self, problem, u0, **options):
        if not unknowns:
            unknowns.append(problem.n_free)
        try:
            u, report = original_solve(self, problem, u0, **options)
        except ConvergenceError as err:
            iterations[0] += err.report.iterations
            raise
        iterations[0] += report.iterations
        return u, report

    NewtonSolver.solve = newton_solve
    timed(NewtonSolver, "solve", "newton")
    gridfold_main(["run", *run_args, "--out", out_dir])
    print(json.dumps({"unknowns": unknowns[0], "iterations": iterations[0], "stats": stats}))


def run_once(run_args: list[str], threads: int) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS="1")
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(
            [sys.executable, __file__, "--child", os.path.join(tmp, "run"), *run_args],
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
    result = json.loads(out.stdout.strip().splitlines()[-1])
    result["load"] = os.getloadavg()[0]
    return result


def summarise(result: dict, threads: int) -> dict:
    """Mean ms per call of each kind and the two assembly shares, in CPU seconds serial and
    wall seconds on several threads."""
    column = 1 if threads == 1 else 2
    stats = result["stats"]
    ms = {k: 1e3 * v[column] / max(v[0], 1) for k, v in stats.items()}
    full = ms["tangent"] + ms["residual"]
    total = sum(stats[k][column] for k in ("residual", "tangent", "factorize", "solve"))
    iterations = max(result.get("iterations", 0), 1)
    # per Newton iteration: assembly without contact, factorisation, solve, contact, other
    contact = stats["contact"][column]
    split = {
        "assembly": stats["residual"][column] + stats["tangent"][column] - contact,
        "factorize": stats["factorize"][column],
        "solve": stats["solve"][column],
        "contact": contact + stats["ccd"][column],
    }
    split["other"] = stats["newton"][column] - sum(split.values())
    return {
        "unknowns": result["unknowns"],
        "load": result["load"],
        "counts": {k: v[0] for k, v in stats.items()},
        "ms": ms,
        "full_iteration_ms": full + ms["factorize"] + ms["solve"],
        "full_iteration_share": full / (full + ms["factorize"] + ms["solve"]),
        "run_share": (stats["residual"][column] + stats["tangent"][column]) / total,
        "newton_s": stats["newton"][column],
        "iterations": result.get("iterations", 0),
        "ms_per_iteration": 1e3 * stats["newton"][column] / iterations,
        "split_ms_per_iteration": {k: 1e3 * v / iterations for k, v in split.items()},
    }


def main() -> None:
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        _child(sys.argv[2], sys.argv[3:])
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeats", type=int, default=3, help="runs per thread count")
    parser.add_argument("--json", metavar="FILE", help="write every number to FILE")
    parser.add_argument(
        "run_args",
        nargs="*",
        help="arguments of gridfold run (after --; default: the default scene at "
        "grid.cells_per_thickness=10, --max-cpu-time 30)",
    )
    args = parser.parse_args()
    run_args = args.run_args or [
        "--set",
        "grid.cells_per_thickness=10",
        "--max-cpu-time",
        "30",
        "--no-progress",
    ]
    run_once(run_args, 1)  # untimed: fills the Numba cache
    rows = {}
    for threads in args.threads:
        runs = [summarise(run_once(run_args, threads), threads) for _ in range(args.repeats)]
        rows[threads] = runs
    print(f"gridfold run {' '.join(run_args)}: {rows[args.threads[0]][0]['unknowns']} unknowns")
    print(
        "| threads (time) | residual ms | tangent ms | factorize ms | solve ms "
        "| full iteration ms | assembly share, full iteration | assembly share, run "
        "| Newton ms per iteration | load |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for threads, runs in rows.items():

        def med(key, sub=None, runs=runs):
            return statistics.median(r[key][sub] if sub else r[key] for r in runs)

        clock = "CPU" if threads == 1 else "wall"
        print(
            f"| {threads} ({clock}) | {med('ms', 'residual'):.1f} | {med('ms', 'tangent'):.1f} "
            f"| {med('ms', 'factorize'):.1f} | {med('ms', 'solve'):.1f} "
            f"| {med('full_iteration_ms'):.0f} | {med('full_iteration_share'):.0%} "
            f"| {med('run_share'):.0%} | {med('ms_per_iteration'):.1f} | {med('load'):.1f} |"
        )
    parts = ("assembly", "factorize", "solve", "contact", "other")
    print("\nper Newton iteration (ms; assembly without contact, other: the rest of the solve):")
    print("| threads (time) | " + " | ".join(parts) + " | total |")
    print("| --- |" + " ---: |" * (len(parts) + 1))
    for threads, runs in rows.items():
        split = {k: statistics.median(r["split_ms_per_iteration"][k] for r in runs) for k in parts}
        clock = "CPU" if threads == 1 else "wall"
        cells = " | ".join(f"{split[k]:.1f}" for k in parts)
        print(f"| {threads} ({clock}) | {cells} | {sum(split.values()):.1f} |")
    counts = rows[args.threads[0]][0]["counts"]
    print(
        f"medians of {args.repeats} runs; the first run: {counts['newton']} Newton solves "
        f"({rows[args.threads[0]][0]['iterations']} iterations), "
        f"{counts['residual']} residuals, {counts['tangent']} tangents, "
        f"{counts['factorize']} factorisations, {counts['solve']} solves"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"run_args": run_args, "runs": rows}, f, indent=1)


if __name__ == "__main__":
    main()
