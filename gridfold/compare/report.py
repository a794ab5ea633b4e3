"""The files of a comparison: ``compare.csv``, ``compare.json`` and the overlay plot."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from ..io import write_json_atomic
from ..io.atomic import write_text_atomic
from .plots import plot_overlay
from .rows import Comparison, Row


def write_report(comparison: Comparison, out_dir: str | Path, plot: bool = True) -> list[Path]:
    """Write ``compare.csv``, ``compare.json`` and (``plot``) ``overlay.png`` into out_dir."""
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
