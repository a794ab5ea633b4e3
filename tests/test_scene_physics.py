"""Tests of gridfold.scene.physics: settings that mean nothing on the grid the scene builds."""

import numpy as np
import pytest

from gridfold.scene import SceneError, load_scene
from gridfold.scene.build import build_setup
from gridfold.scene.physics import LOOSE_NEWTON_TOL, MIN_CELLS_ACROSS, USELESS_NEWTON_TOL

# the default rectangle at grid.preset = quick: 80 cells of 0.025 along L = 2 (even: no cell
# is centred on x = 0); fig6a (ellipse): 604 theta cells over 2 pi; fig9_row1 (ellipsoid):
# 302 theta cells over pi (default preset)
BAND_CASES = {
    "rectangle": ("default", ["grid.preset=quick"], "effects.0"),
    "ellipse": ("fig6a", ["effects.1.type=band_imperfection"], "effects.1"),
    "ellipsoid": ("fig9_row1", ["effects.1.type=band_imperfection"], "effects.1"),
}


def _problems(name, overrides):
    with pytest.raises(SceneError) as err:
        load_scene(name, overrides)
    return {p: text for p, _, text in err.value.problems}


def _nearest_cell_centre(scene):
    """From the built grid: the smallest |band coordinate| of a cell centre."""
    setup, _ = build_setup(scene)
    t, _ = setup.grid.cell_coordinates
    return float(np.min(np.abs(setup.grid.mapping.band_coordinate(t)))), setup


@pytest.mark.parametrize("kind", list(BAND_CASES))
def test_band_that_reaches_no_cell_is_an_error_and_the_limit_is_the_grids(kind):
    name, overrides, effect = BAND_CASES[kind]
    base = load_scene(name, overrides[:1] if kind == "rectangle" else [])
    nearest, _ = _nearest_cell_centre(base)
    for factor in (1.0, 0.5, 1e-3):  # at, and below, the nearest centre: no cell in the band
        problems = _problems(name, [*overrides, f"{effect}.half_width={nearest * factor!r}"])
        assert "reaches no cell" in problems[f"{effect}.half_width"]
        assert f"±{nearest:.4g}" in problems[f"{effect}.half_width"]
    # just above it: accepted, and the built band holds cells
    scene = load_scene(name, [*overrides, f"{effect}.half_width={nearest * 1.01!r}"])
    setup, _ = build_setup(scene)
    band = next(e for e in setup.effects if e.type == "band_imperfection")
    band.bind(setup.grid, scene.growth.gamma_g, scene.material.beta)
    assert np.count_nonzero(band._shape) > 0


def test_band_narrower_than_a_cell_is_noted():
    """79 cells along the quick rectangle: one is centred on x = 0, so any band reaches it
    (and it alone), whatever its width below a cell."""
    odd = ["grid.preset=quick", f"grid.aspect_ratio={2 / (79 * 0.025)!r}"]
    scene = load_scene("default", [*odd, "effects.0.half_width=0.005"])
    setup, _ = build_setup(scene)
    assert setup.grid.shape[0] == 79
    band = setup.effects[0]
    band.bind(setup.grid, scene.growth.gamma_g, scene.material.beta)
    t, _ = setup.grid.cell_coordinates
    assert len(np.unique(t[band._shape != 0])) == 1  # one column of cells
    assert any("effects.0.half_width" in n and "narrower than a cell" in n for n in scene.notes)


@pytest.mark.parametrize(
    ("name", "overrides", "effect", "nyquist"),
    [
        ("default", ["grid.preset=quick", "effects.1.type=harmonic_perturbation"], "effects.1", 40),
        ("fig6a", [], "effects.0", 302),
        ("fig9_row1", [], "effects.0", 302),
        ("fig11_row1", [], "effects.0", 302),  # cortex_growth_pattern
    ],
)
def test_mode_above_what_the_grid_resolves(name, overrides, effect, nyquist):
    for mode in (nyquist, nyquist + 1, 3 * nyquist):
        problems = _problems(name, [*overrides, f"{effect}.mode={mode}"])
        assert "above what the grid resolves" in problems[f"{effect}.mode"]
        assert f"< {nyquist}" in problems[f"{effect}.mode"]
    coarse = load_scene(name, [*overrides, f"{effect}.mode={nyquist - 1}"])
    assert any("fewer than 4 cells per wave" in n for n in coarse.notes)
    fine = load_scene(name, [*overrides, f"{effect}.mode={nyquist // 4}"])
    assert not any(f"{effect}.mode" in n for n in fine.notes)


def test_an_aliased_mode_is_a_lower_mode_at_the_cell_centres():
    """Why the mode error is right: on the 80 cells of the quick rectangle, cos(70 θ) at the
    cell centres is -cos(10 θ), and cos(40 θ) is zero."""
    setup, _ = build_setup(load_scene("default", ["grid.preset=quick"]))
    t, _ = setup.grid.cell_coordinates
    theta = setup.grid.mapping.angle(t)
    assert np.allclose(np.cos(70 * theta), -np.cos(10 * theta), atol=1e-9)
    assert np.allclose(np.cos(40 * theta), 0.0, atol=1e-9)


def test_too_few_cells_along_the_surface_is_noted():
    # quick: cells 0.025 high; aspect 16 makes them 0.4 wide, 5 along L = 2 (one on x = 0,
    # so the band still reaches a cell)
    scene = load_scene("default", ["grid.preset=quick", "grid.aspect_ratio=16"])
    setup, _ = build_setup(scene)
    assert setup.grid.shape[0] == 5 < MIN_CELLS_ACROSS
    assert any("5 cells along the surface" in n for n in scene.notes)
    assert not load_scene("default", ["grid.preset=quick"]).notes


def test_loose_newton_tolerance():
    problems = _problems("default", [f"solver.newton_tol={USELESS_NEWTON_TOL}"])
    assert "no Newton iteration" in problems["solver.newton_tol"]
    loose = load_scene("default", [f"solver.newton_tol={LOOSE_NEWTON_TOL * 10}"])
    assert any("solver.newton_tol" in n for n in loose.notes)
    assert not load_scene("default", [f"solver.newton_tol={LOOSE_NEWTON_TOL}"]).notes
