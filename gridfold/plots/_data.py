"""Reading a run's ``fields.h5`` for plotting."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ..grids import MaterialGrid
from ..io.fields import FIELD_LABELS


@dataclass(frozen=True)
class RunFields:
    """The snapshots stored in a run's ``fields.h5``.

    Attributes
    ----------
    times : numpy.ndarray
        tau of each snapshot, shape (n,).
    data : numpy.ndarray
        Cell fields G_r, G_t, sigma_rr, sigma_tt, sigma_rt in cell order, (n, 5, n_cells).
    displacement : numpy.ndarray
        Node displacement u = x - X, shape (n, n_nodes, 2).
    node_positions : numpy.ndarray
        Reference node positions X, shape (n_nodes, 2).
    connectivity : numpy.ndarray
        Quad corners of each cell, shape (n_cells, 4).
    """

    times: np.ndarray
    data: np.ndarray
    displacement: np.ndarray
    node_positions: np.ndarray
    connectivity: np.ndarray

    @classmethod
    def read(cls, run_dir) -> RunFields:
        """Read ``run_dir/fields.h5`` (or the file itself if ``run_dir`` is a file)."""
        path = Path(run_dir)
        if path.is_dir():
            path = path / "fields.h5"
        if not path.is_file():
            msg = f"no fields.h5 at {path}"
            raise FileNotFoundError(msg)
        with h5py.File(path, "r") as handle:
            times = np.asarray(handle["times"][:], dtype=float)
            data = np.asarray(handle["data"][:], dtype=float)
            displacement = np.asarray(handle["displacement"][:], dtype=float)
            node_positions = np.asarray(handle["node_positions"][:], dtype=float)
            connectivity = np.asarray(handle["connectivity"][:], dtype=np.int64)
        if times.size == 0:
            msg = f"{path} holds no snapshots"
            raise ValueError(msg)
        data = data.reshape(times.size, len(FIELD_LABELS), connectivity.shape[0])
        return cls(times, data, displacement, node_positions, connectivity)

    def __len__(self) -> int:
        return self.times.size

    def index(self, tau: float | None = None) -> int:
        """Index of the snapshot nearest ``tau`` (the last one if ``tau`` is None)."""
        if tau is None:
            return len(self) - 1
        return int(np.argmin(np.abs(self.times - float(tau))))

    def positions(self, k: int) -> np.ndarray:
        """Deformed node positions x = X + u of snapshot ``k``, shape (n_nodes, 2)."""
        return self.node_positions + self.displacement[k]

    def field(self, k: int, label: str) -> np.ndarray:
        """Cell values of field ``label`` (one of ``FIELD_LABELS``) at snapshot ``k``."""
        return self.data[k, FIELD_LABELS.index(label)]

    def check_grid(self, grid: MaterialGrid) -> None:
        """Raise ValueError if ``grid`` is not the grid the snapshots were written on."""
        if (
            grid.n_cells != self.connectivity.shape[0]
            or grid.node_positions.shape != self.node_positions.shape
            or not np.allclose(grid.node_positions, self.node_positions)
        ):
            msg = (
                f"grid ({grid.n_cells} cells, {grid.n_nodes} nodes) does not match fields.h5 "
                f"({self.connectivity.shape[0]} cells, {self.node_positions.shape[0]} nodes)"
            )
            raise ValueError(msg)


def cortex_thickness(grid: MaterialGrid) -> float:
    """Reference cortex thickness h: radial extent of the top ``cortex_cells`` rows."""
    radial = grid.mapping.radial_nodes
    return float(radial[-1] - radial[grid.interface_row])


def interface_nodes(grid: MaterialGrid) -> np.ndarray:
    """Nodes of the cortex/core interface (the cortex's lower boundary), ordered along it."""
    n_t = grid.shape[0]
    n_t_nodes = n_t if grid.periodic else n_t + 1
    return grid.node_index(np.arange(n_t_nodes), grid.interface_row)


def closed(indices: np.ndarray, periodic: bool) -> np.ndarray:
    """Append the first node to a periodic (closed) node line."""
    return np.append(indices, indices[0]) if periodic else indices
