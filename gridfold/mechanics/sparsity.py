"""The CSR pattern of the tangent, built once per grid and boundary conditions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class CsrPattern:
    """Fixed sparsity pattern with each cell's entries located in it.

    Attributes
    ----------
    indptr, indices : numpy.ndarray
        CSR structure of the free-dof tangent (sorted column indices per row).
    cell_positions : numpy.ndarray
        (n_cells, 8, 8) position in the CSR data array of each local entry (-1 where the row
        or column is prescribed); kernels add straight into the data, nothing is re-sorted.
    """

    indptr: np.ndarray
    indices: np.ndarray
    cell_positions: np.ndarray

    @property
    def diagonal_positions(self) -> np.ndarray:
        """Position of each row's diagonal entry in the CSR data array."""
        rows = np.repeat(np.arange(self.n_rows), np.diff(self.indptr))
        positions = np.flatnonzero(self.indices == rows)
        if len(positions) != self.n_rows:
            raise ValueError("the pattern lacks a diagonal entry")
        return positions

    @property
    def nnz(self) -> int:
        return len(self.indices)

    @property
    def n_rows(self) -> int:
        return len(self.indptr) - 1

    @classmethod
    def build(cls, connectivity: np.ndarray, free_index: np.ndarray) -> CsrPattern:
        n_cells = connectivity.shape[0]
        local = (2 * connectivity[:, :, None] + np.arange(2)[None, None, :]).reshape(n_cells, 8)
        dofs = free_index[local]  # (n_cells, 8), -1 = prescribed
        rows = np.broadcast_to(dofs[:, :, None], (n_cells, 8, 8))
        cols = np.broadcast_to(dofs[:, None, :], (n_cells, 8, 8))
        valid = (rows >= 0) & (cols >= 0)
        n = int(free_index.max()) + 1
        keys = rows.astype(np.int64) * n + cols
        unique, inverse = np.unique(keys[valid], return_inverse=True)
        positions = np.full((n_cells, 8, 8), -1, dtype=np.int64)
        positions[valid] = inverse
        row_of = unique // n
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.add.at(indptr, row_of + 1, 1)
        indptr = np.cumsum(indptr)
        return cls(indptr, (unique % n).astype(np.int64), positions)
