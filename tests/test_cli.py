"""The gridfold command: run, resume, scenes, show, theory, and its errors."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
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

SHORT = ["--set", "run.tau_end=0.01", "--set", "run.snapshots=[]"]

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


# ``gridfold run`` in a fresh process, saying how many figure workers it forked
_COUNTING_RUN = """
import sys
import gridfold.cli
from gridfold.runs import scene_run

class Counted(scene_run.FigureWorkers):
    def __init__(self, n, context=None):
        super().__init__(n, context)
        print("figure workers:", self.n_workers, file=sys.stderr)

scene_run.FigureWorkers = Counted
sys.exit(gridfold.cli.main(sys.argv[1:]))
"""


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="forks two workers")
def test_figures_drawn_by_workers_are_those_drawn_in_the_run(tmp_path):
    """``gridfold run`` (a fresh process: its figures drawn by two forked workers) and the
    same run with ``GRIDFOLD_FIGURE_WORKERS=0`` (drawn in its process) write the same
    figures."""
    argv = [*TINY, *SHORT, "--set", "output.figures=true", "--set", "run.snapshots=[0.005]"]
    figures = {}
    for workers in ("2", "0"):
        out = tmp_path / f"workers{workers}"
        env = {**ENV, "GRIDFOLD_FIGURE_WORKERS": workers}
        command = [sys.executable, "-c", _COUNTING_RUN, "run", "--out", str(out), *argv]
        done = subprocess.run(command, env=env, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        assert f"figure workers: {workers}" in done.stderr
        figures[workers] = {p.name: p.read_bytes() for p in sorted(out.glob("*.png"))}
    names = ["panels.png", "panels_tau0.005.png", "surface_profiles.png"]
    assert sorted(figures["2"]) == names
    assert figures["2"] == figures["0"]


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


def _gridfold(*argv: str) -> list[str]:
    return [sys.executable, "-m", "gridfold.cli", *argv]


ENV = {**os.environ, "PYTHONUNBUFFERED": "1"}


def _stamp(folder) -> dict:
    """Bytes and modification time of every file in a run folder."""
    return {
        p.name: (p.read_bytes(), p.stat().st_mtime_ns)
        for p in sorted(folder.iterdir())
        if p.is_file()
    }


def _wait_for_step(out, deadline_s=120):
    """Wait until the run in ``out`` has checkpointed a state after tau = 0."""
    from gridfold.io.checkpoint import Checkpoint

    deadline = time.time() + deadline_s
    while time.time() < deadline:
        try:
            if Checkpoint.load(out).tau > 0:
                return
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.02)
    raise AssertionError(f"no checkpoint after tau = 0 in {out}")


def _default_sigint():
    """In the child: SIGINT as at a terminal. A shell without job control starts background
    jobs with SIGINT ignored, and Python then installs no KeyboardInterrupt handler (seen
    when CI ran in the background: the run did not stop)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize(
    ("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"]
)
def test_ctrl_c_and_sigterm_leave_a_resumable_run(tmp_path, signum, code):
    out = tmp_path / "run"
    steps = ["--set", "run.checkpoint_every=1", "--set", "solver.tolerance=1e-4"]  # many steps
    cmd = _gridfold("run", "--out", str(out), *TINY, *steps)
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
        preexec_fn=_default_sigint,
    )
    _wait_for_step(out)
    proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == code, stdout + stderr
    assert "Traceback" not in stderr
    name = signal.Signals(signum).name
    assert f"interrupted by {name}" in stdout and f"gridfold run --resume {out}" in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] and summary["interrupted_by"] == name
    assert not (out / ".gridfold.lock").exists()
    resumed = subprocess.run(
        _gridfold("run", "--resume", str(out), "--no-progress"), capture_output=True, text=True
    )
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] and summary["fold_amplitude_over_thickness"] >= 1.0
    assert not summary["interrupted"] and summary["interrupted_by"] is None


def test_a_run_killed_before_its_first_checkpoint_resumes_from_the_start(tmp_path, capsys):
    from gridfold.scene import load_scene

    out = tmp_path / "run"
    out.mkdir()
    scene = load_scene("default", [a for a in TINY if "=" in a])
    (out / "scene.toml").write_text(scene.to_toml())  # all a kill during start-up leaves
    assert main(["run", "--resume", str(out), "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] and summary["n_steps"] > 0


@pytest.mark.parametrize(("error", "code"), [("KeyboardInterrupt", 130), ("Terminated", 143)])
def test_an_interrupt_while_the_scene_loads_is_one_line(capsys, monkeypatch, error, code):
    from gridfold.cli import run as run_module
    from gridfold.simulation import interrupts

    def interrupted(*args, **kwargs):
        raise getattr(interrupts, error, KeyboardInterrupt)()

    monkeypatch.setattr(run_module, "load_scene", interrupted)
    assert main(["run", "--no-progress"]) == code
    err = capsys.readouterr().err.strip()
    assert err.startswith("interrupted by SIG") and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    ("settings", "stop"),
    [
        ([*SHORT, "--set", "run.stop_fold_amplitude=null"], "tau_end"),
        ([], "stop_fold_amplitude"),
    ],
)
def test_resume_of_a_finished_run_takes_no_step(tmp_path, capsys, settings, stop):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), *TINY, *settings]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["stop_reason"] == "tau_end") == (stop == "tau_end")
    before = _stamp(out)
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "the run finished" in printed and "nothing to resume" in printed
    assert _stamp(out) == before  # no step, no snapshot, summary.json not rewritten


@pytest.mark.parametrize("flag", ["--max-wall-time", "--max-cpu-time"])
def test_a_run_its_time_budget_stopped_resumes_to_its_end(tmp_path, capsys, flag):
    out, whole = tmp_path / "run", tmp_path / "whole"
    assert main(["run", "--out", str(whole), *TINY]) == 0
    assert main(["run", "--out", str(out), *TINY, flag, "1e-9"]) == 0  # the first step ends it
    stopped = json.loads((out / "summary.json").read_text())
    assert stopped["stopped_by_budget"] and "time limit" in stopped["stop_reason"]
    reference = json.loads((whole / "summary.json").read_text())
    assert stopped["tau_final"] < reference["tau_final"]
    assert main(["run", "--resume", str(out), "--no-progress"]) == 0
    resumed = json.loads((out / "summary.json").read_text())
    assert not resumed["stopped_by_budget"]
    assert resumed["stop_reason"] == reference["stop_reason"]
    assert resumed["tau_final"] == pytest.approx(reference["tau_final"], rel=1e-9)
    with pytest.raises(SystemExit) as refused:  # argparse: usage error
        main(["run", "--out", str(tmp_path / "bad"), *TINY, flag, "-1"])
    assert refused.value.code == 2
    assert "expected a positive number of seconds" in capsys.readouterr().err


def test_resume_of_a_failed_run_says_so_and_takes_no_step(tmp_path, capsys):
    out = tmp_path / "run"
    failing = ["--set", "solver.newton_tol=1e-30", "--set", "solver.snap=off"]
    assert main(["run", "--out", str(out), *TINY, *failing]) == 1
    before = _stamp(out)
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--no-progress"]) == 1
    assert "the run failed at tau" in capsys.readouterr().out
    assert _stamp(out) == before


def test_ctrl_c_while_writing_outputs_is_not_swallowed(tmp_path, capsys, monkeypatch):
    """Ctrl-C in the outputs stops the command (exit 130); the resume writes the outputs
    and takes no step."""
    from gridfold.runs import scene_run

    out = tmp_path / "run"
    argv = ["run", "--out", str(out), *TINY, "--set", "output.paraview=true"]

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    with monkeypatch.context() as patch:
        patch.setattr(scene_run, "write_outputs", interrupted)
        assert main(argv) == 130
    assert "interrupted by SIGINT" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] and not summary["interrupted"]
    assert summary["outputs_complete"] is False and not (out / "fields.pvd").exists()
    history = (out / "history.json").stat().st_mtime_ns
    assert main(["run", "--resume", str(out), "--no-progress"]) == 0
    assert "wrote its missing outputs fields.pvd" in capsys.readouterr().out
    assert json.loads((out / "summary.json").read_text())["outputs_complete"] is True
    assert (out / "history.json").stat().st_mtime_ns == history  # no step taken


def test_a_new_run_into_a_folder_holding_a_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), *TINY, *SHORT]) == 0
    (out / "panels_tau0.5.png").write_bytes(b"an earlier run's panel")
    (out / "paraview").mkdir()
    (out / "paraview" / "step_0009.vtu").write_text("stale")
    before = _stamp(out)
    capsys.readouterr()
    assert main(["run", "--out", str(out), *TINY]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(out) in err and "--overwrite" in err
    assert _stamp(out) == before  # refused: nothing touched
    assert main(["run", "--out", str(out), *TINY, "--overwrite"]) == 0
    assert not (out / "panels_tau0.5.png").exists() and not (out / "paraview").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop_reason"] != "tau_end"  # the new run's, not the earlier one's


@pytest.mark.parametrize(
    ("edit", "named"),
    [
        (["growth.gamma_g=2.5e-4"], []),
        (["grid.cells_per_thickness=3"], ["grid_shape"]),
    ],
)
def test_resume_after_the_scene_was_edited_is_refused(tmp_path, capsys, edit, named):
    from gridfold.scene import load_scene

    out = tmp_path / "run"
    assert main(["run", "--out", str(out), *TINY, *SHORT]) == 0
    edited = load_scene(out / "scene.toml", edit).to_toml()
    (out / "scene.toml").write_text(edited)
    before = _stamp(out)
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--no-progress"]) == 2
    printed = capsys.readouterr()
    err = printed.err.strip()
    assert len(err.splitlines()) == 1 and f"cannot resume {out}" in err
    assert "the scene differs from the one it started with (scene.toml edited?)" in err
    assert all(f"{key}: checkpoint" in err for key in named), err
    assert printed.out == ""  # refused before the run header
    assert ("grid_shape" in err) == ("grid_shape" in named)
    assert _stamp(out) == before


def _steps(out) -> int:
    """Accepted steps in the checkpoint of ``out`` (0 if there is none yet)."""
    from gridfold.io.checkpoint import Checkpoint

    try:
        return Checkpoint.load(out).counters.get("steps", 0)
    except (OSError, ValueError, KeyError):
        return 0


def _locked_by(out, pid: int) -> bool:
    try:
        return json.loads((out / ".gridfold.lock").read_text())["pid"] == pid
    except (OSError, ValueError, KeyError):
        return False


@pytest.mark.slow  # 65-100 s here: seven processes, each loading gridfold and its kernels
def test_a_run_killed_at_random_moments_resumes_to_the_uninterrupted_run(tmp_path, rng):
    """One run killed five times (SIGTERM or SIGKILL, at seeded random moments), resumed
    each time, then to its end: the same steps and fields as the uninterrupted run (a
    SIGTERM that lands during start-up, before gridfold handles it, exits with -15)."""
    import h5py

    from gridfold.io.atomic import TEMPORARY_PATTERNS

    settings = [*TINY, "--set", "run.checkpoint_every=4", "--set", "run.snapshots=[0.01, 0.02]"]
    whole = subprocess.run(
        _gridfold("run", "--out", str(tmp_path / "whole"), *settings), capture_output=True
    )
    assert whole.returncode == 0, whole.stderr
    out = tmp_path / "killed"
    codes, progress = [], [0]  # exit codes; steps in the checkpoint after each process
    # where each kill lands: one during start-up, four while stepping (at a random moment
    # after the process's first checkpoint, so on a slow machine too)
    moments = rng.permutation(["start-up", "stepping", "stepping", "stepping", "stepping"])
    for k, moment in enumerate(moments):
        cmd = _gridfold("run", "--out", str(out), *settings)
        if k:
            cmd = _gridfold("run", "--resume", str(out), "--no-progress")
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=ENV)
        # a folder to resume (the first process), the folder locked (the others)
        while proc.poll() is None and not (
            (out / "scene.toml").exists() if k == 0 else _locked_by(out, proc.pid)
        ):
            time.sleep(0.01)
        if moment == "start-up":
            time.sleep(rng.uniform(0.0, 0.5))
        else:
            while proc.poll() is None and _steps(out) <= progress[-1]:
                time.sleep(0.01)
            time.sleep(rng.uniform(0.0, 0.2))
        proc.send_signal(signal.SIGKILL if rng.random() < 0.5 else signal.SIGTERM)
        _, stderr = proc.communicate(timeout=120)
        codes.append(proc.returncode)
        assert proc.returncode in (0, 143, -signal.SIGKILL, -signal.SIGTERM), stderr
        assert b"Traceback" not in stderr
        progress.append(_steps(out))
    final = subprocess.run(
        _gridfold("run", "--resume", str(out), "--no-progress"), capture_output=True, text=True
    )
    assert final.returncode == 0, (codes, final.stderr)
    steps = json.loads((out / "history.json").read_text())["counters"]["steps"]
    # killed while stepping: progress in that process, the run not at its end
    stepping = [
        code
        for code, before, after in zip(codes, progress[:-1], progress[1:], strict=True)
        if code in (143, -signal.SIGKILL) and before < after < steps
    ]
    assert len(stepping) >= 2, (codes, progress)
    assert not any(p for pattern in TEMPORARY_PATTERNS for p in out.rglob(pattern))
    assert not (out / ".gridfold.lock").exists()

    def read(folder):
        with h5py.File(folder / "fields.h5") as f:
            history = json.loads((folder / "history.json").read_text())
            return f["times"][:], f["data"][:], f["displacement"][:], history

    t_ref, d_ref, u_ref, h_ref = read(tmp_path / "whole")
    t_res, d_res, u_res, h_res = read(out)
    assert h_res["counters"] == h_ref["counters"], codes  # the same steps
    assert h_res["history"]["newton_iterations"] == h_ref["history"]["newton_iterations"]
    # bit for bit: the checkpoint holds what the stepper carries (log G itself, BDF2's state
    # before the last, the last step for the predictor), and a periodic checkpoint resets
    # what it does not (the kept factorisation, the quadratic predictor); at the Newton
    # tolerance the fields would differ by 3e-9 to 4e-8 (tests/test_simulation.py)
    np.testing.assert_array_equal(t_res, t_ref)
    np.testing.assert_array_equal(d_res, d_ref)
    np.testing.assert_array_equal(u_res, u_ref)
