"""Reference-configuration geometry of the bilinear cells, computed once per grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..grids import MaterialGrid

_CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
_G = 1.0 / np.sqrt(3.0)
_CENTRE = np.array([[0.0, 0.0]])

#: Gauss rules of a cell, ``(points, weights)`` in the reference square ``[-1, 1]^2`` whose
#: first axis runs along the surface (the rectangle's x, the curved grids' angle) and the
#: second across it. ``"2x2"``: the tensor rule, exact for bilinear integrands. ``"1x2"``:
#: one point along the surface, two across. It integrates the axial strain of a cell bent
#: along the surface exactly and skips the spurious shear of bilinear cells in bending
#: (zero on the cell's mid-line, so no shear locking, cf. Belytschko and Bachrach 1986),
#: and it still has no zero-energy mode: the two points see the 5 non-rigid modes of a
#: cell (``tests/test_geometry.py``).
QUADRATURES: dict[str, tuple[np.ndarray, np.ndarray]] = {
    "2x2": (np.array([[-_G, -_G], [_G, -_G], [_G, _G], [-_G, _G]]), np.ones(4)),
    "1x2": (np.array([[0.0, -_G], [0.0, _G]]), np.full(2, 2.0)),
}


def shape_functions(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear shape functions N (n_pts, 4) and their reference gradients (n_pts, 4, 2)."""
    xi = points[:, None, 0] * _CORNERS[None, :, 0]
    eta = points[:, None, 1] * _CORNERS[None, :, 1]
    values = 0.25 * (1 + xi) * (1 + eta)
    grads = np.empty((len(points), 4, 2))
    grads[..., 0] = 0.25 * _CORNERS[None, :, 0] * (1 + eta)
    grads[..., 1] = 0.25 * _CORNERS[None, :, 1] * (1 + xi)
    return values, grads


@dataclass(frozen=True, eq=False)
class CellGeometry:
    """Shape-function data of every cell at its ``n_gauss`` Gauss points (2 or 4,
    :data:`QUADRATURES`) and, last, its centre.

    Attributes
    ----------
    shape_values : numpy.ndarray
        N_a at the ``n_gauss + 1`` points, (n_gauss + 1, 4), the same for every cell.
    shape_gradients : numpy.ndarray
        dN_a/dX at the points, (n_cells, n_gauss + 1, 4, 2).
    weights : numpy.ndarray
        Quadrature weights of the Gauss points, (n_cells, n_gauss): reference area, times
        the reference distance to the axis P for an axisymmetric grid (volume per radian).
    inverse_radius : numpy.ndarray
        1/P at the points (zeros in plane strain), (n_cells, n_gauss + 1).
    volume : numpy.ndarray
        Reference volume of each cell (area, or volume per radian), (n_cells,): exact with
        either rule (the Jacobian of a bilinear cell is linear; the 1x2 rule is refused on
        axisymmetric grids).
    quadrature : str
        The Gauss rule, a key of :data:`QUADRATURES`.
    """

    shape_values: np.ndarray
    shape_gradients: np.ndarray
    weights: np.ndarray
    inverse_radius: np.ndarray
    volume: np.ndarray
    quadrature: str = "2x2"

    @property
    def n_gauss(self) -> int:
        """Gauss points per cell."""
        return self.weights.shape[1]

    @classmethod
    def from_grid(cls, grid: MaterialGrid, quadrature: str = "2x2") -> CellGeometry:
        """The geometry of ``grid``'s cells with the Gauss rule ``quadrature``."""
        if quadrature not in QUADRATURES:
            msg = f"grid.quadrature must be one of {list(QUADRATURES)}, got {quadrature!r}"
            raise ValueError(msg)
        if quadrature != "2x2" and grid.axisymmetric:
            # the 1x2 rule does not integrate r dA exactly: the weights would not sum to the
            # volume, Jbar would not be the cells' volume ratio, and a uniform pressure would
            # not be in equilibrium at the axis (docs/curved-grids.md)
            msg = (
                f"grid.quadrature = {quadrature!r} is for plane-strain grids; an axisymmetric "
                "grid uses '2x2'"
            )
            raise ValueError(msg)
        gauss_points, unit_weights = QUADRATURES[quadrature]
        n_gauss = len(unit_weights)
        values, ref_grads = shape_functions(np.vstack([gauss_points, _CENTRE]))
        xe = grid.node_positions[grid.connectivity]  # (n_cells, 4, 2)
        # jac[c, q, i, k] = dX_i / dxi_k
        jac = np.einsum("cai,qak->cqik", xe, ref_grads)
        det = jac[..., 0, 0] * jac[..., 1, 1] - jac[..., 0, 1] * jac[..., 1, 0]
        if np.any(det == 0):
            raise ValueError("degenerate cell in the reference grid (zero Jacobian)")
        inv = np.empty_like(jac)
        inv[..., 0, 0] = jac[..., 1, 1] / det
        inv[..., 1, 1] = jac[..., 0, 0] / det
        inv[..., 0, 1] = -jac[..., 0, 1] / det
        inv[..., 1, 0] = -jac[..., 1, 0] / det
        grads = np.einsum("qak,cqkj->cqaj", ref_grads, inv)
        weights = np.abs(det[:, :n_gauss]) * unit_weights
        inverse_radius = np.zeros(det.shape)
        if grid.axisymmetric:
            radius = np.einsum("qa,ca->cq", values, xe[..., 0])
            if np.any(radius <= 0):
                raise ValueError("an axisymmetric grid needs X[:, 0] > 0 at every Gauss point")
            weights = weights * radius[:, :n_gauss]
            inverse_radius = 1.0 / radius
        return cls(
            values,
            np.ascontiguousarray(grads),
            np.ascontiguousarray(weights),
            inverse_radius,
            weights.sum(axis=1),
            quadrature,
        )
