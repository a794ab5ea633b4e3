"""Time accuracy of the growth steppers: onset τ and λ against the step tolerance.

Runs a scene (default: the built-in ``default``, figure 2 row 2 to a fold of 1 h) with the
backward-Euler stepper (``implicit-growth``) and its BDF2 variant (``implicit-bdf2``) over a
range of ``solver.tolerance``, each a separate ``gridfold run`` process (reused when its
folder holds the finished run), and prints per run: the onset τ (fold amplitude 0.1 h), τ at
1 h, λ/h, steps, Newton iterations and CPU seconds. The reference is the BDF2 run at the
smallest tolerance; the observed order of each stepper is the least-squares slope of
log |τ_onset − reference| against log tolerance over its runs (the reference excluded).

Run from the repository root::

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/time_accuracy.py \
        --runs time-accuracy-runs --json time_accuracy.json --plot time_accuracy.png
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from gridfold.runs.batch import run_preset

STEPPERS = ("implicit-growth", "implicit-bdf2")
TOLERANCES = (1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5)


def tau_at(folder: Path, amplitude: float) -> float | None:
    """τ where the recorded fold amplitude (in cortex thicknesses in ``history.json``) first
    reaches ``amplitude``, linearly interpolated in the history."""
    record = json.loads((folder / "history.json").read_text())["history"]
    tau = np.array(record["tau"])
    values = np.array(record["fold_amplitude"])
    above = np.nonzero(values >= amplitude)[0]
    if not above.size or above[0] == 0:
        return None
    k = above[0]
    return float(np.interp(amplitude, values[k - 1 : k + 1], tau[k - 1 : k + 1]))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="default")
    parser.add_argument("--runs", type=Path, default=Path("time-accuracy-runs"))
    parser.add_argument("--tolerances", type=float, nargs="+", default=list(TOLERANCES))
    parser.add_argument("--steppers", nargs="+", choices=STEPPERS, default=list(STEPPERS))
    parser.add_argument("--set", action="append", default=[], help="override for every run")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--plot", type=Path)
    args = parser.parse_args(argv)

    common = ["output.figures=false", "output.paraview=false", *args.set]
    rows = []
    for stepper in args.steppers:
        for tolerance in sorted(args.tolerances, reverse=True):
            label = f"{stepper}_{tolerance:g}"
            folder = args.runs / label
            overrides = [*common, f"solver.stepper={stepper}", f"solver.tolerance={tolerance!r}"]
            summary = run_preset(args.scene, folder, overrides)
            rows.append(
                {
                    "stepper": stepper,
                    "tolerance": tolerance,
                    "tau_onset": summary["tau_onset"],
                    "tau_1h": tau_at(folder, 1.0),
                    "wavelength_over_thickness": summary["wavelength_over_thickness"],
                    "steps": summary["n_steps"],
                    "rejected": summary["n_rejected_steps"],
                    "newton_iterations": summary["n_newton_iterations"],
                    "cpu_time_s": summary["cpu_time_s"],
                    "converged": summary["converged"],
                }
            )
    finest = min(args.tolerances)
    reference = next(
        (r for r in rows if r["tolerance"] == finest and r["stepper"] == STEPPERS[-1]), rows[-1]
    )
    for row in rows:
        for key in ("tau_onset", "tau_1h", "wavelength_over_thickness"):
            value, ref = row[key], reference[key]
            row[f"{key}_error"] = None if None in (value, ref) else abs(value / ref - 1)
    orders = {}
    for stepper in args.steppers:
        points = [
            (r["tolerance"], r["tau_onset_error"])
            for r in rows
            if r["stepper"] == stepper and r is not reference and r["tau_onset_error"]
        ]
        if len(points) >= 2:
            tol, err = np.log(np.array(points)).T
            orders[stepper] = float(np.polyfit(tol, err, 1)[0])

    print(
        f"scene {args.scene}; reference: {reference['stepper']} at tolerance "
        f"{reference['tolerance']:g} (onset τ {reference['tau_onset']:.5f})"
    )
    print(
        "| stepper | tolerance | onset τ | error | τ at 1 h | error | λ/h | error | steps "
        "| rejected | Newton its | CPU s |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        cells = [
            r["stepper"],
            f"{r['tolerance']:g}",
            *(
                f"{r[k]:.5f}" if r[k] is not None else "–"
                for k in ("tau_onset", "tau_onset_error", "tau_1h", "tau_1h_error")
            ),
            *(
                f"{r[k]:.4g}" if r[k] is not None else "–"
                for k in ("wavelength_over_thickness", "wavelength_over_thickness_error")
            ),
            str(r["steps"]),
            str(r["rejected"]),
            str(r["newton_iterations"]),
            f"{r['cpu_time_s']:.1f}",
        ]
        print("| " + " | ".join(cells) + " |")
    for stepper, order in orders.items():
        print(f"observed order of the onset error in the tolerance, {stepper}: {order:.2f}")
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "orders": orders}, indent=1))
    if args.plot:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(9, 3.6), layout="constrained")
        error_axes, cost_axes = fig.subplots(1, 2)
        for stepper in args.steppers:
            mine = [r for r in rows if r["stepper"] == stepper and r is not reference]
            tol = [r["tolerance"] for r in mine if r["tau_onset_error"]]
            err = [r["tau_onset_error"] for r in mine if r["tau_onset_error"]]
            cpu = [r["cpu_time_s"] for r in mine if r["tau_onset_error"]]
            label = f"{stepper} (order {orders.get(stepper, float('nan')):.2f})"
            error_axes.loglog(tol, err, "o-", label=label)
            cost_axes.loglog(cpu, err, "o-", label=stepper)
        error_axes.set(xlabel="solver.tolerance", ylabel="relative error of onset τ")
        cost_axes.set(xlabel="CPU s", ylabel="relative error of onset τ")
        for axes in (error_axes, cost_axes):
            axes.grid(True, which="both", alpha=0.3)
            axes.legend(fontsize=8)
        fig.savefig(args.plot, dpi=120)


if __name__ == "__main__":
    main()
