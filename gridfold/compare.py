"""FEM cross-check: compare a gridfold run with a reference solution of the same scene.

``gridfold compare DIR REFERENCE [--tau T] [--out FOLDER] [--rtol R] [--field NAME=REFNAME]``

REFERENCE is one of

- a mesh file meshio reads (VTU, XDMF, VTK, ...; an XDMF time series or a ParaView ``.pvd``
  collection gives the step nearest ``--tau``) with the displacement as point data (named
  ``displacement``, ``u``, ``U`` or ``disp``; 2 or 3 components) and, if present, the growth
  and stress fields ``G_r``, ``G_t``, ``sigma_rr``, ``sigma_tt``, ``sigma_rt`` (gridfold's
  names and conventions: stresses in units of μ_f along the material directions) as point or
  cell data (``--field sigma_rr=S_yy`` maps other names). The points may be the reference or
  the deformed configuration (``points - displacement``); ``--points auto`` picks the one
  whose bounding box matches gridfold's reference domain;
- a CSV file of the deformed surface profile: columns ``x`` and ``y`` (or the first two
  columns), ordered along the surface.

Everything is interpolated onto gridfold's reference configuration: point data linearly on
the reference's own cells (triangles, quads split in two; a Delaunay triangulation of the
points if the file has none), cell data as the value of the reference cell containing the
point; the displacement at gridfold's nodes, the other fields at gridfold's cell centres. A
surface profile is sampled where the outward normals through gridfold's deformed surface nodes
cross it. The report (printed, and written as ``compare.csv`` / ``compare.json`` with the
overlay plot ``overlay.png`` into ``--out``, default ``DIR/compare/``) gives the wavelength
and fold amplitude of both (:func:`gridfold.analysis.folds.measure_folds`), and the L2
(area-weighted root mean square) and max differences of the surface profile and of every field
both have, with the L2 difference relative to the field's scale; a row *agrees* when that
relative difference is at most ``--rtol`` (default 0.05). Exit code 0 when every row agrees,
1 when one differs, 2 for a usage error.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "CELL_FIELDS",
    "DISPLACEMENT_NAMES",
    "Comparison",
    "Reference",
    "Row",
    "add_parser",
    "compare_run",
    "load_reference",
    "locate",
    "plot_overlay",
]

CELL_FIELDS = ("G_r", "G_t", "sigma_rr", "sigma_tt", "sigma_rt")
"""gridfold's cell fields (``fields.h5``), compared when the reference has them."""
DISPLACEMENT_NAMES = ("displacement", "displacements", "u", "disp")
"""Names under which the reference's displacement is looked for (case-insensitive)."""
_UNGROWN = {"G_r": 1.0, "G_t": 1.0}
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


# --------------------------------------------------------------------------------------
# the reference
# --------------------------------------------------------------------------------------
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
    import meshio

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
    import meshio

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
        from scipy.spatial import Delaunay

        tri = Delaunay(points[:, :2]).simplices.astype(np.int64)
        tri_cell = np.full(len(tri), -1, dtype=np.int64)
    return Reference("mesh", points[:, :2].copy(), path, tri, tri_cell, point_data, cell_data, time)


# --------------------------------------------------------------------------------------
# interpolation
# --------------------------------------------------------------------------------------
def locate(points: np.ndarray, triangles: np.ndarray, targets: np.ndarray, k: int = 12):
    """The triangle containing each target and the target's barycentric coordinates.

    Targets outside every triangle get the triangle whose barycentric coordinates are least
    negative, with those coordinates clipped to the triangle (the nearest point of it).

    Parameters
    ----------
    points : numpy.ndarray
        (n, 2) vertices.
    triangles : numpy.ndarray
        (m, 3) vertex indices.
    targets : numpy.ndarray
        (p, 2) points to locate.
    k : int
        Candidate triangles per target (those with the nearest centroids; doubled until found).

    Returns
    -------
    index : numpy.ndarray
        (p,) triangle index.
    weights : numpy.ndarray
        (p, 3) barycentric coordinates (non-negative, summing to one).
    inside : numpy.ndarray
        (p,) whether the target lies in (or on) the triangle.
    """
    from scipy.spatial import cKDTree

    corners = points[triangles]  # (m, 3, 2)
    tree = cKDTree(corners.mean(axis=1))
    a = corners[:, 0]
    e1, e2 = corners[:, 1] - a, corners[:, 2] - a
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    det = np.where(np.abs(det) > 0, det, np.inf)  # degenerate triangles never contain
    p = len(targets)
    index = np.zeros(p, dtype=np.int64)
    best = np.full(p, -np.inf)
    weights = np.zeros((p, 3))
    todo = np.arange(p)
    n_tri = len(triangles)
    k = min(k, n_tri)
    while todo.size:
        _, cand = tree.query(targets[todo], k=k)
        cand = np.asarray(cand).reshape(len(todo), -1)
        d = targets[todo][:, None, :] - a[cand]
        l1 = (d[..., 0] * e2[cand, 1] - d[..., 1] * e2[cand, 0]) / det[cand]
        l2 = (e1[cand, 0] * d[..., 1] - e1[cand, 1] * d[..., 0]) / det[cand]
        lam = np.stack([1 - l1 - l2, l1, l2], axis=-1)
        worst = lam.min(axis=-1)
        pick = np.argmax(worst, axis=1)
        rows = np.arange(len(todo))
        score = worst[rows, pick]
        better = score > best[todo]
        sel = todo[better]
        index[sel] = cand[rows, pick][better]
        weights[sel] = lam[rows, pick][better]
        best[sel] = score[better]
        found = best[todo] >= -1e-9
        if k >= n_tri:
            break
        todo = todo[~found]
        k = min(2 * k, n_tri)
    inside = best >= -1e-9
    weights = np.clip(weights, 0.0, None)
    weights /= weights.sum(axis=1, keepdims=True)
    return index, weights, inside


class _Interpolator:
    """Point and cell data of a reference mesh evaluated at target points."""

    def __init__(self, reference: Reference, base: np.ndarray, targets: np.ndarray):
        self.reference = reference
        self.triangle, self.weights, self.inside = locate(base, reference.triangles, targets)

    def __call__(self, where: str, values: np.ndarray) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        if where == "point":
            corner = values[self.reference.triangles[self.triangle]]  # (p, 3, ...)
            w = self.weights.reshape(self.weights.shape + (1,) * (corner.ndim - 2))
            return np.sum(w * corner, axis=1)
        owner = self.reference.triangle_cell[self.triangle]
        if np.any(owner < 0):
            raise CompareError("cell data without cells")
        return values[owner]


# --------------------------------------------------------------------------------------
# the comparison
# --------------------------------------------------------------------------------------
@dataclass
class Row:
    """One line of the report.

    For a measure (wavelength, amplitude, ...): ``gridfold`` and ``reference`` are the two
    values, ``max_difference`` their absolute difference, ``relative`` that over the gridfold
    value. For a field: the two are the L2 norms, ``l2_difference`` and ``max_difference``
    those of the difference, ``relative`` the L2 difference over ``scale``.
    """

    quantity: str
    kind: str
    gridfold: float | None
    reference: float | None
    l2_difference: float | None
    max_difference: float | None
    relative: float | None
    scale: float | None
    agree: bool


@dataclass
class Comparison:
    """The result of :func:`compare_run`.

    Attributes
    ----------
    rows : list of Row
    tau : float
        The gridfold snapshot compared.
    reference_tau : float or None
        The reference step's time (series only).
    points : str
        ``"reference"``, ``"deformed"`` (mesh) or ``"profile"``.
    missing : list of str
        gridfold fields the reference does not have.
    coverage : float
        Fraction of the gridfold points that lie inside the reference (or whose normal
        crosses the reference profile).
    rtol : float
    """

    rows: list[Row]
    tau: float
    reference_tau: float | None
    points: str
    missing: list[str]
    coverage: float
    rtol: float
    reference_path: str = ""
    run_dir: str = ""
    surface: dict = field(default_factory=dict, repr=False)

    @property
    def agree(self) -> bool:
        return all(row.agree for row in self.rows)

    def row(self, quantity: str) -> Row:
        return next(r for r in self.rows if r.quantity == quantity)

    def to_dict(self) -> dict:
        out = asdict(self)
        out.pop("surface")
        out["agree"] = self.agree
        return out

    def table(self) -> str:
        """The report as an aligned text table."""

        def fmt(v):
            if v is None:
                return "-"
            if isinstance(v, bool):
                return "yes" if v else "NO"
            return f"{v:.4g}"

        head = ("quantity", "gridfold", "reference", "L2 diff", "max diff", "relative", "agree")
        lines = [head] + [
            (
                r.quantity,
                fmt(r.gridfold),
                fmt(r.reference),
                fmt(r.l2_difference),
                fmt(r.max_difference),
                fmt(r.relative),
                fmt(r.agree),
            )
            for r in self.rows
        ]
        widths = [max(len(line[c]) for line in lines) for c in range(len(head))]
        text = [
            "  ".join(
                s.rjust(w) if c else s.ljust(w)
                for c, (s, w) in enumerate(zip(line, widths, strict=True))
            )
            for line in lines
        ]
        text.insert(1, "  ".join("-" * w for w in widths))
        return "\n".join(text)


def _weighted(diff: np.ndarray, weights: np.ndarray) -> float:
    return float(np.sqrt(np.sum(weights * diff**2) / np.sum(weights)))


def _field_row(name, kind, ours, theirs, weights, rtol, ungrown=0.0) -> Row:
    ours, theirs = np.asarray(ours, float), np.asarray(theirs, float)
    diff = ours - theirs
    if diff.ndim == 2:  # vectors: pointwise norms
        size = np.linalg.norm(diff, axis=1)
        norm_ours, norm_theirs = np.linalg.norm(ours, axis=1), np.linalg.norm(theirs, axis=1)
        scale = float(np.max(np.linalg.norm(ours - ungrown, axis=1)))
    else:
        size, norm_ours, norm_theirs = np.abs(diff), np.abs(ours), np.abs(theirs)
        scale = float(np.max(np.abs(ours - ungrown)))
    l2 = _weighted(size, weights)
    scale = scale if scale > 0 else 1.0
    relative = l2 / scale
    return Row(
        name,
        kind,
        _weighted(norm_ours, weights),
        _weighted(norm_theirs, weights),
        l2,
        float(np.max(size)),
        relative,
        scale,
        bool(relative <= rtol),
    )


def _measure_row(name, ours, theirs, rtol, exact=False) -> Row:
    if ours is None or theirs is None:
        same = ours is None and theirs is None
        return Row(name, "measure", ours, theirs, None, None, None, None, same)
    ours, theirs = float(ours), float(theirs)
    diff = abs(theirs - ours)
    relative = diff / abs(ours) if ours else (0.0 if diff == 0 else math.inf)
    agree = diff == 0 if exact else relative <= rtol
    return Row(name, "measure", ours, theirs, None, diff, relative, abs(ours), bool(agree))


def _outward(grid) -> np.ndarray:
    """Reference outward unit normals e_r at the surface nodes (as surface_deflection)."""
    nodes = grid.surface_nodes
    t = grid.mapping.tangential_nodes[: len(nodes)]
    r = np.full(len(nodes), grid.mapping.radial_nodes[-1])
    e_r, _ = grid.mapping.frame(t, r)
    return e_r


def _ray_hits(origins: np.ndarray, directions: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Signed distance s along each ray origin + s direction to its nearest crossing of the
    polyline (NaN where it does not cross)."""
    p, q = polyline[:-1], polyline[1:]
    seg = q - p  # (m, 2)
    d = directions[:, None, :]
    w = p[None, :, :] - origins[:, None, :]  # (n, m, 2)
    denom = d[..., 0] * seg[None, :, 1] - d[..., 1] * seg[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[..., 0] * seg[None, :, 1] - w[..., 1] * seg[None, :, 0]) / denom
        t = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / denom
    ok = (np.abs(denom) > 1e-300) & (t >= -1e-9) & (t <= 1 + 1e-9)
    s = np.where(ok, s, np.nan)
    out = np.full(len(origins), np.nan)
    has = ok.any(axis=1)
    out[has] = s[has, np.nanargmin(np.abs(s[has]), axis=1)]
    return out


def _cell_areas(positions: np.ndarray, connectivity: np.ndarray) -> np.ndarray:
    x, y = positions[connectivity, 0], positions[connectivity, 1]
    return 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))


def _node_weights(grid) -> np.ndarray:
    areas = _cell_areas(grid.node_positions, grid.connectivity)
    weights = np.zeros(grid.n_nodes)
    np.add.at(weights, grid.connectivity.ravel(), np.repeat(areas / 4, 4))
    return weights


def _bbox_mismatch(points: np.ndarray, target: np.ndarray) -> float:
    return float(
        np.abs(points.min(axis=0) - target.min(axis=0)).sum()
        + np.abs(points.max(axis=0) - target.max(axis=0)).sum()
    )


def _snapshot(run_dir: Path, tau: float | None):
    import h5py

    path = run_dir / "fields.h5"
    if not path.is_file():
        raise CompareError(f"no fields.h5 in {run_dir} (not a gridfold run folder)")
    with h5py.File(path, "r") as f:
        times = np.asarray(f["times"][:], dtype=float)
        if times.size == 0:
            raise CompareError(f"{path} holds no snapshot")
        k = times.size - 1 if tau is None else int(np.argmin(np.abs(times - tau)))
        data = np.asarray(f["data"][k], dtype=float)
        displacement = np.asarray(f["displacement"][k], dtype=float)
        nodes = np.asarray(f["node_positions"][:], dtype=float)
    cells = {label: data[c].ravel() for c, label in enumerate(CELL_FIELDS)}
    return float(times[k]), displacement, cells, nodes


def compare_run(
    run_dir: str | Path,
    reference: str | Path | Reference,
    tau: float | None = None,
    rtol: float = 0.05,
    points: str = "auto",
    field_names: dict[str, str] | None = None,
) -> Comparison:
    """Compare the gridfold run in ``run_dir`` with a reference solution.

    Parameters
    ----------
    run_dir : str or os.PathLike
        A ``gridfold run`` folder (``scene.toml``, ``fields.h5``).
    reference : str, os.PathLike or Reference
        The reference file (:func:`load_reference`).
    tau : float, optional
        Compare gridfold's snapshot nearest tau (and a series' step nearest tau); default:
        the last of each.
    rtol : float
        A row agrees when its relative difference is at most this.
    points : {"auto", "reference", "deformed"}
        Whether the reference mesh points are the reference or the deformed configuration.
    field_names : dict, optional
        gridfold field name -> the reference's name for it.

    Returns
    -------
    Comparison

    Raises
    ------
    CompareError
        For a run folder or reference that cannot be compared.
    """
    from .analysis.folds import measure_folds
    from .scene import load_scene
    from .scene.build import build_setup

    run_dir = Path(run_dir)
    if not (run_dir / "scene.toml").is_file():
        raise CompareError(f"no scene.toml in {run_dir} (not a gridfold run folder)")
    if points not in ("auto", "reference", "deformed"):
        raise CompareError(f"points must be auto, reference or deformed, not {points!r}")
    setup, _ = build_setup(load_scene(run_dir / "scene.toml"))
    grid, h = setup.grid, setup.cortex_thickness
    tau_run, u_ours, cells_ours, nodes = _snapshot(run_dir, tau)
    if nodes.shape != grid.node_positions.shape or not np.allclose(nodes, grid.node_positions):
        raise CompareError(f"fields.h5 in {run_dir} does not match its scene.toml grid")
    ref = reference if isinstance(reference, Reference) else load_reference(reference, tau)
    names = dict(field_names or {})
    X = grid.node_positions
    ours_positions = X + u_ours
    surface = grid.surface_nodes
    e_r = _outward(grid)
    missing: list[str] = []
    rows: list[Row] = []

    if ref.kind == "profile":
        mode = "profile"
        profile = ref.points
        if grid.mapping.is_flat:
            profile = profile[np.argsort(profile[:, 0], kind="stable")]
        s = _ray_hits(ours_positions[surface], e_r, profile)
        covered = np.isfinite(s)
        coverage = float(covered.mean())
        if not covered.any():
            raise CompareError(f"{ref.path}: the profile does not cross gridfold's surface normals")
        s = np.where(covered, s, 0.0)
        theirs_positions = ours_positions.copy()
        theirs_positions[surface] = ours_positions[surface] + s[:, None] * e_r
        missing = ["displacement", *CELL_FIELDS]
        interp_cells = None
        u_theirs = None
        overlay_ref = profile
    else:
        found = ref.find(names.get("displacement", "displacement"), DISPLACEMENT_NAMES)
        if found is None or found[0] != "point":
            raise CompareError(
                f"{ref.path}: no displacement point data (looked for "
                f"{', '.join(DISPLACEMENT_NAMES)}; have {', '.join(ref.point_data) or 'none'})"
            )
        u_ref = found[1].reshape(len(ref.points), -1)[:, :2]
        if points == "auto":
            as_ref = _bbox_mismatch(ref.points, X)
            as_def = _bbox_mismatch(ref.points - u_ref, X)
            mode = "deformed" if as_def < as_ref else "reference"
        else:
            mode = points
        base = ref.points - u_ref if mode == "deformed" else ref.points
        at_nodes = _Interpolator(ref, base, X)
        u_theirs = at_nodes("point", u_ref)
        theirs_positions = X + u_theirs
        centres = X[grid.connectivity].mean(axis=1)
        interp_cells = _Interpolator(ref, base, centres)
        coverage = float(np.mean(np.concatenate([at_nodes.inside, interp_cells.inside])))
        covered = at_nodes.inside[surface]
        overlay_ref = theirs_positions[surface]

    # measures of the folds
    folds_ours = measure_folds(grid, ours_positions, h)
    folds_theirs = measure_folds(grid, theirs_positions, h)
    for key, exact in (
        ("wavelength_spacing", False),
        ("wavelength_fft", False),
        ("fold_amplitude", False),
        ("n_folds", True),
        ("gyrification_index", False),
    ):
        ours_value, theirs_value = getattr(folds_ours, key), getattr(folds_theirs, key)
        row = _measure_row(key, ours_value, theirs_value, rtol, exact)
        if key == "gyrification_index" and row.gridfold is not None:  # compare GI - 1
            excess = abs(row.gridfold - 1.0) or 1.0
            row.relative = row.max_difference / excess
            row.scale, row.agree = excess, bool(row.relative <= rtol)
        rows.append(row)

    # the surface profile: outward displacement of the surface nodes
    out_ours = np.einsum("ni,ni->n", ours_positions[surface] - X[surface], e_r)
    out_theirs = np.einsum("ni,ni->n", theirs_positions[surface] - X[surface], e_r)
    seg = np.linalg.norm(np.diff(X[surface], axis=0), axis=1)
    w_surface = np.zeros(len(surface))
    w_surface[:-1] += seg / 2
    w_surface[1:] += seg / 2
    w_surface = np.where(covered, w_surface, 0.0)
    if not w_surface.any():
        w_surface = np.ones(len(surface))
    rows.append(
        _field_row(
            "surface_profile",
            "surface",
            out_ours[covered] if covered.any() else out_ours,
            out_theirs[covered] if covered.any() else out_theirs,
            w_surface[covered] if covered.any() else w_surface,
            rtol,
        )
    )

    # the folds alone: the deflection without the uniform thickening (or global shape)
    from .analysis import surface_deflection

    sel = covered if covered.any() else np.ones(len(surface), dtype=bool)
    rows.append(
        _field_row(
            "surface_deflection",
            "surface",
            surface_deflection(grid, ours_positions)[sel],
            surface_deflection(grid, theirs_positions)[sel],
            w_surface[sel] if w_surface[sel].any() else np.ones(int(sel.sum())),
            rtol,
        )
    )

    # the fields
    if u_theirs is not None:
        rows.append(
            _field_row("displacement", "node field", u_ours, u_theirs, _node_weights(grid), rtol)
        )
        areas = _cell_areas(X, grid.connectivity)
        for label in CELL_FIELDS:
            found = ref.find(names.get(label, label))
            if found is None:
                missing.append(label)
                continue
            where, values = found
            values = values.reshape(len(values), -1)
            if values.shape[1] != 1:
                missing.append(label)
                continue
            theirs = interp_cells(where, values[:, 0])
            rows.append(
                _field_row(
                    label,
                    "cell field",
                    cells_ours[label],
                    theirs,
                    areas,
                    rtol,
                    _UNGROWN.get(label, 0.0),
                )
            )
    return Comparison(
        rows,
        tau_run,
        ref.time,
        mode,
        missing,
        coverage,
        rtol,
        str(ref.path),
        str(run_dir),
        surface={
            "along": X[surface] @ np.array([1.0, 0.0])
            if grid.mapping.is_flat
            else np.concatenate([[0.0], np.cumsum(seg)]),
            "ours_positions": ours_positions[surface],
            "reference_curve": overlay_ref,
            "outward_ours": out_ours,
            "outward_reference": out_theirs,
            "covered": covered,
            "h": h,
            "grid": grid,
            "u_ours": u_ours,
            "u_reference": u_theirs,
        },
    )


# --------------------------------------------------------------------------------------
# outputs
# --------------------------------------------------------------------------------------
def plot_overlay(comparison: Comparison, path: str | Path) -> Path:
    """The overlay plot: both deformed surfaces, their outward displacement along the surface
    with the difference, and (for a mesh reference) the displacement difference over the body.

    Returns the path written.
    """
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure

    s = comparison.surface
    h = s["h"]
    has_field = s["u_reference"] is not None
    fig = Figure(figsize=(16.0 if has_field else 11.0, 4.2), layout="constrained")
    panels = fig.subplots(1, 3 if has_field else 2)
    ax_surface, ax_profile = panels[0], panels[1]
    ours, curve = s["ours_positions"], s["reference_curve"]
    ax_surface.plot(ours[:, 0], ours[:, 1], "-", color="C0", lw=1.5, label="gridfold")
    ax_surface.plot(curve[:, 0], curve[:, 1], "--", color="C3", lw=1.2, label="reference")
    ax_surface.set_title("deformed surface")
    ax_surface.set_xlabel("x")
    ax_surface.set_ylabel("y")
    ax_surface.legend(fontsize="small")
    along, covered = s["along"], s["covered"]
    ax_profile.plot(along, s["outward_ours"] / h, color="C0", label="gridfold")
    ax_profile.plot(
        along[covered], s["outward_reference"][covered] / h, "--", color="C3", label="reference"
    )
    ax_profile.plot(
        along[covered],
        (s["outward_reference"] - s["outward_ours"])[covered] / h,
        color="k",
        lw=0.8,
        label="reference − gridfold",
    )
    ax_profile.set_xlabel("along the surface (reference)")
    ax_profile.set_ylabel("outward displacement / h")
    ax_profile.set_title(f"surface profile, τ = {comparison.tau:.4g}")
    ax_profile.legend(fontsize="small")
    if has_field:
        grid = s["grid"]
        ax = panels[2]
        diff = np.linalg.norm(s["u_reference"] - s["u_ours"], axis=1)
        deformed = grid.node_positions + s["u_ours"]
        polys = PolyCollection(deformed[grid.connectivity], cmap="magma", edgecolors="none")
        cell_diff = diff[grid.connectivity].mean(axis=1) / h
        polys.set_array(cell_diff)
        polys.set_clim(0.0, max(float(cell_diff.max()), 1e-12))
        ax.add_collection(polys)
        ax.autoscale_view()
        ax.set_aspect("equal")
        fig.colorbar(polys, ax=ax, label="|u_reference − u_gridfold| / h", shrink=0.8)
        ax.set_title("displacement difference (on gridfold's deformed grid)")
    verdict = "agree" if comparison.agree else "DIFFER"
    fig.suptitle(f"gridfold vs {Path(comparison.reference_path).name}: {verdict}")
    path = Path(path)
    fig.savefig(path, dpi=150)
    return path


def write_report(comparison: Comparison, out_dir: str | Path, plot: bool = True) -> list[Path]:
    """Write ``compare.csv``, ``compare.json`` and (``plot``) ``overlay.png`` into out_dir."""
    from .io import write_json_atomic
    from .io.atomic import write_text_atomic

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    buffer = io.StringIO()
    names = list(Row.__dataclass_fields__)
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(names)
    for row in comparison.rows:
        writer.writerow(["" if getattr(row, n) is None else getattr(row, n) for n in names])
    write_text_atomic(out / "compare.csv", buffer.getvalue())
    write_json_atomic(out / "compare.json", comparison.to_dict())
    written = [out / "compare.csv", out / "compare.json"]
    if plot:
        written.append(plot_overlay(comparison, out / "overlay.png"))
    return written


# --------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------
def _compare_command(args: argparse.Namespace) -> int:
    from .cli import _fail
    from .scene import SceneError

    names = {}
    for item in args.field:
        if "=" not in item:
            return _fail(f"bad --field {item!r}: expected GRIDFOLD_NAME=REFERENCE_NAME")
        ours, theirs = (s.strip() for s in item.split("=", 1))
        if ours not in ("displacement", *CELL_FIELDS):
            return _fail(
                f"--field {item!r}: {ours!r} is not one of displacement, " + ", ".join(CELL_FIELDS)
            )
        names[ours] = theirs
    try:
        comparison = compare_run(args.dir, args.reference, args.tau, args.rtol, args.points, names)
    except (CompareError, SceneError) as err:
        return _fail(str(err))
    out = Path(args.out) if args.out else Path(args.dir) / "compare"
    written = write_report(comparison, out, plot=not args.no_plot)
    when = f"gridfold τ = {comparison.tau:.5g}"
    if comparison.reference_tau is not None:
        when += f", reference τ = {comparison.reference_tau:.5g}"
    print(
        f"gridfold compare: {args.dir} vs {args.reference} ({when}; reference points: "
        f"{comparison.points}; coverage {100 * comparison.coverage:.1f} %)"
    )
    print(comparison.table())
    if comparison.missing:
        print(f"not in the reference: {', '.join(comparison.missing)}")
    verdict = "agree" if comparison.agree else "DIFFER"
    print(f"{verdict} (rtol {comparison.rtol:g}); wrote " + ", ".join(str(p) for p in written))
    return 0 if comparison.agree else 1


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``gridfold compare`` on an argparse subparsers object.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The compare parser; its ``func`` default is the handler (parsed args -> exit code:
        0 agree, 1 differ, 2 a usage error).
    """
    parser = subparsers.add_parser(
        "compare",
        help="compare a run with an FEM reference (VTU/XDMF via meshio, or a CSV profile)",
        description=__doc__.split("\n\n")[0],
    )
    parser.add_argument("dir", help="a gridfold run folder")
    parser.add_argument("reference", help="VTU/XDMF/... (meshio), .pvd, or CSV surface profile")
    parser.add_argument("--tau", type=float, help="compare the snapshot nearest tau (default last)")
    parser.add_argument("--out", help="report folder (default: DIR/compare)")
    parser.add_argument(
        "--rtol", type=float, default=0.05, help="relative difference that still agrees (0.05)"
    )
    parser.add_argument(
        "--points",
        choices=("auto", "reference", "deformed"),
        default="auto",
        help="the reference mesh points are the reference or deformed configuration (auto)",
    )
    parser.add_argument(
        "--field",
        action="append",
        default=[],
        metavar="NAME=REFNAME",
        help="the reference's name for a gridfold field, e.g. sigma_rr=S_yy (repeatable)",
    )
    parser.add_argument("--no-plot", action="store_true", help="no overlay plot")
    parser.set_defaults(func=_compare_command)
    return parser
