"""Example 4: the grown sphere, axisymmetric grid against a 1D boundary-value reference.

A solid sphere with a shell that grows tangentially (G_t = 1.1, as the cortex of eq 9) is
solved on gridfold's axisymmetric meridian grid and compared with the spherically symmetric
solution of the same neo-Hookean problem (a shooting method on the radial ODE,
:mod:`gridfold.verification.sphere`). The displacement and the stresses away from the axis
converge at second order in the cell size.

Run: python examples/ex04_sphere.py
"""

from gridfold.verification.sphere import SphereProblem, convergence_table, format_table

PROBLEM = SphereProblem(inner_radius=0.5, shell_thickness=0.2, growth_tangential=1.1)
RESOLUTIONS = (2, 4, 8)

#: One row of errors per resolution, and the fitted order of each error.
rows, orders = convergence_table(PROBLEM, RESOLUTIONS)

if __name__ == "__main__":
    print(PROBLEM)
    print(format_table(rows, orders))
