"""Parameter sweeps: the Cartesian product of scene values, each run a task on Dask.

``gridfold sweep SCENE --grid growth.gamma_g=2.5e-2,2.5e-3 --grid material.beta=0.5,1,2
[--set key=value ...] [--out DIR] [--scheduler ADDRESS] [--workers N] [--force]``

Every combination of the ``--grid`` values (with the ``--set`` overrides applied to all) is one
scene; each scene runs as one task on a ``dask.distributed`` cluster (a local cluster of
single-threaded worker processes on the loopback interface when no ``--scheduler`` address is
given), into its own folder ``DIR/runs/NAME/`` with the same files as ``gridfold run``.

What the sweep writes into ``DIR``:

- ``sweep.csv``: one row per run, the swept values, the run's status (``ok`` or ``failed``),
  its error, whether it was reused from an earlier sweep, and the summary numbers;
- ``sweep.json``: the sweep's plan (scene, axes, overrides) and the same rows;
- ``sweep-wavelength.png``: λ/h against Γ_G with the closed-form curves of eqs 11-12
  (figure 4a) for each β of the sweep;
- ``sweep-phase.png`` (two swept keys): λ/h and the onset τ as colour over the two axes, runs
  that do not fold by ``tau_end`` marked as smooth (lissencephalic), failed runs crossed.

A rerun skips the runs already finished with the same resolved scene (the ``status`` in
``runs/NAME/sweep-task.json`` is ``ok`` and ``scene.toml`` is unchanged); failed runs run
again. A failed run (an exception, Newton failure, a scene error, a lost worker) is recorded
with its error and does not stop the others.

Needs the ``dist`` extra: ``pip install "gridfold[dist]"`` (``dask[distributed]``).
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import json
import math
import os
import re
import time
import tomllib
import traceback
from collections.abc import Callable, Iterable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__all__ = [
    "SUMMARY_COLUMNS",
    "Axis",
    "SweepResult",
    "SweepTask",
    "add_parser",
    "parse_axis",
    "plan_sweep",
    "plot_phase_map",
    "plot_sweep_wavelengths",
    "read_table",
    "run_scene",
    "run_sweep",
    "run_task",
    "split_values",
    "write_table",
]

RUNS_DIR = "runs"
"""Sub-folder of the sweep folder holding one folder per run."""
TASK_FILE = "sweep-task.json"
"""The record a sweep task leaves in its run folder (status, error, traceback)."""
TABLE_NAME = "sweep.csv"
PLAN_NAME = "sweep.json"
WAVELENGTH_PLOT = "sweep-wavelength.png"
PHASE_PLOT = "sweep-phase.png"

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

_WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


# --------------------------------------------------------------------------------------
# the plan
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Axis:
    """One swept scene key and its values.

    Attributes
    ----------
    key : str
        Dotted scene key, e.g. ``"growth.gamma_g"`` or ``"effects.0.amplitude"``.
    texts : tuple of str
        The values as given (each a TOML value, as for ``--set``).
    values : tuple
        The parsed values.
    """

    key: str
    texts: tuple[str, ...]
    values: tuple[Any, ...]

    @property
    def overrides(self) -> list[str]:
        """``key=value`` override strings, one per value."""
        return [f"{self.key}={text}" for text in self.texts]


def split_values(text: str) -> list[str]:
    """Split ``text`` at the commas that are not inside brackets or quotes.

    ``"2.5e-2,2.5e-3"`` -> ``["2.5e-2", "2.5e-3"]``; ``"[0.1, 0.2],[0.3]"`` ->
    ``["[0.1, 0.2]", "[0.3]"]``; ``'"a,b",c'`` -> ``['"a,b"', "c"]``.
    """
    parts, depth, quote, start = [], 0, "", 0
    for i, char in enumerate(text):
        if quote:
            if char == quote:
                quote = ""
        elif char in "\"'":
            quote = char
        elif char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append(text[start:i].strip())
            start = i + 1
    parts.append(text[start:].strip())
    return parts


def parse_axis(text: str) -> Axis:
    """``"section.key=v1,v2,..."`` -> :class:`Axis` (values parsed as ``--set`` parses them).

    Raises
    ------
    gridfold.scene.SceneError
        For a malformed key, an empty or repeated value.
    """
    from .scene import SceneError, parse_override

    if "=" not in text:
        msg = f"bad --grid {text!r}: expected section.key=v1,v2,... (e.g. material.beta=0.5,1,2)"
        raise SceneError(msg, "", text)
    key, values_text = (s.strip() for s in text.split("=", 1))
    texts = split_values(values_text)
    if any(t == "" for t in texts):
        raise SceneError(f"bad --grid {text!r}: an empty value", key, text)
    values = []
    for t in texts:
        path, value = parse_override(f"{key}={t}")
        values.append(value)
    if len({json.dumps(v, sort_keys=True) for v in values}) < len(values):
        raise SceneError(f"bad --grid {text!r}: a value is repeated", key, text)
    return Axis(".".join(map(str, path)), tuple(texts), tuple(values))


def _value_label(value: Any) -> str:
    if isinstance(value, (list, tuple)):
        return "-".join(_value_label(v) for v in value) or "none"
    text = repr(value) if isinstance(value, float) else json.dumps(value)
    return re.sub(r"[^A-Za-z0-9.+=-]+", "-", text.strip('"')).strip("-") or "value"


def _axis_labels(axes: Sequence[Axis]) -> list[str]:
    """Short axis names for folder names: the last part of the key when that is unique."""
    short = [axis.key.split(".")[-1] for axis in axes]
    return [s if short.count(s) == 1 else axis.key for s, axis in zip(short, axes, strict=True)]


@dataclass
class SweepTask:
    """One run of the sweep.

    Attributes
    ----------
    name : str
        Folder name, e.g. ``gamma_g=0.025_beta=0.5``.
    values : dict
        Swept key -> value.
    overrides : list of str
        All overrides of this run (``--set`` first, then the swept values).
    out_dir : pathlib.Path
        The run's folder.
    scene_toml : str or None
        The resolved scene (None if the overrides give an invalid scene).
    error : str or None
        Why the scene is invalid.
    """

    name: str
    values: dict[str, Any]
    overrides: list[str]
    out_dir: Path
    scene_toml: str | None = None
    error: str | None = None
    scene: dict[str, Any] | None = field(default=None, repr=False)


def plan_sweep(
    scene: str, axes: Sequence[Axis], overrides: Iterable[str] = (), out: str | Path = "."
) -> list[SweepTask]:
    """The runs of a sweep: one per combination of the axis values, in C order.

    Every scene is loaded and validated here (on the client); an invalid combination gives a
    task with ``error`` set and no ``scene_toml``.

    Parameters
    ----------
    scene : str
        Scene file or preset name.
    axes : sequence of Axis
        The swept keys; at least one, distinct keys.
    overrides : iterable of str
        ``key=value`` overrides applied to every run (before the swept values).
    out : str or os.PathLike
        The sweep folder; each run goes into ``out/runs/NAME``.
    """
    from .scene import SceneError, load_scene

    axes = list(axes)
    if not axes:
        raise ValueError("a sweep needs at least one axis (--grid key=v1,v2,...)")
    keys = [axis.key for axis in axes]
    if len(set(keys)) < len(keys):
        raise ValueError(f"a key is swept twice: {', '.join(keys)}")
    labels = _axis_labels(axes)
    base = list(overrides)
    tasks = []
    for combination in itertools.product(*(range(len(axis.values)) for axis in axes)):
        values = {axis.key: axis.values[i] for axis, i in zip(axes, combination, strict=True)}
        name = "_".join(
            f"{label}={_value_label(axis.values[i])}"
            for label, axis, i in zip(labels, axes, combination, strict=True)
        )
        run_overrides = base + [
            axis.overrides[i] for axis, i in zip(axes, combination, strict=True)
        ]
        task = SweepTask(name, values, run_overrides, Path(out) / RUNS_DIR / name)
        try:
            resolved = load_scene(scene, run_overrides)
        except SceneError as err:
            task.error = f"SceneError: {err}"
        else:
            task.scene_toml = resolved.to_toml()
            task.scene = resolved.to_dict()
        tasks.append(task)
    return tasks


# --------------------------------------------------------------------------------------
# one run (executed on a worker)
# --------------------------------------------------------------------------------------
def run_scene(scene, out_dir: str | Path, progress: bool = False) -> dict:
    """Run a resolved scene into ``out_dir`` as ``gridfold run`` does; return the summary.

    Writes ``scene.toml``, ``fields.h5``, ``history.json``, ``checkpoint.npz``,
    ``summary.json`` and, for a converged run, the outputs the scene asks for.

    Parameters
    ----------
    scene : gridfold.scene.Scene
        The scene.
    out_dir : str or os.PathLike
        The run folder (created).
    progress : bool
        Show the progress bar.
    """
    from .simulation.scene_run import run_scene as run

    return run(scene, out_dir, progress=progress)[0]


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
    import numba

    from .io import write_json_atomic
    from .scene import loads_scene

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


def _finished(task: SweepTask) -> dict | None:
    """The summary of a run folder that already holds this task's successful run, else None."""
    out = task.out_dir
    try:
        record = json.loads((out / TASK_FILE).read_text(encoding="utf-8"))
        summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
        stored = tomllib.loads((out / "scene.toml").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if record.get("status") != "ok" or task.scene_toml is None:
        return None
    return summary if stored == tomllib.loads(task.scene_toml) else None


# --------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------
def _row(task: SweepTask, status: str, error, summary: dict | None, reused: bool, root) -> dict:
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


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)


def write_table(rows: Sequence[dict], path: str | Path) -> Path:
    """Write the rows as CSV (None as an empty field), atomically; return the path."""
    from .io.atomic import write_text_atomic

    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(k)) for k in columns])
    path = Path(path)
    write_text_atomic(path, buffer.getvalue())
    return path


def read_table(path: str | Path) -> list[dict[str, str]]:
    """The rows of a ``sweep.csv`` as dicts of strings (empty string for None)."""
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


# --------------------------------------------------------------------------------------
# plots
# --------------------------------------------------------------------------------------
def _number(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def plot_sweep_wavelengths(rows: Sequence[dict], path: str | Path) -> Path:
    """Figure 4a with the sweep: λ/h of each folded run against its Γ_G, coloured by its β,
    over the closed-form curves of eqs 11-12 (and the elastic limits A.9, dotted).

    Runs without a measured wavelength (fewer than two sulci, failed) are left out. Returns
    the path written.
    """
    import numpy as np
    from matplotlib.figure import Figure

    from .theory import elastic_wavelength_over_thickness, wavelength_over_thickness

    gammas = [_number(r.get("gamma_g")) for r in rows]
    betas = sorted({_number(r.get("beta")) for r in rows} - {math.nan})
    betas = [b for b in betas if math.isfinite(b)] or [1.0]
    finite = [g for g in gammas if math.isfinite(g) and g > 0]
    low, high = (min(finite), max(finite)) if finite else (1e-5, 1.0)
    g = np.geomspace(min(1e-5, low / 3), max(1.0, high * 3), 200)
    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    ax = fig.subplots()
    for k, beta in enumerate(betas):
        color = f"C{k}"
        ax.semilogx(
            g, wavelength_over_thickness(g, beta), color=color, label=f"eq 11, β = {beta:g}"
        )
        ax.axhline(elastic_wavelength_over_thickness(beta), color=color, ls=":", lw=0.8)
        points = [
            (_number(r.get("gamma_g")), _number(r.get("wavelength_over_thickness")))
            for r in rows
            if _number(r.get("beta")) == beta and r.get("status") == "ok"
        ]
        points = [(x, y) for x, y in points if math.isfinite(x) and math.isfinite(y)]
        if points:
            x, y = np.array(points).T
            ax.semilogx(x, y, "o", mfc="none", color=color, ms=7, label=f"sweep, β = {beta:g}")
    ax.set_xlabel("Γ_G = G₀ / R_f")
    ax.set_ylabel("λ / h")
    ax.set_title("Sweep against eqs 11-12 (dotted: elastic limit A.9)")
    ax.legend(fontsize="small")
    path = Path(path)
    fig.savefig(path, dpi=150)
    return path


def plot_phase_map(rows: Sequence[dict], axes: Sequence[Axis], path: str | Path) -> Path:
    """Phase map of a two-key sweep: λ/h and the onset τ as colour over the two axes.

    Runs that do not fold by ``tau_end`` (no onset) are hatched and marked *smooth*
    (lissencephalic); failed runs are crossed out; folded runs without a measured wavelength
    show "—" in the λ/h panel. Returns the path written.
    """
    import numpy as np
    from matplotlib.figure import Figure

    if len(axes) != 2:
        raise ValueError(f"a phase map needs two swept keys, not {len(axes)}")
    ax_x, ax_y = axes
    shape = (len(ax_y.values), len(ax_x.values))
    lam, onset = np.full(shape, np.nan), np.full(shape, np.nan)
    state = np.full(shape, "missing", dtype=object)

    def index(axis: Axis, value) -> int | None:
        for i, (v, t) in enumerate(zip(axis.values, axis.texts, strict=True)):
            if str(value) in (str(v), t, _cell(v)) or _number(value) == _number(v):
                return i
        return None

    for row in rows:
        i, j = index(ax_y, row.get(ax_y.key)), index(ax_x, row.get(ax_x.key))
        if i is None or j is None:
            continue
        if row.get("status") != "ok":
            state[i, j] = "failed"
            continue
        lam[i, j] = _number(row.get("wavelength_over_thickness"))
        onset[i, j] = _number(row.get("tau_onset"))
        state[i, j] = "folded" if math.isfinite(onset[i, j]) else "smooth"

    fig = Figure(figsize=(10.0, 4.2), layout="constrained")
    panels = fig.subplots(1, 2)
    edges_x, edges_y = np.arange(shape[1] + 1) - 0.5, np.arange(shape[0] + 1) - 0.5
    for ax, values, title, fmt in (
        (panels[0], lam, "λ / h", "{:.3g}"),
        (panels[1], onset, "onset τ (fold amplitude 0.1 h)", "{:.3g}"),
    ):
        mesh = ax.pcolormesh(edges_x, edges_y, np.ma.masked_invalid(values), cmap="viridis")
        if np.isfinite(values).any():
            fig.colorbar(mesh, ax=ax, label=title)
        for i, j in np.ndindex(shape):
            kind = state[i, j]
            if kind in ("smooth", "failed"):
                ax.add_patch(
                    _rectangle(j, i, hatch="//" if kind == "smooth" else "xx", color="0.55")
                )
                text = "smooth" if kind == "smooth" else "failed"
            elif kind == "folded":
                text = fmt.format(values[i, j]) if math.isfinite(values[i, j]) else "—"
            else:
                text = ""
            ax.text(
                j,
                i,
                text,
                ha="center",
                va="center",
                fontsize=9,
                color="k",
                bbox={"facecolor": "white", "alpha": 0.6, "lw": 0, "pad": 1},
            )
        ax.set_xticks(range(shape[1]), [str(t) for t in ax_x.texts])
        ax.set_yticks(range(shape[0]), [str(t) for t in ax_y.texts])
        ax.set_xlabel(ax_x.key)
        ax.set_ylabel(ax_y.key)
        ax.set_title(title)
        ax.set_xlim(edges_x[0], edges_x[-1])
        ax.set_ylim(edges_y[0], edges_y[-1])
    fig.suptitle("Sweep phase map (hatched: no fold by tau_end, lissencephalic; crossed: failed)")
    path = Path(path)
    fig.savefig(path, dpi=150)
    return path


def _rectangle(j: int, i: int, hatch: str, color: str):
    from matplotlib.patches import Rectangle

    return Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch=hatch, ec=color, lw=0.0)


# --------------------------------------------------------------------------------------
# the sweep
# --------------------------------------------------------------------------------------
@dataclass
class SweepResult:
    """What a sweep produced.

    Attributes
    ----------
    rows : list of dict
        One per run, in plan order (the rows of ``sweep.csv``).
    table : pathlib.Path
        ``sweep.csv``.
    plots : list of pathlib.Path
        The figures written.
    """

    rows: list[dict]
    table: Path
    plots: list[Path]

    @property
    def n_failed(self) -> int:
        return sum(row["status"] != "ok" for row in self.rows)


@contextmanager
def _client(scheduler: str | None, workers: int | None, n_tasks: int):
    """A Dask client on ``scheduler``, or on a local cluster of worker processes."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as err:  # pragma: no cover - depends on the installation
        msg = 'gridfold sweep needs dask.distributed: pip install "gridfold[dist]"'
        raise ImportError(msg) from err
    if scheduler:
        with Client(scheduler) as client:
            if workers:
                client.wait_for_workers(workers)
            yield client
        return
    n = max(1, min(n_tasks, workers or os.cpu_count() or 1))
    with (
        LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",  # a free port: never clashes with a running cluster
            env=_WORKER_ENV,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def run_sweep(
    scene: str,
    axes: Sequence[Axis],
    overrides: Iterable[str] = (),
    out: str | Path = "sweep",
    scheduler: str | None = None,
    workers: int | None = None,
    force: bool = False,
    plots: bool = True,
    log: Callable[[str], None] | None = print,
) -> SweepResult:
    """Run the sweep: plan, skip the finished runs, run the rest on Dask, write the table.

    Parameters
    ----------
    scene : str
        Scene file or preset name.
    axes : sequence of Axis
        The swept keys (:func:`parse_axis`).
    overrides : iterable of str
        ``key=value`` applied to every run.
    out : str or os.PathLike
        The sweep folder.
    scheduler : str, optional
        Address of a running ``dask.distributed`` scheduler (its workers must be able to
        import gridfold and write to ``out``); default: a local cluster.
    workers : int, optional
        Local cluster: number of worker processes (default: the CPU count, at most the
        number of runs). With ``scheduler``: wait for this many workers before submitting.
    force : bool
        Rerun the finished runs too.
    plots : bool
        Draw the figures.
    log : callable, optional
        Called with one line per event (None: silent).

    Returns
    -------
    SweepResult
    """
    from .io import write_json_atomic

    say = log or (lambda line: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    overrides = list(overrides)
    tasks = plan_sweep(scene, axes, overrides, out)
    rows: dict[str, dict] = {}
    pending: list[SweepTask] = []
    for task in tasks:
        if task.error is not None:
            task.out_dir.mkdir(parents=True, exist_ok=True)
            record = {"status": "failed", "error": task.error, "traceback": None}
            write_json_atomic(task.out_dir / TASK_FILE, record)
            rows[task.name] = _row(task, "failed", task.error, None, False, out)
            say(f"  {task.name}: failed before running: {task.error}")
        elif not force and (summary := _finished(task)) is not None:
            rows[task.name] = _row(task, "ok", None, summary, True, out)
        else:
            rows[task.name] = _row(task, "pending", None, None, False, out)
            pending.append(task)

    def save() -> Path:
        ordered = [rows[t.name] for t in tasks]
        plan = {
            "scene": scene,
            "axes": [{"key": a.key, "values": list(a.values)} for a in axes],
            "overrides": overrides,
            "rows": ordered,
        }
        write_json_atomic(out / PLAN_NAME, plan)
        return write_table(ordered, out / TABLE_NAME)

    table = save()
    n_reused = sum(r["reused"] for r in rows.values())
    say(
        f"gridfold sweep: {len(tasks)} runs, {n_reused} already finished, {len(pending)} to run"
        + (f" on {scheduler}" if scheduler and pending else "")
    )
    if pending:
        from dask.distributed import as_completed

        with _client(scheduler, workers, len(pending)) as client:
            futures = {
                client.submit(
                    run_task,
                    t.scene_toml,
                    str(t.out_dir.resolve()),
                    key=f"gridfold-{t.name}",
                    pure=False,
                ): t
                for t in pending
            }
            for done, future in enumerate(as_completed(futures), start=1):
                task = futures[future]
                try:
                    record = future.result()
                except Exception as err:  # the worker died or the task was lost
                    record = {"status": "failed", "error": f"{type(err).__name__}: {err}"}
                    record["summary"] = None
                summary = record.get("summary")
                rows[task.name] = _row(
                    task, record["status"], record.get("error"), summary, False, out
                )
                table = save()
                tail = record.get("error") or _brief(summary)
                say(f"  [{done}/{len(pending)}] {task.name}: {record['status']} ({tail})")
    written = []
    if plots:
        ordered = [rows[t.name] for t in tasks]
        written.append(plot_sweep_wavelengths(ordered, out / WAVELENGTH_PLOT))
        if len(axes) == 2:
            written.append(plot_phase_map(ordered, axes, out / PHASE_PLOT))
    return SweepResult([rows[t.name] for t in tasks], table, written)


def _brief(summary: dict | None) -> str:
    if not summary:
        return "no summary"
    lam = summary.get("wavelength_over_thickness")
    onset = summary.get("tau_onset")
    return (
        f"λ/h {'-' if lam is None else f'{lam:.3g}'}, onset τ "
        f"{'none (smooth)' if onset is None else f'{onset:.3g}'}, "
        f"{summary.get('wall_time_s', 0):.1f} s"
    )


# --------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------
def _sweep_command(args: argparse.Namespace) -> int:
    from .cli import DEFAULT_SCENE, RUNS_FOLDER, _fail, _scene_name
    from .scene import SceneError

    scene = args.scene or DEFAULT_SCENE
    try:
        axes = [parse_axis(text) for text in args.grid]
        tasks = plan_sweep(scene, axes, args.set, ".")
    except (SceneError, ValueError) as err:
        return _fail(str(err))
    if all(t.error is not None for t in tasks):
        return _fail(f"no valid scene in the sweep; the first: {tasks[0].error}")
    if args.workers is not None and args.workers < 1:
        return _fail("--workers must be at least 1")
    out = Path(args.out) if args.out else Path(RUNS_FOLDER) / f"{_scene_name(scene)}-sweep"
    try:
        result = run_sweep(
            scene, axes, args.set, out, args.scheduler, args.workers, force=args.force
        )
    except ImportError as err:
        return _fail(str(err))
    written = ", ".join(p.name for p in [result.table, *result.plots])
    print(
        f"{len(result.rows) - result.n_failed} ok, {result.n_failed} failed; in {out}/: {written}"
    )
    return 1 if result.n_failed else 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``gridfold sweep`` on an argparse subparsers object.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The sweep parser; its ``func`` default is the handler (parsed args -> exit code:
        0 all runs ok, 1 some failed, 2 a usage error).
    """
    parser = subparsers.add_parser(
        "sweep",
        help="run the Cartesian product of scene values on Dask (needs gridfold[dist])",
        description=" ".join(__doc__.split("\n\n")[i] for i in (0, 2)),
    )
    parser.add_argument("scene", nargs="?", help="a scene file or a built-in name")
    parser.add_argument(
        "--grid",
        action="append",
        required=True,
        metavar="SECTION.KEY=V1,V2,...",
        help="a swept key and its values (repeatable: the runs are the Cartesian product)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a scene value in every run (repeatable)",
    )
    parser.add_argument("--out", help="sweep folder (default: gridfold-runs/NAME-sweep)")
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running dask.distributed scheduler, e.g. tcp://10.0.0.5:8786 "
        "(default: a local cluster of processes)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="local worker processes (default: CPU count); with --scheduler: wait for N workers",
    )
    parser.add_argument("--force", action="store_true", help="rerun finished runs too")
    parser.set_defaults(func=_sweep_command)
    return parser
