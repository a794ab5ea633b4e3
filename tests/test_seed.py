"""The cortex_growth_noise seed (gridfold.growth.effects.CortexGrowthNoise)."""

import numpy as np
import pytest

from gridfold.grids import CORTEX, rectangle_grid
from gridfold.growth import (
    CortexGrowthNoise,
    CortexGrowthPattern,
    Effect,
    GrowthLaw,
    GrowthModel,
)
from gridfold.mechanics import Material
from gridfold.scene import SceneError, loads_scene
from gridfold.scene.build import build_setup

ELASTIC_SCENE = """
[geometry]
kind = "rectangle"
length = 1.0
core_depth = 0.5
cortex_thickness = 0.05
[grid]
cells_per_thickness = 1
[material]
beta = 10.0
[growth]
gamma_g = 1.0
core = "elastic"
[[effects]]
type = "cortex_growth_noise"
amplitude = 0.01
seed = 3
[run]
tau_end = 0.1
"""


def test_noise_perturbs_only_the_cortex_and_is_reproducible():
    grid = rectangle_grid(1.0, 0.5, 0.05, 2)
    model = GrowthModel(
        grid, Material(10), GrowthLaw(1.0, core="elastic"), [CortexGrowthNoise(0.01, 7)]
    )
    cortex = grid.cell_material == CORTEX
    g = model.cortex_growth_t(0.1)
    assert g.shape == (cortex.sum(),)
    assert np.all(np.abs(g - 1.1) <= 0.1 * 0.01 + 1e-15) and np.std(g) > 0
    again = GrowthModel(
        grid, Material(10), GrowthLaw(1.0, core="elastic"), [CortexGrowthNoise(0.01, 7)]
    )
    assert np.array_equal(again.cortex_growth_t(0.1), g)
    # the rates the explicit steppers see: d G_t / d tau of the cortex, nothing in the core
    zeros = np.zeros(grid.n_cells)
    _, rate_t = model.growth_rate(0.1, zeros, zeros, np.ones(grid.n_cells), np.ones(grid.n_cells))
    assert np.allclose(rate_t[cortex], (g - 1) / 0.1) and not rate_t[~cortex].any()
    assert Effect.registry["cortex_growth_noise"]().amplitude == 1e-3


def test_noise_rejects_bad_input():
    with pytest.raises(ValueError, match=r"cortex_growth_noise\.amplitude"):
        CortexGrowthNoise(1.5)
    grid = rectangle_grid(1.0, 0.5, 0.05, 1)
    with pytest.raises(ValueError, match="at most one effect may set the cortex growth"):
        GrowthModel(grid, Material(), GrowthLaw(1.0), [CortexGrowthNoise(), CortexGrowthPattern()])


def test_scene_with_an_elastic_core_accepts_the_noise_seed():
    scene = loads_scene(ELASTIC_SCENE)
    setup, _ = build_setup(scene)
    (effect,) = setup.effects
    assert isinstance(effect, CortexGrowthNoise) and effect.seed == 3
    with pytest.raises(SceneError, match="amplitude"):
        loads_scene(ELASTIC_SCENE.replace("amplitude = 0.01", "amplitude = 2.0"))
