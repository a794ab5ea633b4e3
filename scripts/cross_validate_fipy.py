"""Cross-validate gridfold's nonlinear rectangle against the FiPy linearized model (issue 7).

We grow the paper's rectangle (L = 2, H = 1, h = 0.05, β = 1, κ/μ = 100) from the band
imperfection of eq 13 in two independent ways:

* gridfold: the full nonlinear model (eqs 1-10, 13), finite elements, implicit growth;
* :mod:`gridfold.linearized`: the same physics linearized about the flat grown state,
  split exactly into Fourier modes and discretized in depth with FiPy.

For each Γ_G we report the onset τ and the fold wavelength from both, next to eqs 11-12,
and overlay the early fold shapes. Usage::

    python scripts/cross_validate_fipy.py [--quick] [--out DIR] [--gridfold-cache DIR]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from gridfold.io.fields import RunFields
from gridfold.linearized.model import (
    LinearizedProblem,
    ModalSolver,
    band_coefficients,
    seed_increment,
)

H_CORTEX = 0.05
# Onset: the fold amplitude grows by this factor over its value at τ = 0.01, the end of the
# seed of eq 13. (An absolute threshold such as 0.1 h does not work: at small Γ_G the seed
# alone, ∫F dτ = 5e-5 / Γ_G of radial growth, already deflects the surface by more.)
SEED_END = 0.01
ONSET_FACTOR = 3.0
# The fold shape and wavelength are compared when the amplitude first reaches this (in h).
SHAPE_AMPLITUDE = 0.3


# ---------------------------------------------------------------------------------------
# Shared measurements: the same functions read both models' surface profiles.
# ---------------------------------------------------------------------------------------
def onset_tau(times, amplitude, factor=ONSET_FACTOR, seed_end=SEED_END):
    """First τ where the amplitude reaches ``factor`` times its value at τ = ``seed_end``
    (log-linear interpolation); None if it never does."""
    times, amplitude = np.asarray(times), np.asarray(amplitude)
    a0 = np.interp(seed_end, times, amplitude)
    target = factor * a0
    for i in range(1, len(times)):
        if times[i] > seed_end and amplitude[i] >= target:
            la, lb = np.log(amplitude[i - 1]), np.log(amplitude[i])
            s = (np.log(target) - la) / (lb - la) if lb > la else 1.0
            return float(times[i - 1] + s * (times[i] - times[i - 1])), float(a0)
    return None, float(a0)


def sulcus_spacing(x, w):
    """Distance between the two deflection minima nearest the centre x = 0 (one wavelength
    when a gyrus sits on the seed band, as it does here)."""
    x, w = np.asarray(x), np.asarray(w)
    interior = np.arange(1, len(w) - 1)
    minima = interior[(w[interior] < w[interior - 1]) & (w[interior] <= w[interior + 1])]
    minima = minima[w[minima] < 0]
    left, right = minima[x[minima] < 0], minima[x[minima] > 0]
    if len(left) == 0 or len(right) == 0:
        return None
    return float(x[right[0]] - x[left[-1]])


def shape_at(times, amplitude, profiles, level=SHAPE_AMPLITUDE):
    """Index of the first profile whose amplitude reaches ``level`` h (else the last)."""
    above = np.nonzero(np.asarray(amplitude) >= level)[0]
    return int(above[0]) if len(above) else len(times) - 1


# ---------------------------------------------------------------------------------------
# The FiPy linearized model, driven by eq 13's seed projected on the modes.
# ---------------------------------------------------------------------------------------
def run_fipy(gamma_g, tau_end, dtau, n_modes, cortex_cells, x):
    """March the modal model of :mod:`gridfold.linearized.model` from τ = 0.

    The band |x| < 0.05 of eq 13 becomes, per mode n, its cosine coefficient c_n times
    ∫F dτ, added to ln G_r in every core cell (the uniform n = 0 part only lifts the surface).
    Returns times, amplitudes (h) and profiles w(x) (length units).
    """
    problem = LinearizedProblem(gamma_g)
    solver = ModalSolver(problem, n_modes=n_modes, cortex_cells=cortex_cells)
    coeff = band_coefficients(solver.modes, problem.length)[solver.column]
    times, amps, profiles = [0.0], [0.0], [np.zeros_like(x)]
    tau = 0.0
    while tau < tau_end - 1e-12:
        # resolve the seed (τ < 0.01) with at least 5 steps
        step = min(dtau, SEED_END / 5) if tau < SEED_END - 1e-12 else dtau
        seed = seed_increment(tau, tau + step, gamma_g) * coeff
        solver.step(step, seed=np.where(solver.core, seed, 0.0))
        tau = solver.tau
        w = solver.profile(x)
        times.append(tau)
        amps.append(0.5 * (w.max() - w.min()) / H_CORTEX)
        profiles.append(w)
        if amps[-1] > 3.0:  # far past the linear range
            break
    return np.array(times), np.array(amps), np.array(profiles)


# ---------------------------------------------------------------------------------------
# The nonlinear gridfold run (or a cached one).
# ---------------------------------------------------------------------------------------
def run_gridfold(gamma_g, tau_end, cells_per_thickness, out: Path):
    """Run (or reuse) gridfold with the band imperfection; profiles at snapshots 0.0025 apart."""
    from gridfold.analysis import surface_deflection
    from gridfold.grids import rectangle_grid
    from gridfold.growth import BandImperfection, GrowthLaw
    from gridfold.mechanics import Material, rectangle_conditions
    from gridfold.simulation import GrowthSetup, RunSettings, run_growth

    grid = rectangle_grid(cells_per_thickness=cells_per_thickness)
    if not (out / "fields.h5").exists():
        setup = GrowthSetup(
            grid,
            Material(1.0, 100.0),
            GrowthLaw(gamma_g),
            [BandImperfection()],
            rectangle_conditions(),
            H_CORTEX,
        )
        snaps = tuple(np.round(np.arange(0.0025, tau_end + 1e-9, 0.0025), 4))
        settings = RunSettings(
            tau_end, snapshots=snaps, stop_fold_amplitude=1.0, progress=False, viscosity=0.0
        )
        run_growth(setup, settings, out)
    stored = RunFields.read(out)
    times, disp = stored.times, stored.displacement
    nodes = grid.node_positions
    x = nodes[grid.surface_nodes, 0]
    profiles = np.array([surface_deflection(grid, nodes + d) for d in disp])
    amps = 0.5 * (profiles.max(axis=1) - profiles.min(axis=1)) / H_CORTEX
    profiles = np.vstack([np.zeros_like(x), profiles])
    return np.concatenate([[0.0], times]), np.concatenate([[0.0], amps]), x, profiles


def measures(times, amps, x, profiles):
    """Onset τ, amplitude at the seed end, wavelength (h) and the profile used for it."""
    tau_on, a0 = onset_tau(times, amps)
    i = shape_at(times, amps, profiles)
    lam = sulcus_spacing(x, profiles[i])
    return {
        "tau_onset": tau_on,
        "amp_seed_end": a0,
        "shape_tau": float(times[i]),
        "shape_amp": float(amps[i]),
        "wavelength_h": None if lam is None else lam / H_CORTEX,
        "profile": profiles[i],
    }


def fmt(v, spec=".3f"):
    return "—" if v is None else format(v, spec)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one coarse case (Γ_G = 2.5e-3)")
    parser.add_argument("--out", default="cross_validation_out")
    parser.add_argument("--gridfold-cache", default=None, help="dir with gf_<Γ_G>_<cells>/")
    parser.add_argument("--plot", default=None, help="PNG of the early fold shapes")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cache = Path(args.gridfold_cache) if args.gridfold_cache else out

    from gridfold.theory import critical_stress_over_mu, wavelength_over_thickness

    if args.quick:
        cases = [(2.5e-3, 0.3, 0.004)]
        gf_cells, fipy_cells, n_modes = 2, 8, 32
    else:
        cases = [(2.5e-2, 0.54, 0.005), (2.5e-3, 0.3, 0.002), (2.5e-4, 0.1, 0.0005)]
        gf_cells, fipy_cells, n_modes = 4, 16, 40
    x = np.linspace(-1.0, 1.0, 801)
    rows, shapes = [], []
    for gamma_g, tau_end, dtau in cases:
        t0 = time.time()
        ft, fa, fp = run_fipy(gamma_g, tau_end, dtau, n_modes, fipy_cells, x)
        fm = measures(ft, fa, x, fp)
        t_fipy = time.time() - t0
        t0 = time.time()
        gt, ga, gx, gp = run_gridfold(
            gamma_g, tau_end, gf_cells, cache / f"gf_{gamma_g:g}_{gf_cells}"
        )
        gm = measures(gt, ga, gx, gp)
        t_gf = time.time() - t0
        # eq 12's critical stress, reached at τ = σ / 4μ (appendix A.1), and eq 11
        row = {
            "gamma_g": gamma_g,
            "fipy": {k: v for k, v in fm.items() if k != "profile"},
            "gridfold": {k: v for k, v in gm.items() if k != "profile"},
            "eq11_wavelength_h": float(wavelength_over_thickness(gamma_g, 1.0)),
            "eq12_tau": float(critical_stress_over_mu(gamma_g, 1.0)) / 4.0,
            "seconds": {"fipy": t_fipy, "gridfold": t_gf},
        }
        rows.append(row)
        shapes.append((gamma_g, x, fm["profile"], gx, gm["profile"], fm, gm))
        print(json.dumps(row), flush=True)
    table = [
        "| Γ_G | onset τ FiPy | onset τ gridfold | Δ onset | τ_cr eqs 11-12 | λ/h FiPy | "
        "λ/h gridfold | Δ λ | λ/h eq 11 | A(τ=0.01)/h FiPy / gridfold |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        f, g = r["fipy"], r["gridfold"]
        d_on = None
        if f["tau_onset"] and g["tau_onset"]:
            d_on = 100 * (f["tau_onset"] / g["tau_onset"] - 1)
        d_lam = None
        if f["wavelength_h"] and g["wavelength_h"]:
            d_lam = 100 * (f["wavelength_h"] / g["wavelength_h"] - 1)
        table.append(
            f"| {r['gamma_g']:.1e} | {fmt(f['tau_onset'])} | {fmt(g['tau_onset'])} | "
            f"{fmt(d_on, '+.1f')} % | {r['eq12_tau']:.3f} | {fmt(f['wavelength_h'], '.1f')} | "
            f"{fmt(g['wavelength_h'], '.1f')} | {fmt(d_lam, '+.1f')} % | "
            f"{r['eq11_wavelength_h']:.1f} | {f['amp_seed_end']:.3f} / {g['amp_seed_end']:.3f} |"
        )
    text = "\n".join(table)
    print(text)
    (out / "table.md").write_text(text + "\n")
    (out / "results.json").write_text(json.dumps(rows, indent=1))
    if args.plot or not args.quick:
        plot_shapes(shapes, Path(args.plot or out / "cross-validation-shapes.png"))
    return rows


def plot_shapes(shapes, path: Path):
    """Overlay the surface profiles of both models, each normalised to unit peak height."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(shapes), 1, figsize=(7, 2.4 * len(shapes)), squeeze=False)
    for ax, (gamma_g, x, wf, gx, wg, fm, gm) in zip(axes[:, 0], shapes, strict=True):
        ax.plot(x, wf / np.abs(wf).max(), label=f"FiPy linearized (τ={fm['shape_tau']:.3f})")
        ax.plot(gx, wg / np.abs(wg).max(), "--", label=f"gridfold (τ={gm['shape_tau']:.3f})")
        ax.set_title(f"Γ_G = {gamma_g:.1e}: fold amplitude ≈ {SHAPE_AMPLITUDE} h", fontsize=9)
        ax.set_ylabel("w / max|w|")
        ax.legend(fontsize=7, loc="lower right")
    axes[-1, 0].set_xlabel("x")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
