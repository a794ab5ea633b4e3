"""One run of a sweep, executed as a Dask task on a worker, and the check for a finished one."""

from __future__ import annotations

import json
import os
import time
import traceback
from pathlib import Path
from typing import Any

import numba

from ..io import write_json_atomic
from ..runs.folder import finished_summary
from ..runs.scene_run import run_scene as run
from ..scene import loads_scene
from .plan import SweepTask

TASK_FILE = "sweep-task.json"
"""The record a sweep task leaves in its run folder (status, error, traceback)."""


def run_scene(scene, out_dir: str | Path, progress: bool = False) -> dict:
    """Run a resolved scene into ``out_dir`` as ``gridfold run`` does; return the summary.

    Writes ``scene.toml``, ``fields.h5``, ``history.json``, ``checkpoint.npz``,
    ``summary.json`` and, for a converged run, the outputs the scene asks for; an earlier
    run in ``out_dir`` is replaced (the sweep only runs a task again if it did not finish).

    Parameters
    ----------
    scene : gridfold.scene.Scene
        The scene.
    out_dir : str or os.PathLike
        The run folder (created).
    progress : bool
        Show the progress bar.
    """
    return run(scene, out_dir, progress=progress, overwrite=True)[0]


def run_task(scene_toml: str, out_dir: str) -> dict:
    """The Dask task of one run: never raises, returns (and writes) its record.

    Parameters
    ----------
    scene_toml : str
        The resolved scene as TOML text (so the worker needs no access to the scene file).
    out_dir : str
        The run folder.

    Returns
    -------
    dict
        ``status`` (``"ok"`` or ``"failed"``), ``error`` (None or a message), ``traceback``,
        ``summary`` (the run's summary, or None if it stopped before one was written),
        ``host``, ``wall_time_s``. The same without ``summary`` is written to
        ``out_dir/sweep-task.json``.
    """
    # workers are processes, one per core: a run's own threads would only oversubscribe them
    numba.set_num_threads(1)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for stale in (TASK_FILE, "summary.json"):
        (out / stale).unlink(missing_ok=True)
    start = time.perf_counter()
    record: dict[str, Any] = {"status": "failed", "error": None, "traceback": None}
    summary = None
    try:
        summary = run_scene(loads_scene(scene_toml, source=str(out / "scene.toml")), out)
        if summary["interrupted"]:
            record["error"] = f"interrupted at tau = {summary['tau_final']:.5g}"
        elif not summary["converged"]:
            record["error"] = f"run failed at tau = {summary['tau_final']:.5g}: " + str(
                summary["stop_reason"]
            )
        else:
            record["status"] = "ok"
    except Exception as err:  # recorded, never raised: one failure must not stop the sweep
        record["error"] = f"{type(err).__name__}: {err}"
        record["traceback"] = traceback.format_exc()
    record["host"] = os.uname().nodename
    record["wall_time_s"] = time.perf_counter() - start
    write_json_atomic(out / TASK_FILE, record)
    return {**record, "summary": summary}


def finished(task: SweepTask) -> dict | None:
    """The summary of a run folder that already holds this task's successful run, else None:
    a finished run of the task's scene (:func:`gridfold.runs.folder.finished_summary`) whose
    task record says ``ok`` (a failed run of the sweep runs again)."""
    if task.scene is None:
        return None
    try:
        record = json.loads((task.out_dir / TASK_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if record.get("status") != "ok":
        return None
    return finished_summary(task.out_dir, task.scene)
