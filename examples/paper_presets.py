"""Run every built-in scene of the paper that gridfold's geometries cover, and tabulate our
tau beside the paper's.

Each preset runs until the fold amplitude reaches one cortex thickness (or tau_end), storing
the state at the tau the paper shows. The table (docs/presets.md) gives, per preset: the
paper's tau, our tau where the fold amplitude passes 0.1 h (onset) and 1 h (well-developed
folds), the measured and predicted lambda/h, and the cost.

Run: python examples/paper_presets.py [--out DIR] [--only NAME ...] [--set KEY=VALUE ...]
"""

import argparse
import json
import subprocess
import sys
from pathlib import Path

from gridfold.scene import list_presets, load_scene
from gridfold.scene.build import BUILT_KINDS

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="gridfold-runs/presets")
parser.add_argument("--only", nargs="*", help="preset names (default: all built ones)")
parser.add_argument("--set", action="append", default=[], help="override for every preset")
parser.add_argument("--table", default="docs/presets.md", help="markdown table to write")
args = parser.parse_args()

names = args.only or [n for n in list_presets() if load_scene(n).geometry.kind in BUILT_KINDS]
rows = []
for name in names:
    out = Path(args.out) / name
    overrides = [item for value in args.set for item in ("--set", value)]
    command = [
        sys.executable,
        "-m",
        "gridfold.cli",
        "run",
        name,
        "--out",
        str(out),
        "--no-progress",
        *overrides,
    ]
    print("$", " ".join(command[2:]), flush=True)
    done = subprocess.run(command)
    summary = json.loads((out / "summary.json").read_text())
    if done.returncode != 0:
        print(f"{name}: stopped early: {summary['stop_reason']}", flush=True)
    history = json.loads((out / "history.json").read_text())["history"]
    tau_one = next(
        (t for t, a in zip(history["tau"], history["fold_amplitude"], strict=True) if a >= 1.0),
        None,
    )
    scene = summary["scene"]
    rows.append(
        {
            "preset": name,
            "gamma_g": scene["growth"]["gamma_g"],
            "h": scene["geometry"]["cortex_thickness"],
            "paper_tau": scene["meta"]["paper_tau"],
            "tau_onset": summary["tau_onset"],
            "tau_1h": tau_one,
            "lambda_h": summary["wavelength_over_thickness"],
            "lambda_h_fft": None
            if summary["wavelength_fft"] is None
            else summary["wavelength_fft"] / scene["geometry"]["cortex_thickness"],
            "predicted": summary["predicted_wavelength_over_thickness"],
            "newton": summary["n_newton_iterations"],
            "wall": summary["wall_time_s"],
            "cells": scene["grid"]["cells_per_thickness"],
            "stop": "" if summary["converged"] else f" (stopped: {summary['stop_reason'][:60]})",
        }
    )


def fmt(value, spec=".3g"):
    return "–" if value is None else format(value, spec)


lines = [
    "| preset | Γ_G | h | paper τ | our τ at 0.1 h | our τ at 1 h | λ/h (sulci) | λ/h (FFT) "
    "| λ/h eq 11 | Newton its | wall s | cells/h |",
    "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
]
for r in rows:
    lines.append(
        f"| {r['preset']} | {r['gamma_g']:.1e} | {r['h']:g} | {r['paper_tau']:g} | "
        f"{fmt(r['tau_onset'], '.4f')} | {fmt(r['tau_1h'], '.4f')} | {fmt(r['lambda_h'])} | "
        f"{fmt(r['lambda_h_fft'])} | {fmt(r['predicted'])} | {r['newton']} | "
        f"{r['wall']:.1f} | {r['cells']} |{r['stop']}"
    )
table = "\n".join(lines)
print(table)
if args.table:
    path = Path(args.table)
    text = path.read_text() if path.exists() else ""
    start, end = "<!-- presets-table -->", "<!-- /presets-table -->"
    block = f"{start}\n{table}\n{end}"
    text = (
        (text.split(start)[0] + block + text.split(end)[1])
        if start in text
        else (text + "\n" + block + "\n")
    )
    path.write_text(text)
