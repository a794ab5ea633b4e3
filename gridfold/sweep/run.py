"""Running a sweep on a ``dask.distributed`` cluster: plan, skip the finished runs, run the
rest, keep the table current.

``dask.distributed`` is imported when a sweep has runs to do, not with this module: it is the
optional ``dist`` extra, and planning, reading and plotting a sweep work without it.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ..io import write_json_atomic
from .plan import Axis, SweepTask, plan_sweep
from .plots import PHASE_PLOT, WAVELENGTH_PLOT, plot_phase_map, plot_sweep_wavelengths
from .table import PLAN_NAME, TABLE_NAME, table_row, write_table
from .task import TASK_FILE, finished, run_task

_WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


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
            rows[task.name] = table_row(task, "failed", task.error, None, False, out)
            say(f"  {task.name}: failed before running: {task.error}")
        elif not force and (summary := finished(task)) is not None:
            rows[task.name] = table_row(task, "ok", None, summary, True, out)
        else:
            rows[task.name] = table_row(task, "pending", None, None, False, out)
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
                rows[task.name] = table_row(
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
