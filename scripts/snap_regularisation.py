"""Passing the first snap of figure 2 row 1: the snap step against viscous regularisation.

Runs figure 2 row 1 (Γ_G = 2.5e-2, contact on) through its first snap with each way of
passing it, or reuses finished runs in ``--runs``, and writes the table between the
``generated`` markers of ``--docs``/regularisation.md:

- ``solver.snap = "off"``, no viscosity: the plain quasi-static run, which stops at the limit
  point;
- ``"minimize"`` (the default): the frozen-growth energy minimisation with contact;
- ``"viscous"``: pseudo-transient continuation, a drag switched on for the snap only;
- ``solver.viscosity`` = 1e-5, 1e-4, 1e-3: a drag on every step (the snap step stays on).

Each row gives the fold amplitude at fixed τ before and after the snap, where the run
stopped, its cost, and the RMS distance of its deformed surface from the ``"minimize"``
run's at the τ compared (over the largest surface deflection).

Run: python scripts/snap_regularisation.py [--runs DIR] [--docs DIR] [--cells N] [--set KEY=VALUE]
[--budget SECONDS]
"""

import argparse
import json
from pathlib import Path

import numpy as np

from gridfold import open_run
from gridfold.analysis.surface import surface_deflection
from gridfold.runs.batch import run_preset, write_generated

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--runs", default="gridfold-runs/regularisation", help="run folders (reused)")
parser.add_argument("--docs", default="docs", help="where regularisation.md is")
parser.add_argument("--cells", type=int, default=4, help="cells across the cortex")
parser.add_argument("--budget", type=float, default=900.0, help="CPU seconds per run")
parser.add_argument("--set", action="append", default=[], help="override for every run")
args = parser.parse_args()
runs, docs = Path(args.runs), Path(args.docs)

TAU_END = 0.56
SAMPLES = (0.3, 0.45, 0.5, 0.52, 0.53, 0.56)  # before, at and after the snap near 0.52
SNAPSHOTS = (0.06, 0.53)
TAU_COMPARE = TAU_END  # past the snap (near 0.531): the final states
CASES = {
    "snap off": ["solver.snap=off"],
    "minimize": [],
    "viscous": ["solver.snap=viscous"],
    "viscosity 1e-5": ["solver.viscosity=1e-5"],
    "viscosity 1e-4": ["solver.viscosity=1e-4"],
    "viscosity 1e-3": ["solver.viscosity=1e-3"],
}
common = [
    "output.paraview=false",
    "output.figures=false",
    f"grid.cells_per_thickness={args.cells}",
    "run.stop_fold_amplitude=null",
    f"run.tau_end={TAU_END}",
    f"run.snapshots=[{', '.join(map(str, SNAPSHOTS))}]",
    *args.set,
]


def fmt(value, spec=".3g"):
    return "–" if value is None else format(value, spec)


def amplitude_at(history, tau):
    """The fold amplitude (in h) at ``tau``, linear between the accepted steps (a snap step
    is one short step); None past the last step."""
    taus, values = history["tau"], history["fold_amplitude"]
    return None if not taus or tau > taus[-1] + 1e-12 else float(np.interp(tau, taus, values))


summaries = {}
for label, extra in CASES.items():
    folder = runs / label.replace(" ", "_")
    summaries[label] = run_preset("fig2_row1", folder, [*common, *extra], max_cpu_time=args.budget)

reference = open_run(runs / "minimize")
rows = [
    "| case | "
    + " | ".join(f"amplitude/h at τ = {t:g}" for t in SAMPLES)
    + " | τ reached | why it stopped | snaps | Newton its | CPU s | wall s "
    + f"| RMS surface distance from minimize at τ = {TAU_COMPARE:g} / max deflection |",
    "| --- | "
    + " | ".join("---:" for _ in SAMPLES)
    + " | ---: | --- | ---: | ---: | ---: | ---: | ---: |",
]
for label, summary in summaries.items():
    history = json.loads((runs / label.replace(" ", "_") / "history.json").read_text())
    history = history["history"]
    amplitudes = [amplitude_at(history, tau) for tau in SAMPLES]
    run = open_run(runs / label.replace(" ", "_"))
    distance = None
    if np.isclose(run.times, TAU_COMPARE, atol=1e-9).any():
        k = run.snapshots.index(TAU_COMPARE)
        profile = surface_deflection(run.grid, run.snapshots.positions(k))
        k_ref = reference.snapshots.index(TAU_COMPARE)
        ref = surface_deflection(reference.grid, reference.snapshots.positions(k_ref))
        distance = np.sqrt(np.mean((profile - ref) ** 2)) / np.abs(ref).max()
    stop = summary["stop_reason"]
    if stop == "tau_end":
        stop = "τ_end"
    elif "dt_min" in stop:  # GrowthStepError at the limit point
        stop = f"no converged step ≥ dt_min at τ = {summary['tau_final']:.5g} (limit point)"
    rows.append(
        f"| {label} | "
        + " | ".join(fmt(a, ".4f") for a in amplitudes)
        + f" | {summary['tau_final']:.5g} | {stop} | {summary['n_snaps']} | "
        f"{summary['n_newton_iterations']} | {summary['cpu_time_s']:.0f} | "
        f"{summary['wall_time_s']:.0f} | {fmt(distance)} |"
    )
table = "\n".join(rows)
print(table)
write_generated(docs / "regularisation.md", table)
print(f"wrote {docs / 'regularisation.md'}")
