"""The FiPy linearized model (issue 7): incremental moduli, exact rates, and gridfold."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from gridfold.linearized.exact import growth_rate
from gridfold.linearized.model import LinearizedProblem, solver_rates
from gridfold.linearized.moduli import flat_cortex_state, incremental_moduli

ROOT = Path(__file__).resolve().parents[1]


def test_incremental_moduli_reduce_to_lame_and_carry_prestress():
    """𝒜 of eq 3 is isotropic at F* = I; about the flat grown cortex σ_yy = 0 and the
    shear pair obeys a2112 = a1212 - σ_xx = a2121 - σ_yy (major symmetry)."""
    m = incremental_moduli(1.0, 1.0, 1.0, 100.0)
    lam = 100.0 - 2.0 / 3.0
    assert m.a1111 == pytest.approx(lam + 2, rel=1e-6)
    assert m.a1122 == pytest.approx(lam, rel=1e-6)
    assert m.a1212 == pytest.approx(1.0, rel=1e-6)
    _ly, sxx, m = flat_cortex_state(0.2, 1.0, 100.0)
    assert sxx < 0
    assert m.a2112 == pytest.approx(m.a1212 - sxx, rel=1e-5)
    assert m.a2112 == pytest.approx(m.a2121, rel=1e-5)


def test_exact_rate_positive_and_band_limited():
    """Exact dispersion of the compressed cortex: an unstable band, stable short waves, also
    late (the crude σ0 u_xx prestress term made short waves unstable near τ ≈ 0.28)."""
    problem = LinearizedProblem(2.5e-3)
    assert growth_rate(problem, 8 * np.pi / 2, 0.2) > 0
    assert np.isnan(growth_rate(problem, 60 * np.pi / 2, 0.2))
    assert np.isnan(growth_rate(problem, 80 * np.pi / 2, 0.35))


def test_fipy_rates_match_exact_rates_nearly_incompressible():
    """κ/μ = 100, 8 cortex cells: FiPy's rates within 10 % of the exact ones (no locking;
    the error is first order in the cell size, about 3 % with 16 cells)."""
    problem = LinearizedProblem(2.5e-3, bulk_ratio=100.0)
    rates = solver_rates(problem, 12, 8, 0.2, steps=150, dtau=0.01)
    for n in (4, 8, 12):
        exact = growth_rate(problem, n * np.pi / problem.length, 0.2)
        assert rates[n - 1] == pytest.approx(exact, rel=0.10)
        assert rates[n - 1] < exact  # converges from below


def test_cross_validation_quick_agrees_with_gridfold(tmp_path):
    """Γ_G = 2.5e-3 on coarse grids: wavelength within 10 %, onset τ within 15 % (issue 7)."""
    spec = importlib.util.spec_from_file_location(
        "cross_validate_fipy", ROOT / "scripts" / "cross_validate_fipy.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    (row,) = module.main(["--quick", "--out", str(tmp_path)])
    fipy, gf = row["fipy"], row["gridfold"]
    assert fipy["wavelength_h"] == pytest.approx(gf["wavelength_h"], rel=0.10)
    assert fipy["tau_onset"] == pytest.approx(gf["tau_onset"], rel=0.15)
    assert (tmp_path / "table.md").exists()
