"""Reading a reference solution: a mesh file (meshio), a .pvd / XDMF series, or a CSV profile."""

from __future__ import annotations

import csv
import io
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import meshio
import numpy as np
from scipy.spatial import Delaunay

DISPLACEMENT_NAMES = ("displacement", "displacements", "u", "disp")
"""Names under which the reference's displacement is looked for (case-insensitive)."""
_CELL_TYPES = {
    "triangle": [(0, 1, 2)],
    "triangle6": [(0, 1, 2)],
    "triangle7": [(0, 1, 2)],
    "quad": [(0, 1, 2), (0, 2, 3)],
    "quad8": [(0, 1, 2), (0, 2, 3)],
    "quad9": [(0, 1, 2), (0, 2, 3)],
}


class CompareError(ValueError):
    """A reference that cannot be compared (unreadable, no displacement, wrong columns)."""


@dataclass
class Reference:
    """A reference solution read from a file.

    Attributes
    ----------
    kind : {"mesh", "profile"}
        A mesh with fields, or a deformed surface profile.
    points : numpy.ndarray
        Mesh points (n, 2) as read (mesh), or the surface profile points in order (profile).
    triangles : numpy.ndarray
        (m, 3) point indices of the triangles the mesh is interpolated on.
    triangle_cell : numpy.ndarray
        Index of the mesh cell each triangle comes from (-1 for a Delaunay triangulation).
    point_data, cell_data : dict
        Fields by name: (n, k) or (n,) point values, (n_cells, ...) cell values.
    time : float or None
        The time of the step read from a series.
    path : pathlib.Path
        The file.
    """

    kind: str
    points: np.ndarray
    path: Path
    triangles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    triangle_cell: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    point_data: dict[str, np.ndarray] = field(default_factory=dict)
    cell_data: dict[str, np.ndarray] = field(default_factory=dict)
    time: float | None = None

    def find(self, name: str, aliases: Sequence[str] = ()) -> tuple[str, np.ndarray] | None:
        """``("point" | "cell", values)`` of the field called ``name`` or one of ``aliases``
        (case-insensitive; point data first), or None."""
        wanted = [n.lower() for n in (name, *aliases)]
        for where, data in (("point", self.point_data), ("cell", self.cell_data)):
            by_lower = {k.lower(): k for k in data}
            for n in wanted:
                if n in by_lower:
                    return where, data[by_lower[n]]
        return None


def _read_series(path: Path, tau: float | None):
    """The mesh (and its time) of the step of a .pvd / XDMF series nearest ``tau``."""
    if path.suffix.lower() == ".pvd":
        root = ET.parse(path).getroot()
        steps = [
            (float(d.get("timestep", "nan")), path.parent / d.get("file"))
            for d in root.iter("DataSet")
        ]
        if not steps:
            raise CompareError(f"{path}: a .pvd collection without DataSet entries")
        times = np.array([t for t, _ in steps])
        k = len(steps) - 1 if tau is None else int(np.nanargmin(np.abs(times - tau)))
        return meshio.read(steps[k][1]), float(times[k])
    # XDMF: a time series if it is one, else a single mesh
    try:
        with meshio.xdmf.TimeSeriesReader(path) as reader:
            points, cells = reader.read_points_cells()
            n = reader.num_steps
            if n == 0:
                raise ValueError("no steps")
            times = []
            for k in range(n):
                t, _, _ = reader.read_data(k)
                times.append(float(t))
            k = n - 1 if tau is None else int(np.argmin(np.abs(np.array(times) - tau)))
            t, point_data, cell_data = reader.read_data(k)
        return meshio.Mesh(points, cells, point_data=point_data, cell_data=cell_data), float(t)
    except Exception:  # not a time series
        return meshio.read(path), None


def _read_profile(path: Path) -> np.ndarray:
    text = path.read_text(encoding="utf-8")
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise CompareError(f"{path}: an empty CSV file")
    header = [c.strip().lower() for c in rows[0]]
    try:
        [float(c) for c in rows[0]]
        body, columns = rows, (0, 1)
    except ValueError:
        body = rows[1:]
        columns = (header.index("x"), header.index("y")) if {"x", "y"} <= set(header) else (0, 1)
    try:
        points = np.array([[float(r[columns[0]]), float(r[columns[1]])] for r in body])
    except (ValueError, IndexError) as err:
        raise CompareError(f"{path}: expected numeric columns x, y ({err})") from err
    if len(points) < 2:
        raise CompareError(f"{path}: a surface profile needs at least two points")
    return points


def load_reference(path: str | Path, tau: float | None = None) -> Reference:
    """Read a reference: a mesh file (meshio), a .pvd / XDMF series, or a CSV profile.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    tau : float, optional
        For a series: take the step nearest this time (default: the last).

    Raises
    ------
    CompareError
        For a file that cannot be read or has no 2D points.
    """
    path = Path(path)
    if not path.is_file():
        raise CompareError(f"reference {str(path)!r} not found")
    if path.suffix.lower() in (".csv", ".txt"):
        return Reference("profile", _read_profile(path), path)
    time = None
    try:
        if path.suffix.lower() in (".pvd", ".xdmf", ".xmf"):
            mesh, time = _read_series(path, tau)
        else:
            mesh = meshio.read(path)
    except CompareError:
        raise
    except Exception as err:
        raise CompareError(f"cannot read {path} with meshio: {err}") from err
    points = np.asarray(mesh.points, dtype=float)
    if points.ndim != 2 or points.shape[1] < 2:
        raise CompareError(f"{path}: points of shape {points.shape}, expected (n, 2) or (n, 3)")
    if points.shape[1] == 3 and np.ptp(points[:, 2]) > 1e-12 * max(np.ptp(points[:, :2]), 1):
        raise CompareError(f"{path}: the points are not planar (z varies); expected a 2D mesh")
    triangles, owner, offset = [], [], 0
    for block in mesh.cells:
        data = np.asarray(block.data, dtype=np.int64)
        for split in _CELL_TYPES.get(block.type, []):
            triangles.append(data[:, split])
            owner.append(offset + np.arange(len(data)))
        offset += len(data)
    cell_data = {}
    for name, blocks in mesh.cell_data.items():
        if sum(len(b) for b in blocks) == offset:
            cell_data[name] = np.concatenate([np.asarray(b, dtype=float) for b in blocks])
    point_data = {k: np.asarray(v, dtype=float) for k, v in mesh.point_data.items()}
    if triangles:
        tri, tri_cell = np.concatenate(triangles), np.concatenate(owner)
    else:
        tri = Delaunay(points[:, :2]).simplices.astype(np.int64)
        tri_cell = np.full(len(tri), -1, dtype=np.int64)
    return Reference("mesh", points[:, :2].copy(), path, tri, tri_cell, point_data, cell_data, time)
