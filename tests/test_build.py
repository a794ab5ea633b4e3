"""From scenes to simulations: every preset builds; absent effects are never constructed."""

import time

import numpy as np
import pytest

from gridfold import growth
from gridfold.growth import ImplicitGrowthStep
from gridfold.mechanics import HyperelasticOperator
from gridfold.scene import Scene, SceneError, list_presets, load_scene
from gridfold.scene.build import build_effects, build_setup


@pytest.mark.parametrize("name", list(list_presets()))
def test_every_preset_builds(name):
    scene = load_scene(name)
    setup, settings = build_setup(scene)
    assert setup.grid.n_cells > 0
    assert settings.tau_end == scene.run.tau_end
    assert [e.type for e in setup.effects] == [e.name for e in scene.effects]


def test_scene_and_growth_effect_defaults_agree():
    """The scene's effect entries are derived from the growth effects: same keys, same
    defaults, and building one gives the growth effect with its parameters."""
    import dataclasses

    from gridfold.scene import EFFECTS

    for name, scene_cls in EFFECTS.items():
        growth_cls = growth.Effect.registry[name]
        for f in dataclasses.fields(scene_cls):
            assert getattr(growth_cls, f.name) == f.default, (name, f.name)
        assert [f.name for f in dataclasses.fields(scene_cls)] == [
            f.name for f in dataclasses.fields(growth_cls)
        ]
        built = scene_cls().growth_effect()
        assert type(built) is growth_cls and built == growth_cls()


def test_run_settings_come_from_the_scene_sections():
    """Every run setting is read from [solver] or [run] by name; a missing one is an error."""
    import dataclasses

    from gridfold.simulation import RunSettings

    scene = load_scene("default", ["solver.dt_max=0.02", "run.stability_every=3"])
    _, settings = build_setup(scene)
    for f in dataclasses.fields(RunSettings):
        if not f.metadata.get("runtime"):
            section = scene.solver if hasattr(scene.solver, f.name) else scene.run
            assert getattr(settings, f.name) == getattr(section, f.name), f.name
    assert settings.dt_max == 0.02 and settings.stability_every == 3
    with pytest.raises(TypeError, match="tau_end"):
        RunSettings.from_sections(scene.solver)


@pytest.mark.parametrize(
    "absent", ["band_imperfection", "target_stress_tracking", "harmonic_perturbation"]
)
def test_an_absent_effect_is_never_constructed(absent, monkeypatch):
    """Constructing the effect raises; building and stepping a scene without it works, and
    the step gets empty arrays for the hooks nobody asked for."""
    cls = growth.Effect.registry[absent]

    def forbidden(self, *args, **kwargs):
        raise AssertionError(f"{absent} was constructed")

    monkeypatch.setattr(cls, "__init__", forbidden)
    data = load_scene("default", ["grid.cells_per_thickness=1"]).to_dict()
    if absent == "band_imperfection":
        data["effects"] = [{"type": "cortex_growth_pattern"}]
    scene = Scene.from_dict(data)
    setup, _ = build_setup(scene)
    op = HyperelasticOperator(setup.grid, setup.material, setup.conditions)
    model = growth.GrowthModel(setup.grid, setup.material, setup.law, setup.effects)
    step = ImplicitGrowthStep(op, model)
    step.prepare(np.zeros((setup.grid.n_cells, 2)), 0.005, 0.005)
    assert step.target_tangential_cells.size == 0
    if absent == "band_imperfection":
        assert step.source_increment.size == 0
    # the patch is live: asking for the effect does construct it
    with pytest.raises(AssertionError, match="was constructed"):
        build_effects(load_scene("fig5_row2" if absent != "harmonic_perturbation" else "fig7_row2"))


@pytest.mark.parametrize("name", list(list_presets()))
def test_every_preset_runs(name, tmp_path):
    """A few steps of each preset on its coarsest grid: the scene builds, the stepper
    advances and the outputs are written (the full runs are in docs/)."""
    from gridfold.cli import main

    out = tmp_path / name
    code = main(
        [
            "run",
            name,
            "--out",
            str(out),
            "--no-progress",
            "--set",
            "grid.cells_per_thickness=1",
            "--set",
            "run.tau_end=0.004",
            "--set",
            "run.snapshots=[]",
            "--set",
            "output.paraview=false",
            "--set",
            "output.figures=false",
        ]
    )
    assert code == 0
    assert (out / "summary.json").exists() and (out / "fields.h5").exists()


def test_grid_preset_sets_the_built_resolution():
    """A scene without cells_per_thickness builds the grid its [grid] preset names."""
    from gridfold.scene import loads_scene
    from gridfold.scene.schema import GRID_PRESETS

    text = '[geometry]\nkind = "rectangle"\n[growth]\ngamma_g = 2.5e-3\n[run]\ntau_end = 0.01\n'
    quick = build_setup(loads_scene(text, ["grid.preset='quick'"]))[0].grid
    n = GRID_PRESETS["quick"]["cells_per_thickness"]
    explicit = build_setup(loads_scene(text, [f"grid.cells_per_thickness={n}"]))[0].grid
    assert quick.node_positions.shape == explicit.node_positions.shape
    default = build_setup(loads_scene(text))[0].grid
    assert default.node_positions.shape[0] > quick.node_positions.shape[0]
    tol = build_setup(loads_scene(text, ["solver.preset='publication'"]))[1].tolerance
    assert tol == 3e-4


def test_build_refuses_a_grid_larger_than_memory_at_once():
    """Through the API too (build_setup): counted from the scene, nothing allocated."""
    scene = load_scene("default", ["grid.aspect_ratio=1e-6"])  # 80 million cells along
    start = time.perf_counter()
    with pytest.raises(SceneError, match="too large for this machine"):
        build_setup(scene)
    assert time.perf_counter() - start < 1.0


@pytest.mark.parametrize(
    ("name", "rule", "n_gauss"),
    [("default", "1x2", 2), ("fig7_row2", "2x2", 4), ("fig8_row1", "2x2", 4)],
)
def test_auto_quadrature_is_1x2_on_the_rectangle_and_2x2_on_the_curved_grids(name, rule, n_gauss):
    """grid.quadrature = "auto": the operator of a run integrates the rectangle's cells with
    one point along the surface, the ellipse's and the meridian's with 2x2; a rule asked for
    is what the operator gets."""
    from gridfold.growth import GrowthModel, StressDrivenGrowth

    asked_rules = [("auto", rule, n_gauss), ("2x2", "2x2", 4)]
    if name != "fig8_row1":
        asked_rules.append(("1x2", "1x2", 2))
    for asked, expected, points in asked_rules:
        setup, _ = build_setup(load_scene(name, [f"grid.quadrature={asked!r}"]))
        assert setup.quadrature == expected
        model = GrowthModel(setup.grid, setup.material, setup.law, setup.effects)
        op = StressDrivenGrowth(model, setup.conditions, quadrature=setup.quadrature).op
        assert (op.quadrature, op.geometry.n_gauss) == (expected, points)


@pytest.mark.parametrize(
    ("name", "value"),
    [("fig8_row1", "1x2"), ("slab_uniaxial", "1x2"), ("slab_uniaxial", "2x2"), ("default", "3x3")],
)
def test_a_quadrature_the_grid_has_not_is_refused_naming_the_key(name, value):
    with pytest.raises(SceneError, match=r"grid\.quadrature") as err:
        load_scene(name, [f"grid.quadrature={value!r}"])
    assert value in str(err.value)


def test_an_axisymmetric_operator_refuses_the_1x2_rule():
    """The meridian's mean dilatation needs r dA integrated exactly (2x2)."""
    setup, _ = build_setup(load_scene("fig8_row1"))
    with pytest.raises(ValueError, match="plane-strain grids"):
        HyperelasticOperator(setup.grid, setup.material, setup.conditions, quadrature="1x2")
