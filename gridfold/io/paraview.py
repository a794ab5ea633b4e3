"""ParaView export of ``fields.h5``: one VTU file per snapshot plus a ``.pvd`` collection.

Each ``paraview/step_XXXX.vtu`` holds the grid at one snapshot on the *deformed* shape
(points ``x = X + u``, with z = 0) as quad cells, the node displacement as point data and
the cell fields ``G_r``, ``G_t``, ``sigma_rr``, ``sigma_tt``, ``sigma_rt`` (stresses in units
of mu_f, components in the local (e_r, e_t) frame), plus ``material`` (0 core, 1 cortex) when
the :class:`~gridfold.grids.MaterialGrid` is given. ``fields.pvd`` in the run folder lists the
steps with ``timestep = tau``, so ParaView opens the whole run as a time series. Every file is
written atomically (temporary file in the same folder, then :func:`os.replace`).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from ..grids import MaterialGrid
from .atomic import _atomic, atomic_path
from .fields import FIELD_LABELS, RunFields

PARAVIEW_DIR = "paraview"
"""Sub-folder of the run folder holding the VTU files."""
PVD_NAME = "fields.pvd"
"""Name of the ParaView collection file in the run folder."""


def step_name(index: int) -> str:
    """File name of the VTU file of snapshot ``index``, e.g. ``step_0003.vtu``."""
    return f"step_{index:04d}.vtu"


def _write_vtu_atomic(path: Path, mesh: meshio.Mesh) -> None:
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")


def _pvd_text(times, files) -> str:
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    for tau, name in zip(times, files, strict=True):
        lines.append(
            f'    <DataSet timestep="{float(tau)!r}" group="" part="0" file={quoteattr(name)}/>'
        )
    lines += ["  </Collection>", "</VTKFile>", ""]
    return "\n".join(lines)


def write_paraview(run_dir, grid: MaterialGrid | None = None) -> Path:
    """Write the snapshots of ``run_dir/fields.h5`` as VTU files and a ParaView collection.

    Parameters
    ----------
    run_dir : str or os.PathLike
        Run folder containing ``fields.h5``.
    grid : MaterialGrid, optional
        The run's grid; if given, its ``cell_material`` is written as the cell field
        ``material`` and its node positions and connectivity are checked against the file.

    Returns
    -------
    pathlib.Path
        Path of the collection file ``run_dir/fields.pvd``; the VTU files are
        ``run_dir/paraview/step_0000.vtu``, ``step_0001.vtu``, ... in snapshot order.

    Raises
    ------
    FileNotFoundError
        If ``run_dir/fields.h5`` does not exist.
    ValueError
        If ``grid`` does not match the grid stored in the file.
    """
    run_dir = Path(run_dir)
    snapshots = RunFields.read(run_dir, allow_empty=True)
    times, data, displacement = snapshots.times, snapshots.data, snapshots.displacement
    reference, connectivity = snapshots.node_positions, snapshots.connectivity
    n_cells = connectivity.shape[0]
    material = None
    if grid is not None:
        snapshots.check_grid(grid)
        material = np.asarray(grid.cell_material, dtype=np.int32)

    out_dir = run_dir / PARAVIEW_DIR
    out_dir.mkdir(parents=True, exist_ok=True)
    zeros = np.zeros((reference.shape[0], 1))
    names = []
    for k in range(times.size):
        u = displacement[k]
        points = np.hstack([reference + u, zeros])
        cell_data = {
            label: [np.ascontiguousarray(data[k, c].reshape(n_cells))]
            for c, label in enumerate(FIELD_LABELS)
        }
        if material is not None:
            cell_data["material"] = [material]
        mesh = meshio.Mesh(
            points,
            [("quad", connectivity)],
            point_data={"displacement": np.hstack([u, zeros])},
            cell_data=cell_data,
        )
        name = step_name(k)
        _write_vtu_atomic(out_dir / name, mesh)
        names.append(name)

    # Steps left over from an earlier export with more snapshots would be stale.
    for stale in out_dir.glob("step_*.vtu"):
        if stale.name not in names:
            stale.unlink(missing_ok=True)

    text = _pvd_text(times, [f"{PARAVIEW_DIR}/{name}" for name in names]).encode()
    return _atomic(run_dir / PVD_NAME, lambda handle: handle.write(text))
