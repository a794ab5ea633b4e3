"""Example 3: bending without locking. A slender cantilever against Timoshenko beam theory.

A plane-strain cantilever (length/thickness 10, square cells) under a small parabolic end
shear, clamped with the exact warped section of plane elasticity. Bilinear cells with full
quadrature and F-bar (see gridfold.mechanics.kernels) should converge at second order and
give the same error at kappa/mu = 1e4 as at kappa/mu = 10: no volumetric locking.

Run: python examples/ex03_cantilever.py
"""

import numpy as np

from gridfold.verification import cantilever_tip_deflection, timoshenko_tip_deflection

CELLS = (2, 4, 8, 16)
BULK_RATIOS = (10.0, 1e4)

#: Relative tip-deflection error against Timoshenko, errors[bulk_ratio][k] for CELLS[k].
errors = {
    bulk_ratio: np.array(
        [
            cantilever_tip_deflection(cells, bulk_ratio)
            / timoshenko_tip_deflection(1e-5, 10.0, 1.0, 1.0, bulk_ratio)
            - 1
            for cells in CELLS
        ]
    )
    for bulk_ratio in BULK_RATIOS
}
#: Observed order of |error| over the last three resolutions, per bulk ratio.
orders = {
    k: float(-np.polyfit(np.log(CELLS[1:]), np.log(np.abs(e[1:])), 1)[0]) for k, e in errors.items()
}

if __name__ == "__main__":
    print("cells through thickness | error kappa/mu=10 | error kappa/mu=1e4 | ratio")
    for k, cells in enumerate(CELLS):
        low, high = errors[10.0][k], errors[1e4][k]
        print(f"{cells:23d} | {low:+17.4%} | {high:+18.4%} | {high / low:5.2f}")
    print("observed order: " + ", ".join(f"kappa/mu={k:g}: {p:.2f}" for k, p in orders.items()))
