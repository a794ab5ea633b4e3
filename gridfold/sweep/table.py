"""The table of a sweep: one row per run (swept values, status, summary numbers) as CSV."""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..io.atomic import write_text_atomic
from .plan import SweepTask

TABLE_NAME = "sweep.csv"
PLAN_NAME = "sweep.json"

SUMMARY_COLUMNS = (
    "tau_final",
    "tau_onset",
    "wavelength",
    "wavelength_over_thickness",
    "predicted_wavelength_over_thickness",
    "wavelength_spacing",
    "wavelength_fft",
    "wavelength_mean",
    "n_folds",
    "folds_per_radian",
    "gyrification_index",
    "fold_amplitude",
    "fold_amplitude_over_thickness",
    "converged",
    "stop_reason",
    "n_equilibrium_solves",
    "n_newton_iterations",
    "dofs",
    "wall_time_s",
)
"""The ``summary.json`` numbers copied into each row of ``sweep.csv``."""


def table_row(
    task: SweepTask, status: str, error, summary: dict | None, reused: bool, root
) -> dict:
    """The ``sweep.csv`` row of ``task``: swept values, status, the summary's numbers."""
    row: dict[str, Any] = {"run": task.name, **task.values}
    scene = task.scene or {}
    row["gamma_g"] = scene.get("growth", {}).get("gamma_g")
    row["beta"] = scene.get("material", {}).get("beta")
    row["tau_end"] = scene.get("run", {}).get("tau_end")
    row.update(status=status, error=error, reused=reused)
    summary = summary or {}
    for key in SUMMARY_COLUMNS:
        row[key] = summary.get(key)
    onset = summary.get("tau_onset")
    row["folded"] = None if not summary or status != "ok" else onset is not None
    row["path"] = os.path.relpath(task.out_dir, root)
    return row


def cell_text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)


def write_table(rows: Sequence[dict], path: str | Path) -> Path:
    """Write the rows as CSV (None as an empty field), atomically; return the path."""
    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([cell_text(row.get(k)) for k in columns])
    path = Path(path)
    write_text_atomic(path, buffer.getvalue())
    return path


def read_table(path: str | Path) -> list[dict[str, str]]:
    """The rows of a ``sweep.csv`` as dicts of strings (empty string for None)."""
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))
