"""A slender cantilever against Timoshenko beam theory: bending accuracy and freedom from
volumetric locking of the discrete energy."""

from __future__ import annotations

import numpy as np

from ..grids import MaterialGrid, RectangleMapping
from ..mechanics import Dirichlet, HyperelasticOperator, Material, NewtonSolver


def _plane_strain_constants(mu, bulk_ratio):
    """E' = E / (1 - nu^2) and nu' = nu / (1 - nu) of plane strain, from mu and kappa."""
    kappa = bulk_ratio * mu
    nu = (3 * kappa - 2 * mu) / (2 * (3 * kappa + mu))
    return 2 * mu * (1 + nu) / (1 - nu**2), nu / (1 - nu)


def timoshenko_tip_deflection(load, length, thickness, mu, bulk_ratio) -> float:
    """Tip deflection of a plane-strain Timoshenko cantilever under an end shear ``load``.

    delta = P L^3 / (3 E' I) + P L / (k mu A), E' = E / (1 - nu^2) the plane-strain modulus
    (4 mu when incompressible), I = t^3 / 12, A = t, k = 5/6; nu and E from mu and
    kappa = bulk_ratio * mu (3D isotropic relations, as the 3x3 energy of eq 3 gives).
    """
    modulus, _ = _plane_strain_constants(mu, bulk_ratio)
    inertia = thickness**3 / 12
    return load * length**3 / (3 * modulus * inertia) + load * length / (5 / 6 * mu * thickness)


def cantilever_clamp_displacement(y, load, length, thickness, mu, bulk_ratio) -> np.ndarray:
    """Displacement (u, v) of the clamped section x = 0 in the exact plane elasticity solution
    of an end-loaded cantilever (Timoshenko and Goodier's polynomial solution).

    The section warps; its rigid rotation is fixed by zero mean rotation, int u y dy = 0,
    which is the clamp of beam theory: the exact tip deflection is then the Timoshenko value
    with k = 5/6 plus 3 nu' P L / (10 E' t) (below 0.1 % at L/t = 10).
    """
    modulus, nu_p = _plane_strain_constants(mu, bulk_ratio)
    inertia = thickness**3 / 12
    bend = load / (modulus * inertia)
    shear = load / (2 * inertia * mu)
    rotation = nu_p * bend * thickness**2 / 40 + shear * thickness**2 / 5
    u = nu_p * bend * y**3 / 6 + shear * (thickness**2 * y / 4 - y**3 / 3) - rotation * y
    v = 0.5 * nu_p * bend * length * y**2
    return np.stack([u, v], axis=-1)


def cantilever_tip_deflection(
    cells_through: int,
    bulk_ratio: float,
    slenderness: float = 10.0,
    load: float = 1e-5,
    quadrature: str = "2x2",
) -> float:
    """Tip deflection of a cantilever of square cells under a parabolic end shear.

    Beam thickness 1, length ``slenderness``, shear modulus 1. The left end carries the
    exact clamp displacement (:func:`cantilever_clamp_displacement`), the right end a shear
    traction 3P/2 (1 - 4 y^2) distributed consistently on the nodes; the deflection is the
    mean vertical displacement of the loaded end. ``load`` is small: the response is linear.
    ``quadrature`` is the cells' Gauss rule
    (:data:`~gridfold.mechanics.geometry.QUADRATURES`).
    """
    n_x = round(slenderness * cells_through)
    y_nodes = np.linspace(-0.5, 0.5, cells_through + 1)
    mapping = RectangleMapping(np.linspace(0.0, slenderness, n_x + 1), y_nodes, 1)
    grid = MaterialGrid.from_mapping(mapping)
    force = np.zeros((grid.n_nodes, 2))
    end = grid.node_sets["right"]  # ordered bottom to top
    # consistent nodal loads of the parabolic traction on linear edges (Simpson is exact)
    for k in range(cells_through):
        y = np.array([y_nodes[k], 0.5 * (y_nodes[k] + y_nodes[k + 1]), y_nodes[k + 1]])
        traction = 1.5 * load * (1 - 4 * y**2)
        weights = (y[2] - y[0]) / 6 * np.array([1.0, 4.0, 1.0])
        upper = (y - y[0]) / (y[2] - y[0])  # shape function of the upper node
        force[end[k], 1] += np.sum(weights * traction * (1 - upper))
        force[end[k + 1], 1] += np.sum(weights * traction * upper)
    clamp = grid.node_sets["left"]
    clamp_u = cantilever_clamp_displacement(
        grid.node_positions[clamp, 1], load, slenderness, 1.0, 1.0, bulk_ratio
    )
    op = HyperelasticOperator(
        grid,
        Material(beta=1.0, bulk_ratio=bulk_ratio),
        [Dirichlet("left", (0, 1), clamp_u)],
        external_force=force,
        quadrature=quadrature,
    )
    u, _ = NewtonSolver(residual_tol=1e-12).solve(op, op.free_vector(op.reference_positions()))
    x = op.positions(u)
    return float(np.mean(x[end, 1] - grid.node_positions[end, 1]))
