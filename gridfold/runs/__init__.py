"""Scene runs: a scene into a run folder (``gridfold run``, sweeps, scripts) and back.

:mod:`~gridfold.runs.scene_run` builds, runs and summarises one scene;
:mod:`~gridfold.runs.batch` runs scenes as separate processes for the reproduction scripts.
"""

from .batch import run_preset, wanted_scene, write_generated
from .folder import finished_summary
from .scene_run import run_scene, summarize, write_outputs

__all__ = [
    "finished_summary",
    "run_preset",
    "run_scene",
    "summarize",
    "wanted_scene",
    "write_generated",
    "write_outputs",
]
