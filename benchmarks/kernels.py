"""Cost per cell and evaluation of gridfold's Numba kernels, against their floating-point work.

Kernels, on the grid of a scene (default: the default scene, 160 x 28 cells):

- ``energy``: :meth:`HyperelasticOperator.energy` (the cell energy only);
- ``residual``: :meth:`HyperelasticOperator.residual` (energy and gradient);
- ``linearize``: :meth:`HyperelasticOperator.linearize` (energy, gradient and Hessian, written
  into the CSR tangent);
- ``step residual``, ``step linearize``: :class:`~gridfold.growth.implicit.ImplicitGrowthStep`
  (:mod:`gridfold.growth.step_kernel`): the local backward-Euler growth update of every core
  cell, then the residual (and the condensed tangent), as a Newton iteration of a growth step
  calls them.

The state is the reference grid with a grown cortex (G_t = 1.1) and a seeded random
displacement of 2 % of the smallest cell size; the growth step runs from G = 1 in the core
over dtau = 0.01. The step kernels alternate between two such states, so each evaluation's
local Newton starts from the other's solution, as in a Newton solve (2 local iterations per
core cell; a repeated evaluation at one state would need one).

Each time is the median over ``--repeats`` evaluations after an untimed one, in ns per cell:
the CPU time of the process (``process_time``, all threads: what the evaluation costs, which a
shared machine distorts less than wall time) and, for the parallel run, the wall time
(``perf_counter``); serial, and with ``--threads N`` (Numba threads, the parallel
assembly) also in parallel. The flop estimate per cell
is counted from the kernel code for plane strain (:func:`flop_estimate`, the docstring there
gives the count); GFLOP/s is that estimate over the measured time.

    python benchmarks/kernels.py                       # default scene, serial and 2 threads
    python benchmarks/kernels.py --scene fig6a --threads 1 --json k.json --plot k.png
    python benchmarks/kernels.py --set grid.quadrature=2x2    # the 2x2 Gauss rule
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported

import argparse
import json
import statistics
import time

import numba
import numpy as np

from gridfold.grids import CORTEX
from gridfold.growth import GrowthModel
from gridfold.growth.implicit import ImplicitGrowthStep
from gridfold.mechanics import HyperelasticOperator
from gridfold.scene import load_scene
from gridfold.scene.build import build_setup

KERNELS = ("energy", "residual", "linearize", "step residual", "step linearize")

# Flops of one plane-strain cell evaluation, counted from the loops of mechanics/kernels.py,
# mechanics/primitives.py, mechanics/growth_derivatives.py and growth/step_kernel.py (a
# multiply-add counts 2, the zeros a loop skips are not counted; pow, exp: 1 each).
_CENTRE_J0 = 24 + 32 + 33 + 80  # metric, F at the centre, invariants, dJ0/dx = B^T dJ
_POINT_ENERGY = 32 + 33 + 66 + 2  # F_q, invariants, phi and its derivatives, sum
_POINT_GRADIENT = 160 + 56  # B^T ds, B^T dJ, the gradient sum
_POINT_HESSIAN = 40 + 256 + 168 + 32  # rank-2 vectors and update, curvature blocks, J0 vector
_CENTRE_HESSIAN = 384 + 168 + 64  # the J0 rank terms, the centre's d2J blocks, their spread
_LOCAL_ITERATION = 180  # closed-form centre stress, its 2 growth derivatives, the 2x2 update
_STRESS_DX = 8 * 92  # the 8 node-coordinate derivatives of the centre stress
_POINT_MIXED = 420  # d2E/dx dG in the energy's Gauss loop: 2 growth directions per point
_CONDENSE = 96 + 256  # dG/dx and the rank-2 update of the tangent


def flop_estimate(
    kernel: str, growing_fraction: float, local_iterations: int = 2, n_gauss: int = 4
) -> float:
    """Floating-point operations of one cell evaluation of ``kernel`` (plane strain), with
    ``n_gauss`` Gauss points per cell (4: the 2x2 rule, 2: the 1x2 rule).

    With 4 points: energy = J0 at the centre (169) + 4 Gauss points x 133 = 701; residual adds
    4 x 216 (B^T ds, B^T dJ and the gradient sum) = 1565; linearize
    adds per Gauss point 296 (the rank-2 terms of the (s, J) second derivatives in x-space:
    their two vectors and the 8 x 8 update) + 168 (phi_s d2s/dx2 and phi_J d2J/dx2 in 4 x 4
    node blocks) + 32 (the J0 cross vector), and once 384 (the rank terms in dJ0/dx) + 168 + 64
    (the centre's d2J0/dx2 in the same blocks, the blocks spread over the 8 x 8 Hessian)
    = 4165. The growth step adds, per core cell, 180 per local Newton iteration (the
    closed-form centre stress, its growth derivatives, the 2x2 update) and for the tangent 736
    (the stress's x-derivatives), 4 x 420 (d2E/dx dG, in the Gauss loop) and 352 (the
    condensation). ``growing_fraction`` of the cells are core cells.
    """
    energy = _CENTRE_J0 + n_gauss * _POINT_ENERGY
    residual = energy + n_gauss * _POINT_GRADIENT
    tangent = residual + n_gauss * _POINT_HESSIAN + _CENTRE_HESSIAN
    local = local_iterations * _LOCAL_ITERATION
    mixed = n_gauss * _POINT_MIXED
    return {
        "energy": energy,
        "residual": residual,
        "linearize": tangent,
        "step residual": residual + growing_fraction * local,
        "step linearize": tangent + growing_fraction * (local + _STRESS_DX + mixed + _CONDENSE),
    }[kernel]


def build(scene_name: str, parallel: bool, seed: int = 0, overrides=()):
    """The operator (with the scene's Gauss rule), the growth step and two nearby deformed
    states of ``scene_name`` with ``overrides`` (``KEY=VALUE``)."""
    scene = load_scene(scene_name, overrides)
    setup, _ = build_setup(scene)
    grid = setup.grid
    op = HyperelasticOperator(
        grid, setup.material, setup.conditions, parallel=parallel, quadrature=setup.quadrature
    )
    growth_t = np.where(grid.cell_material == CORTEX, 1.1, 1.0)
    op.set_growth(1.0, growth_t)
    model = GrowthModel(grid, setup.material, setup.law, setup.effects)
    step = ImplicitGrowthStep(op, model)
    step.prepare(np.column_stack([np.zeros(grid.n_cells), np.log(growth_t)]), 0.01, 0.01)
    rng = np.random.default_rng(seed)
    u0 = op.free_vector(op.reference_positions())
    scale = 0.02 * op.min_cell_size
    states = [u0 + scale * rng.standard_normal(u0.shape) for _ in range(2)]
    return op, step, states, float(model.growing.mean())


def evaluations(op, step, states):
    """The kernel evaluations by name (each a callable of the evaluation's index)."""
    growth = (op.growth_r.copy(), op.growth_t.copy())

    def plain(method):
        def call(k):
            op.growth_r, op.growth_t = growth  # the growth step overwrites them
            return method(states[k % 2])

        return call

    return {
        "energy": plain(op.energy),
        "residual": plain(op.residual),
        "linearize": plain(op.linearize),
        "step residual": lambda k: step.energy_residual(states[k % 2]),
        "step linearize": lambda k: step.linearize(states[k % 2]),
    }


def time_kernels(scene: str, parallel: bool, repeats: int, overrides=()) -> dict:
    op, step, states, growing = build(scene, parallel, overrides=overrides)
    results = {}
    for name, call in evaluations(op, step, states).items():
        call(0)  # untimed: compiles or loads the kernel
        cpu, wall = [], []
        for k in range(1, repeats + 1):
            t0, c0 = time.perf_counter(), time.process_time()
            call(k)
            cpu.append(time.process_time() - c0)
            wall.append(time.perf_counter() - t0)
        flops = flop_estimate(name, growing, n_gauss=op.geometry.n_gauss)
        ns = statistics.median(cpu) / op.grid.n_cells * 1e9
        results[name] = {
            "cpu_s": statistics.median(cpu),
            "wall_s": statistics.median(wall),
            "ns_per_cell": ns,
            "wall_ns_per_cell": statistics.median(wall) / op.grid.n_cells * 1e9,
            "flops": flops,
            "gflops": flops / ns,
        }
    return {
        "cells": op.grid.n_cells,
        "growing_fraction": growing,
        "quadrature": op.quadrature,
        "kernels": results,
    }


def print_table(runs: dict) -> None:
    """One row per kernel: flops per cell, then per run the CPU ns per cell and the GFLOP/s
    they imply; a parallel run also gets its wall ns per cell and the GFLOP/s of that wall
    time (the rate the threads reach together)."""
    names = list(runs)
    head = f"{'kernel':<15} {'flops/cell':>10} {'serial CPU ns':>14} {'GFLOP/s':>8}"
    for n in names[1:]:
        head += f" {n + ' CPU ns':>17} {n + ' wall ns':>17} {'GFLOP/s (wall)':>15}"
    print(head)
    first = runs[names[0]]["kernels"]
    for kernel in KERNELS:
        k = first[kernel]
        row = f"{kernel:<15} {k['flops']:>10.0f} {k['ns_per_cell']:>14.0f} {k['gflops']:>8.2f}"
        for n in names[1:]:
            k = runs[n]["kernels"][kernel]
            wall_gflops = k["flops"] / k["wall_ns_per_cell"]
            row += f" {k['ns_per_cell']:>17.0f} {k['wall_ns_per_cell']:>17.0f} {wall_gflops:>15.2f}"
        print(row)


def plot(runs: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.8))
    width = 0.8 / len(runs)
    for j, (name, run) in enumerate(runs.items()):
        values = [run["kernels"][k]["ns_per_cell"] for k in KERNELS]
        ax.bar(np.arange(len(KERNELS)) + j * width, values, width, label=name)
    ax.set_xticks(np.arange(len(KERNELS)) + 0.4 - width / 2, KERNELS, fontsize=8)
    ax.set_ylabel("ns per cell and evaluation")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="default", help="scene whose grid is used")
    parser.add_argument("--threads", type=int, default=2, help="Numba threads of the parallel run")
    parser.add_argument("--repeats", type=int, default=15, help="timed evaluations per median")
    parser.add_argument("--json", metavar="FILE", help="write the results to FILE")
    parser.add_argument("--plot", metavar="FILE", help="bar chart of ns per cell to FILE")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="scene override"
    )
    args = parser.parse_args()
    numba.set_num_threads(1)
    runs = {"serial": time_kernels(args.scene, False, args.repeats, args.set)}
    if args.threads > 1:
        numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
        runs[f"{numba.get_num_threads()} threads"] = time_kernels(
            args.scene, True, args.repeats, args.set
        )
    cells, growing = runs["serial"]["cells"], runs["serial"]["growing_fraction"]
    print(
        f"scene {args.scene} {' '.join(args.set)}: {cells} cells, {growing:.0%} growing "
        f"(core), {runs['serial']['quadrature']} Gauss rule, numba {numba.__version__}"
    )
    print_table(runs)
    print(
        "ns: median time of one evaluation over the number of cells (CPU: all threads);\n"
        "GFLOP/s: the flop estimate per cell (plane strain, see flop_estimate) over serial CPU ns\n"
        "(parallel: over wall ns, all threads together)"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"scene": args.scene, "repeats": args.repeats, "runs": runs}, f, indent=1)
    if args.plot:
        plot(runs, args.plot)


if __name__ == "__main__":
    main()
