"""The Python API: load a scene, run it, open a finished run.

>>> import gridfold
>>> scene = gridfold.load_scene("default", overrides={"grid.preset": "quick"})
>>> run = gridfold.run(scene, out="runs/default")        # doctest: +SKIP
>>> run.summary["wavelength_over_thickness"]             # doctest: +SKIP
>>> run.plot_panels("panels.png")                        # doctest: +SKIP
>>> again = gridfold.open_run("runs/default")             # doctest: +SKIP

``gridfold run`` is this API on the command line (:mod:`gridfold.cli.run`).
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pde

from .. import plots
from ..analysis.surface import surface_self_intersections
from ..grids import MaterialGrid
from ..io.fields import RunFields
from ..scene import Scene, SceneError, parse_override
from ..scene import load_scene as _load_scene_file
from ..scene.build import build_setup
from ..simulation import GrowthSetup, RunResult, RunSettings
from .folder import SUMMARY_FILE
from .scene_run import run_scene

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn (gridfold.plots)
    from matplotlib.figure import Figure

__all__ = ["RunOutput", "load_scene", "open_run", "run"]


def load_scene(
    name_or_path: str | Path, overrides: Mapping[str, Any] | Iterable[str] = ()
) -> Scene:
    """A validated scene from a preset name or a TOML file, with overrides.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A built-in scene name (``gridfold scenes``) or a scene file.
    overrides : mapping or iterable of str
        ``{"growth.gamma_g": 2.5e-4, "effects.0.amplitude": 5}``, or ``--set`` strings
        ``"growth.gamma_g=2.5e-4"``; ``None`` as a value means the key's default (null).

    Raises
    ------
    gridfold.scene.SceneError
        Naming every key that is not valid (one per line), and what is allowed.
    """
    if isinstance(overrides, Mapping):
        pairs = []
        for key, value in overrides.items():
            if not isinstance(key, str):
                raise SceneError(f"override key {key!r}: expected a dotted string", "", key)
            path, _ = parse_override(f"{key}=null")  # checks the key path
            pairs.append((path, value))
        return _load_scene_file(name_or_path, pairs)
    return _load_scene_file(name_or_path, list(overrides))


@dataclass
class RunOutput:
    """A run folder and what is in it: the scene, the summary, the history, the fields.

    Attributes
    ----------
    path : pathlib.Path
        The run folder.
    scene : gridfold.scene.Scene
        The scene it ran (its ``scene.toml``).
    summary : dict
        ``summary.json`` (see the README for each key).
    history : dict
        One list per quantity over the accepted steps (``tau``, ``dtau``,
        ``newton_iterations``, ``fold_amplitude`` in cortex thicknesses, ``error``).
    result : RunResult or None
        How the run ended and what it cost, for a run made by :func:`run` (None when read
        back by :func:`open_run`, or when :func:`run` with ``resume`` found it finished).
    written : list of pathlib.Path
        The optional outputs written (ParaView, figures, animation).
    already_finished : bool
        :func:`run` with ``resume`` found the run finished: it took no step.
    """

    path: Path
    scene: Scene
    summary: dict
    history: dict
    result: RunResult | None = None
    written: list[Path] = field(default_factory=list)
    already_finished: bool = False

    @cached_property
    def setup(self) -> GrowthSetup:
        """The grid, materials, growth law, effects and conditions of the scene."""
        return build_setup(self.scene)[0]

    @property
    def grid(self) -> MaterialGrid:
        return self.setup.grid

    @property
    def converged(self) -> bool:
        return bool(self.summary["converged"])

    @property
    def interrupted(self) -> bool:
        return bool(self.summary["interrupted"])

    @cached_property
    def snapshots(self) -> RunFields:
        """Everything ``fields.h5`` holds (cell fields, displacements, the grid)."""
        snapshots = RunFields.read(self.path, allow_empty=True)
        snapshots.check_grid(self.grid)
        return snapshots

    @property
    def times(self) -> np.ndarray:
        """τ of each stored snapshot."""
        return self.snapshots.times

    @property
    def fields(self) -> list[pde.FieldCollection]:
        """The stored snapshots as py-pde FieldCollections on the logical grid, one per τ
        of :attr:`times` (labels G_r, G_t, sigma_rr, sigma_tt, sigma_rt)."""
        return [self.snapshots.collection(k, self.grid) for k in range(len(self.snapshots))]

    def surface_profile(self, tau: float | None = None) -> np.ndarray:
        """Deformed positions (n_surface, 2) of the surface nodes, in order along the surface,
        of the snapshot nearest ``tau`` (default: the last)."""
        if len(self.snapshots) == 0:
            msg = f"{self.path / 'fields.h5'} holds no snapshot"
            raise ValueError(msg)
        k = self.snapshots.index(tau)
        return self.snapshots.positions(k)[self.grid.surface_nodes]

    def self_crossing_times(self) -> list[float]:
        """τ of the stored snapshots whose deformed outer surface crosses itself (empty for
        a physical run: with ``[contact]`` on, none may;
        :func:`gridfold.analysis.surface.surface_self_intersections`)."""
        return [
            float(self.times[k])
            for k in range(len(self.snapshots))
            if len(surface_self_intersections(self.grid, self.snapshots.positions(k)))
        ]

    def plot_panels(self, path=None, tau: float | None = None, **options) -> Figure:
        """The growth and stress panels of the snapshot nearest ``tau``
        (:func:`gridfold.plots.plot_panels`)."""
        return plots.plot_panels(self.path, self.grid, tau=tau, path=path, **options)

    def plot_surface_profiles(self, path=None, **options) -> Figure:
        """The surface of every snapshot (:func:`gridfold.plots.plot_surface_profiles`)."""
        return plots.plot_surface_profiles(self.path, self.grid, path, **options)

    def animate(self, path, **options) -> Path:
        """An animation of the snapshots (:func:`gridfold.plots.animate`)."""
        return plots.animate(self.path, self.grid, path, **options)


def run(
    scene: Scene | str | Path,
    out: str | Path | None = None,
    *,
    progress: bool = False,
    resume: bool = False,
    overwrite: bool = False,
    max_wall_time: float | None = None,
    max_cpu_time: float | None = None,
    announce: Callable[[GrowthSetup, RunSettings], None] | None = None,
) -> RunOutput:
    """Run ``scene`` into the folder ``out`` and return what it wrote.

    Writes ``scene.toml``, ``fields.h5``, ``history.json``, ``checkpoint.npz``,
    ``summary.json`` and the outputs the scene's ``[output]`` asks for. A run that fails (a
    step below ``solver.dt_min``) or is interrupted returns too: see ``converged`` and
    ``interrupted``; the last good state is in the checkpoint.

    Parameters
    ----------
    scene : Scene, str or os.PathLike
        A scene (:func:`load_scene`), or a name or file to load without overrides.
    out : str or os.PathLike, optional
        The run folder (created); default: a new temporary folder.
    progress : bool
        Show a progress bar.
    resume : bool
        Continue the stopped run in ``out`` from its checkpoint (a finished run is not run
        again: ``already_finished``).
    overwrite : bool
        Replace a run that ``out`` holds (else a new run there is refused).
    max_wall_time, max_cpu_time : float, optional
        A budget in seconds of wall time, or of this process's CPU time: the run stops after
        the first step past it, stores its state and can be resumed (``stop_reason`` says
        so).
    announce : callable, optional
        Called with the setup and settings before the run starts.

    Raises
    ------
    gridfold.runs.folder.RunFolderError, gridfold.runs.lock.FolderLockedError,
    gridfold.io.checkpoint.CheckpointMismatchError
        See :func:`gridfold.runs.scene_run.run_scene`.
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    out = Path(tempfile.mkdtemp(prefix="gridfold-run-")) if out is None else Path(out)
    _, result, setup, written = run_scene(
        scene,
        out,
        resume=resume,
        overwrite=overwrite,
        progress=progress,
        max_wall_time=max_wall_time,
        max_cpu_time=max_cpu_time,
        announce=announce,
    )
    if result is None:  # finished before: as open_run reads it
        output = open_run(out)
        output.written, output.already_finished = written, True
        output.setup = setup
        return output
    summary = json.loads((out / SUMMARY_FILE).read_text(encoding="utf-8"))  # as open_run has it
    output = RunOutput(out, scene, summary, result.history, result, written)
    output.setup = setup  # the setup the run used: no second build
    return output


def open_run(path: str | Path) -> RunOutput:
    """Read the run in folder ``path`` (written by :func:`run` or ``gridfold run``).

    Raises
    ------
    FileNotFoundError
        If the folder has no ``scene.toml`` or no ``summary.json`` (a run still going, or
        not a run folder).
    """
    path = Path(path)
    for name in ("scene.toml", SUMMARY_FILE, "history.json"):
        if not (path / name).is_file():
            msg = f"{path} is not a finished gridfold run: no {name}"
            raise FileNotFoundError(msg)
    scene = _load_scene_file(path / "scene.toml")
    summary = json.loads((path / SUMMARY_FILE).read_text(encoding="utf-8"))
    history = json.loads((path / "history.json").read_text(encoding="utf-8"))["history"]
    return RunOutput(path, scene, summary, history)
