"""Stress-driven growth: temporal accuracy, effects, hard cases (eqs 9-16)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from gridfold.analysis import fold_amplitude
from gridfold.grids import CORTEX, rectangle_grid
from gridfold.grids.curved import ellipsoid_grid
from gridfold.growth import (
    BandImperfection,
    CortexGrowthPattern,
    GrowthLaw,
    GrowthModel,
    HarmonicPerturbation,
    ImplicitGrowthStep,
    RandomPerturbation,
    TargetStressTracking,
)
from gridfold.mechanics import Dirichlet, HyperelasticOperator, Material, rectangle_conditions
from gridfold.mechanics.supports import ellipsoid_conditions
from gridfold.simulation import GrowthSetup, RunSettings, run_growth
from gridfold.verification import plane_strain_stress

H, h = 0.3, 0.05


def _small_grid(cells=2):
    return rectangle_grid(
        length=0.4, core_depth=H, cortex_thickness=h, cells_per_thickness=cells, grading=1.3
    )


# --- temporal accuracy --------------------------------------------------------------------
STRETCH, GAMMA, TARGETS = 1.05, 0.02, (0.02, -0.01)


def _held_block_reference(tau_end):
    """log G of the core of a block held at u_x = (STRETCH - 1) X with a free top: the core
    is homogeneous, F = diag(STRETCH, lambda_y) with sigma_yy = 0 (eq 10 as two ODEs)."""
    bulk = 100.0

    def stresses(g):
        gr, gt = np.exp(g)
        lam = brentq(
            lambda ly: plane_strain_stress(STRETCH, ly, gt, gr, 1.0, bulk)[1], 0.2, 5.0, xtol=1e-15
        )
        sigma = plane_strain_stress(STRETCH, lam, gt, gr, 1.0, bulk)
        return sigma[1], sigma[0]  # (sigma_rr, sigma_tt) = (yy, xx)

    def rate(_, g):
        srr, stt = stresses(g)
        return [(srr / 4 - TARGETS[0]) / GAMMA, (stt / 4 - TARGETS[1]) / GAMMA]

    return solve_ivp(
        rate, (0, tau_end), [0.0, 0.0], method="Radau", rtol=1e-11, atol=1e-13, dense_output=True
    )


def _held_block_run(tmp_path, tolerance, tau_end, stepper="implicit-growth"):
    grid = _small_grid()
    x = grid.node_positions[:, 0]
    conditions = [
        Dirichlet(np.arange(grid.n_nodes), (0,), (STRETCH - 1) * x[:, None]),
        Dirichlet("bottom", (1,)),
    ]
    law = GrowthLaw(GAMMA, target_radial=TARGETS[0], target_tangential=TARGETS[1])
    setup = GrowthSetup(grid, Material(beta=1.0, bulk_ratio=100.0), law, [], conditions, h)
    settings = RunSettings(
        tau_end,
        tolerance=tolerance,
        dt_initial=1e-4,
        progress=False,
        newton_tol=1e-12,
        stepper=stepper,
    )
    out = tmp_path / f"{stepper}_tol{tolerance:g}"
    result = run_growth(setup, settings, out)
    import h5py

    with h5py.File(out / "fields.h5") as f:
        data = f["data"][-1]
    core = grid.cell_material != CORTEX
    return result, np.log(np.stack([data[0].ravel()[core], data[1].ravel()[core]]))


def test_growth_relaxation_matches_ode_and_error_falls_with_tolerance(tmp_path):
    tau_end = 0.1  # five relaxation times Gamma_G
    reference = _held_block_reference(tau_end).y[:, -1]
    errors = []
    for tolerance in (1e-2, 1e-3, 1e-4):
        result, log_growth = _held_block_run(tmp_path, tolerance, tau_end)
        assert result.converged and result.tau_final == pytest.approx(tau_end)
        # the core is homogeneous: every core cell follows the same ODE
        assert np.ptp(log_growth, axis=1).max() < 1e-9
        errors.append(np.abs(log_growth[:, 0] - reference).max())
    print("errors in log G against solve_ivp:", errors)
    # backward Euler is first order: local error ~ dtau^2 = tolerance, so dtau ~ sqrt(tol)
    # and the global error ~ sqrt(tol): a factor sqrt(10) per decade of tolerance (>= 2 here)
    assert errors[0] > 2 * errors[1] > 4 * errors[2]
    assert errors[2] < 5e-4  # 0.05 % in G at tolerance 1e-4


def test_bdf2_is_second_order_and_more_accurate_than_backward_euler(tmp_path):
    """The same relaxation with the BDF2 stepper: local error ~ dtau^3 = tolerance, so
    dtau ~ tol^(1/3) and the global error ~ tol^(2/3), a factor 10^(2/3) = 4.6 per decade of
    tolerance (>= 3.5 asserted: the step ratio and the first backward-Euler step perturb
    it); at every tolerance below backward Euler's error (2.5x at 1e-2 to 5x at 1e-4
    measured, in 13, 18, 31 steps against 11, 18, 40)."""
    tau_end = 0.1
    reference = _held_block_reference(tau_end).y[:, -1]
    errors, steps = {}, {}
    for stepper in ("implicit-growth", "implicit-bdf2"):
        for tolerance in (1e-2, 1e-3, 1e-4):
            result, log_growth = _held_block_run(tmp_path, tolerance, tau_end, stepper)
            assert result.converged and result.tau_final == pytest.approx(tau_end)
            errors[stepper, tolerance] = np.abs(log_growth[:, 0] - reference).max()
            steps[stepper, tolerance] = result.counters["steps"]
    print("errors in log G against solve_ivp:", errors, "steps:", steps)
    bdf2 = [errors["implicit-bdf2", tol] for tol in (1e-2, 1e-3, 1e-4)]
    assert bdf2[0] > 3.5 * bdf2[1] > 3.5**2 * bdf2[2]
    for tolerance in (1e-2, 1e-3, 1e-4):
        assert errors["implicit-bdf2", tolerance] < errors["implicit-growth", tolerance]


# --- effects --------------------------------------------------------------------------------
def _model(effects=(), core="stress", gamma_g=2.5e-3):
    return GrowthModel(_small_grid(), Material(), GrowthLaw(gamma_g, core=core), list(effects))


def test_absent_effects_build_nothing():
    model = _model()
    assert model.effects == []
    assert model.radial_source(0.005) is None
    assert model.tangential_target(0.5) is None
    op = HyperelasticOperator(model.grid, model.material, rectangle_conditions())
    step = ImplicitGrowthStep(op, model)
    step.prepare(np.zeros((model.grid.n_cells, 2)), 0.01, 0.01)
    assert step.source_increment.size == 0 and step.target_tangential_cells.size == 0


def test_band_imperfection_acts_in_the_band_while_it_lasts():
    model = _model([BandImperfection(half_width=0.05, duration=0.01)])
    x, _ = model.grid.cell_coordinates
    source = model.radial_source(0.005)
    in_band = (np.abs(x) < 0.05) & (model.grid.cell_material != CORTEX)
    np.testing.assert_allclose(source[in_band], 0.005 / 2.5e-3)  # eq 13: tau / Gamma_G
    assert np.all(source[~in_band] == 0)
    assert model.radial_source(0.0101) is None


@pytest.mark.parametrize("omega", [0.5, 1.0, 2.0])
def test_bdf2_step_gives_a_ramped_source_its_end_value(omega):
    """A BDF2 step (prepare with ``previous``) of step ratio omega gives the eq 13 source,
    linear in tau, the share dtau (1+w)/(1+2w) S(tau_n+1) of BDF2 (exact for the source
    alone: L = its integral is quadratic). The exact integral over the step times that
    weight misses it by (1+w)/(1+2w) dtau^2/2 dS/dtau, which would make BDF2 first order
    while the seed grows (measured: the onset then moved 0.2 % from tolerance 1e-5 to
    1e-6)."""
    model = _model([BandImperfection(half_width=0.05, duration=0.01)])
    op = HyperelasticOperator(model.grid, model.material, rectangle_conditions())
    step = ImplicitGrowthStep(op, model)
    zero = np.zeros((model.grid.n_cells, 2))
    dtau, tau_next = 1e-3, 6e-3
    step.prepare(zero, tau_next, dtau, previous=(zero, dtau / omega))
    weight = (1 + omega) / (1 + 2 * omega)
    assert step.dtau_effective == pytest.approx(weight * dtau, rel=1e-14)
    expected = step.dtau_effective * model.radial_source(tau_next)
    np.testing.assert_allclose(step.source_increment, expected, rtol=1e-12, atol=1e-15)
    assert np.abs(expected).max() > 0
    step.prepare(zero, tau_next, dtau)  # backward Euler: the exact integral over the step
    np.testing.assert_allclose(
        step.source_increment, model.radial_source_integral(tau_next - dtau, tau_next)
    )
    assert model.breakpoints() == [0.01]


@pytest.mark.parametrize(
    "effect",
    [
        BandImperfection(half_width=0.1, duration=0.01),
        HarmonicPerturbation(amplitude=10, mode=3, duration=0.01),
        RandomPerturbation(amplitude=50, seed=3, duration=0.01),
    ],
)
@pytest.mark.parametrize("interval", [(0.0, 0.004), (0.003, 0.008), (0.006, 0.013), (0.01, 0.02)])
def test_source_integral_is_exact_over_a_step(effect, interval):
    """A backward-Euler step sees the integral of S over the step, not dtau S(tau_end): the
    seed (and so the onset) must not depend on the step size. Checked against quadrature,
    including a step across the switch-off."""
    model = _model([effect])
    start, end = interval
    taus = np.linspace(start, end, 4001)
    samples = [model.radial_source(t) for t in taus]
    samples = np.array([np.zeros(model.grid.n_cells) if s is None else s for s in samples])
    quadrature = np.trapezoid(samples, taus, axis=0)
    exact = model.radial_source_integral(start, end)
    if start >= effect.duration:
        assert exact is None
        return
    # trapezoid of a linear ramp is exact up to the one interval cut by the switch-off
    scale = np.abs(samples).max() * (end - start)
    np.testing.assert_allclose(exact, quadrature, atol=scale * 2 / 4000, rtol=0)
    op = HyperelasticOperator(model.grid, model.material, rectangle_conditions())
    step = ImplicitGrowthStep(op, model)
    step.prepare(np.zeros((model.grid.n_cells, 2)), end, end - start)
    np.testing.assert_allclose(step.source_increment, exact, rtol=1e-12)


@pytest.mark.parametrize("seed", [0, 7])
def test_random_perturbation_is_reproducible(seed):
    a = _model([RandomPerturbation(amplitude=50, seed=seed)]).radial_source(0.05)
    b = _model([RandomPerturbation(amplitude=50, seed=seed)]).radial_source(0.05)
    c = _model([RandomPerturbation(amplitude=50, seed=seed + 1)]).radial_source(0.05)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert np.abs(a).max() <= 50 * 0.05


def test_harmonic_perturbation_and_growth_pattern_follow_cos_k_theta():
    model = _model([HarmonicPerturbation(amplitude=10, mode=3)])
    x, _ = model.grid.cell_coordinates
    core = model.grid.cell_material != CORTEX
    theta = 2 * np.pi * x / 0.4
    np.testing.assert_allclose(model.radial_source(0.05)[core], 0.5 * np.cos(3 * theta[core]))
    pattern = _model([CortexGrowthPattern(amplitude=0.1, mode=2)])
    cortex = ~core
    np.testing.assert_allclose(
        pattern.cortex_growth_t(0.2), 1 + 0.2 * (1 + 0.1 * np.cos(2 * theta[cortex]))
    )


def test_target_tracking_follows_the_cortex_and_decays_with_depth():
    model = _model([TargetStressTracking(decay=20.0)])
    _, y = model.grid.cell_coordinates
    target = model.tangential_target(0.1)
    core = model.grid.cell_material != CORTEX
    np.testing.assert_allclose(target[core], -1.0 * 0.1 * np.exp(-20 * (H - y[core])))
    assert np.all(target[~core] == 0)


def test_core_effects_need_a_growing_core():
    with pytest.raises(ValueError, match=r"band_imperfection.*elastic"):
        _model([BandImperfection()], core="elastic")


def _run(tmp_path, name, effects=(), tau_end=0.03, cells=2, **kwargs):
    material = Material(beta=kwargs.pop("beta", 1.0), bulk_ratio=kwargs.pop("bulk_ratio", 100.0))
    law = GrowthLaw(kwargs.pop("gamma_g", 2.5e-3), core=kwargs.pop("core", "stress"))
    grid = rectangle_grid(
        length=kwargs.pop("length", 0.8),
        core_depth=0.5,
        cortex_thickness=h,
        cells_per_thickness=cells,
    )
    setup = GrowthSetup(grid, material, law, list(effects), rectangle_conditions(), h)
    settings = RunSettings(tau_end, progress=False, **kwargs)
    return grid, run_growth(setup, settings, tmp_path / name)


def _final_fields(path):
    import h5py

    with h5py.File(path / "fields.h5") as f:
        return f["data"][-1], f["displacement"][-1]


def test_perfect_rectangle_stays_flat(tmp_path):
    grid, result = _run(tmp_path, "flat", tau_end=0.05)
    _, displacement = _final_fields(tmp_path / "flat")
    assert result.converged
    assert fold_amplitude(grid, grid.node_positions + displacement) < 1e-10 * h
    assert result.history["fold_amplitude"][-1] < 1e-9


def test_elastic_core_does_not_grow(tmp_path):
    grid, result = _run(tmp_path, "elastic", core="elastic", tau_end=0.1)
    data, _ = _final_fields(tmp_path / "elastic")
    core = (grid.cell_material != CORTEX).reshape(grid.shape)
    assert result.converged
    assert np.all(data[0][core] == 1.0) and np.all(data[1][core] == 1.0)
    np.testing.assert_allclose(data[1][~core], 1.1)


def test_band_imperfection_starts_a_central_fold(tmp_path):
    grid, result = _run(tmp_path, "band", [BandImperfection()], tau_end=0.02, gamma_g=2.5e-4)
    _, displacement = _final_fields(tmp_path / "band")
    surface = displacement[grid.surface_nodes, 1]
    x = grid.node_positions[grid.surface_nodes, 0]
    assert result.converged
    assert surface[np.argmin(np.abs(x))] == pytest.approx(surface.max())  # bump at the centre
    np.testing.assert_allclose(surface, surface[::-1], atol=1e-9 * np.abs(surface).max())


# --- hard cases -----------------------------------------------------------------------------
HARD = {
    "gamma_2.5e-5": {"gamma_g": 2.5e-5, "effects": [BandImperfection()], "tau_end": 0.02},
    "bulk_1000": {"bulk_ratio": 1000.0, "effects": [BandImperfection()], "tau_end": 0.03},
    "beta_0.1": {"beta": 0.1, "effects": [BandImperfection()], "tau_end": 0.05},
    "beta_10": {"beta": 10.0, "effects": [BandImperfection()], "tau_end": 0.05},
    "random": {"effects": [RandomPerturbation(amplitude=50, seed=3)], "tau_end": 0.05},
}


@pytest.mark.parametrize("case", sorted(HARD))
def test_hard_cases_stay_stable(tmp_path, case):
    kwargs = dict(HARD[case])
    effects = kwargs.pop("effects")
    _, result = _run(tmp_path, case, effects, **kwargs)
    data, displacement = _final_fields(tmp_path / case)
    assert result.converged, result.stop_reason
    assert result.tau_final == pytest.approx(kwargs["tau_end"])
    assert np.all(np.isfinite(data)) and np.all(np.isfinite(displacement))
    growth = data[:2]
    assert growth.min() > 0.3 and growth.max() < 3.0  # physically bounded


def test_runs_on_into_large_folds(tmp_path):
    """Past the onset until the fold amplitude reaches the cortex thickness."""
    _, result = _run(
        tmp_path,
        "large",
        [BandImperfection()],
        tau_end=0.2,
        gamma_g=2.5e-5,
        stop_fold_amplitude=1.0,
    )
    assert result.converged, result.stop_reason
    assert "stop_fold_amplitude" in result.stop_reason
    assert result.history["fold_amplitude"][-1] >= 1.0
    assert result.tau_onset is not None and result.tau_onset < result.tau_final


@pytest.mark.parametrize("viscosity", [0.0, 1e-3])
@pytest.mark.parametrize(
    "kind, dtau, quadrature",
    [
        ("rectangle", 1e-3, "2x2"),
        ("rectangle", 0.5, "2x2"),
        ("rectangle", 1e-3, "1x2"),
        ("rectangle", 0.5, "1x2"),
        ("ellipsoid", 1e-3, "2x2"),
        ("ellipsoid", 0.05, "2x2"),
    ],
)
def test_condensed_tangent_matches_finite_differences(kind, viscosity, dtau, quadrature, rng):
    """The consistent tangent of the implicit step (local growth update condensed, eq 10,
    with source and tracked target) against central differences of its residual; on the
    ellipsoid meridian too (axisymmetric: mean-dilatation F-bar stress in the local update).
    Not dtau = 0.5 there: dtau/Gamma_G = 200 amplifies the stress round-off to ~1e-12 in the
    local equations, at LOCAL_TOLERANCE, and one local update of this random state stalls
    at 1.1e-12 (a local failure, not a derivative error)."""
    if kind == "rectangle":
        grid, conditions = _small_grid(), rectangle_conditions()
    else:
        grid = ellipsoid_grid(cortex_thickness=0.2, cells_per_thickness=2, inner_radius=0.5)
        conditions = ellipsoid_conditions(grid)
    model = GrowthModel(
        grid,
        Material(beta=2.0, bulk_ratio=50.0),
        GrowthLaw(2.5e-3, target_radial=0.01),
        [BandImperfection(half_width=0.1), TargetStressTracking()],
    )
    op = HyperelasticOperator(grid, model.material, conditions, quadrature=quadrature)
    step = ImplicitGrowthStep(op, model, viscosity, length=h)
    u0 = op.free_vector(grid.node_positions)
    step.prepare(0.05 * rng.random((grid.n_cells, 2)), 0.005, dtau, u0)
    u = u0 + 2e-3 * rng.standard_normal(u0.shape)
    _, residual, tangent = step.linearize(u)
    tangent = tangent.toarray()
    assert np.all(np.isfinite(residual))
    eps = 1e-7
    for _ in range(3):
        direction = rng.standard_normal(u.shape)
        fd = (
            step.energy_residual(u + eps * direction)[1]
            - step.energy_residual(u - eps * direction)[1]
        ) / (2 * eps)
        exact = tangent @ direction
        # local updates are converged to 1e-12, so differences resolve ~1e-7 relative
        assert np.linalg.norm(fd - exact) <= 1e-6 * np.linalg.norm(exact)


def test_parallel_growth_step_equals_serial(rng):
    grid = _small_grid()
    model = GrowthModel(grid, Material(), GrowthLaw(2.5e-3), [BandImperfection(half_width=0.1)])
    results = []
    for parallel in (False, True):
        op = HyperelasticOperator(grid, model.material, rectangle_conditions(), parallel=parallel)
        step = ImplicitGrowthStep(op, model)
        u0 = op.free_vector(grid.node_positions)
        step.prepare(np.zeros((grid.n_cells, 2)), 0.005, 1e-3, u0)
        u = u0 + 1e-3 * np.random.default_rng(1).standard_normal(u0.shape)
        _, residual, tangent = step.linearize(u)
        results.append((residual.copy(), tangent.toarray(), step.log_growth.copy()))
    for serial, threaded in zip(*results, strict=True):
        # the threads' cells are added in cell order by one thread: the same bits
        np.testing.assert_array_equal(threaded, serial)
