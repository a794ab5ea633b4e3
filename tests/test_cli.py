"""The gridfold command: run, resume, scenes, show, theory, and its errors."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from gridfold.cli import main

TINY = [
    "--set",
    "geometry.length=0.8",
    "--set",
    "geometry.core_depth=0.5",
    "--set",
    "grid.cells_per_thickness=2",
    "--set",
    "growth.gamma_g=2.5e-5",
    "--set",
    "output.paraview=false",
    "--set",
    "output.figures=false",
    "--no-progress",
]

SUMMARY_KEYS = {
    "scene",
    "tau_final",
    "tau_onset",
    "wavelength",
    "wavelength_over_thickness",
    "predicted_wavelength_over_thickness",
    "n_folds",
    "gyrification_index",
    "fold_amplitude",
    "converged",
    "n_equilibrium_solves",
    "n_newton_iterations",
    "dofs",
    "wall_time_s",
    "cpu_time_s",
    "gridfold_version",
    "wavelength_spacing",
    "wavelength_fft",
    "wavelength_mean",
    "folds_per_radian",
}


def test_run_writes_summary_and_fields(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), *TINY]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["converged"]
    assert summary["fold_amplitude_over_thickness"] >= 1.0  # default scene stops at 1 h
    assert summary["scene"]["growth"]["gamma_g"] == 2.5e-5
    assert summary["predicted_wavelength_over_thickness"] == pytest.approx(31.84, rel=1e-3)
    for name in ("fields.h5", "history.json", "checkpoint.npz", "scene.toml"):
        assert (out / name).exists(), name
    assert str(out) in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "--set", "growth.gama_g=1"], "gamma_g"),
        (["run", "--set", "growth.gamma_g=-1"], "growth.gamma_g"),
        (["run", "nosuchscene"], "nosuchscene"),
        (["run", "--set", "geometry.kind=torus"], "geometry.kind"),
        (["show", "fig99"], "fig99"),
        (["theory", "--gamma-g", "-1"], "gamma_g"),
    ],
)
def test_bad_input_is_a_clear_error(argv, message, capsys, tmp_path):
    assert main([*argv, "--out", str(tmp_path / "x")] if argv[0] == "run" else argv) == 2
    err = capsys.readouterr().err
    assert "gridfold: error" in err and message in err


def test_scenes_show_and_theory(capsys):
    assert main(["scenes"]) == 0
    listing = capsys.readouterr().out
    assert "default" in listing and "fig2_row1" in listing and "fig11_row2" in listing
    assert main(["show", "fig2_row3"]) == 0
    assert "gamma_g = 2.5e-4" in capsys.readouterr().out.replace("0.00025", "2.5e-4")
    assert main(["theory", "--beta", "1", "--gamma-g", "2.5e-3", "--json"]) == 0
    prediction = json.loads(capsys.readouterr().out)
    assert prediction["wavelength_over_thickness"] == pytest.approx(12.7724, rel=1e-4)


def test_ctrl_c_leaves_a_resumable_run(tmp_path):
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "gridfold.cli",
        "run",
        "--out",
        str(out),
        *TINY,
        "--set",
        "run.checkpoint_every=1",
        "--set",
        "solver.tolerance=1e-4",
    ]
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    deadline = time.time() + 120
    while not (out / "checkpoint.npz").exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    stdout, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, stdout
    assert "gridfold run --resume" in stdout
    resumed = subprocess.run(
        [sys.executable, "-m", "gridfold.cli", "run", "--resume", str(out), "--no-progress"],
        capture_output=True,
        text=True,
    )
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] and summary["fold_amplitude_over_thickness"] >= 1.0
