"""The comparison of a run with a reference: measures of the folds and field differences."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis import surface_deflection
from ..analysis.folds import measure_folds
from ..io.fields import FIELD_LABELS, RunFields
from ..scene import load_scene
from ..scene.build import build_setup
from .interpolate import Interpolator, ray_hits
from .reference import DISPLACEMENT_NAMES, CompareError, Reference, load_reference
from .rows import Comparison, Row, field_row, measure_row

CELL_FIELDS = FIELD_LABELS
"""gridfold's cell fields (``fields.h5``), compared when the reference has them."""
_UNGROWN = {"G_r": 1.0, "G_t": 1.0}


def _outward(grid) -> np.ndarray:
    """Reference outward unit normals e_r at the surface nodes (as surface_deflection)."""
    nodes = grid.surface_nodes
    t = grid.mapping.tangential_nodes[: len(nodes)]
    r = np.full(len(nodes), grid.mapping.radial_nodes[-1])
    e_r, _ = grid.mapping.frame(t, r)
    return e_r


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
    try:
        stored = RunFields.read(run_dir)
    except FileNotFoundError as err:
        raise CompareError(f"{err} (not a gridfold run folder)") from err
    except ValueError as err:
        raise CompareError(str(err)) from err
    k = stored.index(tau)
    cells = {label: stored.field(k, label) for label in CELL_FIELDS}
    return float(stored.times[k]), stored.displacement[k], cells, stored.node_positions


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
        s = ray_hits(ours_positions[surface], e_r, profile)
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
        at_nodes = Interpolator(ref, base, X)
        u_theirs = at_nodes("point", u_ref)
        theirs_positions = X + u_theirs
        centres = X[grid.connectivity].mean(axis=1)
        interp_cells = Interpolator(ref, base, centres)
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
        row = measure_row(key, ours_value, theirs_value, rtol, exact)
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
        field_row(
            "surface_profile",
            "surface",
            out_ours[covered] if covered.any() else out_ours,
            out_theirs[covered] if covered.any() else out_theirs,
            w_surface[covered] if covered.any() else w_surface,
            rtol,
        )
    )

    # the folds alone: the deflection without the uniform thickening (or global shape)
    sel = covered if covered.any() else np.ones(len(surface), dtype=bool)
    rows.append(
        field_row(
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
            field_row("displacement", "node field", u_ours, u_theirs, _node_weights(grid), rtol)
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
                field_row(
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
