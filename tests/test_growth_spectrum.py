"""The growth-rate spectrum of the stress-dependent core (gridfold.analysis.growth_spectrum)."""

import numpy as np
import pytest
from helpers import banded_rectangle_setup

from gridfold.analysis.growth_spectrum import (
    GrowthJacobian,
    equilibrium_at,
    growth_spectrum,
    modal_growth_rates,
)
from gridfold.grids import rectangle_grid
from gridfold.growth import GrowthLaw, GrowthModel, StressDrivenGrowth
from gridfold.io.checkpoint import Checkpoint
from gridfold.io.fields import RunFields
from gridfold.mechanics import Material, rectangle_conditions
from gridfold.simulation import GrowthSetup, RunSettings, run_growth
from gridfold.simulation.monitors import History, OnsetSpectrum, Stability
from gridfold.simulation.resume import restore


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


def onset_run(tmp_path, onset_spectrum):
    """A small rectangle seeded by the band imperfection, stopped at the onset (0.1 h)."""

    setup = banded_rectangle_setup(0.6, 0.3)
    settings = RunSettings(
        1.0,
        stop_fold_amplitude=0.1,
        onset_spectrum=onset_spectrum,
        progress=False,
        parallel=False,
    )
    return setup, run_growth(setup, settings, tmp_path)


def test_a_run_keeps_the_fastest_growing_wavelength_at_onset(tmp_path):
    # run.onset_spectrum: the spectrum at the first accepted state past 0.1 h, against a
    # direct modal_growth_rates call at that state (rebuilt from fields.h5, which holds it:
    # the run stops there)

    setup, result = onset_run(tmp_path / "on", True)
    onset = result.onset_spectrum
    assert result.stop_reason.startswith("fold amplitude")
    assert onset["onset_spectrum_tau"] == result.tau_final >= result.tau_onset > 0
    stored = RunFields.read(tmp_path / "on")
    k = stored.index(result.tau_final)
    assert stored.times[k] == result.tau_final
    model = GrowthModel(setup.grid, setup.material, setup.law, setup.effects)
    pde = StressDrivenGrowth(model, setup.conditions)
    pde.u = pde.op.free_vector(stored.positions(k))
    pde.equilibrate(stored.field(k, "G_r"), stored.field(k, "G_t"))
    direct = modal_growth_rates(pde, result.tau_final, range(1, 7))  # n up to L/(2h)
    rows = onset["rows"]
    assert rows["tau"] == [result.tau_final] * 6
    assert rows["wavelength"] == pytest.approx([1.2 / r.n for r in direct], rel=1e-12)
    # the same state to Newton's tolerance: rates to far better than their grid error
    assert rows["rate"] == pytest.approx([r.rate for r in direct], rel=1e-5)
    fastest = max(direct, key=lambda r: r.rate)
    assert onset["onset_fastest_growing_wavelength"] == pytest.approx(1.2 / fastest.n)
    assert onset["onset_fastest_growing_rate"] == pytest.approx(fastest.rate, rel=1e-5)
    # the folded state couples the Fourier modes a little; the leak says how much
    assert rows["leak"] == pytest.approx([r.leak for r in direct], rel=1e-3)
    assert onset["onset_spectrum_leak"] == max(rows["leak"]) > 1e-3
    # kept by the checkpoint: a resumed run does not lose it (nor compute it again)
    checkpoint = Checkpoint.load(tmp_path / "on")
    history, restored = History(0.05), OnsetSpectrum(True, None, 0.1, 0.05)
    restore(checkpoint, pde, pde.initial_state(), history, Stability(0), restored)
    assert restored.rows == rows
    assert not any(key.startswith("onset") for key in history.rows)
    # off by default: nothing computed, the run the same step for step
    _, plain = onset_run(tmp_path / "off", False)
    assert plain.onset_spectrum == {
        **dict.fromkeys(OnsetSpectrum.SUMMARY_KEYS),
        "rows": {key: [] for key in OnsetSpectrum.KEYS},
    }
    assert plain.history["tau"] == result.history["tau"]
    assert plain.history["fold_amplitude"] == result.history["fold_amplitude"]


def test_onset_spectrum_without_a_growing_core_is_refused_before_the_run(tmp_path):
    grid = rectangle_grid(0.6, 0.3, 0.05, 1)
    setup = GrowthSetup(
        grid, Material(), GrowthLaw(1.0, core="elastic"), [], rectangle_conditions(), 0.05
    )
    settings = RunSettings(0.1, onset_spectrum=True, progress=False)
    with pytest.raises(ValueError, match=r"onset_spectrum.*core = 'elastic'"):
        run_growth(setup, settings, tmp_path)
    with pytest.raises(ValueError, match="onset_spectrum needs a stepper"):
        RunSettings(0.1, onset_spectrum=True, stepper="runge-kutta")
