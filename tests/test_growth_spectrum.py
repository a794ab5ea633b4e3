"""The growth-rate spectrum of the stress-dependent core (gridfold.analysis.growth_spectrum)."""

import numpy as np
import pytest

from gridfold.analysis.growth_spectrum import (
    GrowthJacobian,
    equilibrium_at,
    growth_spectrum,
    modal_growth_rates,
)
from gridfold.grids import rectangle_grid
from gridfold.growth import GrowthLaw, GrowthModel, StressDrivenGrowth
from gridfold.mechanics import Material, rectangle_conditions


def rectangle(cells_per_thickness=1, gamma_g=2.5e-3, tau=0.2):
    grid = rectangle_grid(2.0, 1.0, 0.05, cells_per_thickness)
    model = GrowthModel(grid, Material(1.0, 100.0), GrowthLaw(gamma_g))
    return equilibrium_at(StressDrivenGrowth(model, rectangle_conditions()), tau)


def test_jacobian_matches_fully_converged_equilibria(rng):
    # J v from one Newton correction against d(log G rate) between two converged
    # equilibria at g* +- eps v
    tau = 0.2
    pde = rectangle(tau=tau)
    jac = GrowthJacobian(pde, tau)
    v = rng.normal(size=jac.n)
    jv = jac.matvec(v)
    base = np.log(np.column_stack([pde.op.growth_r, pde.op.growth_t]))
    eps = 1e-5
    rates = []
    for sign in (1, -1):
        pde.u = jac.u.copy()
        growth = np.exp(base + sign * eps * jac.full(v))
        pde.equilibrate(growth[:, 0], growth[:, 1])
        rates.append(pde.log_growth_rate(growth[:, 0], growth[:, 1], tau, False)[jac.growing])
    reference = (rates[0] - rates[1]).reshape(-1) / (2 * eps)
    # both are central differences, O(eps^2) apart; Newton's 1e-9 tolerance / eps sets
    # the floor
    assert np.linalg.norm(jv - reference) < 1e-4 * np.linalg.norm(reference)
    # linear in v
    assert np.allclose(jac.matvec(3 * v), 3 * jv, rtol=1e-6, atol=1e-6 * np.abs(jv).max())


SCENE = """
[geometry]
kind = "rectangle"
length = 0.6
core_depth = 0.3
cortex_thickness = 0.05
[grid]
cells_per_thickness = 1
[material]
beta = 1.0
[growth]
gamma_g = 2.5e-3
core = "{core}"
[run]
tau_end = 0.3
"""


@pytest.mark.parametrize("core", ["stress", "elastic"])
def test_stability_command_writes_table_and_plot(tmp_path, core):
    import json

    from gridfold.cli import main

    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.format(core=core))
    out = tmp_path / "out"
    assert main(["stability", str(scene), "--tau", "0.2", "--count", "3", "--out", str(out)]) == 0
    rows = json.loads((out / "stability.json").read_text())["rows"]
    assert (out / "stability.png").stat().st_size > 0
    kind = "growth_rate" if core == "stress" else "tangent_eigenvalue"
    assert all(r["kind"] == kind and r["tau"] == 0.2 for r in rows)
    values = [r["value"] for r in rows]
    if core == "stress":
        # the rectangle: one row per Fourier mode n = 1 .. L/(2h) = 6, wavelength 2L/n
        assert [r["rank"] for r in rows] == list(range(6))
        assert [r["wavelength"] for r in rows] == pytest.approx([1.2 / n for n in range(1, 7)])
    else:
        assert [r["rank"] for r in rows] == [0, 1, 2]
        assert values == sorted(values)  # eigenvalues nearest zero, ascending


@pytest.mark.slow
def test_modal_rates_are_the_leading_eigenvalues_of_the_whole_jacobian():
    # the dense spectrum of J on the whole grid against the mode-by-mode reduction
    tau = 0.2
    pde = rectangle(tau=tau)
    modes = growth_spectrum(pde, tau, count=4, method="dense")
    length = 2.0
    numbers = [round(2 * length / m.wavelength) for m in modes]
    for m, n in zip(modes, numbers, strict=True):
        assert m.rate > 0 and m.imaginary == 0
        # Fourier modes of the mirror-plane sides: wavelength 2L/n to the fit's accuracy
        assert m.wavelength == pytest.approx(2 * length / n, rel=1e-4)
    modal = modal_growth_rates(pde, tau, numbers)
    for m, r in zip(modes, modal, strict=True):
        assert r.leak < 1e-6
        assert r.rate == pytest.approx(m.rate, rel=1e-6)
    # pde left as it was: the spectrum restores the growth
    assert np.allclose(pde.op.growth_t[pde.model.cortex], 1 + tau)


@pytest.mark.slow
@pytest.mark.parametrize("tau", [0.1, 0.2])
def test_modal_rates_against_the_exact_linearized_rectangle(tau):
    # the same physics solved mode by mode on the continuum (gridfold.linearized.exact);
    # at 4 cells across the cortex the rates of the leading modes are 1-4.5 % low,
    # converging at first order from below (3, 4, 6, 8 cells: n = 8 at tau = 0.2 is
    # 2.5, 1.6, 1.0, 0.7 % low)
    from gridfold.linearized import exact
    from gridfold.linearized.model import LinearizedProblem

    pde = rectangle(cells_per_thickness=4, tau=tau)
    problem = LinearizedProblem(2.5e-3, 1.0, 0.05, 2.0, 1.0, 100.0)
    for r in modal_growth_rates(pde, tau, [4, 8]):
        reference = exact.growth_rate(problem, r.wavenumber, tau)
        assert r.leak < 1e-6
        assert r.rate == pytest.approx(reference, rel=0.05)
        assert r.rate < reference  # from below, as the convergence study shows
