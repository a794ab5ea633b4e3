"""``gridfold stability SCENE --tau T ...``: the growth-rate spectrum of a scene's grid.

At each requested tau the scene's grid is equilibrated in its unfolded state (cortex growth
of eq 9 or 16, core log G = 0; effects that seed the core are not applied) and linearized:
with a stress-dependent core (eq 10) the fastest-growing modes of log G
(:mod:`gridfold.analysis.growth_spectrum`; on the rectangle the rate of every Fourier mode
n = 1 .. L/(2h), i.e. wavelengths >= 4h), with an elastic core the modes of
K v = lambda M v nearest zero (:mod:`gridfold.analysis.bifurcation`). It writes
``stability.json`` (one row per tau and mode: rate or eigenvalue, wavelength, wavenumber)
and ``stability.png`` (rate against wavenumber) into ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .analysis.bifurcation import spectrum
from .analysis.growth_spectrum import equilibrium_at, growth_spectrum, modal_growth_rates
from .growth import GrowthModel, StressDrivenGrowth
from .io.atomic import write_json_atomic
from .scene import SceneError, load_scene
from .scene.build import build_setup


def spectrum_rows(scene, taus, count: int = 6) -> list[dict]:
    """One row per tau and mode (see the module docstring)."""
    setup, _settings = build_setup(scene)
    cortex_effects = [e for e in setup.effects if not e.needs_core_growth]
    model = GrowthModel(setup.grid, setup.material, setup.law, cortex_effects)
    pde = StressDrivenGrowth(model, setup.conditions)
    h = setup.cortex_thickness
    rows = []
    for tau in taus:
        equilibrium_at(pde, tau)
        if model.growing.any() and setup.grid.mapping.is_flat:
            # the rectangle: every Fourier mode n = 1 .. 2L/(4h) (wavelengths >= 4h)
            length = float(np.ptp(setup.grid.node_positions[:, 0]))
            numbers = range(1, max(2, int(length / (2 * h) + 1e-9)) + 1)
            rates = modal_growth_rates(pde, tau, numbers)
            modes = [(r.rate, 2 * np.pi / r.wavenumber) for r in rates]
            kind = "growth_rate"
        elif model.growing.any():
            modes = [(m.rate, m.wavelength) for m in growth_spectrum(pde, tau, count)]
            kind = "growth_rate"
        else:
            found = spectrum(pde.op, pde.u, count).modes
            modes = [(m.eigenvalue, m.wavelength) for m in found]
            kind = "tangent_eigenvalue"
        for rank, (value, wavelength) in enumerate(modes):
            rows.append(
                {
                    "tau": float(tau),
                    "rank": rank,
                    "kind": kind,
                    "value": float(value),
                    "wavelength": None if wavelength is None else float(wavelength),
                    "wavelength_over_h": None if wavelength is None else float(wavelength / h),
                    "wavenumber": None if wavelength is None else float(2 * np.pi / wavelength),
                }
            )
    return rows


def plot_rows(rows: list[dict], path) -> None:
    """Rate (or eigenvalue) against wavenumber, one series per tau."""
    import matplotlib.pyplot as plt

    from .io.atomic import _atomic

    fig, ax = plt.subplots(figsize=(5, 3.5))
    for tau in sorted({r["tau"] for r in rows}):
        pts = sorted(
            (r["wavenumber"], r["value"]) for r in rows if r["tau"] == tau and r["wavenumber"]
        )
        if pts:
            k, v = zip(*pts, strict=True)
            ax.plot(k, v, "o-", label=f"tau = {tau:g}")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("wavenumber k")
    ax.set_ylabel(
        "growth rate per unit tau" if rows and rows[0]["kind"] == "growth_rate" else "lambda"
    )
    ax.legend()
    fig.tight_layout()
    _atomic(Path(path), lambda tmp: fig.savefig(tmp, format="png", dpi=120))
    plt.close(fig)


def _command(args: argparse.Namespace) -> int:
    try:
        scene = load_scene(args.scene, args.set)
    except SceneError as err:
        print(f"gridfold stability: error: {err}")
        return 2
    if any(not t >= 0 for t in args.tau):
        print(f"gridfold stability: error: --tau values must be >= 0, got {args.tau}")
        return 2
    rows = spectrum_rows(scene, args.tau, args.count)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "stability.json", {"scene": args.scene, "rows": rows})
    plot_rows(rows, out / "stability.png")
    for r in rows:
        wl = "-" if r["wavelength_over_h"] is None else f"{r['wavelength_over_h']:.4g}"
        print(f"tau {r['tau']:<8g} mode {r['rank']}  {r['kind']} {r['value']:.6g}  lambda/h {wl}")
    print(f"wrote {out / 'stability.json'} and {out / 'stability.png'}")
    return 0


def add_parser(sub) -> argparse.ArgumentParser:
    """Register ``stability`` on the CLI's subparsers."""
    parser = sub.add_parser("stability", help="growth-rate spectrum / critical modes at tau")
    parser.add_argument("scene", help="a scene file or a built-in name")
    parser.add_argument("--tau", type=float, nargs="+", required=True, help="tau values")
    parser.add_argument(
        "--count", type=int, default=6, help="modes per tau on curved grids or elastic cores"
    )
    parser.add_argument("--out", default="stability", help="output folder")
    parser.add_argument(
        "--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override"
    )
    parser.set_defaults(func=_command)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command alone: ``python -m gridfold.stability_command SCENE --tau ...``."""
    parser = argparse.ArgumentParser(prog="gridfold")
    sub = parser.add_subparsers(dest="command", required=True)
    add_parser(sub)
    args = parser.parse_args(["stability", *(argv or [])])
    return args.func(args)


if __name__ == "__main__":
    import sys

    sys.exit(main(sys.argv[1:]))
