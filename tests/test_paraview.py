"""ParaView export: VTU per snapshot on the deformed shape and a .pvd collection."""

import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest

from gridfold.grids import rectangle_grid
from gridfold.io.fields import FIELD_LABELS
from gridfold.io.paraview import write_paraview


@pytest.fixture(scope="module")
def run(folding_run):
    return folding_run


def _h5(run_dir):
    with h5py.File(run_dir / "fields.h5", "r") as f:
        return {key: f[key][:] for key in f}


def test_vtu_points_and_cell_data_match_fields(run):
    run_dir, grid = run
    pvd = write_paraview(run_dir, grid)
    assert pvd == run_dir / "fields.pvd"
    h5 = _h5(run_dir)
    n = h5["times"].size
    assert n >= 2
    files = sorted((run_dir / "paraview").glob("step_*.vtu"))
    assert [f.name for f in files] == [f"step_{k:04d}.vtu" for k in range(n)]
    for k, file in enumerate(files):
        mesh = meshio.read(file)
        x = h5["node_positions"] + h5["displacement"][k]
        np.testing.assert_allclose(mesh.points[:, :2], x)
        np.testing.assert_array_equal(mesh.points[:, 2], 0.0)
        np.testing.assert_allclose(mesh.point_data["displacement"][:, :2], h5["displacement"][k])
        np.testing.assert_array_equal(mesh.point_data["displacement"][:, 2], 0.0)
        assert len(mesh.cells) == 1
        assert mesh.cells[0].type == "quad"
        np.testing.assert_array_equal(mesh.cells[0].data, h5["connectivity"])
        for c, label in enumerate(FIELD_LABELS):
            np.testing.assert_allclose(mesh.cell_data[label][0], h5["data"][k, c].ravel())
        np.testing.assert_array_equal(mesh.cell_data["material"][0], grid.cell_material)
    # the deformed shape really differs from the reference one at the last snapshot
    assert np.abs(h5["displacement"][-1]).max() > 1e-3


def test_pvd_lists_timesteps(run):
    run_dir, grid = run
    pvd = write_paraview(run_dir, grid)
    root = ET.parse(pvd).getroot()
    assert root.tag == "VTKFile"
    assert root.get("type") == "Collection"
    datasets = root.find("Collection").findall("DataSet")
    times = _h5(run_dir)["times"]
    np.testing.assert_array_equal([float(d.get("timestep")) for d in datasets], times)
    for k, d in enumerate(datasets):
        assert d.get("file") == f"paraview/step_{k:04d}.vtu"
        assert (run_dir / d.get("file")).is_file()


def test_without_grid_has_no_material_and_no_temp_files(run):
    run_dir, _ = run
    write_paraview(run_dir)
    mesh = meshio.read(run_dir / "paraview" / "step_0000.vtu")
    assert "material" not in mesh.cell_data
    assert set(FIELD_LABELS) <= set(mesh.cell_data)
    leftovers = [p for p in run_dir.rglob("*") if p.name.endswith(".tmp")]
    assert leftovers == []


def test_grid_mismatch_and_missing_file(run, tmp_path):
    run_dir, _ = run
    other = rectangle_grid(length=0.4, core_depth=0.5, cortex_thickness=0.05, cells_per_thickness=2)
    with pytest.raises(ValueError, match="does not match"):
        write_paraview(run_dir, other)
    with pytest.raises(FileNotFoundError):
        write_paraview(tmp_path)
