"""Where a run's time goes: every Newton solve and snap minimisation of a ``gridfold run``,
logged with its CPU time.

Wraps :meth:`NewtonSolver.solve` and :meth:`EnergyMinimizer.minimize` of a run in this
process, writes one JSON line per call to ``--log`` (the problem class, τ at the step end,
converged or not, iterations, factorisations, reason, the residual history, active contact
pairs, CPU seconds), then prints the totals up to ``--tau``: solves, failed solves, their
iterations and CPU time, and the snap minimisations.

Run from the repository root (other arguments go to ``gridfold run``)::

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/solve_log.py fig8_row1 \
        --out solve-log-run --log solves.jsonl --tau 0.3956 -- --max-cpu-time 200
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from gridfold.cli import main as gridfold_main
from gridfold.mechanics import minimize, newton


def _record(log, kind, problem, report, ok, seconds):
    contact = getattr(getattr(problem, "op", problem), "contact", None)
    row = {
        "kind": kind,
        "tau": getattr(problem, "tau_next", None),
        "ok": ok,
        "iterations": report.iterations,
        "factorizations": report.factorizations,
        "reason": report.reason,
        "residuals": [float(f"{r:.3g}") for r in report.residual_norms],
        "pairs": None if contact is None else contact.n_pairs,
        "cpu_s": round(seconds, 3),
    }
    log.write(json.dumps(row) + "\n")
    log.flush()


def _wrap(cls, name, kind, log):
    original = getattr(cls, name)

    def logged(self, problem, u0, **options):
        start = time.process_time()
        try:
            result = original(self, problem, u0, **options)
        except newton.ConvergenceError as err:
            _record(log, kind, problem, err.report, False, time.process_time() - start)
            raise
        _record(log, kind, problem, result[1], True, time.process_time() - start)
        return result

    setattr(cls, name, logged)


def totals(rows: list[dict], tau: float | None) -> dict:
    """Counts and CPU seconds of the logged calls up to the first converged solve past
    ``tau`` (all of them without it)."""
    upto = []
    for row in rows:
        upto.append(row)
        if tau is not None and row["ok"] and row["tau"] is not None and row["tau"] > tau:
            break
    solves = [r for r in upto if r["kind"] == "newton"]
    failed = [r for r in solves if not r["ok"]]
    snaps = [r for r in upto if r["kind"] == "minimize"]
    return {
        "solves": len(solves),
        "failed": len(failed),
        "failed_iterations": sum(r["iterations"] for r in failed),
        "failed_cpu_s": sum(r["cpu_s"] for r in failed),
        "solves_cpu_s": sum(r["cpu_s"] for r in solves),
        "snap_minimisations": len(snaps),
        "snap_cpu_s": sum(r["cpu_s"] for r in snaps),
        "tau_reached": max((r["tau"] for r in solves if r["ok"] and r["tau"]), default=None),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--out", type=Path, required=True, help="the run folder")
    parser.add_argument("--log", type=Path, required=True, help="JSON lines, one per call")
    parser.add_argument("--tau", type=float, help="totals up to this τ")
    args, extra = parser.parse_known_args(argv)  # the rest goes to gridfold run
    extra = [a for a in extra if a != "--"]
    with args.log.open("w") as log:
        _wrap(newton.NewtonSolver, "solve", "newton", log)
        _wrap(minimize.EnergyMinimizer, "minimize", "minimize", log)
        code = gridfold_main(
            ["run", args.scene, "--out", str(args.out), "--overwrite", "--no-progress", *extra]
        )
    rows = [json.loads(line) for line in args.log.read_text().splitlines()]
    for key, value in totals(rows, args.tau).items():
        print(f"{key}: {value:.6g}" if isinstance(value, float) else f"{key}: {value}")
    return code


if __name__ == "__main__":
    raise SystemExit(main())
