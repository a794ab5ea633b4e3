"""Tests of gridfold.scene: schema, validation, overrides and the paper's presets."""

import dataclasses
import json
import math

import pytest

from gridfold.scene import (
    EFFECTS,
    SECTIONS,
    BandImperfection,
    Geometry,
    Growth,
    Run,
    Scene,
    SceneError,
    key_specs,
    key_table,
    list_presets,
    load_scene,
    loads_scene,
    parse_override,
    preset_path,
    preset_text,
)
from gridfold.scene.schema import format_value

PAPER_PRESETS = {
    # name: (kind, gamma_g, paper_tau, cortex_thickness, effect types)
    "fig2_row1": ("rectangle", 2.5e-2, 0.060, 0.05, {"band_imperfection"}),
    "fig2_row2": ("rectangle", 2.5e-3, 0.035, 0.05, {"band_imperfection"}),
    "fig2_row3": ("rectangle", 2.5e-4, 0.014, 0.05, {"band_imperfection"}),
    "fig2_row4": ("rectangle", 2.5e-5, 0.008, 0.05, {"band_imperfection"}),
    "fig3a": ("rectangle", 2.5e-3, 0.035, 0.03, {"band_imperfection"}),
    "fig3b": ("rectangle", 2.5e-3, 0.035, 0.07, {"band_imperfection"}),
    "fig5_row1": (
        "rectangle",
        2.5e-2,
        0.059,
        0.05,
        {"band_imperfection", "target_stress_tracking"},
    ),
    "fig5_row2": (
        "rectangle",
        2.5e-3,
        0.034,
        0.05,
        {"band_imperfection", "target_stress_tracking"},
    ),
    "fig5_row3": (
        "rectangle",
        2.5e-4,
        0.013,
        0.05,
        {"band_imperfection", "target_stress_tracking"},
    ),
    "fig5_row4": (
        "rectangle",
        2.5e-5,
        0.0048,
        0.05,
        {"band_imperfection", "target_stress_tracking"},
    ),
    "fig6a": ("ellipse", 0.2, 0.6, 0.05, {"harmonic_perturbation"}),
    "fig6b": ("ellipsoid", 0.2, 1.25, 0.05, {"harmonic_perturbation"}),
    "fig7_row1": ("ellipse", 0.2, 0.9, 0.05, {"harmonic_perturbation", "target_stress_tracking"}),
    "fig7_row2": ("ellipse", 0.2, 0.6, 0.05, {"harmonic_perturbation", "target_stress_tracking"}),
    "fig7_row3": ("ellipse", 0.2, 1.2, 0.05, {"random_perturbation", "target_stress_tracking"}),
    "fig8_row1": ("ellipsoid", 0.5, 0.9, 0.05, {"harmonic_perturbation"}),
    "fig8_row2": ("ellipsoid", 0.2, 1.25, 0.05, {"harmonic_perturbation"}),
    "fig9_row1": ("ellipsoid", 0.5, 0.9, 0.05, {"harmonic_perturbation"}),
    "fig9_row2": ("ellipsoid", 0.2, 1.25, 0.05, {"harmonic_perturbation"}),
    "fig10_row1": ("ellipsoid", 0.5, 0.9, 0.05, {"harmonic_perturbation"}),
    "fig10_row2": ("ellipsoid", 0.2, 1.25, 0.05, {"harmonic_perturbation"}),
    "fig11_row1": ("ellipsoid", 0.5, 1.0, 0.05, {"cortex_growth_pattern"}),
    "fig11_row2": ("ellipsoid", 0.2, 1.25, 0.05, {"cortex_growth_pattern"}),
}
# (F0, k) of the harmonic perturbations (eq 15) in the captions of figs 6-10.
HARMONIC = {
    "fig6a": (10.0, 8),
    "fig6b": (10.0, 8),
    "fig7_row1": (10.0, 32),
    "fig7_row2": (10.0, 8),
    "fig8_row1": (10.0, 32),
    "fig8_row2": (10.0, 32),
    "fig9_row1": (10.0, 8),
    "fig9_row2": (10.0, 8),
    "fig10_row1": (50.0, 8),
    "fig10_row2": (50.0, 8),
}
SLAB_PRESETS = ["slab_isotropic", "slab_uniaxial"]  # 3D: not in the paper, no paper_tau
ALL_PRESETS = ["default", *PAPER_PRESETS, *SLAB_PRESETS]

MINIMAL = """
[geometry]
kind = "rectangle"

[growth]
gamma_g = 2.5e-3

[run]
tau_end = 0.035
"""


def raw_default():
    """The default preset as plain resolved data, to break in the tests."""
    return load_scene("default").to_dict()


# --- presets -------------------------------------------------------------------------------


def test_preset_list_is_complete():
    names = list_presets()
    assert set(names) == set(ALL_PRESETS)
    assert next(iter(names)) == "default"
    assert all(isinstance(d, str) and d for d in names.values())


@pytest.mark.parametrize("name", ALL_PRESETS)
def test_preset_loads_validates_and_round_trips(name):
    scene = load_scene(name)
    assert isinstance(scene, Scene)
    data = scene.to_dict()
    assert json.loads(json.dumps(data)) == data  # JSON-serializable
    assert Scene.from_dict(data) == scene
    assert Scene.from_dict(data).to_dict() == data
    assert loads_scene(scene.to_toml()) == scene
    assert scene.meta.description == list_presets()[name]
    if name in SLAB_PRESETS:
        assert scene.geometry.kind == "slab" and scene.meta.paper_tau is None
        return
    assert scene.meta.paper_tau is not None and scene.meta.paper_tau > 0
    if scene.geometry.kind == "rectangle":
        # run on until the folds are well developed, keeping the state at the paper's tau
        assert scene.run.stop_fold_amplitude == 1.0
        assert scene.run.tau_end > scene.meta.paper_tau
        assert scene.meta.paper_tau in scene.run.snapshots
    else:
        assert scene.run.tau_end == scene.meta.paper_tau
    assert preset_path(name).is_file()
    assert "[geometry]" in preset_text(name)


@pytest.mark.parametrize("name", list(PAPER_PRESETS))
def test_preset_has_the_paper_parameters(name):
    kind, gamma_g, tau, h, effects = PAPER_PRESETS[name]
    scene = load_scene(name)
    assert scene.geometry.kind == kind
    assert scene.growth.gamma_g == pytest.approx(gamma_g, rel=1e-12)
    assert scene.meta.paper_tau == pytest.approx(tau, rel=1e-12)
    assert scene.geometry.cortex_thickness == pytest.approx(h, rel=1e-12)
    assert {e.name for e in scene.effects} == effects
    assert scene.material.beta == 1.0
    assert scene.growth.core == "stress"
    assert scene.growth.target_radial == scene.growth.target_tangential == 0.0
    if kind == "rectangle":
        assert (scene.geometry.length, scene.geometry.core_depth) == (2.0, 1.0)
        band = scene.effect("band_imperfection")
        assert (band.half_width, band.duration, band.amplitude) == (0.05, 0.01, None)
        assert band.amplitude_for(scene.growth.gamma_g) == pytest.approx(1.0 / gamma_g)
    else:
        assert (scene.geometry.a, scene.geometry.b) == (1.2, 1.0)
    if name in HARMONIC:
        harmonic = scene.effect("harmonic_perturbation")
        assert (harmonic.amplitude, harmonic.mode, harmonic.duration) == (*HARMONIC[name], 0.1)
    if name == "fig7_row3":
        random = scene.effect("random_perturbation")
        assert (random.amplitude, random.duration) == (50.0, 0.1)
    if name.startswith("fig11"):
        pattern = scene.effect("cortex_growth_pattern")
        assert (pattern.amplitude, pattern.mode) == (0.1, 8)
    if "target_stress_tracking" in effects:
        assert scene.effect("target_stress_tracking").decay == 20.0


def test_default_is_fig2_row2_at_four_cells_per_thickness():
    default, fig = load_scene("default"), load_scene("fig2_row2")
    assert default.grid.cells_per_thickness == 4
    strip = {"meta", "grid"}
    assert {k: v for k, v in default.to_dict().items() if k not in strip} == {
        k: v for k, v in fig.to_dict().items() if k not in strip
    }


@pytest.mark.parametrize("name", ["fig2_row5", "fig_2_row1", "nonsense"])
def test_unknown_preset(name):
    with pytest.raises(SceneError) as err:
        load_scene(name)
    message = str(err.value)
    assert name in message
    assert "fig2_row1" in message and "default" in message  # lists the presets
    with pytest.raises(SceneError):
        preset_path(name)


def test_unknown_preset_suggests_close_name():
    with pytest.raises(SceneError, match="did you mean 'fig2_row1'"):
        preset_text("fig2_rw1")


# --- schema --------------------------------------------------------------------------------


def test_every_key_has_description_and_type():
    classes = [*SECTIONS.values(), *EFFECTS.values()]
    for cls in classes:
        assert dataclasses.is_dataclass(cls)
        for spec in key_specs(cls).values():
            assert spec.description, spec.name
            assert spec.type in {"float", "int", "str", "bool", "floats"}, spec.name
            assert spec.allowed()
    paths = {row["path"] for row in key_table()}
    assert {"growth.gamma_g", "geometry.kind", "run.tau_end", "solver.linear_solver"} <= paths
    assert "effects[type=harmonic_perturbation].mode" in paths


def test_minimal_scene_gets_documented_defaults():
    scene = loads_scene(MINIMAL)
    geo, grid = scene.geometry, scene.grid
    assert (geo.length, geo.core_depth, geo.cortex_thickness) == (2.0, 1.0, 0.05)
    assert (geo.a, geo.b, geo.inner_radius) == (1.2, 1.0, 0.2)
    assert (grid.cells_per_thickness, grid.grading, grid.aspect_ratio) == (4, 1.1, 1.0)
    assert (scene.material.beta, scene.material.bulk_ratio) == (1.0, 100.0)
    assert scene.growth.core == "stress"
    assert scene.solver.stepper == "implicit-bdf2"  # from solver.preset = "default"
    assert scene.solver.linear_solver == "auto"
    assert (scene.solver.tolerance, scene.solver.dt_initial, scene.solver.dt_max) == (
        1e-3,
        1e-3,
        0.05,
    )
    assert scene.run.snapshots == ()
    assert scene.run.stop_fold_amplitude is None
    assert scene.run.checkpoint_every == 10
    out = scene.output
    assert (out.paraview, out.figures, out.animation) == (True, True, False)
    assert scene.effects == ()


@pytest.mark.parametrize(
    ("name", "defaults"),
    [
        (
            "band_imperfection",
            {"half_width": 0.05, "shape": "line", "duration": 0.01, "amplitude": None},
        ),
        ("harmonic_perturbation", {"amplitude": 10.0, "mode": 8, "duration": 0.1, "mode_y": 0}),
        ("random_perturbation", {"amplitude": 50.0, "seed": 0, "duration": 0.1}),
        ("target_stress_tracking", {"decay": 20.0}),
        ("cortex_growth_pattern", {"amplitude": 0.1, "mode": 8}),
    ],
)
def test_effect_defaults(name, defaults):
    scene = loads_scene(MINIMAL + f'\n[[effects]]\ntype = "{name}"\n')
    assert dataclasses.asdict(scene.effect(name)) == defaults
    assert scene.to_dict()["effects"] == [{"type": name, **defaults}]


def test_int_accepted_as_float_and_stored_as_float():
    scene = loads_scene(MINIMAL.replace("gamma_g = 2.5e-3", "gamma_g = 1"))
    assert scene.growth.gamma_g == 1.0 and isinstance(scene.growth.gamma_g, float)


def test_direct_construction_is_validated():
    scene = Scene(Geometry("rectangle"), Growth(gamma_g=1), Run(tau_end=1))
    assert isinstance(scene.growth.gamma_g, float)
    with pytest.raises(SceneError, match=r"growth\.gamma_g = -1\.0"):
        Scene(Geometry("rectangle"), Growth(gamma_g=-1.0), Run(tau_end=1))
    with pytest.raises(SceneError, match=r"effects\.0\.half_width = 2\.0"):
        Scene(
            Geometry("rectangle"),
            Growth(gamma_g=1.0),
            Run(tau_end=1.0),
            effects=(BandImperfection(half_width=2.0),),
        )


def test_snapshots_sorted():
    scene = load_scene("fig7_row1", ["run.snapshots=[0.5, 0.1, 0.5]"])
    assert scene.run.snapshots == (0.1, 0.5)


# --- bad input -----------------------------------------------------------------------------


def _with(path, value):
    """The default scene's data with one key set (a missing section is created)."""
    data = raw_default()
    *parents, last = path
    node = data
    for p in parents:
        node = node.setdefault(p, {}) if isinstance(node, dict) else node[p]
    node[last] = value
    return data


def _without(path):
    data = raw_default()
    *parents, last = path
    node = data
    for p in parents:
        node = node[p]
    del node[last]
    return data


BAD = {
    # id: (data, key path in the message, value text in the message, other text)
    "unknown key": (_with(("growth", "gama_g"), 1e-3), "growth.gama_g", "0.001", "growth.gamma_g"),
    "unknown key elsewhere": (
        _with(("grid", "tau_end"), 1.0),
        "grid.tau_end",
        "1.0",
        "run.tau_end",
    ),
    "unknown section": (_with(("grwoth", "gamma_g"), 1e-3), "grwoth", "gamma_g", "'growth'"),
    "missing gamma_g": (_without(("growth", "gamma_g")), "growth.gamma_g", "", "missing"),
    "missing kind": (_without(("geometry", "kind")), "geometry.kind", "", "missing"),
    "missing tau_end": (_without(("run", "tau_end")), "run.tau_end", "", "missing"),
    "missing effect type": (_without(("effects", 0, "type")), "effects.0.type", "", "missing"),
    "wrong type str": (_with(("growth", "gamma_g"), "fast"), "growth.gamma_g", '"fast"', "number"),
    "bool for number": (_with(("growth", "gamma_g"), True), "growth.gamma_g", "true", "boolean"),
    "bool for int": (
        _with(("grid", "cells_per_thickness"), True),
        "grid.cells_per_thickness",
        "true",
        "integer",
    ),
    "float for int": (
        _with(("grid", "cells_per_thickness"), 4.5),
        "grid.cells_per_thickness",
        "4.5",
        "integer",
    ),
    "int for bool": (_with(("output", "paraview"), 1), "output.paraview", "1", "true or false"),
    "removed key": (_with(("output", "fields"), True), "output.fields", "true", "always written"),
    "section not a table": (_with(("growth",), 5), "growth", "5", "table"),
    "bad choice": (_with(("geometry", "kind"), "rect"), "geometry.kind", '"rect"', "rectangle"),
    "bad stepper": (_with(("solver", "stepper"), "bdf"), "solver.stepper", '"bdf"', "runge-kutta"),
    "negative thickness": (
        _with(("geometry", "cortex_thickness"), -0.05),
        "geometry.cortex_thickness",
        "-0.05",
        "> 0",
    ),
    "gamma_g zero": (_with(("growth", "gamma_g"), 0.0), "growth.gamma_g", "0.0", "> 0"),
    "gamma_g negative": (_with(("growth", "gamma_g"), -2.5e-3), "growth.gamma_g", "-0.0025", "> 0"),
    "not finite": (_with(("run", "tau_end"), math.inf), "run.tau_end", "inf", "finite"),
    "grading below 1": (_with(("grid", "grading"), 0.9), "grid.grading", "0.9", ">= 1"),
    "cortex thicker than rectangle": (
        _with(("geometry", "cortex_thickness"), 1.0),
        "geometry.cortex_thickness",
        "1.0",
        "core_depth",
    ),
    "key for another kind": (_with(("geometry", "a"), 2.0), "geometry.a", "2.0", "ellipse"),
    "unknown effect type": (
        _with(("effects", 0, "type"), "band"),
        "effects.0.type",
        '"band"',
        "harmonic_perturbation, random_perturbation",
    ),
    "unknown effect key": (
        _with(("effects", 0, "half_widht"), 0.1),
        "effects.0.half_widht",
        "0.1",
        "effects.0.half_width",
    ),
    "half_width too large": (
        _with(("effects", 0, "half_width"), 1.0),
        "effects.0.half_width",
        "1.0",
        "length / 2",
    ),
    "zero duration": (_with(("effects", 0, "duration"), 0.0), "effects.0.duration", "0.0", "> 0"),
    "snapshot after end": (
        _with(("run", "snapshots"), [0.01, 1.5]),
        "run.snapshots.1",
        "1.5",
        "tau_end",
    ),
    "dt_initial > dt_max": (
        _with(("solver", "dt_initial"), 0.1),
        "solver.dt_initial",
        "0.1",
        "dt_max",
    ),
    "dt_min > dt_initial": (
        _with(("solver", "dt_min"), 0.01),
        "solver.dt_min",
        "0.01",
        "dt_initial",
    ),
    "effects not array": (_with(("effects",), {"type": "x"}), "effects", '"x"', "array"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_raises_scene_error_naming_key_and_value(case):
    data, path, value, other = BAD[case]
    with pytest.raises(SceneError) as err:
        Scene.from_dict(data, source="case.toml")
    message = str(err.value)
    assert isinstance(err.value, ValueError)
    assert path in message
    assert value in message
    assert other in message
    assert message.startswith("case.toml: ")
    assert err.value.path == path


def test_unknown_key_suggests_nearest():
    with pytest.raises(SceneError, match=r"did you mean 'growth\.gamma_g'\?"):
        loads_scene(MINIMAL.replace("gamma_g", "gama_g"))


def test_unknown_effect_type_lists_valid_types():
    with pytest.raises(SceneError) as err:
        loads_scene(MINIMAL + '\n[[effects]]\ntype = "wrinkle"\n')
    assert all(name in str(err.value) for name in EFFECTS)
    assert "effects.0.type" in str(err.value) and '"wrinkle"' in str(err.value)


def test_duplicate_effect():
    text = MINIMAL + '\n[[effects]]\ntype = "harmonic_perturbation"\n' * 2
    with pytest.raises(SceneError, match=r"effects\.1\.type = \"harmonic_perturbation\".*dupl"):
        loads_scene(text)


@pytest.mark.parametrize(
    "effect",
    ["band_imperfection", "harmonic_perturbation", "random_perturbation", "target_stress_tracking"],
)
def test_core_growth_effect_with_elastic_core(effect):
    text = MINIMAL.replace("gamma_g = 2.5e-3", 'gamma_g = 2.5e-3\ncore = "elastic"')
    with pytest.raises(SceneError) as err:
        loads_scene(text + f'\n[[effects]]\ntype = "{effect}"\n')
    assert "effects.0.type" in str(err.value)
    assert f'"{effect}"' in str(err.value)
    assert "elastic" in str(err.value)


@pytest.mark.parametrize(
    ("setting", "named"),
    [
        ('[growth]\ncore = "elastic"', 'growth.core = "elastic"'),
        ('[solver]\nstepper = "runge-kutta"', "solver.stepper = 'runge-kutta'"),
    ],
)
def test_onset_spectrum_needs_a_stress_core_and_the_implicit_stepper(setting, named):
    text = MINIMAL.replace("tau_end = 0.035", "tau_end = 0.035\nonset_spectrum = true")
    assert loads_scene(text).run.onset_spectrum is True  # BDF2, the default stepper
    backward_euler = loads_scene(text, ["solver.stepper='implicit-growth'"])
    assert backward_euler.run.onset_spectrum is True
    assert loads_scene(MINIMAL).run.onset_spectrum is False  # off unless a scene names it
    section, line = setting.split("\n")
    text = text.replace(section, f"{section}\n{line}") if section in text else text + setting
    with pytest.raises(SceneError) as err:
        loads_scene(text)
    assert "run.onset_spectrum = true" in str(err.value)
    assert named in str(err.value)


def test_cortex_pattern_fits_elastic_core():
    text = MINIMAL.replace("gamma_g = 2.5e-3", 'gamma_g = 2.5e-3\ncore = "elastic"')
    scene = loads_scene(text + '\n[[effects]]\ntype = "cortex_growth_pattern"\n')
    assert scene.effect("cortex_growth_pattern").mode == 8


@pytest.mark.parametrize(
    ("name", "overrides", "path", "value"),
    [
        ("fig7_row1", ["geometry.cortex_thickness=0.9"], "geometry.cortex_thickness", "0.9"),
        ("fig7_row1", ["geometry.inner_radius=0.96"], "geometry.cortex_thickness", "0.05"),
        ("fig7_row1", ["geometry.length=3"], "geometry.length", "3.0"),
        (
            "fig8_row1",
            ["effects.1.type=band_imperfection", "effects.1.half_width=3.5"],
            "effects.1.half_width",
            "3.5",
        ),
        ("fig11_row1", ["effects.0.amplitude=1.0"], "effects.0.amplitude", "1.0"),
        ("fig7_row1", ["effects.0.mode=0"], "effects.0.mode", "0"),
        ("fig7_row3", ["effects.0.seed=-1"], "effects.0.seed", "-1"),
    ],
)
def test_curved_geometry_rules(name, overrides, path, value):
    with pytest.raises(SceneError) as err:
        load_scene(name, overrides)
    assert path in str(err.value) and value in str(err.value)


def test_band_on_curved_kind_in_radians():
    overrides = ["effects.1.type=band_imperfection", "effects.1.half_width=3"]
    scene = load_scene("fig8_row1", overrides)
    assert scene.effect("band_imperfection").half_width == 3.0


def test_changing_effect_type_keeps_keys_checked():
    with pytest.raises(SceneError, match=r"effects\.0\.mode = 32: unknown key.*band_imperfection"):
        load_scene("fig8_row1", ["effects.0.type=band_imperfection"])


def test_bad_toml_and_missing_file(tmp_path):
    with pytest.raises(SceneError, match="not valid TOML"):
        loads_scene("[growth\ngamma_g = 1")
    with pytest.raises(SceneError, match="not found"):
        load_scene(tmp_path / "none.toml")


def test_load_from_file(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(preset_text("fig5_row3"), encoding="utf-8")
    assert load_scene(path) == load_scene("fig5_row3") == load_scene(str(path))
    path.write_text(MINIMAL.replace("2.5e-3", "-1"), encoding="utf-8")
    with pytest.raises(SceneError, match=r"case\.toml: growth\.gamma_g = -1\.0"):
        load_scene(path)


# --- overrides -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "path", "value"),
    [
        ("growth.gamma_g=2.5e-4", ("growth", "gamma_g"), 2.5e-4),
        ("effects.0.amplitude=5", ("effects", 0, "amplitude"), 5),
        ("growth.core=elastic", ("growth", "core"), "elastic"),
        ('growth.core="elastic"', ("growth", "core"), "elastic"),
        ("output.animation=true", ("output", "animation"), True),
        ("run.snapshots=[0.1, 0.2]", ("run", "snapshots"), [0.1, 0.2]),
        ("run.stop_fold_amplitude=null", ("run", "stop_fold_amplitude"), None),
        (" grid.cells_per_thickness = 8 ", ("grid", "cells_per_thickness"), 8),
        ("meta.description=a b = c", ("meta", "description"), "a b = c"),
    ],
)
def test_parse_override(text, path, value):
    assert parse_override(text) == (path, value)


@pytest.mark.parametrize(
    "text",
    [
        "growth.gamma_g",
        "growth",
        "=1",
        "growth.gamma_g=",
        "growth..gamma_g=1",
        "growth.gamma_g.x=1",
        "effects.amplitude=5",
        "effects.x.amplitude=5",
        "effects.0=5",
        "0.gamma_g=1",
        "gro wth.gamma_g=1",
    ],
)
def test_bad_override_syntax(text):
    with pytest.raises(SceneError) as err:
        parse_override(text)
    assert repr(text) in str(err.value)
    with pytest.raises(SceneError):
        load_scene("default", [text])


def test_overrides_apply():
    scene = load_scene("default", ["growth.gamma_g=2.5e-4", "effects.0.amplitude=5"])
    assert scene.growth.gamma_g == 2.5e-4
    assert scene.effect("band_imperfection").amplitude == 5.0
    assert scene.effect("band_imperfection").amplitude_for(scene.growth.gamma_g) == 5.0
    assert load_scene("default").effect("band_imperfection").amplitude is None


def test_override_appends_effect():
    scene = load_scene("default", ["effects.1.type=target_stress_tracking", "effects.1.decay=10"])
    assert scene.effect("target_stress_tracking").decay == 10.0
    assert scene == load_scene(
        "fig5_row2",
        [
            "grid.cells_per_thickness=4",
            "effects.1.decay=10",
            "meta.description=" + scene.meta.description,
            "meta.paper_tau=0.035",
            "run.snapshots=[0.035]",
        ],
    )


@pytest.mark.parametrize(
    ("override", "path", "value"),
    [
        ("growth.gamma_g=-2.5e-4", "growth.gamma_g", "-0.00025"),
        ("growth.gamma_g=true", "growth.gamma_g", "true"),
        ("growth.gama_g=2.5e-4", "growth.gama_g", "0.00025"),
        ("effects.0.amplitude=fast", "effects.0.amplitude", '"fast"'),
        ("effects.0.half_width=2", "effects.0.half_width", "2.0"),
        ("effects.3.amplitude=5", "effects.3", "5"),
        ("effects.1.type=band_imperfection", "effects.1.type", '"band_imperfection"'),
    ],
)
def test_overrides_are_validated(override, path, value):
    with pytest.raises(SceneError) as err:
        load_scene("default", [override])
    assert path in str(err.value) and value in str(err.value)


def test_override_error_names_the_override():
    with pytest.raises(SceneError, match=r"from override 'growth\.gamma_g=0'"):
        load_scene("default", ["growth.gamma_g=0"])


@pytest.mark.parametrize(
    ("value", "text"),
    [(None, "null"), (True, "true"), ("a", '"a"'), (0.5, "0.5"), ([1, 2.5], "[1, 2.5]")],
)
def test_format_value(value, text):
    assert format_value(value) == text


# --- accuracy presets ([grid] preset, [solver] preset) -------------------------------------


@pytest.mark.parametrize("name", ["quick", "default", "publication"])
def test_accuracy_presets_supply_resolution_and_tolerance(name):
    from gridfold.scene.schema import GRID_PRESETS, SOLVER_PRESETS

    scene = loads_scene(MINIMAL, [f"grid.preset={name!r}", f"solver.preset={name!r}"])
    assert scene.grid.preset == scene.solver.preset == name
    assert scene.grid.cells_per_thickness == GRID_PRESETS[name]["cells_per_thickness"]
    assert scene.solver.tolerance == SOLVER_PRESETS[name]["tolerance"]
    assert scene.solver.stepper == SOLVER_PRESETS[name]["stepper"]


def test_accuracy_presets_order_and_default():
    from gridfold.scene.schema import GRID_PRESETS, SOLVER_PRESETS

    cells = [GRID_PRESETS[n]["cells_per_thickness"] for n in ("quick", "default", "publication")]
    tols = [SOLVER_PRESETS[n]["tolerance"] for n in ("quick", "default", "publication")]
    assert cells == sorted(cells) and tols == sorted(tols, reverse=True)
    scene = loads_scene(MINIMAL)
    assert (scene.grid.preset, scene.solver.preset) == ("default", "default")
    assert scene.grid.cells_per_thickness == GRID_PRESETS["default"]["cells_per_thickness"]
    assert scene.solver.tolerance == SOLVER_PRESETS["default"]["tolerance"]


def test_explicit_keys_win_over_accuracy_presets():
    scene = loads_scene(
        MINIMAL,
        [
            "grid.preset='publication'",
            "grid.cells_per_thickness=3",
            "solver.preset='quick'",
            "solver.tolerance=5e-4",
            "solver.stepper='implicit-growth'",
        ],
    )
    assert (scene.grid.cells_per_thickness, scene.solver.tolerance) == (3, 5e-4)
    assert scene.solver.stepper == "implicit-growth"  # backward Euler stays selectable
    assert (scene.grid.preset, scene.solver.preset) == ("publication", "quick")


def test_accuracy_presets_round_trip_resolved():
    scene = loads_scene(MINIMAL, ["grid.preset='quick'", "solver.preset='publication'"])
    data = scene.to_dict()
    assert data["grid"]["preset"] == "quick"
    assert data["grid"]["cells_per_thickness"] == scene.grid.cells_per_thickness  # resolved
    assert data["solver"]["tolerance"] == scene.solver.tolerance
    assert data["solver"]["stepper"] == scene.solver.stepper == "implicit-bdf2"
    assert Scene.from_dict(data) == scene
    assert Scene.from_dict(json.loads(json.dumps(data))) == scene
    assert loads_scene(scene.to_toml()) == scene


def test_direct_construction_applies_accuracy_presets():
    from gridfold.scene.schema import GRID_PRESETS, Geometry, Grid, Growth, Run

    scene = Scene(
        geometry=Geometry(kind="rectangle"),
        growth=Growth(gamma_g=2.5e-3),
        run=Run(tau_end=0.035),
        grid=Grid(preset="quick"),
    )
    assert scene.grid.cells_per_thickness == GRID_PRESETS["quick"]["cells_per_thickness"]
    assert scene.solver.tolerance is not None


def test_unknown_accuracy_preset_is_rejected():
    with pytest.raises(SceneError) as err:
        loads_scene(MINIMAL, ["grid.preset='fast'"])
    assert err.value.path == "grid.preset"
    assert "quick" in str(err.value)


# --- every problem at once; preset notes; strings that round-trip -------------------------


def test_validation_reports_every_problem_at_once():
    data = _with(("growth", "gamma_g"), -1.0)
    data["solver"]["dt_max"] = "fast"
    data["run"]["tau_end"] = 0.0
    data["effects"][0]["half_width"] = 5.0
    data["grid"]["grading"] = 0.5
    data["bogus"] = {}
    with pytest.raises(SceneError) as err:
        Scene.from_dict(data, source="case.toml")
    lines = str(err.value).splitlines()
    assert lines[0] == "case.toml: 6 problems:"
    paths = [p for p, _, _ in err.value.problems]
    expected = {
        "growth.gamma_g",
        "solver.dt_max",
        "run.tau_end",
        "effects.0.half_width",
        "grid.grading",
        "bogus",
    }
    assert set(paths) == expected and len(paths) == 6
    for path in expected:  # one line each, naming the key
        assert sum(line.strip().startswith(f"{path} = ") for line in lines[1:]) == 1


def test_a_bad_key_is_not_reported_again_by_a_rule_that_reads_it():
    # dt_initial is bad by itself: the dt_initial <= dt_max rule must not add a second line
    with pytest.raises(SceneError) as err:
        loads_scene(MINIMAL, ["solver.dt_initial=-1", "solver.dt_max=1e-3"])
    assert [p for p, _, _ in err.value.problems] == ["solver.dt_initial"]


def test_each_override_is_named_in_its_own_line():
    with pytest.raises(SceneError) as err:
        load_scene("default", ["growth.gamma_g=0", "run.tau_end=-1"])
    lines = str(err.value).splitlines()[1:]
    assert any("growth.gamma_g" in ln and "override 'growth.gamma_g=0'" in ln for ln in lines)
    assert any("run.tau_end" in ln and "override 'run.tau_end=-1'" in ln for ln in lines)


def test_removed_key_says_why():
    with pytest.raises(SceneError, match=r"output\.fields = true: unknown key \(removed: fields"):
        load_scene("default", ["output.fields=true"])


def test_default_preset_follows_grid_preset():
    assert load_scene("default", ["grid.preset=quick"]).grid.cells_per_thickness == 2
    assert load_scene("default").grid.cells_per_thickness == 4


def test_preset_overridden_by_explicit_key_is_noted():
    scene = load_scene("fig2_row2", ["grid.preset=publication"])  # pins cells_per_thickness = 6
    assert scene.grid.cells_per_thickness == 6
    assert any(
        "grid.cells_per_thickness = 6" in n and 'grid.preset = "publication"' in n and "8" in n
        for n in scene.notes
    )
    assert not load_scene("fig2_row2").notes  # no preset asked for: nothing overridden
    assert not load_scene("fig6a", ["grid.preset=publication"]).notes  # the preset applies


@pytest.mark.parametrize(
    "text",
    ["line one\nline two", 'quote " and \\ backslash', "tab\tand\rreturn", "\x00\x1b\x7f", "ünï"],
)
def test_strings_with_control_characters_round_trip(text):
    scene = load_scene("default")
    scene = dataclasses.replace(scene, meta=dataclasses.replace(scene.meta, description=text))
    again = loads_scene(scene.to_toml())
    assert again.meta.description == text
    assert again == scene
