"""Locating the elastic bifurcation and its critical mode (gridfold.analysis.bifurcation)."""

import numpy as np
import pytest
import scipy.linalg

from gridfold.analysis import bifurcation as bf
from gridfold.grids import rectangle_grid
from gridfold.growth import GrowthLaw, GrowthModel, StressDrivenGrowth
from gridfold.linearized import film_substrate as fs
from gridfold.mechanics import Material, rectangle_conditions


def film_on_substrate(beta, cells_per_thickness, periods, aspect_ratio=1.0, grading=1.1, depth=2.0):
    """A cortex of unit thickness on an elastic core ``depth`` lambda deep, L = periods *
    lambda, lambda the exact critical wavelength (so the side conditions admit it,
    n = 2 periods)."""
    wavelength = fs.wrinkling(beta).wavelength
    grid = rectangle_grid(
        periods * wavelength, depth * wavelength, 1.0, cells_per_thickness, grading, aspect_ratio
    )
    # kappa/mu = 1e4: incompressible as in the theory to O(1e-4); F-bar does not lock
    model = GrowthModel(grid, Material(beta, 1e4), GrowthLaw(1.0, core="elastic"))
    return StressDrivenGrowth(model, rectangle_conditions())


def test_lumped_mass_is_the_area_per_component():
    grid = rectangle_grid(1.0, 0.5, 0.05, 2)
    pde = StressDrivenGrowth(
        GrowthModel(grid, Material(), GrowthLaw(1.0, core="elastic")), rectangle_conditions()
    )
    mass = bf.lumped_mass(pde.op)
    assert mass.shape == (pde.op.n_free,)
    full = np.zeros(grid.n_nodes * 2)
    full[pde.op.dofs.free_mask] = mass
    assert full[0::2].sum() <= 0.55 and np.all(mass > 0)
    # all nodes' masses (free or not) add up to the area in each component
    nodal = np.zeros(grid.n_nodes)
    np.add.at(nodal, grid.connectivity.ravel(), np.repeat(pde.op.geometry.volume / 4, 4))
    assert nodal.sum() == pytest.approx(0.55, rel=1e-12)


@pytest.mark.parametrize("periods", [3.3, 7.71])
def test_fitted_wavelength_is_exact_for_a_sinusoid(periods):
    # a non-integer number of periods: twice the mean zero spacing or the FFT bin are off
    grid = rectangle_grid(2.0, 0.5, 0.05, 1)
    wavelength = 2.0 / periods
    x = grid.node_positions[:, 0]
    mode = np.zeros((grid.n_nodes, 2))
    mode[:, 1] = np.cos(2 * np.pi * x / wavelength + 0.4)
    assert bf.fitted_wavelength(grid, mode) == pytest.approx(wavelength, rel=1e-6)
    assert bf.fitted_wavelength(grid, np.zeros_like(mode)) is None


def test_critical_modes_solve_the_generalized_problem():
    pde = film_on_substrate(10.0, 1, 2.0)
    tau = fs.wrinkling(10.0).growth - 1
    growth_r, growth_t = np.ones(pde.grid.n_cells), np.ones(pde.grid.n_cells)
    pde.model.prescribed_growth(tau, growth_r, growth_t)
    pde.equilibrate(growth_r, growth_t)
    spectrum = bf.spectrum(pde.op, pde.u, 4)
    modes = spectrum.modes
    K = pde.op.tangent(pde.u).toarray()
    M = bf.lumped_mass(pde.op)
    dense = scipy.linalg.eigh(K, np.diag(M), eigvals_only=True)
    nearest = dense[np.argsort(np.abs(dense))[:4]]
    # the coarse grid is past its crossing at the exact tau: the inertia sees it
    assert spectrum.negative == np.count_nonzero(dense < 0) > 0
    assert spectrum.indicator < 0
    values = [m.eigenvalue for m in modes]
    assert values == sorted(values)
    # Lanczos at tol 1e-10 against LAPACK: relative to the spectrum's scale
    assert np.allclose(values, np.sort(nearest), atol=1e-8 * np.abs(dense).max())
    v = modes[0].displacement.reshape(-1)[pde.op.dofs.free_mask]
    residual = np.linalg.norm(K @ v - values[0] * M * v)
    assert residual < 1e-6 * np.abs(dense).max() * np.linalg.norm(v)


@pytest.mark.parametrize("shift", [0.97, 1.03])
def test_spectrum_started_from_nearby_modes_is_the_cold_one(shift):
    # Lanczos started from the modes of a nearby tau (as the refinement's trials are) finds
    # the eigenpairs of the cold start, below and above the crossing, to its tolerance
    pde = film_on_substrate(10.0, 1, 3.0)
    tau = fs.wrinkling(10.0).growth - 1
    n = pde.grid.n_cells
    spectra = []
    for t in (tau, shift * tau):
        growth_r, growth_t = np.ones(n), np.ones(n)
        pde.model.prescribed_growth(t, growth_r, growth_t)
        pde.equilibrate(growth_r, growth_t)
        spectra.append(bf.spectrum(pde.op, pde.u, 3))
    warm = bf.spectrum(pde.op, pde.u, 3, start=spectra[0].modes)
    cold = spectra[1]
    scale = max(abs(m.eigenvalue) for m in cold.modes)
    assert [m.eigenvalue for m in warm.modes] == pytest.approx(
        [m.eigenvalue for m in cold.modes], abs=1e-8 * scale
    )
    assert warm.negative == cold.negative
    for w, c in zip(warm.modes, cold.modes, strict=True):
        # the same mode up to its sign (M-normalised both)
        assert abs(np.vdot(w.displacement, c.displacement)) == pytest.approx(
            np.vdot(c.displacement, c.displacement), rel=1e-6
        )


def test_locate_bifurcation_refines_the_crossing():
    pde = film_on_substrate(10.0, 1, 3.0)
    tau_exact = fs.wrinkling(10.0).growth - 1
    states, values = bf.scan_stability(pde, [0.7 * tau_exact, 1.3 * tau_exact])
    assert values[0] > 0 > values[1]
    path = bf.FrozenGrowthPath(pde, *states, count=3)
    result = bf.locate_bifurcation(path, rtol=1e-4)
    assert result.tau_error <= 1e-4 * result.tau
    # the null vector: its eigenvalue is zero on the scale of the bracket's eigenvalues
    assert abs(result.modes[0].eigenvalue) < 1e-3 * min(abs(v) for v in values)
    below, above = (path.spectrum(result.tau * f).indicator for f in (1 - 1e-3, 1 + 1e-3))
    assert below > 0 > above
    # a mode of the side conditions, cos(n pi x'/L): its fitted wavelength is 2L/n exactly
    # (the one-cell cortex is too soft for the exact n; the converged grids are slow tests)
    length = 3.0 * fs.wrinkling(10.0).wavelength
    n = round(2 * length / result.wavelength)
    assert result.wavelength == pytest.approx(2 * length / n, rel=1e-6)
    with pytest.raises(ValueError, match="do not bracket"):
        bf.locate_bifurcation(
            bf.FrozenGrowthPath(
                pde,
                states[1],
                bf.BracketState(2 * states[1].tau, states[1].log_growth, states[1].u),
            )
        )


@pytest.mark.slow
# beta = 1000 on a core 1 lambda deep (27 000 cells) takes 184 s (335 s before Lanczos kept
# 40 vectors and started each trial from the last one's modes); the mode decays as
# exp(-2 pi y/lambda), so the depth moves the crossing by 3e-4 (1.7 % below the theory on a
# core 2 lambda deep: 44 000 cells; docs/stability.md)
@pytest.mark.parametrize(
    ("beta", "periods", "depth"), [(10.0, 10.0, 2.0), (100.0, 8.0, 2.0), (1000.0, 8.0, 1.0)]
)
def test_film_on_substrate_wrinkles_as_the_exact_theory(beta, periods, depth):
    # three cells across the cortex, square cells, core graded by 1.25: at beta = 10 the
    # crossing is 2.4 %, 1.0 %, 0.55 %, 0.22 % below the theory for 2, 3, 4, 6 cells (second
    # order); 1.5 % at beta = 100 and 1.7 % at 1000 (3 cells); lambda is the admissible 2L/n
    # nearest the theory
    exact = fs.wrinkling(beta)
    pde = film_on_substrate(beta, 3, periods, grading=1.25, depth=depth)
    states, _ = bf.scan_stability(pde, [0.9 * (exact.growth - 1), 1.1 * (exact.growth - 1)])
    result = bf.locate_bifurcation(bf.FrozenGrowthPath(pde, *states, count=6))
    strain = 1 - 1 / (1 + result.tau)  # the film's elastic stretch is 1/G_t = 1/(1 + tau)
    assert strain == pytest.approx(exact.strain, rel=0.02)
    assert result.tau == pytest.approx(exact.growth - 1, rel=0.02)
    assert result.wavelength == pytest.approx(exact.wavelength, rel=0.02)
    # the next modes are the neighbouring admissible wavenumbers n pi / L
    length = periods * exact.wavelength
    for k in result.wavenumbers()[1:3]:
        n = k * length / np.pi
        assert n == pytest.approx(round(n), abs=1e-4)


def test_a_run_reports_the_refined_crossing(tmp_path):
    # run.stability_every: the monitor refines the first sign change; the run's
    # tau_bifurcation is the refined crossing, not the linear interpolation of step ends
    from gridfold.simulation import GrowthSetup, RunSettings, run_growth

    pde = film_on_substrate(10.0, 1, 3.0)
    tau_exact = fs.wrinkling(10.0).growth - 1
    states, _ = bf.scan_stability(pde, [0.7 * tau_exact, 1.3 * tau_exact])
    reference = bf.locate_bifurcation(bf.FrozenGrowthPath(pde, *states, count=3))
    setup = GrowthSetup(
        pde.grid, pde.model.material, pde.model.law, [], rectangle_conditions(), 1.0
    )
    settings = RunSettings(
        1.3 * tau_exact,
        stability_every=1,
        dt_initial=0.1 * tau_exact,
        dt_max=0.1 * tau_exact,
        progress=False,
        parallel=False,
    )
    result = run_growth(setup, settings, tmp_path)
    assert result.tau_bifurcation == pytest.approx(reference.tau, rel=2e-4)
    assert result.bifurcation_wavelength == pytest.approx(reference.wavelength, rel=1e-6)
    # the first few critical wavenumbers, the null vector's first
    # (the run's monitor keeps 6 modes, the reference path 3)
    assert len(result.bifurcation_wavenumbers) == 6
    assert result.bifurcation_wavenumbers[:3] == pytest.approx(reference.wavenumbers(), rel=1e-6)
