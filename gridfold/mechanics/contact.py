"""Frictionless self-contact of the free surface: an IPC barrier on the boundary polylines.

The grid's free outer surface (node set ``top``; closed on a periodic grid) and, on request,
the inner cavity boundary of a curved domain (``bottom``) form a 2D collision mesh of
vertices and edges (:class:`ipctk.CollisionMesh`). The cortex-core interface is bonded and
is not part of it. The contact energy added to the discrete elastic energy is the
incremental-potential-contact barrier (Li et al. 2020, the IPC toolkit ``ipctk``)

    E_c(x) = kappa * sum_c w_c * b(d_c(x)^2; dhat^2) / dhat^3,
    b(s; s_hat) = -(s - s_hat)^2 log(s / s_hat)   for s < s_hat, 0 otherwise,

a sum over the vertex-edge and vertex-vertex pairs ``c`` of non-adjacent boundary elements
closer than the activation distance ``dhat`` (ipctk's ``NormalCollisions`` in its IPC
mode, which counts a vertex near an edge end once). b is ipctk's clamped log barrier on the
squared distance, C2 at d = dhat and +inf at d = 0; dividing by dhat^3 (ipctk's "physical
barrier") gives it the units of a length.

Parameters and why they are mesh-consistent
-------------------------------------------
- ``dhat = activation_distance * l_min``: a fraction of the shortest reference surface
  edge, so no pair is active in the reference state and the barrier acts on a layer that
  shrinks with the grid.
- ``kappa = stiffness * mu_cortex``. ``w_c`` is the mean over the pair's vertices of the
  vertex's dual length (half its two reference edges; times the mean distance to the axis
  on that dual segment on an axisymmetric grid). Then ``E_c`` is a quadrature of
  ``kappa * b(d^2)/dhat^3`` over the surface, i.e. a contact pressure
  ``p(d) = -kappa d(b/dhat^3)/dd``, which is a function of d/dhat alone (p = 4.3 kappa at
  d = dhat / 2). Refining the grid keeps the pressure law at the same d/dhat and the total
  contact force per unit surface the same, as the elastic forces per unit surface are.
- Axisymmetric grids: the energy is per radian, sum of W rho dA. The barrier is the 2D one
  in the meridian plane, weighted by the mean *reference* distance to the axis of each
  vertex's dual segment, ``(1/l_k) * integral rho ds`` (exact for rho linear along an
  edge): the per-radian quadrature of the surface integral of b. The reference radius keeps
  the weights constant, so the derivatives of ``E_c`` are exactly those of the barrier (a
  current radius would add a weight gradient for an O(strain) change of the weight); the
  dual segments of the pole vertices reach out to rho = l/2 and keep a weight of about l/4.

Derivatives
-----------
Gradient and Hessian are the exact ones of E_c (ipctk per pair, no projection to positive
semi-definite): equilibrium is Newton on one energy with exact derivatives, quadratically
convergent, and the condensed unsymmetric tangent of implicit growth stays consistent.
A PSD projection would make the tangent the Hessian of a different function and cost the
quadratic rate near contact; the line search (CCD-limited) provides the robustness.

The Hessian couples nodes that are not grid neighbours, so it is a separate sparse matrix
on the free unknowns, rebuilt at each tangent evaluation; it is ``None`` (and the tangent is
the grid's own CSR matrix) when no pair is within dhat.

Continuous collision detection (ipctk's tight-inclusion CCD on the linear path between two
states) gives the largest collision-free fraction of a step; Newton's line search starts
below it so that no iterate interpenetrates (:class:`~gridfold.mechanics.NewtonSolver`).
"""

from __future__ import annotations

from dataclasses import dataclass

import ipctk
import numpy as np
import scipy.sparse as sp

from ..grids import MaterialGrid
from .boundary import DofMap


@dataclass(frozen=True)
class ContactParameters:
    """Barrier parameters of :class:`SurfaceContact` (scene section ``[contact]``).

    Parameters
    ----------
    activation_distance : float
        dhat over the shortest reference surface edge.
    stiffness : float
        kappa over the cortex shear modulus.
    cavity : bool
        Also let the inner cavity boundary of a curved domain touch itself. Its edges are
        shorter than the surface's (by the inner radius), and dhat is a fraction of the
        shortest edge of either, so this shrinks the barrier layer of the outer surface.
    """

    activation_distance: float = 0.25
    stiffness: float = 1.0
    cavity: bool = False

    def __post_init__(self):
        if not 0 < self.activation_distance <= 1:
            msg = f"activation_distance must be in (0, 1], got {self.activation_distance!r}"
            raise ValueError(msg)
        if not self.stiffness > 0:
            msg = f"stiffness must be > 0, got {self.stiffness!r}"
            raise ValueError(msg)


def boundary_polylines(grid: MaterialGrid, cavity: bool = False) -> list[tuple[np.ndarray, bool]]:
    """The free boundary polylines of a grid as (node indices in order, closed).

    The outer surface ``top`` always; the inner cavity ``bottom`` of a curved domain if
    ``cavity`` (the rectangle's bottom is fixed and never moves).
    """
    lines = [(grid.surface_nodes, grid.periodic)]
    if cavity and not grid.mapping.is_flat:
        lines.append((grid.node_sets["bottom"], grid.periodic))
    return lines


class SurfaceContact:
    """IPC self-contact energy of a grid's free boundary, its derivatives and CCD.

    Parameters
    ----------
    grid : MaterialGrid
        Reference grid.
    dofs : DofMap
        Free unknowns of the operator the contact is added to.
    cortex_shear_modulus : float
        mu of the cortex (kappa = stiffness * mu).
    parameters : ContactParameters
        dhat and kappa in relative units, and whether the cavity is included.

    Attributes
    ----------
    dhat, kappa : float
        Activation distance and barrier stiffness.
    hessian : scipy.sparse.csr_matrix or None
        Contact Hessian on the free unknowns after the last evaluation that asked for it;
        None when no pair was active.
    n_pairs : int
        Active pairs (distance < dhat) at the last evaluation.
    """

    def __init__(
        self,
        grid: MaterialGrid,
        dofs: DofMap,
        cortex_shear_modulus: float,
        parameters: ContactParameters | None = None,
    ):
        self.parameters = parameters or ContactParameters()
        # ipctk's threaded queries differ at round-off from call to call, so a run with a
        # snap could take another route each time (fig10_row2: fields.h5 differed at 1e-10
        # between two runs); on one thread two runs are bit-identical, and its work on a
        # polyline of a few thousand vertices is cheap
        ipctk.set_num_threads(1)
        nodes, edges, weights, offset = [], [], [], 0
        for line, closed in boundary_polylines(grid, self.parameters.cavity):
            n = len(line)
            local = np.arange(n)
            pairs = np.stack([local[:-1], local[1:]], axis=1)
            if closed:
                pairs = np.vstack([pairs, [[n - 1, 0]]])
            nodes.append(line)
            edges.append(pairs + offset)
            weights.append(_vertex_weights(grid.node_positions[line], pairs, grid.axisymmetric))
            offset += n
        self.nodes = np.concatenate(nodes).astype(np.int64)
        self.edges = np.ascontiguousarray(np.vstack(edges), dtype=np.int32)
        self.vertex_weights = np.concatenate(weights)
        rest = grid.node_positions[self.nodes]
        self.mesh = ipctk.CollisionMesh(np.asfortranarray(rest), np.asfortranarray(self.edges))
        self.edge_length = float(
            np.linalg.norm(rest[self.edges[:, 1]] - rest[self.edges[:, 0]], axis=1).min()
        )
        self.dhat = self.parameters.activation_distance * self.edge_length
        self.kappa = self.parameters.stiffness * float(cortex_shear_modulus)
        self.barrier = ipctk.BarrierPotential(self.dhat, self.kappa, True)
        # collision-mesh dof 2 k + c -> free unknown (or -1 where prescribed)
        self.free_index = dofs.free_index[(2 * self.nodes[:, None] + np.arange(2)[None, :]).ravel()]
        self.n_free = dofs.n_free
        self.hessian = None
        self.n_pairs = 0

    # geometry ------------------------------------------------------------------------------
    def surface_positions(self, positions: np.ndarray) -> np.ndarray:
        """Collision-mesh vertex positions from full node positions (n_nodes, 2)."""
        return np.asfortranarray(positions[self.nodes])

    def collisions(self, positions: np.ndarray) -> ipctk.NormalCollisions:
        """The pairs closer than dhat at ``positions`` (full node positions)."""
        collisions = ipctk.NormalCollisions()
        collisions.build(self.mesh, self.surface_positions(positions), self.dhat)
        return collisions

    # energy and derivatives ----------------------------------------------------------------
    def evaluate(
        self, positions: np.ndarray, residual: np.ndarray | None = None, want_hess=False
    ) -> float:
        """Contact energy at ``positions``; adds its gradient to ``residual`` (free
        unknowns) when given and non-empty, and sets :attr:`hessian` when ``want_hess``.

        Nothing is added when no pair is active (the residual is untouched, bit for bit).
        """
        vertices = self.surface_positions(positions)
        collisions = ipctk.NormalCollisions()
        collisions.build(self.mesh, vertices, self.dhat)
        self.n_pairs = len(collisions)
        if want_hess:
            self.hessian = None
        if not self.n_pairs:
            return 0.0
        want_grad = residual is not None and residual.size > 0
        edges, faces = self.mesh.edges, self.mesh.faces
        # ipctk's broad phase on several threads returns the pairs in an order that changes
        # from call to call: sum in the order of their vertex ids, so the sums do not
        # depend on ipctk's thread count (tests/test_contact.py)
        pair_ids = [tuple(collisions[k].vertex_ids(edges, faces)) for k in range(self.n_pairs)]
        energy = 0.0
        rows, cols, vals = [], [], []
        for k in sorted(range(self.n_pairs), key=pair_ids.__getitem__):
            collision = collisions[k]  # a view into ``collisions``: must not outlive it
            ids = np.asarray(pair_ids[k])
            ids = ids[ids >= 0]
            local = collision.dof(vertices, edges, faces)
            weight = float(self.vertex_weights[ids].mean())
            energy += weight * self.barrier(collision, local)
            if not (want_grad or want_hess):
                continue
            free = self.free_index[(2 * ids[:, None] + np.arange(2)[None, :]).ravel()]
            if want_grad:
                gradient = weight * np.asarray(self.barrier.gradient(collision, local))
                keep = free >= 0
                np.add.at(residual, free[keep], gradient.ravel()[keep])
            if want_hess:
                block = weight * np.asarray(self.barrier.hessian(collision, local))
                r, c = np.meshgrid(free, free, indexing="ij")
                keep = (r >= 0) & (c >= 0)
                rows.append(r[keep])
                cols.append(c[keep])
                vals.append(block[keep])
        del collision  # before the container it points into (see above)
        if want_hess:
            self.hessian = sp.csr_matrix(
                (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                shape=(self.n_free, self.n_free),
            )
            self.hessian.sum_duplicates()
        return energy

    # collision detection -------------------------------------------------------------------
    def max_step_fraction(self, start: np.ndarray, end: np.ndarray) -> float:
        """Largest fraction t in [0, 1] of the straight path from ``start`` to ``end`` (full
        node positions) along which no boundary vertex crosses a boundary edge (CCD)."""
        v0, v1 = self.surface_positions(start), self.surface_positions(end)
        if np.array_equal(v0, v1):
            return 1.0
        return float(ipctk.compute_collision_free_stepsize(self.mesh, v0, v1))

    def min_gap(self, positions: np.ndarray, search_radius: float) -> float:
        """Smallest distance between non-adjacent boundary elements, if below
        ``search_radius``; else ``inf``."""
        vertices = self.surface_positions(positions)
        collisions = ipctk.NormalCollisions()
        collisions.build(self.mesh, vertices, search_radius)
        if not len(collisions):
            return np.inf
        # ipctk returns the squared distance
        return float(np.sqrt(collisions.compute_minimum_distance(self.mesh, vertices)))

    def intersects(self, positions: np.ndarray) -> bool:
        """Whether the boundary crosses itself at ``positions``."""
        return bool(ipctk.has_intersections(self.mesh, self.surface_positions(positions)))


def _vertex_weights(rest: np.ndarray, edges: np.ndarray, axisymmetric: bool) -> np.ndarray:
    """Quadrature weight of each polyline vertex: its dual length (half of each adjacent
    edge), times on an axisymmetric grid the mean distance to the axis over that dual
    segment, ``integral rho ds / length`` with rho linear along the edge."""
    weights = np.zeros(len(rest))
    a, b = edges[:, 0], edges[:, 1]
    length = np.linalg.norm(rest[b] - rest[a], axis=1)
    if axisymmetric:
        rho = rest[:, 0]
        # the half-edge from vertex a to the midpoint: length/2, mean rho (3 rho_a + rho_b)/4
        np.add.at(weights, a, 0.5 * length * (3 * rho[a] + rho[b]) / 4)
        np.add.at(weights, b, 0.5 * length * (3 * rho[b] + rho[a]) / 4)
    else:
        np.add.at(weights, a, 0.5 * length)
        np.add.at(weights, b, 0.5 * length)
    return weights
