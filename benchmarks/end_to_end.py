"""Where the CPU time of one ``gridfold run`` goes: imports, kernel loading, stepping, outputs.

Each repeat is a fresh process running ``gridfold run SCENE`` (the command's own ``main``), with
the CPU time (``time.process_time``) of these phases taken by wrapping the functions that do
them; a phase called inside another is counted in its own phase only:

- ``imports``: interpreter start-up and ``import gridfold.cli``;
- ``kernel load``: first calls of the Numba kernels (``Dispatcher._compile_for_args``: loading
  them from the disk cache, or compiling them when the cache is cold);
- ``stepping``: the growth run (``run_growth``) less the other phases inside it;
- ``hdf5``: ``fields.h5`` (``SnapshotWriter.add``, ``RunFields.read``);
- ``checkpoints``: ``Checkpoint.save``;
- ``paraview``: ``write_paraview``;
- ``figures``: the PNGs, as the run waits for them (``FigureWorkers.wait``): drawn by the
  figure workers (:mod:`gridfold.runs.figure_workers`, which import matplotlib while the run
  steps), or with ``--figure-workers 0`` drawn in the run's process, matplotlib's import
  included;
- ``other``: the rest (scene loading and building, summary, JSON files, the header).

The outputs' share is (hdf5 + paraview + figures) over the process total (``getrusage`` user
+ sys). Each phase is also timed in wall seconds (``perf_counter``), and the whole process as
``time`` shows it (from its start to its exit, measured by the parent; the interpreter's
start-up is counted with the imports): on several threads the CPU time of the parallel phases
exceeds the time waited. ``workers`` is the CPU time of the figure workers (their matplotlib
import and drawing; not in the total). Medians over ``--repeats`` runs after an untimed one
that fills the Numba cache.

    OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/end_to_end.py --repeats 5
    NUMBA_NUM_THREADS=2 python benchmarks/end_to_end.py --repeats 5 --figure-workers 0
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

PHASES = (
    "imports",
    "kernel load",
    "stepping",
    "hdf5",
    "checkpoints",
    "paraview",
    "figures",
    "other",
)
OUTPUTS = ("hdf5", "paraview", "figures")


def _child(out_dir: str, scene_args: list[str]) -> None:
    """One timed run in this process; prints the phases as JSON on the last line."""
    import resource
    import time

    start = resource.getrusage(resource.RUSAGE_SELF)
    wall_start = time.perf_counter()
    totals = dict.fromkeys(PHASES, 0.0)
    walls = dict.fromkeys(PHASES, 0.0)
    totals["imports"] = start.ru_utime + start.ru_stime
    stack = []  # [phase, CPU start, wall start, CPU and wall time of nested phases]

    def timed(phase, func):
        def wrapper(*args, **kwargs):
            if stack and stack[-1][0] == phase:  # recursion within one phase
                return func(*args, **kwargs)
            stack.append([phase, time.process_time(), time.perf_counter(), 0.0, 0.0])
            try:
                return func(*args, **kwargs)
            finally:
                _, t0, w0, nested, nested_wall = stack.pop()
                spent, spent_wall = time.process_time() - t0, time.perf_counter() - w0
                totals[phase] += spent - nested
                walls[phase] += spent_wall - nested_wall
                if stack:
                    stack[-1][3] += spent
                    stack[-1][4] += spent_wall

        return wrapper

    t0, w0 = time.process_time(), time.perf_counter()
    import numba.core.dispatcher

    from gridfold import cli
    from gridfold.io import fields
    from gridfold.io.checkpoint import Checkpoint
    from gridfold.runs import figure_workers, scene_run

    totals["imports"] += time.process_time() - t0
    walls["imports"] = time.perf_counter() - w0  # and interpreter start-up: see run_once
    dispatcher = numba.core.dispatcher.Dispatcher
    dispatcher._compile_for_args = timed("kernel load", dispatcher._compile_for_args)
    fields.SnapshotWriter.add = timed("hdf5", fields.SnapshotWriter.add)
    fields.RunFields.read = classmethod(timed("hdf5", fields.RunFields.read.__func__))
    Checkpoint.save = timed("checkpoints", Checkpoint.save)
    scene_run.run_growth = timed("stepping", scene_run.run_growth)
    scene_run.write_paraview = timed("paraview", scene_run.write_paraview)
    workers = figure_workers.FigureWorkers
    workers.wait = timed("figures", workers.wait)
    t_main, w_main = time.process_time(), time.perf_counter()
    code = cli.main(["run", *scene_args, "--out", out_dir, "--overwrite"])
    main_time, main_wall = time.process_time() - t_main, time.perf_counter() - w_main
    end = resource.getrusage(resource.RUSAGE_SELF)
    total = end.ru_utime + end.ru_stime
    inside = [p for p in PHASES if p not in ("imports", "other")]
    totals["other"] = main_time - sum(totals[p] for p in inside)
    walls["other"] = main_wall - sum(walls[p] for p in inside)
    walls["in process"] = time.perf_counter() - wall_start
    children = resource.getrusage(resource.RUSAGE_CHILDREN)  # the figure workers, joined
    workers_cpu = children.ru_utime + children.ru_stime
    record = {"exit": code, "total": total, **totals, "workers": workers_cpu, "wall": walls}
    print(json.dumps(record))


def run_once(scene_args: list[str], out_dir: str, figure_workers: int | None = None) -> dict:
    env = dict(os.environ)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env.setdefault("NUMBA_NUM_THREADS", "1")
    if figure_workers is not None:
        env["GRIDFOLD_FIGURE_WORKERS"] = str(figure_workers)
    w0 = time.perf_counter()
    result = subprocess.run(
        [sys.executable, __file__, "--child", out_dir, *scene_args],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    wall = time.perf_counter() - w0
    record = json.loads(result.stdout.strip().splitlines()[-1])
    # the process's wall time as `time` shows it; start-up before the child's first line
    # (the interpreter, site) is counted with the imports
    record["wall"]["imports"] += wall - record["wall"].pop("in process")
    record["wall"]["total"] = wall
    return record


def print_table(runs: list[dict]) -> dict:
    medians = {k: statistics.median(r[k] for r in runs) for k in ("total", *PHASES)}
    walls = {k: statistics.median(r["wall"][k] for r in runs) for k in ("total", *PHASES)}
    outputs = sum(medians[p] for p in OUTPUTS)
    outputs_wall = sum(walls[p] for p in OUTPUTS)
    print(
        f"{'phase':<12} {'CPU s':>7} {'share':>6} {'wall s':>7} {'share':>6}"
        f"   (median of {len(runs)} runs)"
    )
    for phase in (*PHASES, "total"):
        cpu, wall = medians[phase], walls[phase]
        print(
            f"{phase:<12} {cpu:>7.2f} {cpu / medians['total']:>6.1%} "
            f"{wall:>7.2f} {wall / walls['total']:>6.1%}"
        )
    print(
        f"{'outputs':<12} {outputs:>7.2f} {outputs / medians['total']:>6.1%} "
        f"{outputs_wall:>7.2f} {outputs_wall / walls['total']:>6.1%}  ({' + '.join(OUTPUTS)})"
    )
    workers = statistics.median(r["workers"] for r in runs)
    print(f"{'workers':<12} {workers:>7.2f}   CPU s of the figure workers (not in the total)")
    return {
        **medians,
        "outputs": outputs,
        "workers": workers,
        "wall": {**walls, "outputs": outputs_wall},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs (median)")
    parser.add_argument("--json", metavar="FILE", help="write every run's phases to FILE")
    parser.add_argument(
        "--figure-workers",
        type=int,
        metavar="N",
        help="GRIDFOLD_FIGURE_WORKERS for the runs (0: figures drawn in the run's process)",
    )
    # every other argument is passed on to gridfold run (default: the default scene)
    args, scene_args = parser.parse_known_args()
    args.scene_args = scene_args
    workers = "(unset)" if args.figure_workers is None else args.figure_workers
    print(
        f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', '1')} "
        f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', '1')}, "
        f"GRIDFOLD_FIGURE_WORKERS={workers}, "
        f"gridfold run {' '.join(args.scene_args) or '(default scene)'}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        run_once(args.scene_args, out, args.figure_workers)  # fills the Numba cache
        runs = [run_once(args.scene_args, out, args.figure_workers) for _ in range(args.repeats)]
    medians = print_table(runs)
    if args.json:
        with open(args.json, "w") as f:
            record = {"scene_args": args.scene_args, "runs": runs, "medians": medians}
            json.dump(record, f, indent=1)


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        _child(sys.argv[2], sys.argv[3:])
    else:
        main()
