"""Supports of the curved brain models: a traction-free inner cavity, the symmetry axis of the
ellipsoid, and the removal of rigid-body motion without stiffening the body.

The elliptic section and the ellipsoid carry no external load: growth (eqs 4-7) only makes
self-equilibrated internal forces. A *statically determinate* set of point constraints, one
per rigid-body mode (3 in plane strain: two translations and the rotation; 1 axisymmetric:
the axial translation), then removes the modes and carries no reaction at equilibrium,
because the internal forces of an energy invariant under rigid motions have zero resultant
and zero moment. So the constraints fix where the body is, not what shape it takes; the fold
pattern is that of the free body. :func:`reaction_forces` measures this: the tests check that
the reactions at the point constraints vanish to solver tolerance.

The axis of the ellipsoid is not a support but kinematics: material on the axis stays on it
(u_rho = 0 for the nodes at theta = 0 and pi); the reactions there are the hoop forces of the
missing rest of the body and need not vanish.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..grids import MaterialGrid
from .boundary import Dirichlet
from .operator import HyperelasticOperator

Inner = Literal["free", "fixed"]


def _check_inner(inner: str) -> None:
    if inner not in ("free", "fixed"):
        msg = f"inner must be 'free' (traction-free cavity) or 'fixed', got {inner!r}"
        raise ValueError(msg)


def ellipse_conditions(grid: MaterialGrid, inner: Inner = "free") -> list[Dirichlet]:
    """Supports of the elliptic section (plane strain, periodic theta).

    ``inner="free"`` (default): the inner boundary r = r_in is a traction-free cavity and the
    three rigid-body modes are removed by a statically determinate set of point constraints:
    the inner node at theta = 0 is pinned (u_x = u_y = 0) and the inner node farthest from it
    (theta = pi when the number of theta cells is even) has the displacement component
    across the line joining the two held (u_y for the paper's grids). No reactions arise from
    growth (see the module docstring). ``inner="fixed"`` clamps the whole inner boundary
    (u = 0 at r = r_in): a stiff inner core, for comparison (it does stiffen the body).

    Parameters
    ----------
    grid : MaterialGrid
        An :func:`~gridfold.grids.curved.ellipse_grid` (any periodic annulus grid).
    inner : {"free", "fixed"}
        Boundary condition of the inner boundary.

    Returns
    -------
    list of Dirichlet
    """
    _check_inner(inner)
    if not grid.periodic or grid.axisymmetric:
        raise ValueError("ellipse_conditions needs a periodic plane-strain grid")
    if inner == "fixed":
        return [Dirichlet("bottom", (0, 1))]
    bottom = grid.node_sets["bottom"]
    pinned = int(bottom[0])
    offsets = grid.node_positions[bottom] - grid.node_positions[pinned]
    other = int(bottom[np.argmax(np.einsum("ni,ni->n", offsets, offsets))])
    d = grid.node_positions[other] - grid.node_positions[pinned]
    # hold the component that a rotation about the pinned node moves most
    component = 1 if abs(d[0]) >= abs(d[1]) else 0
    return [Dirichlet([pinned], (0, 1)), Dirichlet([other], (component,))]


def ellipsoid_conditions(grid: MaterialGrid, inner: Inner = "free") -> list[Dirichlet]:
    """Supports of the axisymmetric meridian section (theta from pole to pole).

    - Axis: u_rho = 0 on every node with rho = 0 (the node lines theta = 0 and theta = pi,
      node sets ``left`` and ``right``, which include the ends of the inner boundary).
    - ``inner="free"`` (default): the cavity R = r_in is traction free and the only rigid
      mode, the axial translation, is removed by holding u_z of one node: the inner node
      closest to the equator (on the equator when the number of theta cells is even, so
      a body symmetric about the equator plane stays symmetric). Its reaction vanishes at
      equilibrium. ``inner="fixed"`` clamps the inner boundary instead.

    Parameters
    ----------
    grid : MaterialGrid
        An :func:`~gridfold.grids.curved.ellipsoid_grid` (axisymmetric, non-periodic).
    inner : {"free", "fixed"}
        Boundary condition of the inner boundary.

    Returns
    -------
    list of Dirichlet
    """
    _check_inner(inner)
    if grid.periodic or not grid.axisymmetric:
        raise ValueError("ellipsoid_conditions needs a non-periodic axisymmetric grid")
    axis = np.concatenate([grid.node_sets["left"], grid.node_sets["right"]])
    on_axis = np.flatnonzero(grid.node_positions[:, 0] == 0.0)
    if not np.array_equal(np.sort(axis), on_axis):
        raise ValueError("the left/right node lines of the grid are not exactly on the axis")
    conditions = [Dirichlet("left", (0,)), Dirichlet("right", (0,))]
    if inner == "fixed":
        return [*conditions, Dirichlet("bottom", (0, 1))]
    bottom = grid.node_sets["bottom"]
    equator = int(bottom[np.argmin(np.abs(grid.node_positions[bottom, 1]))])
    return [*conditions, Dirichlet([equator], (1,))]


def point_constraints(conditions: list[Dirichlet], grid: MaterialGrid) -> np.ndarray:
    """The constrained node components ``dim * node + component`` of ``conditions``."""
    dim = grid.node_positions.shape[1]
    dofs = [
        dim * condition.node_indices(grid)[:, None]
        + np.asarray(condition.component_indices(dim), dtype=np.int64)[None, :]
        for condition in conditions
    ]
    return np.unique(np.concatenate([np.zeros(0, dtype=np.int64), *(d.ravel() for d in dofs)]))


def reaction_forces(op: HyperelasticOperator, positions: np.ndarray) -> np.ndarray:
    """Nodal internal forces dE/dx of every node component at ``positions``, (n_nodes, 2).

    At an equilibrium of ``op`` these vanish on the free components, and on the prescribed
    ones they are the reactions of the supports (minus the external load there). Computed
    by a second operator on the same grid, material and growth with no Dirichlet condition,
    whose residual is the full energy gradient.
    """
    free = HyperelasticOperator(
        op.grid, op.material, [], external_force=op.external_force, quadrature=op.quadrature
    )
    free.set_growth(op.growth_r, op.growth_t)
    return free.residual(free.free_vector(np.asarray(positions, dtype=float))).reshape(-1, 2)
