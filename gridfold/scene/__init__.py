"""Scenes: the TOML description of one simulation case, validated before any work is done.

:mod:`~gridfold.scene.keys` holds what every key shares (its spec, the error, TOML values),
:mod:`~gridfold.scene.schema` the structure (one frozen dataclass per section, one per effect
type), :mod:`~gridfold.scene.validate` the checks, :mod:`~gridfold.scene.physics` the checks
against the grid the scene builds, :mod:`~gridfold.scene.size` the grid counted and its
memory estimated before building, :mod:`~gridfold.scene.resolved` the validated
:class:`Scene`, :mod:`~gridfold.scene.load` the readers, :mod:`~gridfold.scene.build` the
objects that simulate a scene, and ``presets/`` one TOML file per case of the paper.
"""

from .load import (
    apply_overrides,
    list_presets,
    load_scene,
    loads_scene,
    parse_override,
    preset_path,
    preset_text,
)
from .resolved import Scene
from .schema import (
    EFFECTS,
    SECTIONS,
    BandImperfection,
    Contact,
    CortexGrowthPattern,
    Effect,
    Geometry,
    Grid,
    Growth,
    HarmonicPerturbation,
    KeySpec,
    Material,
    Meta,
    Output,
    RandomPerturbation,
    Run,
    SceneError,
    Solver,
    TargetStressTracking,
    key_specs,
    key_table,
)

__all__ = [
    "EFFECTS",
    "SECTIONS",
    "BandImperfection",
    "Contact",
    "CortexGrowthPattern",
    "Effect",
    "Geometry",
    "Grid",
    "Growth",
    "HarmonicPerturbation",
    "KeySpec",
    "Material",
    "Meta",
    "Output",
    "RandomPerturbation",
    "Run",
    "Scene",
    "SceneError",
    "Solver",
    "TargetStressTracking",
    "apply_overrides",
    "key_specs",
    "key_table",
    "list_presets",
    "load_scene",
    "loads_scene",
    "parse_override",
    "preset_path",
    "preset_text",
]
