"""The paper's rectangle results (figures 2-5) from gridfold runs, with an honest comparison.

For each preset of figures 2, 3 and 5 it runs gridfold (or reuses a finished run in
``--runs``), then writes into ``--docs``:

- ``fig2.png``, ``fig5.png``: four rows (Gamma_G = 2.5e-2 ... 2.5e-5) of G_r, G_t, sigma_r,
  sigma_t on the deformed shape, once the folds are well developed (amplitude = h), and
  ``fig2_paper_tau.png``, ``fig5_paper_tau.png`` at the tau the paper shows;
- ``fig3.png`` (h = 0.03 and 0.07) and ``fig4b.png`` (measured lambda/h on the eq 11-12
  curve, beta = 1);
- ``rectangle-results.md``: the tables (Gamma_G, the paper's tau, our onset tau, measured and
  predicted lambda/h, their ratio, what each run cost), the grid convergence of one case, the
  imperfection study that explains why our onset differs from the paper's tau, and every
  preset run on past its stop to a fold of 2 h (``--budget`` seconds each).

Run: python scripts/reproduce_rectangle.py [--runs DIR] [--docs DIR] [--set KEY=VALUE] [--quick]
[--budget SECONDS] (``--quick``: 2 cells across the cortex and no studies, for the test that
runs every example).
"""

import argparse
import json
from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.image import imread

from gridfold import open_run
from gridfold.analysis.onset import first_passage
from gridfold.plots import plot_panels
from gridfold.plots.theory import plot_wavelength_curves
from gridfold.runs.batch import run_preset, write_generated
from gridfold.scene import load_scene
from gridfold.scene.build import build_setup

FIG2 = ["fig2_row1", "fig2_row2", "fig2_row3", "fig2_row4"]
FIG5 = ["fig5_row1", "fig5_row2", "fig5_row3", "fig5_row4"]
FIG3 = ["fig3a", "fig2_row2", "fig3b"]

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--runs", default="gridfold-runs/paper", help="run folders (reused)")
parser.add_argument("--docs", default="docs", help="where figures and tables go")
parser.add_argument("--quick", action="store_true", help="coarse grids, no studies")
parser.add_argument("--set", action="append", default=[], help="override for every run")
parser.add_argument("--budget", type=float, default=600.0, help="CPU seconds per run to 2 h")
args = parser.parse_args()
runs, docs = Path(args.runs), Path(args.docs)
docs.mkdir(parents=True, exist_ok=True)
common = ["output.paraview=false", *args.set]
common += ["grid.cells_per_thickness=2"] if args.quick else []


def run(name, extra=(), label=None, max_cpu_time=None):
    """Run preset ``name`` (with ``extra`` overrides) into runs/label unless it is done."""
    return run_preset(name, runs / (label or name), [*common, *extra], max_cpu_time=max_cpu_time)


def cost(summary, folder):
    """Newton iterations, snap steps, stored states whose surface crosses itself (of all
    stored), wall seconds: table cells."""
    stored = open_run(folder)
    return (
        f"{summary['n_newton_iterations']} | {summary['n_snaps']} | "
        f"{len(stored.self_crossing_times())} of {len(stored.times)} | "
        f"{fmt(summary.get('cpu_time_s'), '.0f')} | {summary['wall_time_s']:.0f}"
    )


def tau_at(folder, amplitude):
    """First tau at which the fold amplitude reaches ``amplitude`` h (None if never)."""
    history = json.loads((Path(folder) / "history.json").read_text())["history"]
    return first_passage(history["tau"], history["fold_amplitude"], amplitude)


def fmt(value, spec=".3g"):
    return "–" if value is None else format(value, spec)


def stacked(names, path, tau_key):
    """Rows of four panels, one per run, stacked into one PNG."""
    images = []
    for name in names:
        scene = load_scene(runs / name / "scene.toml")  # as run, with the overrides
        setup, _ = build_setup(scene)
        tau = scene.meta.paper_tau if tau_key == "paper" else None
        row = docs / f".{name}_{tau_key}.png"
        title = f"{name}: Γ_G = {scene.growth.gamma_g:g}"
        plot_panels(runs / name, setup.grid, tau=tau, path=row, depth=12.0, title=title)
        images.append(imread(row))
        row.unlink()
    width = max(i.shape[1] for i in images)
    height = sum(i.shape[0] for i in images)
    fig = Figure(figsize=(width / 150, height / 150), dpi=150)
    top = 1.0
    for image in images:
        h = image.shape[0] / height
        ax = fig.add_axes((0, top - h, image.shape[1] / width, h))
        ax.imshow(image)
        ax.set_axis_off()
        top -= h
    fig.savefig(path, dpi=150)


rows, results = [], {}
for name in FIG2 + FIG5 + ["fig3a", "fig3b"]:
    summary = run(name)
    results[name] = summary
    scene = summary["scene"]
    h = scene["geometry"]["cortex_thickness"]
    measured = summary["wavelength_over_thickness"]
    predicted = summary["predicted_wavelength_over_thickness"]
    fft = None if summary["wavelength_fft"] is None else summary["wavelength_fft"] / h
    ratio = None if measured is None else measured / predicted
    pattern = summary["stress_pattern"] or {}
    rows.append(
        f"| {name} | {scene['growth']['gamma_g']:.1e} | {h:g} | {scene['meta']['paper_tau']:g} | "
        f"{fmt(summary['tau_onset'], '.4f')} | {fmt(tau_at(runs / name, 1.0), '.4f')} | "
        f"{fmt(measured)} | {fmt(fft)} | {predicted:.3g} | {fmt(ratio, '.2f')} | "
        f"{summary['n_folds']} | {summary['gyrification_index']:.3f} | "
        f"{pattern.get('radial_tension_in_gyri')} | "
        f"{pattern.get('tangential_tension_beneath_sulci')} | "
        f"{pattern.get('tangential_compression_in_gyri')} | {cost(summary, runs / name)} |"
        + ("" if summary["converged"] else f" stopped: {summary['stop_reason'][:50]}")
    )
table = "\n".join(
    [
        "| case | Γ_G | h | paper τ | our onset τ (0.1 h) | our τ at 1 h | λ/h (sulci) "
        "| λ/h (FFT) | λ/h eq 11 | measured / eq 11 | folds | GI | radial tension in gyri "
        "| tangential tension beneath sulci | tangential compression in gyri "
        "| Newton its | snaps | self-crossing states | CPU s | wall s |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
        "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: |",
        *rows,
    ]
)
print(table)

stacked(FIG2, docs / "fig2.png", "final")
stacked(FIG5, docs / "fig5.png", "final")
stacked(FIG2, docs / "fig2_paper_tau.png", "paper")
stacked(FIG5, docs / "fig5_paper_tau.png", "paper")
stacked(["fig3a", "fig3b"], docs / "fig3.png", "final")
points = [
    (results[n]["scene"]["growth"]["gamma_g"], results[n]["wavelength_over_thickness"])
    for n in FIG2
    if results[n]["wavelength_over_thickness"] is not None
]
plot_wavelength_curves(docs / "fig4b.png", betas=(1.0,), points=points)

sections = [f"## Figures 2, 3 and 5\n\n{table}\n"]
if not args.quick:
    # grid convergence of lambda and onset tau for figure 2 row 2
    lines = [
        "| cells across the cortex | λ/h (sulci) | onset τ | τ at 1 h | Newton its | wall s |",
        "| ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for cells in (2, 4, 8):
        label = f"fig2_row2_n{cells}"
        summary = run("fig2_row2", [f"grid.cells_per_thickness={cells}"], label)
        lines.append(
            f"| {cells} | {fmt(summary['wavelength_over_thickness'], '.4g')} | "
            f"{fmt(summary['tau_onset'], '.4f')} | {fmt(tau_at(runs / label, 1.0), '.4f')} "
            f"| {summary['n_newton_iterations']} | {summary['wall_time_s']:.0f} |"
        )
    sections.append("## Grid convergence (figure 2 row 2)\n\n" + "\n".join(lines) + "\n")
    # why our onset is later than the paper's tau: the size of the imperfection
    lines = [
        "| imperfection amplitude × eq 13 | onset τ (0.1 h) | τ at 1 h | λ/h |",
        "| ---: | ---: | ---: | ---: |",
    ]
    for factor in (0.1, 1.0, 10.0, 100.0):
        label = f"fig2_row2_imperfection{factor:g}"
        amplitude = factor / 2.5e-3
        summary = run(
            "fig2_row2",
            [f"effects.0.amplitude={amplitude:g}", "grid.cells_per_thickness=3"],
            label,
        )
        lines.append(
            f"| {factor:g} | {fmt(summary['tau_onset'], '.4f')} | "
            f"{fmt(tau_at(runs / label, 1.0), '.4f')} | "
            f"{fmt(summary['wavelength_over_thickness'])} |"
        )
    sections.append(
        "## Onset against the size of the imperfection (figure 2 row 2, 3 cells)"
        "\n\n" + "\n".join(lines) + "\n"
    )
    # past the preset's stop: every preset on to a fold of 2 h
    lines = [
        "| case | τ at 1 h | τ at 2 h | τ reached | why it stopped | λ/h (sulci) | GI "
        "| contact pairs (max) | min gap / h | Newton its | snaps | self-crossing states "
        "| CPU s | wall s |",
        "| --- | ---: | ---: | ---: | --- " + "| ---: " * 9 + "|",
    ]
    for name in FIG2 + FIG5 + ["fig3a", "fig3b"]:
        label = f"{name}_2h"
        summary = run(name, ["run.stop_fold_amplitude=2"], label, max_cpu_time=args.budget)
        stop = summary["stop_reason"]
        stop = "fold 2 h" if stop.startswith("fold amplitude") else stop[:60]
        lines.append(
            f"| {name} | {fmt(tau_at(runs / label, 1.0), '.4f')} | "
            f"{fmt(tau_at(runs / label, 2.0), '.4f')} | {summary['tau_final']:.4f} | {stop} | "
            f"{fmt(summary['wavelength_over_thickness'])} | "
            f"{summary['gyrification_index']:.3f} | {fmt(summary['contact_pairs'], 'd')} "
            f"| {fmt(summary['min_gap'])} | {cost(summary, runs / label)} |"
        )
    sections.append("## On to a fold of 2 h\n\n" + "\n".join(lines) + "\n")

results_md = docs / "rectangle-results.md"
write_generated(results_md, "\n".join(sections))
print(f"wrote {results_md} and figures in {docs}/")
