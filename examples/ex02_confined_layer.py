"""Example 2: the confined growing layer, before it folds, against the exact solution.

The paper's rectangle (bottom fixed, sides u_x = 0, top free) with a growing cortex
(G_t = 1 + tau, eq 9) on a core of given uniform growth: every layer is homogeneous,
F = diag(1, lambda) with sigma_yy = 0 at the free top, and lambda solves one scalar equation
(:func:`gridfold.verification.confined_layer_stretch`). The discrete solution reproduces the
surface height and the compressive cortex stress sigma_xx that drives the folding.

Run: python examples/ex02_confined_layer.py
"""

import numpy as np

from gridfold.grids import CORTEX, rectangle_grid
from gridfold.mechanics import HyperelasticOperator, Material, NewtonSolver, rectangle_conditions
from gridfold.verification import confined_layer_stretch, plane_strain_stress

TAU, BETA, BULK_RATIO = 0.2, 2.0, 100.0
CORE_GROWTH = (1.1, 0.95)  # (G_r, G_t) of the core
CORE_DEPTH, CORTEX_THICKNESS = 0.3, 0.05

grid = rectangle_grid(
    length=0.4,
    core_depth=CORE_DEPTH,
    cortex_thickness=CORTEX_THICKNESS,
    cells_per_thickness=2,
    grading=1.3,
)
op = HyperelasticOperator(grid, Material(beta=BETA, bulk_ratio=BULK_RATIO), rectangle_conditions())
cortex = grid.cell_material == CORTEX
op.set_growth(np.where(cortex, 1.0, CORE_GROWTH[0]), np.where(cortex, 1 + TAU, CORE_GROWTH[1]))
u, report = NewtonSolver(residual_tol=1e-12).solve(op, op.free_vector(grid.node_positions))
positions = op.positions(u)
stress = op.stress(positions)

core_stretch = confined_layer_stretch(CORE_GROWTH[1], CORE_GROWTH[0], 1.0, BULK_RATIO)
cortex_stretch = confined_layer_stretch(1 + TAU, 1.0, BETA, BULK_RATIO * BETA)
#: The exact height of the free surface and the cortex's (compressive) sigma_xx, in mu_f.
exact_height = CORE_DEPTH * core_stretch + CORTEX_THICKNESS * cortex_stretch
exact_cortex_stress = plane_strain_stress(
    1.0, cortex_stretch, 1 + TAU, 1.0, BETA, BULK_RATIO * BETA
)[0]
#: Relative errors of the computed surface height and cortex stress.
height_error = float(np.abs(positions[grid.surface_nodes, 1] / exact_height - 1).max())
cortex_stress_error = float(np.abs(stress["xx"][cortex] / exact_cortex_stress - 1).max())

if __name__ == "__main__":
    print(f"tau = {TAU}: surface height {exact_height:.6f} (error {height_error:.1e})")
    print(f"cortex sigma_xx = {exact_cortex_stress:.5f} mu_f (error {cortex_stress_error:.1e})")
