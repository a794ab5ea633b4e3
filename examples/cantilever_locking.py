"""Bending and volumetric locking: a slender cantilever against Timoshenko beam theory.

A plane-strain cantilever (length/thickness 10, square cells) under a small parabolic end
shear, clamped with the exact warped section of plane elasticity. Bilinear cells with full
quadrature and F-bar (see gridfold.mechanics.kernels) should converge at second order and
give the same error at kappa/mu = 1e4 as at kappa/mu = 10: no volumetric locking.

Run: python examples/cantilever_locking.py
"""

from gridfold.verification import cantilever_tip_deflection, timoshenko_tip_deflection

print("cells through thickness | error kappa/mu=10 | error kappa/mu=1e4 | ratio")
for cells in (2, 4, 8, 16):
    errors = []
    for bulk_ratio in (10.0, 1e4):
        exact = timoshenko_tip_deflection(1e-5, 10.0, 1.0, 1.0, bulk_ratio)
        errors.append(cantilever_tip_deflection(cells, bulk_ratio) / exact - 1)
    print(f"{cells:23d} | {errors[0]:+17.4%} | {errors[1]:+18.4%} | {errors[1] / errors[0]:5.2f}")
