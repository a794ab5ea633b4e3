"""``gridfold run`` on bad input and failing runs: one clear line, exit 2 (bad input) or 1
(failed run), never a traceback; and every stepper of the schema runs at its defaults."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gridfold.cli import main
from gridfold.mechanics import DofMap, LinearSolver
from gridfold.scene import load_scene, preset_text
from gridfold.scene.build import build_setup
from gridfold.scene.schema import STEPPERS

TINY = [
    "--set",
    "geometry.length=0.8",
    "--set",
    "geometry.core_depth=0.5",
    "--set",
    "grid.cells_per_thickness=2",
    "--set",
    "output.paraview=false",
    "--set",
    "output.figures=false",
    "--set",
    "run.snapshots=[]",
    "--set",
    "run.tau_end=0.002",
    "--no-progress",
]


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gridfold: error: "), err
    assert "Traceback" not in err
    return lines[0]


def _bad_scene_file(tmp_path, kind) -> Path:
    if kind == "binary":
        path = tmp_path / "binary.toml"
        path.write_bytes(bytes(range(128, 256)) * 4)
    elif kind == "latin-1":
        path = tmp_path / "latin.toml"
        path.write_bytes('[meta]\ndescription = "café"\n'.encode("latin-1"))
    elif kind == "directory":
        path = tmp_path / "folder.toml"
        path.mkdir()
    else:  # a directory without the .toml ending, named with a path separator
        path = tmp_path / "plain"
        path.mkdir()
    return path


@pytest.mark.parametrize(
    ("kind", "cause"),
    [
        ("binary", "is not UTF-8 text"),
        ("latin-1", "is not UTF-8 text"),
        ("directory", "is a directory"),
        ("plain directory", "is a directory"),
    ],
)
def test_scene_file_that_is_not_utf8_text(tmp_path, capsys, kind, cause):
    path = _bad_scene_file(tmp_path, kind)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), *TINY]) == 2
    line = _one_error_line(capsys)
    assert cause in line and str(path) in line
    assert not (tmp_path / "out").exists()


def test_scene_file_with_a_byte_order_mark_loads(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + preset_text("default").encode("utf-8"))
    assert load_scene(path) == load_scene("default")


def _bad_out(tmp_path, kind) -> tuple[Path, str]:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    if kind == "file":
        return blocker, "is a file, not a folder"
    if kind == "under a file":
        return blocker / "run", "is under the file"
    return Path("/proc/gridfold-cannot-write-here/run"), "cannot write in"


@pytest.mark.parametrize("kind", ["file", "under a file", "not writable"])
def test_output_folder_that_cannot_be_written(tmp_path, capsys, kind):
    out, cause = _bad_out(tmp_path, kind)
    if kind == "not writable" and not Path("/proc/self").exists():
        pytest.skip("needs /proc, a file system nobody (not even root) can create files in")
    assert main(["run", "--out", str(out), *TINY]) == 2
    line = _one_error_line(capsys)
    assert cause in line and "--out" in line


@pytest.mark.parametrize(
    "overrides",
    [
        ["grid.cells_per_thickness=400"],  # 45 million unknowns: hours, and > 300 GB
        ["grid.cells_per_thickness=100000"],
        ["geometry.cortex_thickness=1e-9"],  # hung in the grid construction before
        ["grid.aspect_ratio=1e-6"],
        ["grid.grading=1.0", "grid.cells_per_thickness=60"],
    ],
)
def test_grid_too_large_is_refused_before_anything_is_built(tmp_path, capsys, overrides):
    out = tmp_path / "out"
    argv = ["run", "--out", str(out), "--set", "run.snapshots=[]", "--no-progress"]
    argv += [item for o in overrides for item in ("--set", o)]
    start = time.perf_counter()
    assert main(argv) == 2
    assert time.perf_counter() - start < 2.0
    line = _one_error_line(capsys)
    assert "the grid is too large for this machine" in line and "available" in line
    assert not out.exists()


def test_the_header_gives_the_grid_and_the_memory_estimate(tmp_path, capsys):
    assert main(["run", "--out", str(tmp_path / "out"), *TINY]) == 0
    header = capsys.readouterr().out.splitlines()[1]
    overrides = [TINY[i + 1] for i, a in enumerate(TINY) if a == "--set"]
    setup, _ = build_setup(load_scene("default", overrides))
    unknowns = DofMap.from_conditions(setup.grid, setup.conditions).n_free
    cells = f"{setup.grid.shape[0]} x {setup.grid.shape[1]} cells, {unknowns} unknowns"
    assert header.startswith(f"  {cells}, estimated peak memory ")
    assert header.endswith(" available")


def test_header_says_which_value_won_over_a_preset(tmp_path, capsys):
    argv = ["run", "fig2_row2", "--out", str(tmp_path / "out"), *TINY]
    argv += ["--set", "grid.cells_per_thickness=null", "--set", "grid.preset=quick"]
    assert main(argv) == 0  # null: the preset applies, nothing to say
    assert "note:" not in capsys.readouterr().out
    argv = ["run", "fig2_row2", "--out", str(tmp_path / "out2"), *TINY[:4], *TINY[6:]]
    argv += ["--set", "grid.preset=quick"]  # fig2_row2 pins cells_per_thickness = 6
    assert main(argv) == 0
    notes = [ln for ln in capsys.readouterr().out.splitlines() if "note:" in ln]
    assert len(notes) == 1 and "grid.cells_per_thickness = 6" in notes[0]
    assert 'grid.preset = "quick"' in notes[0]


@pytest.mark.skipif(LinearSolver.installed("pardiso"), reason="pypardiso is installed here")
def test_optional_linear_solver_not_installed(tmp_path, capsys):
    argv = ["run", "--out", str(tmp_path / "out"), *TINY, "--set", "solver.linear_solver=pardiso"]
    assert main(argv) == 2
    line = _one_error_line(capsys)
    assert "solver.linear_solver" in line and "gridfold[pardiso]" in line and "superlu" in line


def test_run_failing_on_its_first_step_reports_the_real_error(tmp_path, capsys):
    """A band source of -1e9 inverts cells at once: the step fails at tau = 0."""
    out = tmp_path / "out"
    argv = ["run", "--out", str(out), *TINY, "--set", "effects.0.amplitude=-1e9"]
    argv += ["--set", "solver.snap=off", "--set", "solver.dt_min=1e-3"]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "fields.h5" not in err
    assert "GrowthStepError" in err and "inverted cell" in err and "first step" in err
    summary = json.loads((out / "summary.json").read_text())
    assert not summary["converged"] and "inverted cell" in summary["stop_reason"]


def test_no_traceback_from_the_command_itself(tmp_path):
    """The real command line (a subprocess): a binary scene file is one line on stderr."""
    path = _bad_scene_file(tmp_path, "binary")
    proc = subprocess.run(
        [sys.executable, "-m", "gridfold.cli", "run", str(path), "--no-progress"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "not UTF-8 text" in proc.stderr


@pytest.mark.parametrize("stepper", STEPPERS)
def test_every_stepper_of_the_schema_runs_at_its_defaults(tmp_path, capsys, stepper):
    out = tmp_path / "out"
    assert main(["run", "--out", str(out), *TINY, "--set", f"solver.stepper={stepper}"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] and summary["tau_final"] == 0.002
    assert summary["scene"]["solver"]["stepper"] == stepper
    assert summary["n_equilibrium_solves"] > 0


def test_snapshots_at_zero_and_after_the_stop(tmp_path, capsys):
    """tau = 0 is stored at 0; a snapshot after the run stopped (stop_fold_amplitude) is
    reported as not reached and not drawn (no panel of another tau under its name)."""
    from gridfold.io.fields import RunFields

    out = tmp_path / "out"
    argv = ["run", "--out", str(out), *TINY, "--set", "run.tau_end=0.5"]
    argv += ["--set", "run.snapshots=[0.0, 0.001, 0.45]", "--set", "output.figures=true"]
    argv += ["--set", "run.stop_fold_amplitude=0.001"]  # reached within the first steps
    assert main(argv) == 0
    stdout = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["tau_final"] < 0.45
    assert summary["snapshots_not_reached"] == [0.45]
    assert "snapshots not reached" in stdout and "0.45" in stdout
    times = RunFields.read(out).times
    assert times[0] == 0.0 and 0.001 in times.tolist()
    assert (out / "panels_tau0.png").exists() and (out / "panels_tau0.001.png").exists()
    assert not (out / "panels_tau0.45.png").exists()


def test_multi_line_description_round_trips_through_scene_toml(tmp_path, capsys):
    out = tmp_path / "out"
    text = 'first line\nsecond "quoted" line\twith a tab'
    argv = ["run", "--out", str(out), *TINY, "--set", f"meta.description={json.dumps(text)}"]
    assert main(argv) == 0
    assert 'first line second "quoted" line with a tab' in capsys.readouterr().out  # header
    again = load_scene(out / "scene.toml")
    assert again.meta.description == text


@pytest.mark.parametrize(
    ("overrides", "cause"),
    [
        (["grid.aspect_ratio=1e-6"], "too large for this machine"),
        (["solver.linear_solver=pardiso"], "gridfold[pardiso]"),
    ],
)
def test_stability_command_errors_are_one_line(tmp_path, capsys, overrides, cause):
    if "pardiso" in cause and LinearSolver.installed("pardiso"):
        pytest.skip("pypardiso is installed here")
    argv = ["stability", "default", "--tau", "0.01", "--out", str(tmp_path / "s")]
    argv += [item for o in overrides for item in ("--set", o)]
    assert main(argv) == 2
    assert cause in _one_error_line(capsys)


@pytest.mark.parametrize("value", ["two", "-1"])
def test_a_bad_figure_workers_variable_is_one_line(tmp_path, capsys, monkeypatch, value):
    monkeypatch.setenv("GRIDFOLD_FIGURE_WORKERS", value)
    assert main(["run", "--out", str(tmp_path / "run"), *TINY]) == 2
    line = _one_error_line(capsys)
    assert f"GRIDFOLD_FIGURE_WORKERS='{value}'" in line and "whole number" in line
    assert not (tmp_path / "run").exists()
