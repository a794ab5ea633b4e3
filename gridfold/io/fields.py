"""``fields.h5``: snapshots of the growth and stress fields, readable by py-pde and h5py.

Layout (py-pde's :class:`~pde.FileStorage` layout, plus node data):

- ``times`` (n,): tau of each snapshot;
- ``data`` (n, 5, n_t, n_r): cell fields G_r, G_t, sigma_rr, sigma_tt, sigma_rt on the
  logical grid (stresses in units of mu_f), a py-pde FieldCollection per snapshot;
- ``displacement`` (n, n_nodes, 2): node displacement x - X;
- ``node_positions`` (n_nodes, 2) and ``connectivity`` (n_cells, 4): the reference grid;
- attributes (JSON strings, as py-pde writes them): ``field_attributes``, ``data_length``.

``pde.FileStorage("fields.h5", write_mode="readonly")`` gives the cell fields as
FieldCollections. The file is rewritten atomically at every snapshot (temporary file, then
rename), so a run killed at any moment leaves a readable file with the snapshots so far.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pde

from ..grids import MaterialGrid
from .atomic import _atomic

FIELD_LABELS = ("G_r", "G_t", "sigma_rr", "sigma_tt", "sigma_rt")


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
            with h5py.File(writer.path, "r") as handle:
                times = handle["times"][:]
                keep = times <= tau + 1e-12
                writer.times = [float(t) for t in times[keep]]
                writer.cell_data = list(handle["data"][:][keep])
                writer.displacements = list(handle["displacement"][:][keep])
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
