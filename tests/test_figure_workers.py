"""Figures drawn by forked workers: the same files, errors reported, no worker left behind."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from gridfold.plots import plot_panels, plot_surface_profiles
from gridfold.runs import figure_workers
from gridfold.runs.figure_workers import (
    WORKERS_VARIABLE,
    FigureWorkerError,
    FigureWorkers,
    worker_count,
    workers_limit,
)

needs_fork = pytest.mark.skipif(
    not hasattr(os, "fork") or (os.cpu_count() or 1) < 2, reason="forks workers on 2 cores"
)


# jobs: their first argument is the workers' context (the grid of a run)
def _panels(grid, run_dir, tau, path):
    plot_panels(run_dir, grid, tau=tau, path=path)
    return path


def _profiles(grid, run_dir, path):
    plot_surface_profiles(run_dir, grid, path)
    return path


def _pid(_context, _=None):
    return os.getpid()


def _slow_pid(_context, seconds):
    time.sleep(seconds)
    return os.getpid()


def _fail(_context, text):
    raise ValueError(text)


def _die(_context, _):
    os._exit(3)


def _context_of(context):
    return context


def _worker_pids(workers):
    """The pids of the workers (one quick job each, so each is up)."""
    for _ in range(workers.n_workers):
        workers.submit(_pid)
    return workers.wait()


def _draw_all(workers, run_dir, folder):
    folder.mkdir()
    for tau in (0.01, None):
        workers.submit(_panels, run_dir, tau, folder / f"panels_{tau}.png")
    workers.submit(_profiles, run_dir, folder / "profiles.png")
    return workers.wait()


@needs_fork
@pytest.mark.parametrize("n", [1, 2])
def test_workers_draw_the_same_files_as_this_process(folding_run, tmp_path, n):
    """PNG files byte for byte equal to those drawn here, returned in submission order."""
    run_dir, grid = folding_run
    with FigureWorkers(0, grid) as here:
        expected = _draw_all(here, run_dir, tmp_path / "here")
    with FigureWorkers(n, grid) as workers:
        assert workers.n_workers == n
        drawn = _draw_all(workers, run_dir, tmp_path / "workers")
    assert [p.name for p in drawn] == [p.name for p in expected]
    for a, b in zip(drawn, expected, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name


@needs_fork
def test_jobs_run_in_parallel_on_other_processes():
    """Two jobs of 0.5 s on two workers: two worker processes, not this one, and together
    well under the 1 s they take one after the other (the workers are up first)."""
    with FigureWorkers(2) as workers:
        _worker_pids(workers)
        start = time.perf_counter()
        workers.submit(_slow_pid, 0.5)
        workers.submit(_slow_pid, 0.5)
        pids = workers.wait()
        elapsed = time.perf_counter() - start
    assert os.getpid() not in pids
    assert len(set(pids)) == 2
    assert elapsed < 0.9


@needs_fork
@pytest.mark.parametrize("n", [0, 1, 2])
def test_a_failing_job_is_reported_and_the_others_still_run(tmp_path, n):
    """A job that raises: the others' results are there; the error names the exception
    (raised as is in this process, as FigureWorkerError with its traceback from a worker)."""
    with FigureWorkers(n) as workers:
        workers.submit(_pid, None)
        workers.submit(_fail, "no such snapshot")
        workers.submit(_pid, None)
        error = ValueError if n == 0 else FigureWorkerError
        with pytest.raises(error, match="no such snapshot"):
            workers.wait()
        if n:  # the workers still serve
            workers.submit(_pid, None)
            assert len(workers.wait()) == 1


@needs_fork
def test_a_worker_that_dies_is_reported_and_its_jobs_go_to_the_other():
    with FigureWorkers(2) as workers:
        workers.submit(_die, None)
        for _ in range(3):
            workers.submit(_pid, None)
        with pytest.raises(FigureWorkerError, match="exit code 3"):
            workers.wait()
        workers.submit(_pid, None)
        assert len(workers.wait()) == 1  # the survivor
    with FigureWorkers(1) as workers:
        workers.submit(_die, None)
        workers.submit(_pid, None)
        with pytest.raises(FigureWorkerError, match="no worker left"):
            workers.wait()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:  # a zombie is dead
        return f.read().split(")")[-1].split()[0] != "Z"


@needs_fork
def test_closing_ends_the_workers():
    with FigureWorkers(2) as workers:
        pids = _worker_pids(workers)
    assert len(set(pids)) == 2
    assert not any(_alive(pid) for pid in pids)


@needs_fork
@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="reads /proc")
def test_workers_of_a_killed_run_end():
    """SIGKILL to the process that forked the workers: they see their pipe close and end."""
    script = (
        "import os, sys, time\n"
        "from gridfold.runs.figure_workers import FigureWorkers\n"
        "def pid(_context):\n"
        "    return os.getpid()\n"
        "workers = FigureWorkers(2)\n"
        "for _ in range(2):\n"
        "    workers.submit(pid)\n"
        "print(*workers.wait(), flush=True)\n"
        "time.sleep(60)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    pids = [int(p) for p in proc.stdout.readline().split()]
    assert len(pids) == 2
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in pids)


def test_no_workers_from_a_process_with_threads(monkeypatch):
    monkeypatch.delenv(WORKERS_VARIABLE, raising=False)
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    try:
        assert worker_count(3) == 0
    finally:
        stop.set()
        thread.join()


@needs_fork
@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="reads /proc")
@pytest.mark.parametrize(("limit", "expected"), [(None, 2), ("1", 1), ("0", 0)])
def test_a_fresh_process_forks_up_to_the_cores_and_the_limit(limit, expected):
    """What ``gridfold run`` gets: a process with one thread (the command keeps OpenBLAS
    to one), 3 figures, 2 or more cores."""
    env = {k: v for k, v in os.environ.items() if k != WORKERS_VARIABLE}
    env["OPENBLAS_NUM_THREADS"] = "1"
    if limit is not None:
        env[WORKERS_VARIABLE] = limit
    script = "from gridfold.runs.figure_workers import worker_count; print(worker_count(3))"
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) == min(expected, len(os.sched_getaffinity(0)))


@pytest.mark.parametrize("text", ["two", "-1", "1.5"])
def test_a_bad_limit_is_a_clear_error(monkeypatch, text):
    monkeypatch.setenv(WORKERS_VARIABLE, text)
    with pytest.raises(ValueError, match=f"{WORKERS_VARIABLE}='{text}'.*whole number"):
        workers_limit()


def test_no_figures_no_workers(monkeypatch):
    monkeypatch.setattr(figure_workers, "fork_is_safe", lambda: True)
    monkeypatch.delenv(WORKERS_VARIABLE, raising=False)
    assert worker_count(0) == 0


def _slow_write(_context, path, seconds):
    time.sleep(seconds)
    path.write_text("done")
    return path


@needs_fork
def test_closing_lets_a_running_job_finish_its_file(tmp_path):
    """A run stopped while a snapshot is drawn: the figure is finished, then the worker ends."""
    path = tmp_path / "figure.txt"
    with FigureWorkers(1) as workers:
        (pid,) = _worker_pids(workers)
        workers.submit(_slow_write, path, 0.3)
    assert path.read_text() == "done"
    assert not _alive(pid)


@needs_fork
def test_closing_kills_a_job_past_the_timeout(tmp_path, monkeypatch):
    monkeypatch.setattr(FigureWorkers, "close_timeout", 0.2)
    with FigureWorkers(1) as workers:
        (pid,) = _worker_pids(workers)
        workers.submit(_slow_write, tmp_path / "never.txt", 30.0)
        start = time.monotonic()
    assert time.monotonic() - start < 5.0
    assert not _alive(pid)
    assert not (tmp_path / "never.txt").exists()


@needs_fork
def test_a_worker_killed_while_idle_is_reported_and_the_other_takes_its_jobs():
    with FigureWorkers(2) as workers:
        pids = _worker_pids(workers)
        os.kill(pids[0], signal.SIGKILL)
        while _alive(pids[0]):
            time.sleep(0.01)
        for _ in range(4):
            workers.submit(_pid, None)  # does not raise: the dead worker's pipe is closed
        with pytest.raises(FigureWorkerError, match="a worker ended"):
            workers.wait()
        workers.submit(_pid, None)
        assert workers.wait() == [pids[1]]


@needs_fork
def test_jobs_get_the_context_without_it_being_sent():
    """The context (a run's grid) is inherited at the fork: a job sees the same values, and
    a job submitted before a worker is up does not wait for it (its pipe holds the job)."""
    context = {"cells": list(range(100_000))}  # ~0.6 MB pickled: more than a pipe holds
    with FigureWorkers(1, context) as workers:
        start = time.perf_counter()
        for _ in range(20):
            workers.submit(_context_of)
        submitted = time.perf_counter() - start
        results = workers.wait()
    assert submitted < 0.1  # the worker is still importing matplotlib meanwhile
    assert all(r == context for r in results)
