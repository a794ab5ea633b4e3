"""Reference-configuration geometry of the bilinear cells, computed once per grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..grids import MaterialGrid

_CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
_G = 1.0 / np.sqrt(3.0)
#: 2x2 Gauss points (unit weights) followed by the cell centre, in the reference square.
POINTS = np.array([[-_G, -_G], [_G, -_G], [_G, _G], [-_G, _G], [0.0, 0.0]])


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
    """Shape-function data of every cell at its 4 Gauss points and its centre.

    Attributes
    ----------
    shape_values : numpy.ndarray
        N_a at the 5 points, (5, 4), the same for every cell.
    shape_gradients : numpy.ndarray
        dN_a/dX at the 5 points, (n_cells, 5, 4, 2).
    weights : numpy.ndarray
        Quadrature weights of the 4 Gauss points, (n_cells, 4): reference area, times the
        reference distance to the axis P for an axisymmetric grid (volume per radian).
    inverse_radius : numpy.ndarray
        1/P at the 5 points (zeros in plane strain), (n_cells, 5).
    volume : numpy.ndarray
        Reference volume of each cell (area, or volume per radian), (n_cells,).
    """

    shape_values: np.ndarray
    shape_gradients: np.ndarray
    weights: np.ndarray
    inverse_radius: np.ndarray
    volume: np.ndarray

    @classmethod
    def from_grid(cls, grid: MaterialGrid) -> CellGeometry:
        values, ref_grads = shape_functions(POINTS)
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
        weights = np.abs(det[:, :4])
        inverse_radius = np.zeros(det.shape)
        if grid.axisymmetric:
            radius = np.einsum("qa,ca->cq", values, xe[..., 0])
            if np.any(radius <= 0):
                raise ValueError("an axisymmetric grid needs X[:, 0] > 0 at every Gauss point")
            weights = weights * radius[:, :4]
            inverse_radius = 1.0 / radius
        return cls(
            values,
            np.ascontiguousarray(grads),
            np.ascontiguousarray(weights),
            inverse_radius,
            weights.sum(axis=1),
        )
