"""The scene structure: one frozen dataclass per TOML section, one per effect type.

Every key is a dataclass field whose ``metadata["spec"]`` (a :class:`KeySpec`) holds its
one-line description, its allowed range or choices and, for geometry keys, the kinds it
applies to. The field's annotation gives its type and the field's default its default, so the
dataclasses are the single source of truth for validation (:mod:`gridfold.scene.load`), for
the resolved scene written with each run, and for the key reference (:func:`key_table`).

Types: ``float`` accepts TOML floats and integers (stored as float), never booleans; ``int``
accepts integers only; ``bool`` accepts booleans only; ``X | None`` may be omitted or null;
``tuple[float, ...]`` is a TOML array of numbers.

Equation numbers refer to the paper (docs: cortical-folding-stress-dependent-growth).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

__all__ = [
    "CURVED_KINDS",
    "EFFECTS",
    "GEOMETRY_KINDS",
    "GRID_PRESETS",
    "SECTIONS",
    "SECTION_ORDER",
    "SOLVER_PRESETS",
    "BandImperfection",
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
    "format_value",
    "key_specs",
    "key_table",
]

GEOMETRY_KINDS = ("rectangle", "ellipse", "ellipsoid")
CURVED_KINDS = ("ellipse", "ellipsoid")


class SceneError(ValueError):
    """An invalid scene: the message names the key path, the offending value and what is allowed.

    ``path`` is the dotted key path (``"growth.gamma_g"``, ``"effects.0.amplitude"``) or ``""``
    when the problem is not tied to one key; ``value`` is the offending value (or None).
    """

    def __init__(self, message: str, path: str = "", value: Any = None):
        super().__init__(message)
        self.path = path
        self.value = value


def format_value(value: Any) -> str:
    """A value as it is written in TOML (``true``, ``"text"``, ``[0.1, 0.2]``, ``null``)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {format_value(v)}" for k, v in value.items()) + "}"
    return repr(value)


@dataclass(frozen=True)
class KeySpec:
    """What one scene key is and what it allows (filled in from the dataclass field)."""

    description: str
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    applies_to: tuple[str, ...] | None = None  # geometry kinds the key is used for (None: all)
    # Filled in by key_specs():
    name: str = ""
    type: str = ""  # "float" | "int" | "str" | "bool" | "floats"
    nullable: bool = False
    choices: tuple[str, ...] | None = None
    required: bool = False
    default: Any = None

    def allowed(self) -> str:
        """The allowed values in words, e.g. ``'a number > 0'`` or ``'one of "a", "b"'``."""
        if self.choices is not None:
            text = "one of " + ", ".join(format_value(c) for c in self.choices)
        else:
            text = {
                "float": "a number",
                "int": "an integer",
                "str": "a string",
                "bool": "true or false",
                "floats": "an array of numbers",
            }[self.type]
            bounds = []
            if self.gt is not None:
                bounds.append(f"> {self.gt:g}")
            if self.ge is not None:
                bounds.append(f">= {self.ge:g}")
            if self.lt is not None:
                bounds.append(f"< {self.lt:g}")
            if self.le is not None:
                bounds.append(f"<= {self.le:g}")
            if bounds:
                text += " " + " and ".join(bounds)
        if self.nullable:
            text += " (or omitted/null)"
        return text


def _key(description: str, default: Any = dataclasses.MISSING, **limits: Any) -> Any:
    spec = KeySpec(description, **limits)
    if default is dataclasses.MISSING:
        return field(metadata={"spec": spec})
    if isinstance(default, (list, dict)):
        raise TypeError("mutable default")
    return field(default=default, metadata={"spec": spec})


_RECT = ("rectangle",)


@dataclass(frozen=True)
class Meta:
    """[meta]: what the scene is."""

    section: ClassVar[str] = "meta"
    description: str = _key("one-line description of the case", "")
    paper_tau: float | None = _key("scaled time τ at which the paper shows the case", None, ge=0)


@dataclass(frozen=True)
class Geometry:
    """[geometry]: the domain (paper: rectangle L=2, H=1; ellipse/ellipsoid A=1.2, B=1.0)."""

    section: ClassVar[str] = "geometry"
    kind: Literal["rectangle", "ellipse", "ellipsoid"] = _key(
        "domain: plane-strain rectangle, plane-strain ellipse, or axisymmetric ellipsoid"
    )
    length: float = _key("rectangle length L", 2.0, gt=0, applies_to=_RECT)
    core_depth: float = _key(
        "rectangle core (foundation) depth H below the cortex", 1.0, gt=0, applies_to=_RECT
    )
    cortex_thickness: float = _key("cortex thickness h", 0.05, gt=0)
    a: float = _key(
        "semi-axis A (x on the ellipse, z on the ellipsoid's axis)",
        1.2,
        gt=0,
        applies_to=CURVED_KINDS,
    )
    b: float = _key(
        "semi-axis B (y on the ellipse, radial on the ellipsoid)",
        1.0,
        gt=0,
        applies_to=CURVED_KINDS,
    )
    inner_radius: float = _key(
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
#: benchmarks/accuracy_cost.py (docs/accuracy-cost.md) on the paper's rectangle: λ (sulci
#: located between nodes) within 10 % ("quick"), 3 % ("default") and 1 % ("publication") of
#: the converged value; the node-based λ that measure_folds reports misses 3 % at "default".
GRID_PRESETS: dict[str, dict[str, Any]] = {
    "quick": {"cells_per_thickness": 2},
    "default": {"cells_per_thickness": 4},
    "publication": {"cells_per_thickness": 8},
}
#: What ``[solver] preset`` supplies, for keys the scene leaves out (or null).
SOLVER_PRESETS: dict[str, dict[str, Any]] = {
    "quick": {"tolerance": 3e-3},
    "default": {"tolerance": 1e-3},
    "publication": {"tolerance": 3e-4},
}


@dataclass(frozen=True)
class Grid:
    """[grid]: resolution of the structured grid."""

    section: ClassVar[str] = "grid"
    preset: Literal["quick", "default", "publication"] = _key(
        "accuracy preset (GRID_PRESETS): supplies the keys of this section that the scene "
        "does not set (docs/accuracy-cost.md)",
        "default",
    )
    cells_per_thickness: int | None = _key(
        "cells across the cortex; sets the resolution everywhere (null: from grid.preset)",
        None,
        ge=1,
    )
    grading: float = _key("geometric growth factor of cell size with depth in the core", 1.1, ge=1)
    aspect_ratio: float = _key("tangential/radial size of the cortex cells", 1.0, gt=0)


@dataclass(frozen=True)
class Material:
    """[material]: neo-Hookean cortex and core (eq 3)."""

    section: ClassVar[str] = "material"
    beta: float = _key("modulus ratio β = μ/μ_f of cortex to core", 1.0, gt=0)
    bulk_ratio: float = _key("κ/μ, bulk to shear modulus (near incompressibility)", 100.0, ge=1)


@dataclass(frozen=True)
class Growth:
    """[growth]: cortex growth (eq 9) and stress-dependent core growth (eq 10)."""

    section: ClassVar[str] = "growth"
    gamma_g: float = _key("Γ_G = G0/R_f, cortical growth rate over core growth rate constant", gt=0)
    core: Literal["stress", "elastic"] = _key(
        "core grows in response to stress (eq 10) or stays elastic (no growth)", "stress"
    )
    target_radial: float = _key("target radial stress σ̄_r0 of the core (eq 10)", 0.0)
    target_tangential: float = _key("target tangential stress σ̄_t0 of the core (eq 10)", 0.0)


@dataclass(frozen=True)
class Effect:
    """Base of the ``[[effects]]`` entries; ``name`` is the TOML ``type``."""

    name: ClassVar[str] = ""
    equation: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    core_growth: ClassVar[bool] = False  # acts on the stress-dependent core growth (eq 10)


@dataclass(frozen=True)
class BandImperfection(Effect):
    """Radial core growth F = amplitude·τ in a central band |θ| < half_width for τ < duration."""

    name: ClassVar[str] = "band_imperfection"
    equation: ClassVar[str] = "eq 13"
    summary: ClassVar[str] = "small radial core growth in a narrow central band (imperfection)"
    core_growth: ClassVar[bool] = True
    half_width: float = _key(
        "band half-width δ: length on the rectangle (|x| < δ), radians on curved kinds (|θ| < δ)",
        0.05,
        gt=0,
    )
    duration: float = _key("F acts for τ < duration", 0.01, gt=0)
    amplitude: float | None = _key("F = amplitude·τ in the band; null means 1/Γ_G as eq 13", None)

    def amplitude_for(self, gamma_g: float) -> float:
        """The band's F0: ``amplitude``, or 1/Γ_G (eq 13) when it is null."""
        return 1.0 / gamma_g if self.amplitude is None else self.amplitude


@dataclass(frozen=True)
class HarmonicPerturbation(Effect):
    """Radial core growth F = F0·τ·cos(kθ) for τ < duration."""

    name: ClassVar[str] = "harmonic_perturbation"
    equation: ClassVar[str] = "eq 15"
    summary: ClassVar[str] = "harmonic radial core growth F0·τ·cos(kθ) (initial shape)"
    core_growth: ClassVar[bool] = True
    amplitude: float = _key("F0", 10.0)
    mode: int = _key("k; on the rectangle θ = 2πx/L, so k waves across the domain", 8, ge=1)
    duration: float = _key("F acts for τ < duration", 0.1, gt=0)


@dataclass(frozen=True)
class RandomPerturbation(Effect):
    """Radial core growth F = F0·τ·random(r, θ) for τ < duration."""

    name: ClassVar[str] = "random_perturbation"
    equation: ClassVar[str] = "eq 15"
    summary: ClassVar[str] = "random radial core growth F0·τ·random(r, θ) (initial shape)"
    core_growth: ClassVar[bool] = True
    amplitude: float = _key("F0", 50.0)
    seed: int = _key("seed of the random field (numpy default_rng)", 0, ge=0)
    duration: float = _key("F acts for τ < duration", 0.1, gt=0)


@dataclass(frozen=True)
class TargetStressTracking(Effect):
    """Target tangential stress of the outer core tracks the cortex: -4μτ·exp(decay·(r - H))."""

    name: ClassVar[str] = "target_stress_tracking"
    equation: ClassVar[str] = "eq 14"
    summary: ClassVar[str] = "compressive target stress in the outer core, decaying with depth"
    core_growth: ClassVar[bool] = True
    decay: float = _key("decay rate with distance below the cortex (paper: 20)", 20.0, gt=0)


@dataclass(frozen=True)
class CortexGrowthPattern(Effect):
    """Spatially varying cortex growth G_t = 1 + τ(1 + ε cos(mθ))."""

    name: ClassVar[str] = "cortex_growth_pattern"
    equation: ClassVar[str] = "eq 16"
    summary: ClassVar[str] = "spatial variation of the cortical growth rate 1 + ε cos(mθ)"
    core_growth: ClassVar[bool] = False
    amplitude: float = _key("ε (|ε| < 1 keeps the cortex growing everywhere)", 0.1, gt=-1, lt=1)
    mode: int = _key("m; on the rectangle θ = 2πx/L, so m waves across the domain", 8, ge=1)


EFFECTS: dict[str, type[Effect]] = {
    cls.name: cls
    for cls in (
        BandImperfection,
        HarmonicPerturbation,
        RandomPerturbation,
        TargetStressTracking,
        CortexGrowthPattern,
    )
}


@dataclass(frozen=True)
class Solver:
    """[solver]: time stepping of eq 10 and the equilibrium solves."""

    section: ClassVar[str] = "solver"
    stepper: Literal["implicit-growth", "runge-kutta"] = _key(
        "time stepper for the growth ODEs", "implicit-growth"
    )
    preset: Literal["quick", "default", "publication"] = _key(
        "accuracy preset (SOLVER_PRESETS): supplies the keys of this section that the scene "
        "does not set (docs/accuracy-cost.md)",
        "default",
    )
    tolerance: float | None = _key(
        "local error per step in log G (adaptive steps; null: from solver.preset)", None, gt=0
    )
    dt_initial: float = _key("first step in τ", 1e-3, gt=0)
    dt_max: float = _key("largest step in τ", 0.05, gt=0)
    dt_min: float = _key(
        "smallest step in τ: a step that would have to be cut below it ends the run, keeping "
        'the last converged state (with solver.snap = "off"; otherwise a snap step is '
        "taken below solver.snap_below)",
        1e-6,
        gt=0,
    )
    newton_tol: float = _key("Newton tolerance of the equilibrium solve", 1e-9, gt=0)
    reuse_factorization: bool = _key(
        "modified Newton: keep the tangent's LU factorisation across iterations and steps "
        "while it contracts the residual 4-fold per iteration (false: factorise every "
        "iteration); the converged states are the same",
        True,
    )
    viscosity: float = _key(
        "viscous regularisation of snaps (0: none): relaxation time in τ of displacements of "
        "the size of the cortex thickness",
        0.0,
        ge=0,
    )
    snap: Literal["minimize", "viscous", "off"] = _key(
        "how a snap or crease is passed where the step would fall below solver.snap_below: "
        "minimize the energy at the growth of the step end, or a viscous drag switched on "
        "for the snap only; off: the run stops there (docs/snap-through.md)",
        "minimize",
    )
    snap_below: float = _key("step in τ below which a snap step is taken", 1e-4, gt=0)
    snap_viscosity: float = _key(
        'drag of solver.snap = "viscous" (as solver.viscosity, for the snap only)', 1e-3, gt=0
    )
    linear_solver: Literal["superlu", "pardiso"] = _key("sparse direct solver", "superlu")


@dataclass(frozen=True)
class Run:
    """[run]: how far to run and what to keep."""

    section: ClassVar[str] = "run"
    tau_end: float = _key("final scaled time τ = G0·t", gt=0)
    snapshots: tuple[float, ...] = _key(
        "τ values to store, each in [0, tau_end]; empty: only the final state", ()
    )
    stop_fold_amplitude: float | None = _key(
        "stop early once the surface relief / h exceeds this", None, gt=0
    )
    checkpoint_every: int = _key("write a restart checkpoint every this many steps", 10, ge=1)
    stability_every: int = _key(
        "smallest stiffness eigenvalue at frozen growth every this many steps (0: never)", 0, ge=0
    )


@dataclass(frozen=True)
class Output:
    """[output]: which outputs to write."""

    section: ClassVar[str] = "output"
    fields: bool = _key("fields.h5 with the fields at the stored τ", True)
    paraview: bool = _key("ParaView VTU files and a .pvd collection", True)
    figures: bool = _key("PNG panels like the paper's figures", True)
    animation: bool = _key("an animation of the run", False)


SECTIONS: dict[str, type] = {
    cls.section: cls for cls in (Meta, Geometry, Grid, Material, Growth, Solver, Run, Output)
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
            specs[f.name] = dataclasses.replace(
                f.metadata["spec"],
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


@dataclass(frozen=True)
class Scene:
    """A validated, fully resolved scene (construct with :meth:`from_dict` or ``load_scene``).

    Direct construction is validated too, so every ``Scene`` obeys the schema and fit rules.
    """

    geometry: Geometry
    growth: Growth
    run: Run
    meta: Meta = field(default_factory=Meta)
    grid: Grid = field(default_factory=Grid)
    material: Material = field(default_factory=Material)
    effects: tuple[Effect, ...] = ()
    solver: Solver = field(default_factory=Solver)
    output: Output = field(default_factory=Output)

    def __post_init__(self) -> None:
        from .validate import resolve

        object.__setattr__(self, "effects", tuple(self.effects))
        resolved = resolve(self.to_dict())  # raises SceneError; normalizes (int -> float, ...)
        for name in SECTION_ORDER:
            if name != "effects":
                object.__setattr__(self, name, SECTIONS[name](**resolved[name]))
        object.__setattr__(self, "effects", _effects(resolved["effects"]))

    def to_dict(self) -> dict[str, Any]:
        """The fully resolved scene (every key, defaults included) as JSON-serializable data."""
        out: dict[str, Any] = {}
        for name in SECTION_ORDER:
            if name == "effects":
                out["effects"] = [
                    {"type": e.name, **_plain(dataclasses.asdict(e))} for e in self.effects
                ]
            else:
                out[name] = _plain(dataclasses.asdict(getattr(self, name)))
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "") -> Scene:
        """Validate ``data`` (as read from TOML, or from :meth:`to_dict`) and build the scene.

        Raises :class:`SceneError` naming the first offending key; ``source`` (a file or
        preset name) prefixes the message.
        """
        from .validate import resolve

        return _build(resolve(data, source=source))

    def effect(self, name: str) -> Effect | None:
        """The effect of type ``name`` if the scene has it, else None."""
        if name not in EFFECTS:
            raise SceneError(
                f"unknown effect type {format_value(name)}; valid types: " + ", ".join(EFFECTS),
                "effects.type",
                name,
            )
        return next((e for e in self.effects if e.name == name), None)

    def to_toml(self) -> str:
        """The resolved scene as TOML text (null values are omitted: they are the defaults)."""
        lines: list[str] = []
        data = self.to_dict()
        for name in SECTION_ORDER:
            if name == "effects":
                for effect in data["effects"]:
                    lines += ["", "[[effects]]"]
                    lines += [
                        f"{k} = {format_value(v)}" for k, v in effect.items() if v is not None
                    ]
            else:
                lines += ["", f"[{name}]"]
                lines += [
                    f"{k} = {format_value(v)}" for k, v in data[name].items() if v is not None
                ]
        return "\n".join(lines).lstrip("\n") + "\n"


def _plain(d: dict[str, Any]) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


def _build(resolved: dict[str, Any]) -> Scene:
    """A Scene from already resolved data (every key present and valid)."""
    kwargs: dict[str, Any] = {
        name: SECTIONS[name](**resolved[name]) for name in SECTION_ORDER if name != "effects"
    }
    kwargs["effects"] = _effects(resolved["effects"])
    return Scene(**kwargs)


def _effects(resolved: list[dict[str, Any]]) -> tuple[Effect, ...]:
    return tuple(
        EFFECTS[e["type"]](**{k: v for k, v in e.items() if k != "type"}) for e in resolved
    )
