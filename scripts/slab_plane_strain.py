"""Cross-check the slab against the 2D model: a slab one cell wide is the plane-strain run.

The scene (default: the built-in default, figure 2 row 2) runs twice: as given (the 2D
plane-strain rectangle) and as a slab one cell wide with symmetric sides, so u_y = 0 at
every node, and G_t acting along x only (``GrowthSetup.grows_y`` all False: then the
growth law's tangential stress is sigma_xx, as in 2D). The two discretisations differ in
the F-bar form (2D plane strain scales the in-plane F by (J0/J)^(1/2), the hexahedron all of
F by (J0/J)^(1/3); J0 is the same on these box cells), an O(h^2) difference. Prints the
onset tau (fold amplitude 0.1 h), tau at the stop and lambda of both, and their relative
differences, and writes them as JSON.

    python scripts/slab_plane_strain.py --json slab_plane_strain.json [--scene NAME]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from gridfold.analysis.folds import measure_folds
from gridfold.scene import load_scene
from gridfold.scene.build import build_setup
from gridfold.simulation import run_growth


def slab_data(scene_dict: dict) -> dict:
    """The scene as a slab one cell wide (symmetric sides, no contact term)."""
    data = json.loads(json.dumps(scene_dict))
    geometry = data["geometry"]
    grid = data["grid"]
    cell = grid["aspect_ratio"] * geometry["cortex_thickness"] / grid["cells_per_thickness"]
    data["geometry"] = {
        "kind": "slab",
        "length": geometry["length"],
        "width": cell,
        "core_depth": geometry["core_depth"],
        "cortex_thickness": geometry["cortex_thickness"],
        "sides": "symmetric",
    }
    grid["quadrature"] = "auto"  # the hexahedra's 2x2x2
    data["contact"] = {"enabled": False}
    data["output"] = {"paraview": False, "figures": False, "animation": False}
    return data


def section_positions(grid, positions: np.ndarray) -> np.ndarray:
    """The slab's nodes on the plane y = 0 as the 2D rectangle's node positions: node
    (i, k) at index i (nz + 1) + k, x shifted to the rectangle's [-L/2, L/2]."""
    index = grid.node_index(np.arange(len(grid.x_nodes))[:, None], 0, np.arange(len(grid.z_nodes)))
    section = np.asarray(positions)[index.reshape(-1)][:, [0, 2]].copy()
    section[:, 0] -= 0.5 * grid.length
    return section


def run(scene, out, plane_strain_slab: bool, plane=None) -> dict:
    setup, settings = build_setup(scene)
    if plane_strain_slab:
        setup.grows_y = np.zeros(setup.grid.n_cells, dtype=bool)
    start = time.process_time()
    result = run_growth(setup, settings, out)
    cpu = time.process_time() - start
    if plane_strain_slab:  # the y = 0 plane of the slab, measured as the 2D grid is
        grid2d = build_setup(plane)[0].grid
        positions = section_positions(setup.grid, result.positions)
    else:
        grid2d, positions = setup.grid, result.positions
    folds = measure_folds(grid2d, positions, setup.cortex_thickness)
    return {
        "tau_onset": result.tau_onset,
        "tau_final": result.tau_final,
        "wavelength": folds.wavelength_spacing,
        "dofs": result.dofs,
        "cpu_s": cpu,
        "z_nodes": [float(z) for z in _vertical_nodes(setup.grid)],
    }


def _vertical_nodes(grid) -> np.ndarray:
    """The node heights of the grid's first column (2D: y; slab: z)."""
    if grid.dimension == 3:
        return grid.z_nodes
    return np.unique(np.round(grid.node_positions[:, 1], 12))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="default", help="preset name or TOML file")
    parser.add_argument("--runs", default="slab-plane-strain-runs", help="run folders")
    parser.add_argument("--json", help="write the results here")
    args = parser.parse_args(argv)
    plane = load_scene(args.scene)
    data = plane.to_dict()
    # the slab's hexahedra integrate like 2x2 quads in the x-z plane: compare like with like
    data["grid"] = {**data["grid"], "quadrature": "2x2"}
    data["output"] = {"paraview": False, "figures": False, "animation": False}
    plane = type(plane).from_dict(data)
    slab = type(plane).from_dict(slab_data(plane.to_dict()))
    results = {
        "2d": run(plane, f"{args.runs}/2d", False),
        "slab": run(slab, f"{args.runs}/slab", True, plane),
    }
    same_grid = np.allclose(results["2d"].pop("z_nodes"), results["slab"].pop("z_nodes"))
    print(f"scene {args.scene}; the vertical node planes coincide: {same_grid}")
    print("| run | unknowns | onset τ | τ at stop | λ | CPU s |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, r in results.items():
        print(
            f"| {name} | {r['dofs']} | {r['tau_onset']:.5f} | {r['tau_final']:.5f} | "
            f"{r['wavelength']:.5f} | {r['cpu_s']:.1f} |"
        )
    for key in ("tau_onset", "tau_final", "wavelength"):
        diff = results["slab"][key] / results["2d"][key] - 1
        print(f"relative difference slab - 2D in {key}: {diff:+.2e}")
        results[f"relative_difference_{key}"] = diff
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(results, handle, indent=2)


if __name__ == "__main__":
    main()
