"""Example 1: the patch test. A homogeneous deformation is reproduced exactly.

Every boundary node of a graded (non-uniform) grid is moved by the linear field
u = (F - I) X of a constant deformation gradient F; the interior nodes are free and start
from x = F X plus a random perturbation (1 % of the smallest cell size: the near-
incompressible Newton has a small basin of convergence). Bilinear
cells represent a linear field exactly, so the discrete equilibrium must be x = F X at every
node, with the uniform neo-Hookean stress of eq 3,

    sigma = mu J^(-5/3) (b - tr(b)/3 I) + kappa (J - 1) I,   b = F F^T (plane strain, F_zz = 1),

in every cell. A discretisation (or F-bar) error would show up as a non-zero error here.

Run: python examples/ex01_patch_test.py
"""

import numpy as np

from gridfold.grids import rectangle_grid
from gridfold.mechanics import Dirichlet, HyperelasticOperator, Material, NewtonSolver

F = np.array([[1.05, 0.02], [0.01, 0.97]])
MU, BULK_RATIO = 1.0, 100.0

grid = rectangle_grid(
    length=0.4, core_depth=0.3, cortex_thickness=0.05, cells_per_thickness=2, grading=1.3
)
X = grid.node_positions
exact_positions = X @ F.T
boundary = np.unique(
    np.concatenate([grid.node_sets[s] for s in ("bottom", "top", "left", "right")])
)
conditions = [Dirichlet(boundary, (0, 1), (exact_positions - X)[boundary])]
# beta = 1: cortex and core are the same material, so the state is homogeneous
op = HyperelasticOperator(grid, Material(beta=1.0, bulk_ratio=BULK_RATIO), conditions)
interior = np.setdiff1d(np.arange(grid.n_nodes), boundary)
start = exact_positions.copy()
cell_size = np.diff(grid.mapping.radial_nodes).min()
start[interior] += 0.01 * cell_size * np.random.default_rng(0).uniform(-1, 1, (interior.size, 2))
u, report = NewtonSolver(residual_tol=1e-12).solve(op, op.free_vector(start))
positions = op.positions(u)
stress = op.stress(positions)

b = np.eye(3)
b[:2, :2] = F @ F.T
J = np.linalg.det(F)
exact_stress = MU * J ** (-5 / 3) * (b - np.trace(b) / 3 * np.eye(3)) + MU * BULK_RATIO * (
    J - 1
) * np.eye(3)

#: Largest node position error relative to the largest displacement.
position_error = float(
    np.abs(positions - exact_positions).max() / np.abs(exact_positions - X).max()
)
#: Largest cell stress error (xx, yy, xy, zz) relative to the largest exact stress component.
stress_error = float(
    max(
        np.abs(stress[name] - exact_stress[i, j]).max()
        for name, (i, j) in {"xx": (0, 0), "yy": (1, 1), "xy": (0, 1), "zz": (2, 2)}.items()
    )
    / np.abs(exact_stress).max()
)
n_interior = interior.size

if __name__ == "__main__":
    print(
        f"{grid.n_cells} cells, {n_interior} free interior nodes, {report.iterations} Newton steps"
    )
    print(f"position error {position_error:.2e}, stress error {stress_error:.2e} (relative)")
