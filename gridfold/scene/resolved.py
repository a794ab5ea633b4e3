"""The resolved scene: every section of :mod:`~gridfold.scene.schema`, validated.

:class:`Scene` lives apart from the schema because it validates itself with
:func:`gridfold.scene.validate.resolve`, which reads the schema.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from .schema import (
    EFFECTS,
    SECTION_ORDER,
    SECTIONS,
    Contact,
    Effect,
    Geometry,
    Grid,
    Growth,
    Material,
    Meta,
    Output,
    Run,
    SceneError,
    Solver,
    format_value,
)
from .validate import resolve

__all__ = ["Scene"]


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
    contact: Contact = field(default_factory=Contact)
    output: Output = field(default_factory=Output)
    notes: tuple[str, ...] = field(default=(), compare=False, repr=False)
    """What a run should say about the scene as it was written (not part of the scene, not
    in :meth:`to_dict`): an explicit key that overrides its section's preset, physically
    doubtful settings (:func:`gridfold.scene.physics.check_physics`)."""

    def __post_init__(self) -> None:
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

        Raises :class:`SceneError` listing every offending key, one per line; ``source``
        (a file or preset name) prefixes the message. The scene's :attr:`notes` say which
        explicit keys override a preset and which settings are physically doubtful.
        """
        notes: list[str] = []
        resolved = resolve(data, source=source, notes=notes)
        return dataclasses.replace(_build(resolved), notes=tuple(dict.fromkeys(notes)))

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
