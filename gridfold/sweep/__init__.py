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

The package: :mod:`~gridfold.sweep.plan` (axes and tasks), :mod:`~gridfold.sweep.task` (one
run on a worker), :mod:`~gridfold.sweep.table` (``sweep.csv``), :mod:`~gridfold.sweep.plots`
(the figures), :mod:`~gridfold.sweep.run` (the Dask driver); the command line is
:mod:`gridfold.cli.sweep`.
"""

from .plan import RUNS_DIR, Axis, SweepTask, parse_axis, plan_sweep, split_values
from .plots import PHASE_PLOT, WAVELENGTH_PLOT, plot_phase_map, plot_sweep_wavelengths
from .run import SweepResult, run_sweep
from .table import PLAN_NAME, SUMMARY_COLUMNS, TABLE_NAME, read_table, write_table
from .task import TASK_FILE, finished, run_scene, run_task

__all__ = [
    "PHASE_PLOT",
    "PLAN_NAME",
    "RUNS_DIR",
    "SUMMARY_COLUMNS",
    "TABLE_NAME",
    "TASK_FILE",
    "WAVELENGTH_PLOT",
    "Axis",
    "SweepResult",
    "SweepTask",
    "finished",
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
