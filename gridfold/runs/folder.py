"""A run folder and the one rule for "this folder holds a finished run of that scene"."""

from __future__ import annotations

import json
from pathlib import Path

SUMMARY_FILE = "summary.json"


def stored_form(scene: dict) -> dict:
    """A resolved scene as ``summary.json`` stores it (JSON turns tuples into lists)."""
    return json.loads(json.dumps(scene))


def finished_summary(out, scene: dict) -> dict | None:
    """The summary of the run in ``out`` if it is a run of exactly ``scene`` (a resolved
    scene's ``to_dict()``) that was not interrupted, else None.

    A run that failed is finished too (its summary says ``converged: false``): whether to run
    it again is the caller's choice.
    """
    path = Path(out) / SUMMARY_FILE
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if summary.get("scene") != stored_form(scene) or summary.get("interrupted"):
        return None
    return summary
