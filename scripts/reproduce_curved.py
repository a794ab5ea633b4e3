"""The paper's curved brains (figures 6-11) from gridfold runs, with the studies behind them.

For each curved preset it runs gridfold (or reuses a finished run in ``--runs``) as the preset
says, without regularisation, and records how far it got and why it stopped; then writes
into ``--docs``:

- ``fig6.png`` ... ``fig11.png``: the paper's columns (initial G_r or G_t at tau = 0.1, G_r,
  G_t, stresses, and for the ellipsoid a 3D view of the revolved surface coloured by
  sigma_r), one row per preset, at the state where the run stopped;
- ``curved-results.md`` (between its ``generated`` markers): the table of tau reached, why
  the run stopped, folds around the section, folds per radian and wavelengths against what
  the paper reports; the wavelength ordering rectangle < ellipse < ellipsoid at equal
  Gamma_G; the independence of the fold pattern from the inner radius; and the post-snap
  states of the two snap modes (``solver.snap`` = "minimize" and "viscous") compared.

Each preset run gets ``--budget`` seconds of CPU time (default 600, the cost target of
issue 13 for the wall time on 2 cores; with ``NUMBA_NUM_THREADS=1`` a run's CPU time is its
one-core time, an upper bound of its wall time alone on the machine, and does not depend on
what else runs); a run stopped by it is reported with the tau it reached.

Run: python scripts/reproduce_curved.py [--runs DIR] [--docs DIR] [--set KEY=VALUE] [--quick]
[--budget SECONDS] (``--quick``: 2 cells across the cortex, tau_end 0.15 and no studies, for
the example test).
"""

import argparse
import json
from pathlib import Path

import numpy as np

from gridfold import open_run
from gridfold.analysis.folds import measure_folds
from gridfold.analysis.surface import surface_deflection
from gridfold.plots import RunFields
from gridfold.plots.figure_rows import Row, plot_figure_rows
from gridfold.runs.batch import run_preset, write_generated
from gridfold.scene import load_scene
from gridfold.scene.build import build_setup

FIGURES = {
    "fig6": (["fig6a", "fig6b"], ["G_t", "sigma_rr"]),
    "fig7": (
        ["fig7_row1", "fig7_row2", "fig7_row3"],
        ["G_r@0.1", "G_r", "G_t", "sigma_rr", "sigma_tt"],
    ),
    "fig8": (
        ["fig8_row1", "fig8_row2"],
        ["G_r@0.1", "G_r", "G_t", "sigma_rr", "sigma_tt", "sigma_rr@3d"],
    ),
    "fig9": (["fig9_row1", "fig9_row2"], ["G_r@0.1", "G_r", "G_t", "sigma_rr@3d"]),
    "fig10": (["fig10_row1", "fig10_row2"], ["G_r@0.1", "G_r", "G_t", "sigma_rr@3d"]),
    "fig11": (["fig11_row1", "fig11_row2"], ["G_t@0.1", "G_r", "G_t", "sigma_rr@3d"]),
}
PAPER_SAYS = {
    "fig6a": "longer λ than the rectangle at similar parameters",
    "fig6b": "longer λ than the rectangle and the ellipse",
    "fig7_row1": "short folds (cos 32θ seed)",
    "fig7_row2": "8 lobes shaped by the cos 8θ seed",
    "fig7_row3": "fine random seed, relatively coarse folds",
    "fig8_row1": "short λ (Γ_G = 0.5)",
    "fig8_row2": "longer λ (Γ_G = 0.2)",
    "fig9_row1": "same short λ as fig 8 row 1 despite a 4× coarser seed",
    "fig9_row2": "almost no folding",
    "fig10_row1": "hybrid: seed lobes plus short folds",
    "fig10_row2": "hybrid: seed lobes, few secondary folds",
    "fig11_row1": "8 lobes (eq 16) with short folds superimposed",
    "fig11_row2": "8 lobes (eq 16), gyri at fastest growth",
}

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--runs", default="gridfold-runs/curved", help="run folders (reused)")
parser.add_argument("--docs", default="docs", help="where figures and tables go")
parser.add_argument("--quick", action="store_true", help="coarse grids, short runs, no studies")
parser.add_argument("--set", action="append", default=[], help="override for every run")
parser.add_argument("--budget", type=float, default=600.0, help="CPU seconds per preset run")
PARTS = ("presets", "order", "inner-radius", "snap")
parser.add_argument(
    "--parts", nargs="+", choices=PARTS, default=PARTS, help="what to run (default: all)"
)
ALL_PRESETS = [name for names, _ in FIGURES.values() for name in names]
parser.add_argument(
    "--presets",
    nargs="+",
    choices=ALL_PRESETS,
    default=ALL_PRESETS,
    help="which presets, in this order (default: all; the docs are written only for all)",
)
args = parser.parse_args()
runs, docs = Path(args.runs), Path(args.docs)
docs.mkdir(parents=True, exist_ok=True)
common = ["output.paraview=false", "output.figures=false", *args.set]
if args.quick:
    common += ["grid.cells_per_thickness=2", "run.tau_end=0.15"]


def fmt(value, spec=".3g"):
    return "–" if value is None else format(value, spec)


def why(summary):
    if summary["converged"] and summary["stop_reason"].startswith("CPU-time limit"):
        return f"budget of {args.budget:g} CPU s"
    if summary["converged"]:
        return summary["stop_reason"]
    reason = summary["stop_reason"]
    if "blowing up" in reason or "dt_min" in reason:
        return "snap/crease: no converged step ≥ dt_min"
    return reason[:60]


def deflection_at(folder, tau):
    """tau, theta-ordered surface deflection (global modes removed), fold measures and the
    cortex thickness h of the snapshot nearest tau."""
    scene = load_scene(Path(folder) / "scene.toml")
    grid = build_setup(scene)[0].grid
    fields = RunFields.read(folder)
    k = fields.index(tau)
    x = fields.positions(k)
    h = scene.geometry.cortex_thickness
    return fields.times[k], surface_deflection(grid, x), measure_folds(grid, x, h), h


def random_seed_scene(base, overrides, path):
    """``base`` with ``overrides`` and its effects replaced by one random core seed (eq 15,
    50 tau xi for tau < 0.1, no target tracking), written to ``path``."""
    text = load_scene(base, overrides).to_toml()
    head, rest = text.split("\n[[effects]]", 1)
    seed = '\n[[effects]]\ntype = "random_perturbation"\namplitude = 50.0\nseed = 1\n'
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(head + seed + rest[rest.index("\n[solver]") :])
    return path


# --- the presets, as they are ---------------------------------------------------------------
summaries = {}
for name in args.presets if "presets" in args.parts else ():
    summaries[name] = run_preset(name, runs / name, common, max_cpu_time=args.budget)

rows = [
    "| preset | body | Γ_G | paper τ | τ reached | why it stopped | folds (section) | folds/rad "
    "| dominant mode | λ/h mean | λ/h middle | λ/h eq 11 | amplitude / h | GI | Newton its "
    "| snaps | contact pairs (max) | min gap / h | self-crossing states | CPU s | wall s "
    "| the paper |",
    "| --- | --- | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
    "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
]
for name, s in summaries.items():
    scene = s["scene"]
    # measured again on the stored final state (as summary.json does at the end of a run)
    _, _, folds, h = deflection_at(runs / name, None)
    stored = open_run(runs / name)
    rows.append(
        f"| {name} | {scene['geometry']['kind']} | {scene['growth']['gamma_g']:g} | "
        f"{scene['meta']['paper_tau']:g} | {s['tau_final']:.4g} | {why(s)} | {folds.n_folds} | "
        f"{folds.n_folds / (2 * np.pi):.2f} | {folds.dominant_mode} | "
        f"{fmt(folds.wavelength_mean and folds.wavelength_mean / h)} | "
        f"{fmt(folds.wavelength_spacing and folds.wavelength_spacing / h)} | "
        f"{s['predicted_wavelength_over_thickness']:.3g} | {folds.fold_amplitude / h:.2f} | "
        f"{folds.gyrification_index:.3f} | "
        f"{s['n_newton_iterations']} | {s['n_snaps']} | {fmt(s['contact_pairs'], 'd')} | "
        f"{fmt(s['min_gap'])} | {len(stored.self_crossing_times())} of {len(stored.times)} | "
        f"{s['cpu_time_s']:.0f} | {s['wall_time_s']:.0f} | {PAPER_SAYS[name]} |"
    )
sections = ["## The presets\n\n" + "\n".join(rows) + "\n"]
print(sections[0])

complete = "presets" in args.parts and set(args.presets) == set(ALL_PRESETS)
for figure, (names, columns) in FIGURES.items() if complete else ():
    figure_rows = []
    for name in names:
        scene = load_scene(runs / name / "scene.toml")
        label = f"{name}: $Γ_G$ = {scene.growth.gamma_g:g} (paper τ {scene.meta.paper_tau:g})"
        figure_rows.append(Row(runs / name, build_setup(scene)[0].grid, label))
    plot_figure_rows(figure_rows, columns, docs / f"{figure}.png", title=f"{figure}, gridfold")

if not args.quick and "order" in args.parts:
    # --- wavelength ordering at equal Gamma_G: the same random seed on the three bodies ------
    lines = [
        "| Γ_G | rectangle λ/h | ellipse λ/h | ellipsoid λ/h | rectangle < ellipse < ellipsoid |",
        "| ---: | ---: | ---: | ---: | --- |",
    ]
    for gamma in (0.2, 0.5):
        lam = {}
        for base, kind in (
            ("fig2_row2", "rectangle"),
            ("fig7_row3", "ellipse"),
            ("fig10_row1", "ellipsoid"),
        ):
            label = f"order_{kind}_{gamma:g}"
            settings = [
                *common,
                f"growth.gamma_g={gamma}",
                "grid.cells_per_thickness=4",
                "run.tau_end=1.5",
                "run.snapshots=[]",
                "run.stop_fold_amplitude=0.3",
            ]
            scene_file = random_seed_scene(base, settings, runs / f"{label}.toml")
            run_preset(str(scene_file), runs / label)
            _, _, folds, h = deflection_at(runs / label, None)
            lam[kind] = None if folds.wavelength_mean is None else folds.wavelength_mean / h
        ordered = None not in lam.values() and lam["rectangle"] < lam["ellipse"] < lam["ellipsoid"]
        lines.append(
            f"| {gamma:g} | {fmt(lam['rectangle'])} | {fmt(lam['ellipse'])} | "
            f"{fmt(lam['ellipsoid'])} | {'yes' if ordered else 'no'} |"
        )
    sections.append("## Wavelength at equal Γ_G\n\n" + "\n".join(lines) + "\n")

if not args.quick and "inner-radius" in args.parts:
    # --- inner radius: fig 7 row 2 with three cavities ----------------------------------
    lines = [
        "| inner radius | τ | folds | λ/h mean | amplitude / h | RMS profile difference / max |",
        "| ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    reference = None
    for radius in (0.2, 0.1, 0.35):
        label = f"rin_{radius:g}"
        run_preset("fig7_row2", runs / label, [*common, f"geometry.inner_radius={radius}"])
        tau, profile, folds, h = deflection_at(runs / label, None)
        if reference is None:
            reference = profile  # the same surface nodes: the grid differs only in the core
        diff = np.sqrt(np.mean((profile - reference) ** 2)) / np.abs(reference).max()
        lines.append(
            f"| {radius:g} | {tau:.3g} | {folds.n_folds} | {folds.wavelength_mean / h:.3g} | "
            f"{folds.fold_amplitude / h:.3f} | {diff:.3f} |"
        )
    sections.append("## Inner radius (figure 7 row 2)\n\n" + "\n".join(lines) + "\n")

if not args.quick and "snap" in args.parts:
    # --- the two snap modes past the first snap of figure 8 row 1 (2 cells across) -------
    name, coarse = "fig8_row1", [*common, "grid.cells_per_thickness=2"]
    run_preset(name, runs / f"{name}_n2", [*coarse, "run.tau_end=0.4"], max_cpu_time=args.budget)
    history = json.loads((runs / f"{name}_n2" / "history.json").read_text())["history"]
    snaps = history.get("snap_tau", [])
    lines = [
        "| solver.snap | τ compared | folds | λ/h mean | amplitude / h | Newton its | snaps "
        "| CPU s | RMS surface difference / max deflection |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    if snaps:
        tau_compare = round(snaps[0] + 0.02, 4)  # the first snap passed, the next not yet
        reference = None
        for mode in ("minimize", "viscous"):
            label = f"{name}_snap_{mode}"
            overrides = [
                *coarse,
                f"solver.snap={mode}",
                f"run.snapshots=[0.1, {tau_compare!r}]",
                f"run.tau_end={tau_compare!r}",
            ]
            s = run_preset(name, runs / label, overrides, max_cpu_time=args.budget)
            tau, profile, folds, h = deflection_at(runs / label, tau_compare)
            reference = profile if reference is None else reference
            diff = np.sqrt(np.mean((profile - reference) ** 2)) / np.abs(reference).max()
            lines.append(
                f"| {mode} | {tau:.4g} | {folds.n_folds} | {fmt(folds.wavelength_mean / h)} | "
                f"{folds.fold_amplitude / h:.3f} | {s['n_newton_iterations']} | {s['n_snaps']} | "
                f"{s['cpu_time_s']:.0f} | {diff:.3f} |"
            )
    sections.append(
        "## Snap modes past the first snap (figure 8 row 1, 2 cells across the cortex)\n\n"
        + "\n".join(lines)
        + "\n"
    )

if set(args.parts) != set(PARTS) or not complete:
    print("\n".join(sections))
    print("only some --parts were run: curved-results.md left as it is")
    raise SystemExit(0)
results_md = docs / "curved-results.md"
write_generated(results_md, "\n".join(sections))
print("\n".join(sections[1:]))
print(f"wrote {results_md} and figures in {docs}/")
