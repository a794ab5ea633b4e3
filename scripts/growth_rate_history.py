"""The tau-history of the fastest-growing wavelength during a run, against the wavelength the
run selects (docs/stability.md, "Against the measured λ").

A gridfold run of the paper's rectangle (L = 2, H = 1, h = 0.05, β = 1, κ/μ = 100,
Γ_G = 2.5e-3, the band imperfection of eq 13, no viscosity, stopped at a fold amplitude of
1 h: the run of docs/cross-validation.md) stores its state every ``--every`` in τ and at the
onset computes its own spectrum (``run.onset_spectrum``). At each stored state the run's
equilibrium is rebuilt from ``fields.h5`` and linearized
(:func:`gridfold.analysis.growth_spectrum.rate_spectrum`: the rate of every Fourier mode
n = 1 .. L/(2h) of log G, wavelength 2L/n); the fastest-growing wavelength is the peak of a
parabola through the three largest rates in k (between the admissible 2L/n). Beside it: the
same on the continuum (``gridfold.linearized.exact.growth_rate`` of the flat state, peak
located by a bounded scalar search in k), and what the run shows at that τ: the fold
amplitude and the sulcus spacing nearest the middle (``measure_folds``). Last, the most
amplified mode: the n with the largest ∫_0^τ rate_n dτ' over the sampled states
(trapezoids), the mode a flat seed spectrum would have grown most by τ.

Prints a table and writes ``growth_rate_history.png`` and ``growth_rate_history.json`` into
``--out``. 297 CPU s at the default 3 cells across the cortex (the table in
docs/stability.md); ``--cells 1 --every 0.05`` (29 CPU s) is the quick check the test suite
runs.

    MPLBACKEND=agg python scripts/growth_rate_history.py [--cells 3] [--every 0.02] [--out DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from scipy.optimize import minimize_scalar

from gridfold.analysis.folds import measure_folds
from gridfold.analysis.growth_spectrum import rate_spectrum
from gridfold.grids import rectangle_grid
from gridfold.growth import BandImperfection, GrowthLaw, GrowthModel, StressDrivenGrowth
from gridfold.io import write_json_atomic
from gridfold.io.fields import RunFields
from gridfold.linearized import exact
from gridfold.linearized.model import LinearizedProblem
from gridfold.mechanics import Material, rectangle_conditions
from gridfold.simulation import GrowthSetup, RunSettings, run_growth

GAMMA_G, H, LENGTH, DEPTH, BULK = 2.5e-3, 0.05, 2.0, 1.0, 100.0


def over_h(length: float | None) -> float | None:
    return None if length is None else length / H


def fmt(value, spec: str) -> str:
    """``value`` formatted, "-" for None or NaN."""
    return "-" if value is None or not np.isfinite(value) else format(value, spec)


def peak_wavelength(wavenumbers: np.ndarray, rates: np.ndarray) -> float:
    """Wavelength at the vertex of the parabola through the largest rate and its two
    neighbours in k (the largest rate's own wavelength at an end of the range)."""
    i = int(np.argmax(rates))
    if i == 0 or i == len(rates) - 1:
        return float(2 * np.pi / wavenumbers[i])
    k, r = wavenumbers[i - 1 : i + 2], rates[i - 1 : i + 2]
    a, b, _ = np.polyfit(k, r, 2)
    return float(2 * np.pi / (-b / (2 * a)))


def exact_fastest(problem: LinearizedProblem, tau: float, k_grid: np.ndarray):
    """(rate, wavelength) of the fastest-growing mode of the continuum at tau, or NaNs if
    none grows."""
    rates = np.array([exact.growth_rate(problem, k, tau) for k in k_grid])
    if np.all(np.isnan(rates)):
        return np.nan, np.nan
    i = int(np.nanargmax(rates))
    lo, hi = k_grid[max(i - 1, 0)], k_grid[min(i + 1, len(k_grid) - 1)]
    best = minimize_scalar(
        lambda k: -exact.growth_rate(problem, k, tau), bounds=(lo, hi), method="bounded"
    )
    return float(-best.fun), float(2 * np.pi / best.x)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=3, help="cells across the cortex")
    parser.add_argument("--every", type=float, default=0.02, help="τ between sampled states")
    parser.add_argument("--out", default="growth_rate_history", help="output folder")
    args = parser.parse_args(argv)
    out = Path(args.out)
    cpu = time.process_time()

    grid = rectangle_grid(LENGTH, DEPTH, H, args.cells)
    setup = GrowthSetup(
        grid,
        Material(1.0, BULK),
        GrowthLaw(GAMMA_G),
        [BandImperfection()],
        rectangle_conditions(),
        H,
    )
    snapshots = tuple(np.round(np.arange(0.0, 1.0, args.every), 6))
    settings = RunSettings(
        1.0,
        snapshots=snapshots,
        stop_fold_amplitude=1.0,
        onset_spectrum=True,
        viscosity=0.0,
        progress=False,
    )
    result = run_growth(setup, settings, out / "run")
    cpu_run = time.process_time() - cpu
    stored = RunFields.read(out / "run")

    model = GrowthModel(grid, setup.material, setup.law, setup.effects)
    pde = StressDrivenGrowth(model, setup.conditions, quadrature=setup.quadrature)
    problem = LinearizedProblem(GAMMA_G, 1.0, H, LENGTH, DEPTH, BULK)
    k_grid = np.pi / LENGTH * np.arange(2, 25)  # the modes n = 2 .. 24 of the rectangle
    rows = []
    for k, tau in enumerate(stored.times):
        pde.u = pde.op.free_vector(stored.positions(k))
        pde.equilibrate(stored.field(k, "G_r"), stored.field(k, "G_t"))
        found = rate_spectrum(pde, float(tau), H)
        wavenumbers = 2 * np.pi / found.wavelengths
        folds = measure_folds(grid, stored.positions(k), H)
        exact_rate, exact_wavelength = exact_fastest(problem, float(tau), k_grid)
        rows.append(
            {
                "tau": float(tau),
                "fold_amplitude_over_h": folds.fold_amplitude / H,
                "fastest_n": round(2 * LENGTH / found.fastest_wavelength)
                if found.fastest_rate > 0
                else None,
                "fastest_rate": found.fastest_rate,
                "fastest_wavelength_over_h": found.fastest_wavelength / H,
                "peak_wavelength_over_h": peak_wavelength(wavenumbers, found.rates) / H
                if found.fastest_rate > 0
                else np.nan,
                "exact_fastest_rate": exact_rate,
                "exact_fastest_wavelength_over_h": exact_wavelength / H,
                "run_wavelength_over_h": None
                if folds.wavelength_spacing is None
                else folds.wavelength_spacing / H,
                "max_leak": float(found.leaks.max()),
                "rates": found.rates.tolist(),
                "wavelengths_over_h": (found.wavelengths / H).tolist(),
            }
        )
    # the most amplified mode by each tau: the largest integral of the rate over the samples
    taus = np.array([r["tau"] for r in rows])
    rates = np.array([r["rates"] for r in rows])
    gains = np.concatenate(
        [
            np.zeros((1, rates.shape[1])),
            np.cumsum(0.5 * np.diff(taus)[:, None] * (rates[1:] + rates[:-1]), axis=0),
        ]
    )
    for r, gain in zip(rows, gains, strict=True):
        best = int(np.argmax(gain))
        grown = gain[best] > 0
        r["most_amplified_wavelength_over_h"] = r["wavelengths_over_h"][best] if grown else None
        r["most_amplified_gain"] = float(gain[best]) if grown else None
    onset = result.onset_spectrum
    cpu_total = time.process_time() - cpu
    summary = {
        "cells_per_thickness": args.cells,
        "tau_onset": result.tau_onset,
        "tau_final": result.tau_final,
        "stop_reason": result.stop_reason,
        "final_wavelength_over_h": over_h(
            measure_folds(grid, result.positions, H).wavelength_spacing
        ),
        "onset_spectrum_tau": onset["onset_spectrum_tau"],
        "onset_fastest_growing_wavelength_over_h": over_h(
            onset["onset_fastest_growing_wavelength"]
        ),
        "onset_spectrum_leak": onset["onset_spectrum_leak"],
        "cpu_run_s": cpu_run,
        "cpu_total_s": cpu_total,
    }
    write_json_atomic(out / "growth_rate_history.json", {"summary": summary, "rows": rows})

    print(
        "| τ | fold amplitude / h | fastest n | its rate | λ_fast/h (2L/n) | λ_fast/h (peak) "
        "| exact λ_fast/h | exact rate | most amplified λ/h (∫ rate dτ) "
        "| run's λ/h (sulcus spacing) | leak |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['tau']:.2f} | {r['fold_amplitude_over_h']:.3g} | {r['fastest_n'] or '-'} "
            f"| {r['fastest_rate']:.2f} "
            f"| {fmt(r['fastest_wavelength_over_h'] if r['fastest_n'] else None, '.2f')} "
            f"| {fmt(r['peak_wavelength_over_h'], '.2f')} "
            f"| {fmt(r['exact_fastest_wavelength_over_h'], '.2f')} "
            f"| {fmt(r['exact_fastest_rate'], '.2f')} "
            f"| {fmt(r['most_amplified_wavelength_over_h'], '.2f')} "
            f"(gain {fmt(r['most_amplified_gain'], '.2f')}) "
            f"| {fmt(r['run_wavelength_over_h'], '.2f')} "
            f"| {r['max_leak']:.1e} |"
        )
    print(
        f"onset (0.1 h) at τ = {fmt(summary['tau_onset'], '.4f')}; the run's spectrum at the "
        f"first state past it (τ = {fmt(summary['onset_spectrum_tau'], '.4f')}): λ_fast/h = "
        f"{fmt(summary['onset_fastest_growing_wavelength_over_h'], '.2f')} (leak "
        f"{fmt(summary['onset_spectrum_leak'], '.1e')}); run stopped at τ = "
        f"{summary['tau_final']:.4f} ({summary['stop_reason']}), λ/h = "
        f"{fmt(summary['final_wavelength_over_h'], '.2f')}"
    )
    print(f"CPU: run {cpu_run:.0f} s, total {cpu_total:.0f} s")

    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    colours = plt.cm.viridis(np.linspace(0, 1, len(rows)))
    for r, colour in zip(rows, colours, strict=True):
        left.plot(
            r["wavelengths_over_h"], r["rates"], ".-", color=colour, label=f"τ = {r['tau']:.2f}"
        )
    left.set_xscale("log")
    left.set_xlabel("λ/h = 2L/(n h)")
    left.set_ylabel("growth rate per unit τ")
    left.axhline(0, color="0.6", lw=0.8)
    left.legend(fontsize=6, ncol=2)
    right.plot(taus, [r["peak_wavelength_over_h"] for r in rows], "o-", label="fastest (grid)")
    right.plot(
        taus, [r["exact_fastest_wavelength_over_h"] for r in rows], "s--", label="fastest (exact)"
    )
    right.plot(
        taus,
        [
            np.nan if r["run_wavelength_over_h"] is None else r["run_wavelength_over_h"]
            for r in rows
        ],
        "^-",
        label="run: sulcus spacing",
    )
    right.plot(
        taus,
        [
            np.nan
            if r["most_amplified_wavelength_over_h"] is None
            else r["most_amplified_wavelength_over_h"]
            for r in rows
        ],
        "v:",
        label="most amplified (∫ rate dτ)",
    )
    if summary["tau_onset"] is not None:
        right.axvline(summary["tau_onset"], color="0.5", ls=":", label="onset (0.1 h)")
    right.set_xlabel("τ")
    right.set_ylabel("λ/h")
    right.legend(fontsize=8)
    amplitude = right.twinx()
    right.set_ylim(0, 30)
    grown = [r for r in rows if r["fold_amplitude_over_h"] > 0]
    amplitude.semilogy(
        [r["tau"] for r in grown], [r["fold_amplitude_over_h"] for r in grown], color="0.7", lw=0.8
    )
    amplitude.set_ylabel("fold amplitude / h (grey)")
    figure.tight_layout()
    figure.savefig(out / "growth_rate_history.png", dpi=130)
    print(f"wrote {out / 'growth_rate_history.json'} and {out / 'growth_rate_history.png'}")


if __name__ == "__main__":
    main()
