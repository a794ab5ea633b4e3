"""Example 3: bending without locking. A slender cantilever against Timoshenko beam theory.

A plane-strain cantilever (length/thickness 10, square cells) under a small parabolic end
shear, clamped with the exact warped section of plane elasticity. Bilinear cells with F-bar
(see gridfold.mechanics.kernels), with either Gauss rule (``grid.quadrature``: 2x2, or 1x2,
one point along the beam), should converge at second order and give the same error at
kappa/mu = 1e4 as at kappa/mu = 10: no volumetric locking.

Run: python examples/ex03_cantilever.py
"""

import numpy as np

from gridfold.verification import cantilever_tip_deflection, timoshenko_tip_deflection

CELLS = (2, 4, 8, 16)
BULK_RATIOS = (10.0, 1e4)
QUADRATURES = ("2x2", "1x2")

#: Relative tip-deflection error against Timoshenko, errors[rule][bulk_ratio][k] for CELLS[k].
errors = {
    rule: {
        bulk_ratio: np.array(
            [
                cantilever_tip_deflection(cells, bulk_ratio, quadrature=rule)
                / timoshenko_tip_deflection(1e-5, 10.0, 1.0, 1.0, bulk_ratio)
                - 1
                for cells in CELLS
            ]
        )
        for bulk_ratio in BULK_RATIOS
    }
    for rule in QUADRATURES
}
#: Observed order of |error| over the last three resolutions, per rule and bulk ratio.
orders = {
    (rule, k): float(-np.polyfit(np.log(CELLS[1:]), np.log(np.abs(e[1:])), 1)[0])
    for rule, by_bulk in errors.items()
    for k, e in by_bulk.items()
}

if __name__ == "__main__":
    print("rule | cells through thickness | error kappa/mu=10 | error kappa/mu=1e4 | ratio")
    for rule in QUADRATURES:
        for k, cells in enumerate(CELLS):
            low, high = errors[rule][10.0][k], errors[rule][1e4][k]
            print(f"{rule} | {cells:23d} | {low:+17.4%} | {high:+18.4%} | {high / low:5.2f}")
    print(
        "observed order: "
        + ", ".join(f"{rule} kappa/mu={k:g}: {p:.2f}" for (rule, k), p in orders.items())
    )
