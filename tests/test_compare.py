"""``gridfold compare``: a run against references made by independent routes, and perturbed."""

import argparse
import json

import h5py
import meshio
import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator
from scipy.spatial import Delaunay

from gridfold.cli import main as gridfold_main
from gridfold.cli.compare import add_parser
from gridfold.compare import (
    CELL_FIELDS,
    CompareError,
    compare_run,
    load_reference,
    locate,
)

TINY = [
    "geometry.length=0.8",
    "geometry.core_depth=0.5",
    "grid.cells_per_thickness=2",
    "growth.gamma_g=2.5e-5",
    "output.figures=false",
]
H = 0.05


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A tiny folded run (amplitude 1 h) with its ParaView export, made once."""
    out = tmp_path_factory.mktemp("compare") / "run"
    argv = ["run", "--out", str(out), "--no-progress"]
    assert gridfold_main([*argv, *[a for s in TINY for a in ("--set", s)]]) == 0
    with h5py.File(out / "fields.h5") as f:
        data = {k: f[k][-1] for k in ("data", "displacement")}
        data["X"] = f["node_positions"][:]
        data["tau"] = float(f["times"][-1])
    return out, data


def _compare(argv):
    parser = argparse.ArgumentParser(prog="gridfold")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["compare", *argv])
    return args.func(args)


def _tensor_grid(data):
    """gridfold's rectangle as a tensor product: node x, node y, node and cell values."""
    X = data["X"]
    xs, ys = np.unique(X[:, 0]), np.unique(X[:, 1])
    n_t, n_r = len(xs) - 1, len(ys) - 1
    u = data["displacement"].reshape(n_t + 1, n_r + 1, 2)
    return xs, ys, u, data["data"]  # data: (5, n_t, n_r)


def _cell_value(xs, ys, cells, points):
    """The value of the gridfold cell containing each point (piecewise constant)."""
    i = np.clip(np.searchsorted(xs, points[:, 0], side="right") - 1, 0, len(xs) - 2)
    j = np.clip(np.searchsorted(ys, points[:, 1], side="right") - 1, 0, len(ys) - 2)
    return cells[:, i, j].T  # (n, 5)


def _unstructured_reference(data, rng, n_core=1500, n_cortex=2500):
    """The run exported by a route of its own: random points (denser in the cortex) and the
    boundary, Delaunay triangles, the displacement by bilinear interpolation on gridfold's
    cells (exact for its elements), growth as triangle cell data and stress as point data,
    both sampled from the containing gridfold cell."""
    xs, ys, u, cells = _tensor_grid(data)
    x0, x1, top = xs[0], xs[-1], ys[-1]
    core = np.column_stack([rng.uniform(x0, x1, n_core), rng.uniform(0, top - H, n_core)])
    cortex = np.column_stack([rng.uniform(x0, x1, n_cortex), rng.uniform(top - H, top, n_cortex)])
    edge = np.linspace(0, 1, 151)[1:-1]  # not on gridfold's nodes
    side = np.concatenate([np.linspace(0, top - H, 30, endpoint=False), top - H * edge[::4]])
    boundary = np.concatenate(
        [
            np.column_stack([x0 + (x1 - x0) * edge, np.zeros_like(edge)]),
            np.column_stack([x0 + (x1 - x0) * edge, np.full_like(edge, top)]),
            np.column_stack([np.full_like(side, x0), side]),
            np.column_stack([np.full_like(side, x1), side]),
            [[x0, 0], [x1, 0], [x0, top], [x1, top]],
        ]
    )
    points = np.concatenate([core, cortex, boundary])
    triangles = Delaunay(points).simplices
    ux = RegularGridInterpolator((xs, ys), u[..., 0])(points)
    uy = RegularGridInterpolator((xs, ys), u[..., 1])(points)
    displacement = np.column_stack([ux, uy, np.zeros_like(ux)])
    at_points = _cell_value(xs, ys, cells, points)
    at_triangles = _cell_value(xs, ys, cells, points[triangles].mean(axis=1))
    point_data = {"displacement": displacement}
    point_data.update({CELL_FIELDS[c]: at_points[:, c] for c in (2, 3, 4)})
    cell_data = {CELL_FIELDS[c]: [at_triangles[:, c]] for c in (0, 1)}
    return points, triangles, point_data, cell_data


def _perturb(points, point_data, how):
    """A reference that must be reported as different."""
    point_data = {k: v.copy() for k, v in point_data.items()}
    x, y = points[:, 0], points[:, 1]
    if how == "bump":  # a shorter wave of 0.3 h on the surface, fading with depth
        point_data["displacement"][:, 1] += 0.3 * H * np.cos(2 * np.pi * x / 0.4) * (y / y.max())
    elif how == "scaled":
        point_data["displacement"] *= 1.2
    elif how == "stress":
        point_data["sigma_tt"] = 1.5 * point_data["sigma_tt"]
    return point_data


def _write(path, points, triangles, point_data, cell_data, deformed=False):
    xyz = np.column_stack([points, np.zeros(len(points))])
    if deformed:
        xyz = xyz + point_data["displacement"]
    meshio.write(
        path,
        meshio.Mesh(xyz, [("triangle", triangles)], point_data=point_data, cell_data=cell_data),
    )
    return path


@pytest.mark.parametrize("n", [1, 7])
def test_locate_finds_the_containing_triangle(rng, n):
    points = rng.random((200, 2))
    triangles = Delaunay(points).simplices
    targets = rng.random((500, 2)) * 0.8 + 0.1
    index, weights, inside = locate(points, triangles, targets, k=n)
    np.testing.assert_allclose(np.einsum("pk,pkd->pd", weights, points[triangles[index]]), targets)
    assert np.all(weights >= 0)
    expected = Delaunay(points).find_simplex(targets)
    assert np.all(inside == (expected >= 0))


def test_own_paraview_export_agrees_exactly(run, capsys):
    out, _ = run
    vtu = sorted((out / "paraview").glob("step_*.vtu"))[-1]
    assert _compare([str(out), str(vtu), "--out", str(out / "own")]) == 0
    comparison = json.loads((out / "own" / "compare.json").read_text())
    assert comparison["points"] == "deformed"
    assert comparison["agree"] and comparison["missing"] == []
    for row in comparison["rows"]:
        assert row["agree"], row
        if row["max_difference"] is not None:
            assert row["max_difference"] <= 1e-12
    assert (out / "own" / "overlay.png").stat().st_size > 0
    text = capsys.readouterr().out
    assert "fold_amplitude" in text and "sigma_rt" in text and "agree" in text


@pytest.mark.parametrize("suffix", ["vtu", "xdmf"])
@pytest.mark.parametrize("deformed", [False, True])
def test_unstructured_reference_agrees(run, tmp_path, rng, suffix, deformed):
    out, data = run
    points, triangles, point_data, cell_data = _unstructured_reference(data, rng)
    path = _write(tmp_path / f"ref.{suffix}", points, triangles, point_data, cell_data, deformed)
    comparison = compare_run(out, path)
    assert comparison.points == ("deformed" if deformed else "reference")
    assert comparison.coverage == pytest.approx(1.0)
    assert comparison.missing == []
    assert comparison.agree, comparison.table()
    assert comparison.row("fold_amplitude").relative < 0.01
    assert comparison.row("displacement").relative < 0.01
    assert comparison.row("surface_deflection").relative < 0.02
    assert comparison.row("G_t").relative < 0.05  # cell data: the containing triangle's value


@pytest.mark.parametrize(
    ("how", "flagged"),
    [
        ("bump", {"surface_profile", "surface_deflection", "gyrification_index"}),
        ("scaled", {"surface_profile", "displacement", "fold_amplitude"}),
        ("stress", {"sigma_tt"}),
    ],
)
def test_perturbed_reference_is_reported_different(run, tmp_path, rng, how, flagged):
    out, data = run
    points, triangles, point_data, cell_data = _unstructured_reference(data, rng)
    path = _write(
        tmp_path / "ref.vtu", points, triangles, _perturb(points, point_data, how), cell_data
    )
    assert _compare([str(out), str(path), "--out", str(tmp_path / "report")]) == 1
    comparison = json.loads((tmp_path / "report" / "compare.json").read_text())
    assert not comparison["agree"]
    differ = {row["quantity"] for row in comparison["rows"] if not row["agree"]}
    assert flagged <= differ
    if how == "stress":
        assert differ == {"sigma_tt"}


def _profile(data, n=97):
    """The deformed surface resampled at other points along it (arc-length interpolation)."""
    xs, ys, u, _ = _tensor_grid(data)
    surface = np.column_stack([xs, np.full_like(xs, ys[-1])]) + u[:, -1, :]
    arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(surface, axis=0), axis=1))])
    s = np.linspace(0, arc[-1], n)
    return np.column_stack([np.interp(s, arc, surface[:, 0]), np.interp(s, arc, surface[:, 1])])


@pytest.mark.parametrize(("perturb", "agree"), [(0.0, True), (0.3, False)])
def test_surface_profile_csv(run, tmp_path, perturb, agree):
    out, data = run
    profile = _profile(data)
    profile[:, 1] += perturb * H * np.cos(2 * np.pi * profile[:, 0] / 0.4)
    path = tmp_path / "profile.csv"
    np.savetxt(path, profile[::-1], delimiter=",", header="x,y", comments="")  # any order
    comparison = compare_run(out, path)
    assert comparison.points == "profile"
    assert comparison.coverage == pytest.approx(1.0)
    assert set(comparison.missing) == {"displacement", *CELL_FIELDS}
    assert comparison.agree == agree, comparison.table()
    assert (comparison.row("surface_deflection").relative < 0.01) == agree


def test_tau_picks_the_snapshot_and_the_series_step(run):
    out, _ = run
    with h5py.File(out / "fields.h5") as f:
        times = f["times"][:]
    assert len(times) >= 2
    comparison = compare_run(out, out / "fields.pvd", tau=times[0])
    assert comparison.tau == comparison.reference_tau == pytest.approx(times[0])
    assert comparison.agree
    last = compare_run(out, out / "fields.pvd")
    assert last.tau == pytest.approx(times[-1])


@pytest.mark.parametrize(
    ("content", "message"),
    [("x,y\n", "at least two"), ("a,b\n1,nope\n2,3\n", "numeric"), (None, "not found")],
)
def test_bad_references(run, tmp_path, content, message):
    out, _ = run
    path = tmp_path / "bad.csv"
    if content is not None:
        path.write_text(content)
    with pytest.raises(CompareError, match=message):
        load_reference(path)
    assert _compare([str(out), str(path)]) == 2


def test_reference_without_displacement(run, tmp_path):
    out, data = run
    points, triangles, point_data, cell_data = _unstructured_reference(
        data, np.random.default_rng(1), 200, 200
    )
    point_data["U_fem"] = point_data.pop("displacement")
    path = _write(tmp_path / "ref.vtu", points, triangles, point_data, cell_data)
    with pytest.raises(CompareError, match="no displacement"):
        compare_run(out, path)
    comparison = compare_run(out, path, field_names={"displacement": "U_fem"})
    assert comparison.row("displacement").relative < 0.02
