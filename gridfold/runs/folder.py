"""A run folder: the one rule for "this folder holds a finished run of that scene", the
scene's hash its checkpoint records, and what a new run may do with an earlier run's files."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

SUMMARY_FILE = "summary.json"


def stored_form(scene: dict) -> dict:
    """A resolved scene as ``summary.json`` stores it (JSON turns tuples into lists)."""
    return json.loads(json.dumps(scene))


def finished_run(out, scene: dict) -> dict | None:
    """The summary of the run in ``out`` if it is a run of exactly ``scene`` (a resolved
    scene's ``to_dict()``) that was not interrupted, else None; its outputs (figures,
    ParaView, animation) may not all be written (``outputs_complete``).

    A run that failed is finished too (its summary says ``converged: false``): whether to run
    it again is the caller's choice.
    """
    path = Path(out) / SUMMARY_FILE
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(summary, dict):
        return None
    if summary.get("scene") != stored_form(scene) or summary.get("interrupted"):
        return None
    return summary


def finished_summary(out, scene: dict) -> dict | None:
    """As :func:`finished_run`, for a run whose outputs are all written too (a summary
    without ``outputs_complete``, from before it was recorded, counts as complete)."""
    summary = finished_run(out, scene)
    if summary is None or not summary.get("outputs_complete", True):
        return None
    return summary


def scene_hash(scene: dict) -> str:
    """The SHA-256 of a resolved scene (``to_dict()``), as the checkpoint records it: the
    same for a scene and its ``scene.toml`` read back."""
    text = json.dumps(stored_form(scene), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


#: The files that make a folder a run folder (any one of them).
RUN_FILES = ("scene.toml", SUMMARY_FILE, "history.json", "checkpoint.npz", "fields.h5")
#: Everything a run writes into its folder (names and glob patterns), cleared by --overwrite.
RUN_OUTPUTS = (
    *RUN_FILES,
    "fields.pvd",
    "panels*.png",
    "surface_profiles.png",
    "surface_3d.png",
    "folding.gif",
    "folding.mp4",
    "sweep-task.json",
)
#: Sub-folders a run writes (cleared by --overwrite).
RUN_FOLDERS = ("paraview",)


class RunFolderError(RuntimeError):
    """A run folder that cannot be used as asked (it holds another run, or none to resume)."""


def holds_run(out) -> bool:
    """Whether the folder ``out`` holds (part of) a run: any of :data:`RUN_FILES`."""
    return any((Path(out) / name).exists() for name in RUN_FILES)


def clear_run(out) -> list[Path]:
    """Delete the outputs of the run in ``out`` (:data:`RUN_OUTPUTS`, :data:`RUN_FOLDERS`),
    leaving other files; return what was deleted."""
    out = Path(out)
    removed = []
    for pattern in RUN_OUTPUTS:
        for path in out.glob(pattern):
            if path.is_file():
                path.unlink()
                removed.append(path)
    for name in RUN_FOLDERS:
        if (out / name).is_dir():
            shutil.rmtree(out / name)
            removed.append(out / name)
    return removed


def check_new_run(out, overwrite: bool) -> None:
    """Make ``out`` ready for a new run: clear an earlier run's outputs with ``overwrite``,
    else refuse.

    Raises
    ------
    RunFolderError
        If ``out`` holds a run and ``overwrite`` is False, or ``out`` is not a folder.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        msg = f"{out} is a file, not a run folder: choose another --out"
        raise RunFolderError(msg)
    if not holds_run(out):
        return
    if not overwrite:
        msg = (
            f"{out} already holds a run: give --overwrite to replace it, --resume {out} to "
            "continue it, or another --out"
        )
        raise RunFolderError(msg)
    clear_run(out)
