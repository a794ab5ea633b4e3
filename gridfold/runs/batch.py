"""Run scenes as separate ``gridfold run`` processes, reusing finished runs (for scripts that
reproduce many figures: each run is timed on its own and a stopped script can be rerun)."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from ..io.atomic import write_text_atomic
from ..scene import load_scene
from .folder import finished_summary, stored_form


def wanted_scene(name: str, overrides: Sequence[str]) -> dict:
    """The resolved scene of ``name`` with ``--set`` ``overrides``, as ``summary.json`` stores it
    (JSON turns tuples into lists)."""
    return stored_form(load_scene(name, list(overrides)).to_dict())


def run_preset(
    name: str,
    out,
    overrides: Sequence[str] = (),
    *,
    quiet: bool = True,
    max_wall_time: float | None = None,
    max_cpu_time: float | None = None,
) -> dict:
    """Run scene ``name`` (a built-in name or a file) into ``out`` unless a finished run of the
    same scene is there; return its summary (a failed run's too: see ``converged``).

    Parameters
    ----------
    name : str
        The scene.
    out : path
        The run folder.
    overrides : sequence of str
        ``SECTION.KEY=VALUE`` values, as ``gridfold run --set``.
    quiet : bool
        No progress bar.
    max_wall_time, max_cpu_time : float, optional
        ``gridfold run --max-wall-time``, ``--max-cpu-time``: a run stopped by its budget is
        finished for this function (its ``stop_reason`` says so).
    """
    scene = wanted_scene(name, overrides)
    summary = finished_summary(out, scene)
    if summary is not None:
        return summary
    # what the folder holds is not this scene's finished run: replace it
    command = [sys.executable, "-m", "gridfold.cli", "run", name, "--out", str(out), "--overwrite"]
    command += ["--no-progress"] if quiet else []
    command += [] if max_wall_time is None else ["--max-wall-time", f"{max_wall_time:g}"]
    command += [] if max_cpu_time is None else ["--max-cpu-time", f"{max_cpu_time:g}"]
    for value in overrides:
        command += ["--set", value]
    print("$", " ".join(command[2:]), flush=True)
    subprocess.run(command, check=False)
    summary = finished_summary(out, scene)
    if summary is None:
        msg = f"gridfold run {name} left no summary in {out}"
        raise RuntimeError(msg)
    return summary


GENERATED = ("<!-- generated -->", "<!-- /generated -->")


def write_generated(path, text: str) -> None:
    """Put ``text`` between the ``<!-- generated -->`` markers of the Markdown file ``path``
    (appended with the markers if it has none), keeping what is written around them."""
    path = Path(path)
    start, end = GENERATED
    old = path.read_text() if path.exists() else ""
    block = f"{start}\n{text}\n{end}"
    new = old.split(start)[0] + block + old.split(end)[1] if start in old else old + block + "\n"
    write_text_atomic(path, new)
