"""Figures drawn by forked worker processes, so that they cost the run little wall time.

A run's figures (the panels of each snapshot and of the end, the surface profiles) are drawn
from ``fields.h5``; drawn in the run's process after the last step, they put the import of
matplotlib (about 0.3 s) and every figure (0.1-0.3 s each) on the run's wall time one after
the other: about 20 % of the default run. :class:`FigureWorkers` forks its workers before the
stepping starts. Each imports matplotlib while the run steps (which uses about 1.5 of the 2
cores); a snapshot's panels are drawn as soon as ``fields.h5`` holds it, and the figures of
the end in parallel, one per worker at a time. The workers keep the run's priority: at
``nice`` 19 they took 1-2 % of a core beside two other busy processes, and the run waited
35 s for its figures (0.6 s at the run's priority). The figures are the same, byte for
byte, as those drawn in the run's process (``tests/test_cli.py``,
``tests/test_figure_workers.py``).

Workers are forked only where that is safe and pays: on a POSIX system with ``fork``, from a
process with a single thread (a process that has started the Numba or BLAS thread pools, a
dask worker, a test session draws in its own process instead) and at least 2 usable cores.
A worker ignores Ctrl-C (the run handles it, then lets the figure being drawn finish) and
ends when the run's end of its pipe closes, so a run killed by SIGKILL leaves no worker
behind.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import signal
import time
import traceback
from collections.abc import Callable
from multiprocessing.connection import Connection, wait

WORKERS_VARIABLE = "GRIDFOLD_FIGURE_WORKERS"
"""Environment variable capping the workers (0: draw in the run's process)."""


def _single_threaded() -> bool:
    """Whether this process runs one thread (False where that cannot be told)."""
    try:
        return len(os.listdir("/proc/self/task")) == 1
    except OSError:
        return False


def _usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def fork_is_safe() -> bool:
    """Whether :class:`FigureWorkers` may fork here: ``fork`` exists, this process has one
    thread and is not itself a daemonic worker (which may not have children)."""
    return (
        "fork" in multiprocessing.get_all_start_methods()
        and not multiprocessing.current_process().daemon
        and _single_threaded()
    )


def workers_limit() -> int | None:
    """The cap on the workers that ``GRIDFOLD_FIGURE_WORKERS`` sets (None: unset).

    Raises
    ------
    ValueError
        If it is set to something else than a whole number >= 0.
    """
    text = os.environ.get(WORKERS_VARIABLE, "").strip()
    if not text:
        return None
    if not text.isdigit():
        msg = f"{WORKERS_VARIABLE}={text!r}: expected a whole number of workers >= 0 (0: none)"
        raise ValueError(msg)
    return int(text)


def worker_count(n_figures: int) -> int:
    """Workers worth forking for ``n_figures`` figures here (0: draw in this process), at
    most :func:`workers_limit`."""
    limit = workers_limit()
    if n_figures < 1 or _usable_cores() < 2 or not fork_is_safe():
        return 0
    return min(n_figures, _usable_cores(), n_figures if limit is None else limit)


def _warm_up() -> None:
    """Import what drawing needs and build matplotlib's font and mathtext caches."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .. import plots  # noqa: F401  (its modules import matplotlib's)

    figure = Figure(figsize=(1, 1), dpi=10)
    FigureCanvasAgg(figure)
    figure.text(0.5, 0.5, r"$\tau$")
    figure.canvas.draw()


def _serve(jobs: Connection, results: Connection, unused: list[Connection], context) -> None:
    """A worker's loop: run each job received on ``context`` and send back
    ``(True, result)`` or ``(False, the error and its traceback as text)``; end when the
    run's end closes."""
    for connection in unused:  # the run's ends: EOF must come when the run's copies close
        connection.close()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _warm_up()
    while True:
        try:
            function, args, kwargs = jobs.recv()
        except (EOFError, OSError):
            return
        try:
            reply = (True, function(context, *args, **kwargs))
        except Exception as err:  # the run raises it
            reply = (False, f"{type(err).__name__}: {err}\n{traceback.format_exc()}")
        try:
            results.send(reply)
        except OSError:  # the run has ended
            return


class FigureWorkerError(RuntimeError):
    """A figure job failed in a worker (the worker's traceback is in the message)."""


class FigureWorkers:
    """Up to ``n`` forked processes that draw figures; with ``n = 0``, this process draws.

    Use as a context manager: :meth:`submit` hands a job (a module-level function and its
    picklable arguments) to a free worker at once, or queues it; :meth:`wait` returns the
    results of every job submitted, in submission order; leaving the context ends the
    workers (:meth:`close`). With no worker, the jobs run in this process at :meth:`wait`.

    Parameters
    ----------
    n : int
        Workers to fork (:func:`worker_count` says how many are worth it; 0 forks none).
    context : object, optional
        The first argument of every job (e.g. the run's grid). The workers inherit it when
        they fork, so that a job sent to them is a few hundred bytes: a pipe holds it
        whole, and :meth:`submit` never waits for a worker that is still starting.
    """

    close_timeout: float = 30.0
    """Seconds :meth:`close` waits for the workers to end before it kills them."""

    def __init__(self, n: int, context=None):
        self._context = context
        self._workers: list[tuple[multiprocessing.Process, Connection, Connection]] = []
        self._pending: list[tuple[int, tuple]] = []  # (job number, job) not yet sent
        self._busy: dict[Connection, int] = {}  # a worker's result pipe -> its job number
        self._results: dict[int, object] = {}
        self._failures: list[str] = []
        self._submitted = 0
        forking = multiprocessing.get_context("fork") if n > 0 else None
        if n > 0:  # the run's objects stay out of its collections: fewer copy-on-write faults
            gc.freeze()
        for _ in range(n):
            job_read, job_write = multiprocessing.Pipe(duplex=False)
            result_read, result_write = multiprocessing.Pipe(duplex=False)
            process = forking.Process(
                target=_serve,
                args=(job_read, result_write, [job_write, result_read], context),
                name="gridfold-figures",
                daemon=True,
            )
            process.start()
            job_read.close()  # the worker's ends
            result_write.close()
            self._workers.append((process, job_write, result_read))
        self._free = list(self._workers)

    @property
    def n_workers(self) -> int:
        """Workers forked (0: the jobs run in this process)."""
        return len(self._workers)

    def submit(self, function: Callable, *args, **kwargs) -> None:
        """Run ``function(context, *args, **kwargs)`` on a free worker, or as soon as one
        is free."""
        self._pending.append((self._submitted, (function, args, kwargs)))
        self._submitted += 1
        self._dispatch()

    def _dispatch(self) -> None:
        while self._pending and self._free:
            k, job = self._pending[0]
            worker = self._free.pop()
            try:
                worker[1].send(job)
            except OSError:  # the worker died while idle: the job goes to another
                worker[0].join(timeout=1.0)
                self._failures.append(f"a worker ended (exit code {worker[0].exitcode})")
                continue
            self._pending.pop(0)
            self._busy[worker[2]] = k

    def _collect(self) -> None:
        """Receive the results of the jobs that have finished (blocks until one has)."""
        for connection in wait(list(self._busy)):
            k = self._busy.pop(connection)
            worker = next(w for w in self._workers if w[2] is connection)
            try:
                ok, value = connection.recv()
            except (EOFError, OSError):  # the worker died: it gets no more jobs
                worker[0].join(timeout=1.0)
                self._failures.append(f"job {k}: its worker ended (exit code {worker[0].exitcode})")
                continue
            self._free.append(worker)
            if ok:
                self._results[k] = value
            else:
                self._failures.append(f"job {k}: {value}")

    def wait(self) -> list:
        """The results of the jobs submitted since the last call, in submission order.

        Raises
        ------
        FigureWorkerError
            A job raised in a worker, or a worker died; the other jobs still ran.
        """
        if not self._workers:
            jobs, self._pending = self._pending, []
            context = self._context
            results = [function(context, *a, **kw) for _, (function, a, kw) in jobs]
        else:
            while self._pending or self._busy:
                if not self._free and not self._busy:  # every worker died
                    self._failures += [f"job {k}: no worker left" for k, _ in self._pending]
                    self._pending = []
                    break
                self._dispatch()
                self._collect()
            results = [self._results.pop(k, None) for k in sorted(self._results)]
        failures, self._failures = self._failures, []
        if failures:
            raise FigureWorkerError("a figure failed to draw:\n" + "\n".join(failures))
        return results

    def close(self) -> None:
        """End the workers: a job still running (a run stopped while a snapshot is drawn)
        finishes its file first, for up to :attr:`close_timeout` seconds."""
        for _, job_write, result_read in self._workers:
            job_write.close()  # EOF once the worker is back in its loop
            result_read.close()
        deadline = time.monotonic() + self.close_timeout
        for process, _, _ in self._workers:
            process.join(timeout=max(0.0, deadline - time.monotonic()))
            if process.is_alive():
                process.kill()  # SIGKILL: no handler, nothing printed
                process.join()
        if self._workers:
            gc.unfreeze()
        self._workers, self._free, self._busy, self._pending = [], [], {}, []

    def __enter__(self) -> FigureWorkers:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
