"""``fields.h5``: snapshots of the growth and stress fields, readable by py-pde and h5py.

Layout (py-pde's :class:`~pde.FileStorage` layout, plus node data):

- ``times`` (n,): tau of each snapshot;
- ``data`` (n, 5, n_t, n_r): cell fields G_r, G_t, sigma_rr, sigma_tt, sigma_rt on the
  logical grid (stresses in units of mu_f), a py-pde FieldCollection per snapshot;
- ``displacement`` (n, n_nodes, 2): node displacement x - X;
- ``node_positions`` (n_nodes, 2) and ``connectivity`` (n_cells, 4): the reference grid;
- attributes (JSON strings, as py-pde writes them): ``field_attributes``, ``data_length``.

``pde.FileStorage("fields.h5", write_mode="readonly")`` gives the cell fields as
FieldCollections; :class:`RunFields` reads everything (cell fields, displacements, the grid):
it is the one reader of the file in gridfold. The file is rewritten atomically at every
snapshot (temporary file, then rename), so a run killed at any moment leaves a readable file
with the snapshots so far.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import pde

from ..grids import MaterialGrid
from .atomic import _atomic

FIELD_LABELS = ("G_r", "G_t", "sigma_rr", "sigma_tt", "sigma_rt")
"""The cell fields of ``fields.h5``, in file order: the one list every reader and writer uses."""


class SnapshotWriter:
    """Collects snapshots and rewrites ``path`` atomically after each one."""

    def __init__(self, path, grid: MaterialGrid):
        self.path = Path(path)
        self.grid = grid
        self.times: list[float] = []
        self.cell_data: list[np.ndarray] = []
        self.displacements: list[np.ndarray] = []
        collection = pde.FieldCollection(
            [pde.ScalarField(grid.logical, 0.0, label=label) for label in FIELD_LABELS]
        )
        self._attributes = collection.attributes_serialized

    @classmethod
    def resume(cls, path, grid: MaterialGrid, tau: float) -> SnapshotWriter:
        """Reopen the snapshots of an earlier run, keeping those at or before tau."""
        writer = cls(path, grid)
        if writer.path.exists():
            stored = RunFields.read(writer.path, allow_empty=True)
            keep = stored.times <= tau + 1e-12
            writer.times = [float(t) for t in stored.times[keep]]
            writer.cell_data = [
                d.reshape(len(FIELD_LABELS), *grid.shape) for d in stored.data[keep]
            ]
            writer.displacements = list(stored.displacement[keep])
        return writer

    def add(self, tau: float, growth_r, growth_t, stress: dict, displacement) -> None:
        """Append the snapshot at tau and rewrite the file."""
        shape = self.grid.shape
        fields = [growth_r, growth_t, stress["rr"], stress["tt"], stress["rt"]]
        self.times.append(float(tau))
        self.cell_data.append(np.stack([np.reshape(f, shape) for f in fields]))
        self.displacements.append(np.asarray(displacement, dtype=float))
        self.write()

    def write(self) -> None:
        def dump(handle):
            with h5py.File(handle, "w") as f:
                f.create_dataset("times", data=np.array(self.times))
                f.create_dataset("data", data=np.array(self.cell_data), compression="gzip")
                f.create_dataset(
                    "displacement", data=np.array(self.displacements), compression="gzip"
                )
                f.create_dataset("node_positions", data=self.grid.node_positions)
                f.create_dataset("connectivity", data=self.grid.connectivity)
                f.attrs["field_attributes"] = json.dumps(self._attributes)
                f.attrs["data_length"] = json.dumps(len(self.times))
                f.attrs["field_labels"] = json.dumps(list(FIELD_LABELS))

        _atomic(self.path, dump)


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
    def read(cls, run_dir, allow_empty: bool = False) -> RunFields:
        """Read ``run_dir/fields.h5`` (or the file itself if ``run_dir`` is a file).

        Raises FileNotFoundError if there is no such file, ValueError if it holds no
        snapshot (unless ``allow_empty``).
        """
        path = Path(run_dir)
        if path.is_dir():
            path = path / "fields.h5"
        if not path.is_file():
            msg = f"no fields.h5 in {path.parent}" if path.name == "fields.h5" else f"no {path}"
            raise FileNotFoundError(msg)
        with h5py.File(path, "r") as handle:
            times = np.asarray(handle["times"][:], dtype=float)
            data = np.asarray(handle["data"][:], dtype=float)
            displacement = np.asarray(handle["displacement"][:], dtype=float)
            node_positions = np.asarray(handle["node_positions"][:], dtype=float)
            connectivity = np.asarray(handle["connectivity"][:], dtype=np.int64)
        if times.size == 0 and not allow_empty:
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

    def collection(self, k: int, grid: MaterialGrid) -> pde.FieldCollection:
        """Snapshot ``k`` as a py-pde FieldCollection on ``grid.logical`` (labels FIELD_LABELS)."""
        self.check_grid(grid)
        return pde.FieldCollection(
            [grid.cell_field(self.data[k, c], label) for c, label in enumerate(FIELD_LABELS)]
        )

    def stress(self, k: int) -> dict[str, np.ndarray]:
        """Cell stresses ``{"rr", "tt", "rt"}`` of snapshot ``k`` (units of mu_f)."""
        return {part: self.field(k, f"sigma_{part}") for part in ("rr", "tt", "rt")}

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
