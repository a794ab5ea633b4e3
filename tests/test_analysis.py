"""Measurements on folded surfaces, the bifurcation estimate, and the paper's trends."""

import numpy as np
import pytest

from gridfold.analysis.folds import measure_folds
from gridfold.analysis.onset import first_passage
from gridfold.analysis.stability import zero_crossing
from gridfold.analysis.stress_patterns import stress_pattern
from gridfold.analysis.surface import surface_deflection, surface_length
from gridfold.grids import rectangle_grid
from gridfold.grids.curved import ellipse_grid, ellipsoid_grid
from gridfold.growth import BandImperfection, GrowthLaw, TargetStressTracking
from gridfold.mechanics import Material, rectangle_conditions
from gridfold.simulation import GrowthSetup, RunSettings, run_growth
from gridfold.theory import elastic_critical_stress, elastic_wavelength_over_thickness
from gridfold.verification import confined_layer_stretch, plane_strain_stress

H_CORTEX = 0.05


def _wavy(wavelength, amplitude, cells=2):
    grid = rectangle_grid(cells_per_thickness=cells)
    x = grid.node_positions.copy()
    top = grid.surface_nodes
    x[top, 1] += amplitude * np.cos(2 * np.pi * x[top, 0] / wavelength)
    return grid, x


@pytest.mark.parametrize("wavelength", [0.25, 0.4, 1.0])
def test_wavelength_and_folds_of_a_cosine_surface(wavelength):
    grid, x = _wavy(wavelength, 0.01)
    folds = measure_folds(grid, x, H_CORTEX)
    assert folds.wavelength_spacing == pytest.approx(wavelength, rel=1e-6)
    assert folds.wavelength_fft == pytest.approx(wavelength, rel=1e-6)
    assert folds.fold_amplitude == pytest.approx(0.01, rel=1e-9)
    crests = np.cos(2 * np.pi * grid.node_positions[grid.surface_nodes, 0] / wavelength)
    interior = crests[1:-1]
    expected = np.sum((interior > crests[:-2]) & (interior > crests[2:]))
    assert folds.n_folds == expected
    # arc length of a small cosine: L (1 + (pi a k)^2 ...) over the hull length L
    k = 2 * np.pi / wavelength
    assert folds.gyrification_index == pytest.approx(1 + (0.01 * k) ** 2 / 4, rel=2e-2)


@pytest.mark.parametrize("phase", [0.13, 0.37, 0.5])
@pytest.mark.parametrize("wavelength", [0.23, 0.4])
def test_sulci_are_located_between_the_nodes(wavelength, phase):
    """Sulci off the nodes: the spacing is that of the cosine, not rounded to the node
    spacing (0.025 here, up to 6 % of lambda); the parabola's error is O((dx/lambda)^2)."""
    grid = rectangle_grid(cells_per_thickness=2)
    x = grid.node_positions.copy()
    top = grid.surface_nodes
    x[top, 1] += 0.01 * np.cos(2 * np.pi * (x[top, 0] / wavelength + phase))
    folds = measure_folds(grid, x, H_CORTEX)
    dx = np.diff(x[top, 0]).max()
    assert folds.wavelength_spacing == pytest.approx(wavelength, rel=(dx / wavelength) ** 2)
    assert folds.wavelength_mean == pytest.approx(wavelength, rel=(dx / wavelength) ** 2)


@pytest.mark.parametrize("kind", ["ellipse", "ellipsoid"])
@pytest.mark.parametrize("mode", [8, 20])
def test_folds_on_a_curved_surface(kind, mode):
    """A wavy ellipse (or meridian): ``mode`` gyri around the section (on the meridian, theta
    in [0, pi], with gyri at both poles: mode/2 - 1 inside, mirrored, plus the two poles),
    their mean spacing, and a gyrification index above 1 that is exactly 1 on the smooth body
    (the closed convex hull, mirrored on the meridian)."""
    builder = ellipse_grid if kind == "ellipse" else ellipsoid_grid
    grid = builder(cells_per_thickness=1, inner_radius=0.6)
    smooth = measure_folds(grid, grid.node_positions, H_CORTEX)
    assert smooth.n_folds == 0 and smooth.gyrification_index == pytest.approx(1.0, abs=1e-12)
    x = grid.node_positions.copy()
    top = grid.surface_nodes
    theta = grid.mapping.tangential_nodes[: len(top)]
    e_r, _ = grid.mapping.frame(theta, np.ones(len(top)))
    x[top] += 0.03 * np.cos(mode * theta)[:, None] * e_r  # not convex: a k^2 > curvature
    folds = measure_folds(grid, x, H_CORTEX)
    assert folds.n_folds == mode  # around the whole section
    assert folds.dominant_mode == mode
    # a rigid translation (what the supports leave free) changes nothing
    shift = np.array([0.0 if grid.axisymmetric else 0.05, 0.03])
    np.testing.assert_allclose(
        surface_deflection(grid, x + shift), surface_deflection(grid, x), atol=1e-12
    )
    sulci = mode if grid.periodic else mode // 2
    expected = (
        surface_length(grid, x) / sulci
        if grid.periodic
        else (surface_length(grid, x) * (1 - 1 / sulci)) / (sulci - 1)
    )
    assert folds.wavelength_mean == pytest.approx(expected, rel=0.05)  # arc ~ uniform in theta
    assert folds.gyrification_index > 1.0


def test_flat_surface_has_no_folds():
    grid = rectangle_grid(cells_per_thickness=2)
    folds = measure_folds(grid, grid.node_positions, H_CORTEX)
    assert folds.fold_amplitude == 0 and folds.n_folds == 0
    assert folds.wavelength_spacing is None and folds.wavelength_fft is None
    assert folds.gyrification_index == pytest.approx(1.0)


def test_first_passage():
    assert first_passage([0, 1, 2], [0.0, 0.05, 0.15], 0.1) == pytest.approx(1.5)
    assert first_passage([0, 1], [0.2, 0.3], 0.1) == 0.0
    assert first_passage([0, 1], [0.0, 0.05], 0.1) is None


def test_zero_crossing():
    assert zero_crossing([0, 1, 2], [2.0, 1.0, -1.0]) == pytest.approx(1.5)
    assert zero_crossing([0, 1, 2], [2.0, 1.0, 0.5]) is None


def test_bifurcation_of_an_elastic_core_matches_plate_theory(tmp_path):
    """beta = 10, elastic core: the smallest tangent eigenvalue crosses zero where the cortex
    stress of the exact flat state reaches the plate-on-foundation load (A.8, minimum of
    A.7), with the wavelength of A.9. Plate theory neglects the cortex's finite strain and
    the foundation's finite depth: 10 % on tau and on lambda (the side conditions admit
    only wavelengths 2L/n)."""
    beta, bulk = 10.0, 100.0
    grid = rectangle_grid(length=1.0, cells_per_thickness=3)
    setup = GrowthSetup(
        grid,
        Material(beta, bulk),
        GrowthLaw(1.0, core="elastic"),
        [],
        rectangle_conditions(),
        H_CORTEX,
    )
    result = run_growth(
        setup,
        RunSettings(0.2, stability_every=1, dt_max=0.01, progress=False),
        tmp_path / "elastic",
    )
    critical = elastic_critical_stress(beta, 1.0)

    def cortex_stress(tau):
        stretch = confined_layer_stretch(1 + tau, 1.0, beta, bulk * beta)
        return -plane_strain_stress(1.0, stretch, 1 + tau, 1.0, beta, bulk * beta)[0]

    taus = np.linspace(0, 0.3, 3001)
    tau_theory = taus[np.argmax([cortex_stress(t) >= critical for t in taus])]
    assert result.tau_bifurcation == pytest.approx(tau_theory, rel=0.1)
    lam_theory = elastic_wavelength_over_thickness(beta) * H_CORTEX
    assert result.bifurcation_wavelength == pytest.approx(lam_theory, rel=0.1)


# --- the paper's trends on coarse grids -----------------------------------------------------
def _fold(tmp_path, gamma_g, h=H_CORTEX, track=False):
    grid = rectangle_grid(cortex_thickness=h, cells_per_thickness=2)
    effects = [BandImperfection()] + ([TargetStressTracking()] if track else [])
    setup = GrowthSetup(
        grid, Material(1.0, 100.0), GrowthLaw(gamma_g), effects, rectangle_conditions(), h
    )
    result = run_growth(
        setup,
        RunSettings(1.0, stop_fold_amplitude=1.0, progress=False),
        tmp_path / f"g{gamma_g}_h{h}_{track}",
    )
    assert result.converged and "stop_fold_amplitude" in result.stop_reason
    return grid, result


@pytest.fixture(scope="module")
def folded(tmp_path_factory):
    path = tmp_path_factory.mktemp("folds")
    return {
        key: _fold(path, *key)
        for key in [
            (2.5e-3, H_CORTEX, False),
            (2.5e-4, H_CORTEX, False),
            (2.5e-4, 0.03, False),
            (2.5e-4, 0.07, False),
            (2.5e-4, H_CORTEX, True),
        ]
    }


def _wavelength_over_h(folded, key):
    grid, result = folded[key]
    return measure_folds(grid, result.positions, key[1]).wavelength_spacing / key[1]


def test_wavelength_grows_as_gamma_g_falls(folded):
    """Figures 2 and 4: slower cortical growth, longer folds."""
    fast = _wavelength_over_h(folded, (2.5e-3, H_CORTEX, False))
    slow = _wavelength_over_h(folded, (2.5e-4, H_CORTEX, False))
    assert slow > 1.3 * fast


def test_wavelength_scales_with_cortex_thickness(folded):
    """Figure 3: lambda / h roughly constant for h = 0.03, 0.05, 0.07 (within 20 %)."""
    ratios = [_wavelength_over_h(folded, (2.5e-4, h, False)) for h in (0.03, 0.05, 0.07)]
    assert max(ratios) / min(ratios) < 1.2


@pytest.mark.parametrize("track", [False, True])
def test_radial_tension_in_gyral_cores(folded, track):
    """Figure 1, cut 3: circumferential cuts through gyri open: radial tension."""
    grid, result = folded[(2.5e-4, H_CORTEX, track)]
    pattern = _pattern(grid, result, H_CORTEX)
    assert pattern["radial_tension_in_gyri"] is True


def test_tangential_compression_in_gyri_with_target_tracking(folded):
    """Figure 5 with eq 14: the tangential stress inside gyri is compressive, and more so
    than without the target."""
    grid, result = folded[(2.5e-4, H_CORTEX, True)]
    tracked = _pattern(grid, result, H_CORTEX)
    grid0, result0 = folded[(2.5e-4, H_CORTEX, False)]
    basic = _pattern(grid0, result0, H_CORTEX)
    assert tracked["tangential_compression_in_gyri"] is True
    assert tracked["tangential_inside_gyri"] < basic["tangential_inside_gyri"]


def _pattern(grid, result, h):
    import h5py

    with h5py.File(result.out_dir / "fields.h5") as f:
        data = f["data"][-1]
    stress = {"rr": data[2].ravel(), "tt": data[3].ravel()}
    return stress_pattern(grid, result.positions, stress, h)
