"""The numbered examples are tests: each is imported and its results are checked; the long
reproduction scripts (scripts/) run with their quick settings (slow)."""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).parents[1]
SCRIPTS = {
    "reproduce_rectangle.py": ["--quick", "--runs", "runs", "--docs", "docs"],
    "reproduce_curved.py": ["--quick", "--runs", "runs", "--docs", "docs"],
    "growth_rate_history.py": ["--cells", "1", "--every", "0.05", "--out", "out"],  # 29 CPU s
}


def load_example(name: str):
    """Import ``examples/<name>.py`` as a module (its results are module values)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_example_is_checked_here():
    examples = sorted(p.stem for p in (ROOT / "examples").glob("ex*.py"))
    tested = sorted(n[len("test_") :] for n in globals() if n.startswith("test_ex"))
    assert examples == tested


def test_ex01_patch_test():
    """A linear field on the boundary gives x = F X and the exact uniform stress inside (to the
    Newton tolerance 1e-12: errors ~1e-13, 1e-9 leaves room for rounding)."""
    ex = load_example("ex01_patch_test")
    assert ex.report.converged and ex.n_interior > 50
    assert ex.position_error < 1e-9
    assert ex.stress_error < 1e-9
    assert abs(ex.exact_stress[0, 1]) > 0.01  # the shear part is tested, not just zeros


def test_ex02_confined_layer():
    """Homogeneous layers: surface height and cortex stress exact to the Newton tolerance."""
    ex = load_example("ex02_confined_layer")
    assert ex.exact_cortex_stress < 0  # the grown cortex is compressed: what folds it
    assert ex.height_error < 1e-10
    assert ex.cortex_stress_error < 1e-8


def test_ex03_cantilever():
    """Second order without volumetric locking, with both Gauss rules: observed order >= 1.7
    at both bulk ratios (1.80-1.90 measured), and the nearly incompressible error within
    15 % of the compressible one at every resolution (ratio 1.03-1.13 measured)."""
    ex = load_example("ex03_cantilever")
    for order in ex.orders.values():
        assert order >= 1.7
    for by_bulk in ex.errors.values():
        ratio = by_bulk[1e4] / by_bulk[10.0]
        assert np.all((ratio > 0.85) & (ratio < 1.15))
        assert np.abs(by_bulk[10.0][-1]) < 0.005


@pytest.mark.slow
def test_ex04_sphere():
    """Second order away from the axis and in rms (as tests/test_sphere.py), errors below 1 %
    at the finest grid."""
    ex = load_example("ex04_sphere")
    for key in ("rms_u", "rms_rr", "rms_tt", "rms_phi"):
        assert ex.orders[key] >= 1.8, key
    for key in ("u_far", "rr_far", "tt_far", "phi_far"):
        assert ex.orders[key] >= 1.6, key
    assert ex.rows[-1]["rms_u"] < 0.01 and ex.rows[-1]["rr_far"] < 0.01


@pytest.mark.slow
def test_ex05_quick_fold(tmp_path):
    """The quick fold stops at one cortex thickness of relief with sulci to measure."""
    ex = load_example("ex05_quick_fold")
    run = ex.main(tmp_path / "run")
    summary = run.summary
    assert run.converged
    assert summary["stop_reason"].startswith("fold amplitude")
    assert summary["fold_amplitude_over_thickness"] >= 1.0
    assert summary["n_folds"] >= 1
    assert 0 < summary["tau_final"] < run.scene.run.tau_end


def test_ex06_slab_stripes(tmp_path):
    """Growth along x folds the slab into stripes normal to x: order parameter near 1, the
    wavevector along x, one cortex thickness of relief (15 CPU s; measured S = 1.00, 0 deg)."""
    ex = load_example("ex06_slab_stripes")
    run = ex.main(tmp_path / "run")
    summary = run.summary
    assert run.converged
    assert summary["stop_reason"].startswith("fold amplitude")
    assert summary["pattern"] == "stripes"
    assert summary["pattern_order_parameter"] > 0.9
    # the direction is that of the wavevector, in [0, pi): x is 0 or pi
    assert min(summary["pattern_direction"], np.pi - summary["pattern_direction"]) < 0.1
    assert (run.path / "surface_height.png").stat().st_size > 0


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_script_runs(name, tmp_path):
    env = {**os.environ, "MPLBACKEND": "agg"}
    command = [sys.executable, str(ROOT / "scripts" / name), *SCRIPTS[name]]
    result = subprocess.run(
        command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=3600
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip()
