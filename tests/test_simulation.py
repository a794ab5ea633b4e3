"""Runs: outputs, stop conditions, checkpoints; a killed run resumes to the same result."""

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pde
import pytest

from gridfold.grids import rectangle_grid
from gridfold.growth import BandImperfection, GrowthLaw
from gridfold.io.checkpoint import Checkpoint
from gridfold.mechanics import HyperelasticOperator, Material, rectangle_conditions
from gridfold.simulation import GrowthSetup, RunSettings, run_growth

SCRIPT = """
import sys
from gridfold.grids import rectangle_grid
from gridfold.growth import BandImperfection, GrowthLaw
from gridfold.mechanics import Material, rectangle_conditions
from gridfold.simulation import GrowthSetup, RunSettings, run_growth

def setup():
    grid = rectangle_grid(length=0.8, core_depth=0.5, cortex_thickness=0.05,
                          cells_per_thickness=2)
    return GrowthSetup(grid, Material(1.0, 100.0), GrowthLaw(2.5e-4), [BandImperfection()],
                       rectangle_conditions(), 0.05)

SETTINGS = dict(tau_end=0.04, snapshots=(0.005, 0.01, 0.02, 0.03), checkpoint_every=1,
                progress=False, tolerance=3e-4)

if __name__ == "__main__":
    run_growth(setup(), RunSettings(**SETTINGS), sys.argv[1], resume=sys.argv[2] == "resume")
"""


def _load_script(tmp_path):
    path = tmp_path / "job.py"
    path.write_text(SCRIPT)
    namespace = {}
    exec(compile(SCRIPT, str(path), "exec"), namespace)  # setup() and SETTINGS for the test
    return path, namespace


def _fields(folder):
    with h5py.File(folder / "fields.h5") as f:
        return f["times"][:], f["data"][:], f["displacement"][:]


def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path):
    script, ns = _load_script(tmp_path)
    reference = run_growth(ns["setup"](), RunSettings(**ns["SETTINGS"]), tmp_path / "whole")
    assert reference.converged

    killed = tmp_path / "killed"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, str(script), str(killed), "fresh"], env=env)
    deadline = time.time() + 120
    while time.time() < deadline:  # kill it mid-run, once a few checkpoints exist
        if (killed / "checkpoint.npz").exists() and (killed / "fields.h5").exists():
            tau = Checkpoint.load(killed).tau
            if tau > 0.012:
                break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    # what a killed run leaves is readable
    checkpoint = Checkpoint.load(killed)
    assert 0 < checkpoint.tau < 0.04
    times, _, _ = _fields(killed)
    assert len(times) >= 1
    assert len(pde.FileStorage(str(killed / "fields.h5"), write_mode="readonly")) == len(times)

    resumed = subprocess.run([sys.executable, str(script), str(killed), "resume"], env=env)
    assert resumed.returncode == 0
    summary = json.loads((killed / "history.json").read_text())
    assert summary["converged"] and summary["tau_final"] == pytest.approx(0.04)

    t_ref, d_ref, u_ref = _fields(tmp_path / "whole")
    t_res, d_res, u_res = _fields(killed)
    np.testing.assert_allclose(t_res, t_ref)
    # same steps after the resume: equal to the Newton tolerance (1e-9 relative)
    np.testing.assert_allclose(d_res, d_ref, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(u_res, u_ref, rtol=1e-7, atol=1e-10)
    assert summary["counters"]["steps"] == reference.counters["steps"]


def test_resume_refuses_other_settings(tmp_path):
    _, ns = _load_script(tmp_path)
    run_growth(ns["setup"](), RunSettings(**{**ns["SETTINGS"], "tau_end": 0.006}), tmp_path / "a")
    with pytest.raises(ValueError, match="cannot resume"):
        run_growth(
            ns["setup"](),
            RunSettings(**{**ns["SETTINGS"], "tau_end": 0.006, "tolerance": 1e-2}),
            tmp_path / "a",
            resume=True,
        )


def test_resume_without_checkpoint_is_a_clear_error(tmp_path):
    _, ns = _load_script(tmp_path)
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        run_growth(ns["setup"](), RunSettings(**ns["SETTINGS"]), tmp_path / "none", resume=True)


@pytest.mark.parametrize("fail_at_solve", [4, 7])
def test_a_run_that_fails_midway_stores_its_last_converged_state(
    tmp_path, monkeypatch, fail_at_solve
):
    """Newton stops converging after some accepted steps (as at a snap): fields.h5 ends with
    the last converged state at tau_final, the same as the checkpoint, so figures and the
    summary show where the run stopped."""
    from gridfold.mechanics.newton import ConvergenceError, NewtonReport, NewtonSolver

    solve, calls = NewtonSolver.solve, {"n": 0}

    def failing(self, problem, u0):
        calls["n"] += 1
        if calls["n"] >= fail_at_solve:
            raise ConvergenceError("forced", NewtonReport(reason="forced"))
        return solve(self, problem, u0)

    monkeypatch.setattr(NewtonSolver, "solve", failing)
    grid = rectangle_grid(length=0.4, core_depth=0.3, cortex_thickness=0.05, cells_per_thickness=1)
    setup = GrowthSetup(
        grid, Material(1.0, 100.0), GrowthLaw(2.5e-3), [], rectangle_conditions(), 0.05
    )
    settings = RunSettings(0.5, progress=False, dt_initial=0.01, dt_min=1e-3, snap="off")
    result = run_growth(setup, settings, tmp_path / "fail")
    assert not result.converged and "dt_min" in result.stop_reason
    assert 0 < result.tau_final < 0.5
    with h5py.File(tmp_path / "fail" / "fields.h5") as f:
        assert f["times"][-1] == pytest.approx(result.tau_final, rel=1e-12)
        stored = f["displacement"][-1]
        growth = np.asarray(f["data"][-1]).reshape(5, grid.n_cells)[:2]
    checkpoint = Checkpoint.load(tmp_path / "fail")
    np.testing.assert_allclose(growth, np.exp(checkpoint.log_growth).T, rtol=1e-12)
    assert checkpoint.tau == pytest.approx(result.tau_final, rel=1e-12)
    np.testing.assert_allclose(stored, result.positions - grid.node_positions, atol=1e-14)


def test_failed_run_is_reported_and_keeps_the_last_good_state(tmp_path):
    """A Newton solver that cannot converge: the run ends with converged = False, a reason,
    and the checkpoint of the last accepted step (here the initial state)."""
    grid = rectangle_grid(length=0.4, core_depth=0.3, cortex_thickness=0.05, cells_per_thickness=1)
    setup = GrowthSetup(
        grid,
        Material(1.0, 100.0),
        GrowthLaw(2.5e-3),
        [BandImperfection()],
        rectangle_conditions(),
        0.05,
    )
    settings = RunSettings(0.05, progress=False, newton_tol=1e-30, dt_initial=0.01, snap="off")
    result = run_growth(setup, settings, tmp_path / "fail")
    assert not result.converged
    assert "dt_min" in result.stop_reason or "Newton" in result.stop_reason
    summary = json.loads((tmp_path / "fail" / "history.json").read_text())
    assert summary["converged"] is False


@pytest.mark.parametrize("stepper", ["implicit-growth", "runge-kutta"])
def test_every_stored_state_is_an_equilibrium_of_its_growth(tmp_path, stepper):
    """The states in fields.h5 (snapshots, tau = 0 and the last) are equilibria of the growth
    stored with them, for each stepper: py-pde's explicit steppers leave the mechanics at
    their last stage, which the stored state must not take (it did: runge-kutta stored a
    residual of 4.9e-3 against a tolerance of 6.6e-10 here, and a fold amplitude 10 % off
    at solver.tolerance = 1e-7)."""
    grid = rectangle_grid(length=0.8, core_depth=0.5, cortex_thickness=0.05, cells_per_thickness=2)
    material = Material(1.0, 100.0)
    setup = GrowthSetup(
        grid, material, GrowthLaw(2.5e-3), [BandImperfection()], rectangle_conditions(), 0.05
    )
    settings = RunSettings(0.002, progress=False, stepper=stepper, snapshots=(0.0, 0.0005, 0.001))
    result = run_growth(setup, settings, tmp_path)
    assert result.converged
    op = HyperelasticOperator(grid, material, rectangle_conditions())
    with h5py.File(tmp_path / "fields.h5") as f:
        times = f["times"][:]
        assert times.tolist() == pytest.approx([0.0, 0.0005, 0.001, 0.002], abs=1e-12)
        for k in range(len(times)):
            data = np.asarray(f["data"][k]).reshape(5, grid.n_cells)
            op.set_growth(data[0], data[1])
            u = op.free_vector(grid.node_positions + f["displacement"][k])
            norm = np.linalg.norm(op.residual(u))
            assert norm <= settings.newton_tol * op.force_scale, (stepper, times[k])
        # the summary's state (result.positions) is the stored last one
        last = grid.node_positions + f["displacement"][-1]
        assert np.allclose(last, result.positions, rtol=0, atol=1e-13)
