"""The scene structure: one frozen dataclass per TOML section, one per effect type.

Every key is a dataclass field (made by :func:`gridfold.scene.keys.key`) whose metadata (read
into a :class:`~gridfold.scene.keys.KeySpec`) holds its one-line description, its allowed
range and, for geometry keys, the kinds it applies to. The field's annotation gives its type
and the field's default its default, so the dataclasses are the single source of truth for
validation (:mod:`gridfold.scene.validate`), for the resolved scene written with each run
(:mod:`gridfold.scene.resolved`), and for the key reference (:func:`key_table`). The effects'
keys are the fields of :mod:`gridfold.growth.effects`; the choices of the stepper, the linear
solver and the effect type come from their registries.

Adding a section: its dataclass here, its entry in :data:`SECTIONS` and :data:`SECTION_ORDER`,
and its field on :class:`gridfold.scene.Scene`.

Types: ``float`` accepts TOML floats and integers (stored as float), never booleans; ``int``
accepts integers only; ``bool`` accepts booleans only; ``X | None`` may be omitted or null;
``tuple[float, ...]`` is a TOML array of numbers.

Equation numbers refer to the paper (docs: cortical-folding-stress-dependent-growth).
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

from .. import growth
from ..mechanics import LinearSolver
from ..simulation import STEPPERS as SUPPORTED_STEPPERS
from .keys import KeySpec, SceneError, format_value, key

__all__ = [
    "CURVED_KINDS",
    "EFFECTS",
    "FLAT_KINDS",
    "GEOMETRY_KINDS",
    "GRID_PRESETS",
    "LINEAR_SOLVERS",
    "SECTIONS",
    "SECTION_ORDER",
    "SOLVER_PRESETS",
    "STEPPERS",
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
    "SceneError",
    "Solver",
    "TargetStressTracking",
    "format_value",
    "key_specs",
    "key_table",
]

GEOMETRY_KINDS = ("rectangle", "ellipse", "ellipsoid", "slab")
CURVED_KINDS = ("ellipse", "ellipsoid")
FLAT_KINDS = ("rectangle", "slab")
"""The kinds with a flat cortex: length and core depth, bottom fixed."""


_SLAB = ("slab",)


@dataclass(frozen=True)
class Meta:
    """[meta]: what the scene is."""

    section: ClassVar[str] = "meta"
    description: str = key("one-line description of the case", "")
    paper_tau: float | None = key(
        "scaled time τ at which the paper shows the case (a record for comparisons, read by "
        "scripts/reproduce_*.py; the run itself does not use it: see run.tau_end, "
        "run.snapshots)",
        None,
        ge=0,
    )


@dataclass(frozen=True)
class Geometry:
    """[geometry]: the domain (paper: rectangle L=2, H=1; ellipse/ellipsoid A=1.2, B=1.0;
    the slab is the rectangle's 3D counterpart, docs/three-dimensions.md)."""

    section: ClassVar[str] = "geometry"
    kind: Literal["rectangle", "ellipse", "ellipsoid", "slab"] = key(
        "domain: plane-strain rectangle, plane-strain ellipse, axisymmetric ellipsoid, or 3D "
        "slab (a box with the cortex on top)"
    )
    length: float = key("rectangle or slab length L (x)", 2.0, gt=0, applies_to=FLAT_KINDS)
    width: float = key("slab width W (y)", 2.0, gt=0, applies_to=_SLAB)
    core_depth: float = key(
        "rectangle or slab core (foundation) depth H below the cortex",
        1.0,
        gt=0,
        applies_to=FLAT_KINDS,
    )
    sides: Literal["symmetric", "periodic"] = key(
        "slab side walls: zero normal displacement, or periodic in x and y",
        "symmetric",
        applies_to=_SLAB,
    )
    cortex_thickness: float = key("cortex thickness h", 0.05, gt=0)
    a: float = key(
        "semi-axis A (x on the ellipse, z on the ellipsoid's axis)",
        1.2,
        gt=0,
        applies_to=CURVED_KINDS,
    )
    b: float = key(
        "semi-axis B (y on the ellipse, radial on the ellipsoid)",
        1.0,
        gt=0,
        applies_to=CURVED_KINDS,
    )
    inner_radius: float = key(
        "fraction of the semi-axes where the core ends (inner boundary)",
        0.2,
        gt=0,
        lt=1,
        applies_to=CURVED_KINDS,
    )

    @property
    def curved(self) -> bool:
        return self.kind in CURVED_KINDS


#: What ``[grid] preset`` supplies, for keys the scene leaves out (or null). Measured by
#: benchmarks/accuracy_cost.py (docs/accuracy-cost.md) on the paper's rectangle with its
#: default 1x2 cells, to a fold of 0.5 h: λ (sulci located between nodes) within 0.2 %
#: ("quick"), 0.7 % ("default") and 0.5 % ("publication") of the reference run, the onset
#: within 0.4 %, 0.2 % and 0.1 %.
GRID_PRESETS: dict[str, dict[str, Any]] = {
    "quick": {"cells_per_thickness": 2},
    "default": {"cells_per_thickness": 4},
    "publication": {"cells_per_thickness": 8},
}
#: What ``[solver] preset`` supplies, for keys the scene leaves out (or null): the stepper
#: and its tolerance. BDF2 (second order) puts the onset of the default scene within 0.5 %
#: of its step-converged value at "default", at less cost than backward Euler
#: (docs/time-accuracy.md, benchmarks/time_accuracy.py).
SOLVER_PRESETS: dict[str, dict[str, Any]] = {
    "quick": {"stepper": "implicit-bdf2", "tolerance": 3e-3},
    "default": {"stepper": "implicit-bdf2", "tolerance": 1e-3},
    "publication": {"stepper": "implicit-bdf2", "tolerance": 3e-4},
}


@dataclass(frozen=True)
class Grid:
    """[grid]: resolution of the structured grid."""

    section: ClassVar[str] = "grid"
    preset: Literal["quick", "default", "publication"] = key(
        "accuracy preset (GRID_PRESETS): supplies the keys of this section that the scene "
        "does not set (docs/accuracy-cost.md)",
        "default",
    )
    cells_per_thickness: int | None = key(
        "cells across the cortex; sets the resolution everywhere (null: from grid.preset)",
        None,
        ge=1,
    )
    grading: float = key("geometric growth factor of cell size with depth in the core", 1.1, ge=1)
    aspect_ratio: float = key("tangential/radial size of the cortex cells", 1.0, gt=0)
    quadrature: Literal["auto", "2x2", "1x2"] = key(
        "Gauss rule of the cells, points along the surface x across it; 1x2 does not lock "
        "in bending (auto: 1x2 on the rectangle, 2x2 on the ellipse and the ellipsoid's "
        "meridian; the slab's hexahedra have 2x2x2; docs/time-accuracy.md)",
        "auto",
    )


@dataclass(frozen=True)
class Material:
    """[material]: neo-Hookean cortex and core (eq 3)."""

    section: ClassVar[str] = "material"
    beta: float = key("modulus ratio β = μ/μ_f of cortex to core", 1.0, gt=0)
    bulk_ratio: float = key("κ/μ, bulk to shear modulus (near incompressibility)", 100.0, ge=1)


@dataclass(frozen=True)
class Growth:
    """[growth]: cortex growth (eq 9) and stress-dependent core growth (eq 10)."""

    section: ClassVar[str] = "growth"
    gamma_g: float = key("Γ_G = G0/R_f, cortical growth rate over core growth rate constant", gt=0)
    core: Literal["stress", "elastic"] = key(
        "core grows in response to stress (eq 10) or stays elastic (no growth)", "stress"
    )
    target_radial: float = key("target radial stress σ̄_r0 of the core (eq 10)", 0.0)
    target_tangential: float = key("target tangential stress σ̄_t0 of the core (eq 10)", 0.0)
    cortex_growth: Literal["isotropic", "x"] = key(
        "slab only: the cortex grows by eq 9 in both in-plane directions, or along x only",
        "isotropic",
    )


@dataclass(frozen=True)
class Effect:
    """Base of the ``[[effects]]`` entries; ``name`` is the TOML ``type``.

    The entries are derived from the growth effects (:mod:`gridfold.growth.effects`), where
    each parameter, its default, description and range are declared once: the schema's
    class has the same fields, frozen.
    """

    name: ClassVar[str] = ""
    equation: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    core_growth: ClassVar[bool] = False  # acts on the stress-dependent core growth (eq 10)
    growth_type: ClassVar[type[growth.Effect]] = growth.Effect

    def growth_effect(self) -> growth.Effect:
        """A new (unbound) growth effect with these parameters."""
        return self.growth_type(**{f.name: getattr(self, f.name) for f in dataclasses.fields(self)})


#: Methods of a growth effect that its scene entry has too (they read parameters only).
_SHARED_METHODS = ("amplitude_for",)


def _scene_effect(cls: type[growth.Effect]) -> type[Effect]:
    """The frozen scene entry of growth effect ``cls``: its fields, defaults and metadata."""
    # evaluated in the module only: the class attribute ``type`` would shadow the builtin
    hints = typing.get_type_hints(cls, localns={})
    fields = [
        (f.name, hints[f.name], field(default=f.default, metadata=f.metadata))
        for f in dataclasses.fields(cls)
    ]
    namespace = {
        "__module__": __name__,
        "__doc__": cls.__doc__,
        "name": cls.type,
        "equation": cls.equation,
        "summary": cls.summary,
        "core_growth": cls.needs_core_growth,
        "growth_type": cls,
        **{m: vars(cls)[m] for m in _SHARED_METHODS if m in vars(cls)},
    }
    return dataclasses.make_dataclass(
        cls.__name__, fields, bases=(Effect,), frozen=True, namespace=namespace
    )


EFFECTS: dict[str, type[Effect]] = {
    name: _scene_effect(cls) for name, cls in growth.Effect.registry.items()
}
BandImperfection = EFFECTS["band_imperfection"]
HarmonicPerturbation = EFFECTS["harmonic_perturbation"]
RandomPerturbation = EFFECTS["random_perturbation"]
TargetStressTracking = EFFECTS["target_stress_tracking"]
CortexGrowthPattern = EFFECTS["cortex_growth_pattern"]
CortexGrowthNoise = EFFECTS["cortex_growth_noise"]

#: The time steppers (names in py-pde's solver registry, see gridfold.simulation.runner) and
#: the sparse direct solvers (gridfold.mechanics.LinearSolver's registry).
STEPPERS = SUPPORTED_STEPPERS
LINEAR_SOLVERS = tuple(LinearSolver.registered())


@dataclass(frozen=True)
class Solver:
    """[solver]: time stepping of eq 10 and the equilibrium solves."""

    section: ClassVar[str] = "solver"
    stepper: Literal[STEPPERS] | None = key(
        "time stepper for the growth ODEs (null: from solver.preset)", None
    )
    preset: Literal["quick", "default", "publication"] = key(
        "accuracy preset (SOLVER_PRESETS): supplies the keys of this section that the scene "
        "does not set (docs/accuracy-cost.md)",
        "default",
    )
    tolerance: float | None = key(
        "local error per step in log G (adaptive steps; null: from solver.preset)", None, gt=0
    )
    dt_initial: float = key("first step in τ", 1e-3, gt=0)
    dt_max: float = key("largest step in τ", 0.05, gt=0)
    dt_min: float = key(
        "smallest step in τ: a step that would have to be cut below it ends the run, keeping "
        'the last converged state (with solver.snap = "off"; otherwise a snap step is '
        "taken below solver.snap_below)",
        1e-6,
        gt=0,
    )
    fold_floor: float = key(
        'with solver.stepper = "implicit-bdf2": the error estimate also holds the fold '
        "(the surface deflection) to solver.tolerance relative to its amplitude, or to this "
        "amplitude in cortex thicknesses when the fold is smaller (0: the absolute error of "
        "the node positions only); a small fold's relative error is what shifts the onset "
        "(docs/time-accuracy.md)",
        0.01,
        ge=0,
    )
    newton_tol: float = key("Newton tolerance of the equilibrium solve", 1e-9, gt=0)
    reuse_factorization: bool = key(
        "modified Newton: keep the tangent's LU factorisation across iterations and steps "
        "while it contracts the residual 4-fold per iteration (false: factorise every "
        "iteration); the converged states are the same",
        True,
    )
    viscosity: float = key(
        "viscous regularisation of snaps (0: none): relaxation time in τ of displacements of "
        "the size of the cortex thickness",
        0.0,
        ge=0,
    )
    snap: Literal["minimize", "viscous", "off"] = key(
        "how a snap or crease is passed where the step would fall below solver.snap_below: "
        "minimize the energy at the growth of the step end, or a viscous drag switched on "
        "for the snap only; off: the run stops there (docs/snap-through.md)",
        "minimize",
    )
    snap_below: float = key(
        "step in τ below which a failed solve becomes a snap step (a step limited by the "
        "error estimate snaps only below solver.dt_min)",
        1e-4,
        gt=0,
    )
    snap_viscosity: float = key(
        'drag of solver.snap = "viscous" (as solver.viscosity, for the snap only)', 1e-3, gt=0
    )
    linear_solver: Literal[LINEAR_SOLVERS] = key(
        "sparse direct solver; auto: banded LU on a narrow band, else superlu "
        "(docs/linear-solvers.md)",
        "auto",
    )


@dataclass(frozen=True)
class Contact:
    """[contact]: frictionless self-contact of the free surface, an IPC barrier
    (docs/contact.md). On by default on the 2D kinds: every one has a free surface on which a
    crease or a deep fold can close; it costs nothing while no pair is within the barrier's
    activation distance. The slab has no contact term (off, and refused if asked for)."""

    section: ClassVar[str] = "contact"
    enabled: bool = key(
        "barrier against self-contact of the free outer surface (and cavity, below)", True
    )
    activation_distance: float = key(
        "barrier activation distance dhat over the shortest reference surface edge",
        0.25,
        gt=0,
        le=1,
    )
    stiffness: float = key("barrier stiffness kappa over the cortex shear modulus", 1.0, gt=0)
    cavity: bool = key(
        "include the inner cavity boundary of the ellipse and the ellipsoid (no effect on "
        "the rectangle, whose bottom is fixed); its edges are shorter than the surface's, so "
        "this also shrinks dhat",
        False,
    )


@dataclass(frozen=True)
class Run:
    """[run]: how far to run and what to keep."""

    section: ClassVar[str] = "run"
    tau_end: float = key("final scaled time τ = G0·t", gt=0)
    snapshots: tuple[float, ...] = key(
        "τ values to store, each in [0, tau_end]; empty: only the final state", ()
    )
    stop_fold_amplitude: float | None = key(
        "stop early once the surface relief / h exceeds this", None, gt=0
    )
    checkpoint_every: int = key("write a restart checkpoint every this many steps", 10, ge=1)
    stability_every: int = key(
        "smallest stiffness eigenvalue at frozen growth every this many steps (0: never)", 0, ge=0
    )
    onset_spectrum: bool = key(
        "growth-rate spectrum of the stress-dependent core (eq 10) at the first state past "
        "the onset (fold amplitude 0.1 h); summary.json keeps its fastest-growing wavelength "
        "(docs/stability.md). Costs 2 x core cell rows x L/(2h) equilibrium corrections on "
        "the rectangle (27 CPU s on the default scene, twice its run)",
        False,
    )


@dataclass(frozen=True)
class Output:
    """[output]: which optional outputs to write (``fields.h5`` with the fields at the stored
    τ is always written: the summary, the figures, ParaView and ``--resume`` read it)."""

    section: ClassVar[str] = "output"
    paraview: bool = key("ParaView VTU files and a .pvd collection", True)
    figures: bool = key("PNG panels like the paper's figures", True)
    animation: bool = key("an animation of the run", False)


SECTIONS: dict[str, type] = {
    cls.section: cls
    for cls in (Meta, Geometry, Grid, Material, Growth, Solver, Contact, Run, Output)
}
#: TOML order of the sections in a resolved scene (``effects`` is the array of tables).
SECTION_ORDER = (
    "meta",
    "geometry",
    "grid",
    "material",
    "growth",
    "effects",
    "solver",
    "contact",
    "run",
    "output",
)
#: The accuracy presets of the sections that have a ``preset`` key.
PRESETS: dict[str, dict[str, dict[str, Any]]] = {"grid": GRID_PRESETS, "solver": SOLVER_PRESETS}
_SCALAR_TYPES = {float: "float", int: "int", str: "str", bool: "bool"}
_SPECS: dict[type, dict[str, KeySpec]] = {}


def _type_of(annotation: Any) -> tuple[str, bool, tuple[str, ...] | None]:
    """(type name, nullable, choices) of a field annotation."""
    if annotation in _SCALAR_TYPES:
        return _SCALAR_TYPES[annotation], False, None
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is Literal:
        return "str", False, tuple(args)
    if origin is tuple and args == (float, Ellipsis):
        return "floats", False, None
    if type(None) in args and len(args) == 2:
        inner = next(a for a in args if a is not type(None))
        name, _, choices = _type_of(inner)
        return name, True, choices
    raise TypeError(f"unsupported scene annotation {annotation!r}")


def key_specs(cls: type) -> dict[str, KeySpec]:
    """The keys of a section or effect dataclass, in order, with type, default and limits."""
    if cls not in _SPECS:
        hints = typing.get_type_hints(cls)
        specs = {}
        for f in dataclasses.fields(cls):
            kind, nullable, choices = _type_of(hints[f.name])
            required = f.default is dataclasses.MISSING
            specs[f.name] = KeySpec(
                **f.metadata,
                name=f.name,
                type=kind,
                nullable=nullable,
                choices=choices,
                required=required,
                default=None if required else f.default,
            )
        _SPECS[cls] = specs
    return _SPECS[cls]


def key_table() -> list[dict[str, Any]]:
    """The key reference: one row per key (path, type, default, allowed, description)."""
    rows = []

    def add(prefix: str, cls: type) -> None:
        for spec in key_specs(cls).values():
            note = ""
            if spec.applies_to is not None:
                note = " [" + ", ".join(spec.applies_to) + " only]"
            rows.append(
                {
                    "path": f"{prefix}.{spec.name}",
                    "type": spec.type + (" | null" if spec.nullable else ""),
                    "default": "(required)" if spec.required else format_value(spec.default),
                    "allowed": spec.allowed(),
                    "description": spec.description + note,
                }
            )

    for name in SECTION_ORDER:
        if name == "effects":
            for effect in EFFECTS.values():
                rows.append(
                    {
                        "path": f"effects[type={effect.name}]",
                        "type": "table",
                        "default": "",
                        "allowed": "at most once",
                        "description": f"{effect.summary} ({effect.equation})",
                    }
                )
                add(f"effects[type={effect.name}]", effect)
        else:
            add(name, SECTIONS[name])
    return rows
