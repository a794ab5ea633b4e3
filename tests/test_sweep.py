"""``gridfold sweep``: the plan, the Dask runs on a local cluster, the table, skip-on-rerun."""

import argparse
import json

import pytest

pytest.importorskip("dask.distributed")

from gridfold.cli.sweep import add_parser
from gridfold.scene import SceneError
from gridfold.sweep import (
    PHASE_PLOT,
    TABLE_NAME,
    TASK_FILE,
    WAVELENGTH_PLOT,
    parse_axis,
    plan_sweep,
    plot_phase_map,
    plot_sweep_wavelengths,
    read_table,
    split_values,
)

TINY = [
    "geometry.length=0.8",
    "geometry.core_depth=0.5",
    "grid.cells_per_thickness=2",
    "growth.gamma_g=2.5e-5",
    "output.paraview=false",
    "output.figures=false",
    "run.stop_fold_amplitude=0.3",
]


def _sweep(argv):
    parser = argparse.ArgumentParser(prog="gridfold")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["sweep", *argv])
    return args.func(args)


@pytest.mark.parametrize(
    ("text", "parts"),
    [
        ("2.5e-2,2.5e-3,2.5e-4", ["2.5e-2", "2.5e-3", "2.5e-4"]),
        ("0.5, 1 ,2", ["0.5", "1", "2"]),
        ("[0.1, 0.2],[0.3]", ["[0.1, 0.2]", "[0.3]"]),
        ('"a,b",c', ['"a,b"', "c"]),
        ("elastic", ["elastic"]),
    ],
)
def test_split_values(text, parts):
    assert split_values(text) == parts


@pytest.mark.parametrize(
    ("text", "key", "values"),
    [
        ("growth.gamma_g=2.5e-2,2.5e-3", "growth.gamma_g", (0.025, 0.0025)),
        ("material.beta=0.5,1,2", "material.beta", (0.5, 1, 2)),
        ("run.snapshots=[],[0.035]", "run.snapshots", ([], [0.035])),
        ("effects.0.amplitude=5,10", "effects.0.amplitude", (5, 10)),
        ("growth.core=elastic,stress", "growth.core", ("elastic", "stress")),
    ],
)
def test_parse_axis(text, key, values):
    axis = parse_axis(text)
    assert axis.key == key
    assert axis.values == values
    assert axis.overrides == [f"{key}={t}" for t in split_values(text.split("=", 1)[1])]


@pytest.mark.parametrize(
    "text", ["material.beta", "material.beta=", "material.beta=1,,2", "beta=1,2", "x.y=1,1"]
)
def test_parse_axis_rejects(text):
    with pytest.raises(SceneError):
        parse_axis(text)


def test_plan_is_the_cartesian_product_and_validates_each_scene(tmp_path):
    axes = [parse_axis("growth.gamma_g=2.5e-2,2.5e-3,2.5e-4"), parse_axis("material.beta=0.5,1,2")]
    tasks = plan_sweep("default", axes, ["grid.cells_per_thickness=2"], tmp_path)
    assert len(tasks) == 9
    assert len({t.name for t in tasks}) == 9
    assert tasks[1].name == "gamma_g=0.025_beta=1"
    assert tasks[1].values == {"growth.gamma_g": 0.025, "material.beta": 1}
    assert tasks[1].scene["grid"]["cells_per_thickness"] == 2
    assert all(t.error is None for t in tasks)
    assert tasks[5].out_dir == tmp_path / "runs" / "gamma_g=0.0025_beta=2"
    bad = plan_sweep("default", [parse_axis("material.beta=1,-1")], [], tmp_path)
    assert bad[0].error is None
    assert bad[1].error.startswith("SceneError") and "material.beta" in bad[1].error
    with pytest.raises(ValueError, match="twice"):
        plan_sweep("default", [parse_axis("material.beta=1"), parse_axis("material.beta=2")])


@pytest.mark.parametrize(
    ("grid", "failing", "error", "smooth"),
    [
        # four runs, the last made to fail at run time (Newton cannot reach 1e-30)
        (
            ["--grid", "solver.newton_tol=1e-8,1e-9,1e-10,1e-30"],
            "newton_tol=1e-30",
            "ConvergenceError",
            None,
        ),
        # a 2 x 2 phase map: one scene invalid (snapshot after tau_end), one smooth run
        (
            ["--grid", "run.tau_end=0.002,1.0", "--grid", "run.snapshots=[],[0.035]"],
            "tau_end=0.002_snapshots=0.035",
            "snapshot outside the run",
            "tau_end=0.002_snapshots=none",
        ),
    ],
)
def test_sweep_on_a_local_cluster(tmp_path, capsys, grid, failing, error, smooth):
    out = tmp_path / "sweep"
    argv = ["default", *grid, *[a for s in TINY for a in ("--set", s)], "--out", str(out)]
    assert _sweep([*argv, "--workers", "2"]) == 1  # one run failed
    rows = read_table(out / TABLE_NAME)
    assert len(rows) == 4
    by_name = {row["run"]: row for row in rows}
    assert by_name[failing]["status"] == "failed"
    assert error in by_name[failing]["error"]
    record = json.loads((out / "runs" / failing / TASK_FILE).read_text())
    assert record["status"] == "failed" and error in record["error"]
    ok = [row for row in rows if row["run"] != failing]
    assert all(row["status"] == "ok" and row["error"] == "" for row in ok)
    for row in ok:
        summary = json.loads((out / row["path"] / "summary.json").read_text())
        assert float(row["tau_final"]) == pytest.approx(summary["tau_final"])
        assert row["reused"] == "False"
        if row["run"] == smooth:
            assert row["tau_onset"] == "" and row["folded"] == "False"
        else:
            assert float(row["tau_onset"]) > 0 and row["folded"] == "True"
            assert float(row["fold_amplitude_over_thickness"]) >= 0.3
    assert (out / WAVELENGTH_PLOT).stat().st_size > 0
    assert (out / PHASE_PLOT).exists() == (len(grid) == 4)

    # a rerun skips the finished runs and tries the failed one again
    stamps = {row["run"]: (out / row["path"] / "summary.json").stat().st_mtime_ns for row in ok}
    capsys.readouterr()
    assert _sweep([*argv, "--workers", "1"]) == 1
    assert "3 already finished" in capsys.readouterr().out
    again = {row["run"]: row for row in read_table(out / TABLE_NAME)}
    for row in ok:
        assert again[row["run"]]["reused"] == "True"
        assert again[row["run"]]["tau_final"] == row["tau_final"]
        assert (out / row["path"] / "summary.json").stat().st_mtime_ns == stamps[row["run"]]
    assert again[failing]["status"] == "failed" and again[failing]["reused"] == "False"


def test_a_changed_scene_is_not_skipped(tmp_path):
    """A finished run folder whose scene.toml differs from the plan's scene runs again."""
    from gridfold.sweep import finished, run_task

    task = plan_sweep(
        "default", [parse_axis("run.tau_end=0.002")], [*TINY, "run.snapshots=[]"], tmp_path
    )[0]
    record = run_task(task.scene_toml, str(task.out_dir))
    assert record["status"] == "ok" and record["summary"]["tau_onset"] is None
    assert finished(task)["tau_final"] == pytest.approx(0.002)
    other = plan_sweep(
        "default",
        [parse_axis("run.tau_end=0.002")],
        [*TINY, "run.snapshots=[]", "material.beta=2"],
        tmp_path,
    )[0]
    assert other.out_dir == task.out_dir
    assert finished(other) is None


def _rows(states):
    rows = []
    for (g, b), state in states.items():
        row = {"growth.gamma_g": g, "material.beta": b, "gamma_g": g, "beta": b}
        row["status"] = "failed" if state == "failed" else "ok"
        row["tau_onset"] = None if state in ("smooth", "failed") else 0.01 * b
        row["wavelength_over_thickness"] = 10.0 * b if state == "folded" else None
        rows.append(row)
    return rows


@pytest.mark.parametrize(
    "states",
    [
        {(2.5e-3, 1): "folded", (2.5e-3, 2): "smooth", (2.5e-4, 1): "failed", (2.5e-4, 2): "one"},
        {
            (2.5e-3, 1): "smooth",
            (2.5e-3, 2): "smooth",
            (2.5e-4, 1): "smooth",
            (2.5e-4, 2): "smooth",
        },
    ],
)
def test_plots(tmp_path, states):
    axes = [parse_axis("growth.gamma_g=2.5e-3,2.5e-4"), parse_axis("material.beta=1,2")]
    rows = _rows(states)
    for path in (
        plot_sweep_wavelengths(rows, tmp_path / "w.png"),
        plot_phase_map(rows, axes, tmp_path / "p.png"),
    ):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="two swept keys"):
        plot_phase_map(rows, axes[:1], tmp_path / "q.png")


def test_sweep_on_a_running_scheduler(tmp_path, capsys):
    """--scheduler ADDRESS: the tasks go to an already running dask.distributed cluster."""
    from dask.distributed import LocalCluster

    with LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=":0",
    ) as cluster:
        out = tmp_path / "sweep"
        argv = ["default", "--grid", "run.tau_end=0.002,0.003", "--set", "run.snapshots=[]"]
        argv += [a for s in TINY for a in ("--set", s)]
        argv += ["--out", str(out), "--scheduler", cluster.scheduler_address, "--workers", "1"]
        assert _sweep(argv) == 0
    assert f"on {cluster.scheduler_address}" in capsys.readouterr().out
    rows = read_table(out / TABLE_NAME)
    assert [row["status"] for row in rows] == ["ok", "ok"]
    assert [float(row["tau_final"]) for row in rows] == pytest.approx([0.002, 0.003])
    assert all(row["folded"] == "False" for row in rows)  # too short to fold: smooth
    assert not (out / PHASE_PLOT).exists()  # one swept key: no phase map
