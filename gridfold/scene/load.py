"""Reading scenes: TOML files, the paper's presets, and ``section.key=value`` overrides."""

from __future__ import annotations

import copy
import re
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from .resolved import Scene
from .schema import SceneError, format_value
from .validate import suggest

__all__ = [
    "PRESET_DIR",
    "apply_overrides",
    "list_presets",
    "load_scene",
    "loads_scene",
    "parse_override",
    "preset_path",
    "preset_text",
]

PRESET_DIR = Path(__file__).resolve().parent / "presets"
_PATH_PART = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*|\d+")


def _natural(name: str) -> tuple:
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name))


def _preset_names() -> list[str]:
    names = sorted((p.stem for p in PRESET_DIR.glob("*.toml")), key=_natural)
    return sorted(names, key=lambda n: n != "default")


def list_presets() -> dict[str, str]:
    """The bundled presets (``default`` first, then the paper's figures) and their descriptions."""
    out = {}
    for name in _preset_names():
        data = tomllib.loads(preset_path(name).read_text(encoding="utf-8"))
        out[name] = data.get("meta", {}).get("description", "")
    return out


def preset_path(name: str) -> Path:
    """The TOML file of preset ``name``; an unknown name raises :class:`SceneError`."""
    names = _preset_names()
    if name not in names:
        msg = f"unknown preset {format_value(name)}{suggest(name, names)}; presets: " + ", ".join(
            names
        )
        raise SceneError(msg, "", name)
    return PRESET_DIR / f"{name}.toml"


def preset_text(name: str) -> str:
    """The TOML text of preset ``name`` (to copy and edit)."""
    return preset_path(name).read_text(encoding="utf-8")


def parse_override(text: str) -> tuple[tuple[str | int, ...], Any]:
    """``"section.key=value"`` -> ``(("section", "key"), value)``.

    The value is parsed as a TOML value (``2.5e-4``, ``true``, ``[0.1, 0.2]``, ``"text"``),
    falling back to the plain string (``growth.core=elastic``); ``null`` gives None (the
    default of the optional keys). Effects are addressed by position, ``effects.0.amplitude=5``;
    ``effects.N.type=...`` with N = the number of effects appends a new one.
    """
    if not isinstance(text, str) or "=" not in text:
        raise SceneError(
            f"bad override {text!r}: expected section.key=value (e.g. growth.gamma_g=2.5e-4 or "
            "effects.0.amplitude=5)",
            "",
            text,
        )
    lhs, rhs = text.split("=", 1)
    parts = lhs.strip().split(".")
    if not all(_PATH_PART.fullmatch(p) for p in parts) or parts[0].isdigit():
        raise SceneError(
            f"bad override {text!r}: the key path {lhs.strip()!r} must be dotted names "
            "(section.key, or effects.<index>.key)",
            lhs.strip(),
            text,
        )
    if parts[0] == "effects":
        if len(parts) != 3 or not parts[1].isdigit() or parts[2].isdigit():
            raise SceneError(
                f"bad override {text!r}: effects are set as effects.<index>.key=value "
                "(e.g. effects.0.amplitude=5)",
                lhs.strip(),
                text,
            )
        path: tuple[str | int, ...] = ("effects", int(parts[1]), parts[2])
    else:
        if len(parts) != 2 or parts[1].isdigit():
            raise SceneError(
                f"bad override {text!r}: expected section.key=value (e.g. growth.gamma_g=2.5e-4)",
                lhs.strip(),
                text,
            )
        path = (parts[0], parts[1])
    value_text = rhs.strip()
    if value_text == "":
        raise SceneError(f"bad override {text!r}: no value after '='", ".".join(parts), text)
    if value_text == "null":
        return path, None
    try:
        value = tomllib.loads(f"v = {value_text}")["v"]
    except tomllib.TOMLDecodeError:
        value = value_text
    return path, value


def apply_overrides(data: dict[str, Any], overrides: Iterable[Any]) -> dict[str, Any]:
    """A copy of raw scene data with the overrides (strings or parsed pairs) applied."""
    data = copy.deepcopy(dict(data))
    for item in overrides:
        path, value = parse_override(item) if isinstance(item, str) else item
        dotted = ".".join(map(str, path))
        if path[0] == "effects":
            effects = data.setdefault("effects", [])
            index = path[1]
            if not isinstance(effects, list) or index > len(effects):
                raise SceneError(
                    f"override {dotted} = {format_value(value)}: there is no effects.{index} "
                    f"(the scene has {len(effects) if isinstance(effects, list) else 0} "
                    f"effect(s); effects.{len(effects) if isinstance(effects, list) else 0}"
                    ".type=... appends one)",
                    dotted,
                    value,
                )
            if index == len(effects):
                effects.append({})
            if not isinstance(effects[index], dict):
                effects[index] = {}
            effects[index][path[2]] = value
        else:
            section = data.setdefault(path[0], {})
            if not isinstance(section, dict):
                data[path[0]] = section = {}
            section[path[1]] = value
    return data


def loads_scene(text: str, overrides: Iterable[Any] = (), source: str = "") -> Scene:
    """A scene from TOML text, with overrides applied before validation."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        where = f"{source}: " if source else ""
        raise SceneError(f"{where}not valid TOML: {err}", "", None) from err
    return _from_data(data, overrides, source)


def load_scene(path_or_name: str | Path, overrides: Iterable[Any] = ()) -> Scene:
    """Load a scene from a TOML file or a preset name, apply overrides, validate everything.

    A string that names an existing file, contains a path separator, or ends in ``.toml`` is a
    file; any other string is a preset name (:func:`list_presets`).
    """
    text_path = str(path_or_name)
    is_file = (
        isinstance(path_or_name, Path)
        or text_path.endswith(".toml")
        or "/" in text_path
        or "\\" in text_path
        or Path(text_path).is_file()
    )
    if is_file:
        path = Path(path_or_name)
        return loads_scene(_read_scene_file(path), overrides, source=str(path))
    return loads_scene(preset_text(text_path), overrides, source=f"preset {text_path}")


def _read_scene_file(path: Path) -> str:
    """The text of a scene file; anything that is not a readable UTF-8 text file raises
    :class:`SceneError` saying what it is instead."""
    where = str(path)
    if path.is_dir():
        msg = (
            f"scene file {where!r} is a directory; give a .toml file (gridfold show NAME > x.toml)"
        )
        raise SceneError(msg, "", where)
    if not path.exists():
        raise SceneError(f"scene file {where!r} not found", "", where)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise SceneError(f"scene file {where!r} cannot be read: {err.strerror}", "", where) from err
    try:
        return data.decode("utf-8-sig")  # a byte-order mark (Windows editors) is dropped
    except UnicodeDecodeError as err:
        msg = (
            f"scene file {where!r} is not UTF-8 text (byte {err.start}: "
            f"{data[err.start : err.start + 1]!r}); a scene is a TOML text file, saved as UTF-8"
        )
        raise SceneError(msg, "", where) from None


def _from_data(data: dict[str, Any], overrides: Iterable[Any], source: str) -> Scene:
    overrides = list(overrides)
    parsed = [parse_override(o) if isinstance(o, str) else tuple(o) for o in overrides]
    data = apply_overrides(data, parsed)
    try:
        return Scene.from_dict(data, source=source)
    except SceneError as err:
        shown = [
            text if isinstance(text, str) else f"{'.'.join(map(str, path))}={format_value(value)}"
            for text, (path, value) in zip(overrides, parsed, strict=True)
        ]
        dotted = [".".join(map(str, path)) for path, _ in parsed]
        problems = []
        for path, value, text in err.problems:
            origin = next(
                (
                    s
                    for s, d in zip(shown, dotted, strict=True)
                    if path == d or path.startswith(d + ".")
                ),
                None,
            )
            problems.append(
                (path, value, text if origin is None else f"{text} (from override {origin!r})")
            )
        if problems == list(err.problems):
            raise
        raise SceneError.combine(problems, f"{source}: " if source else "") from None
