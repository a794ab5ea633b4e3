"""Validation of raw scene data against :mod:`gridfold.scene.schema`.

:func:`resolve` checks everything before any work is done and returns the fully resolved data
(every key present, defaults filled in, integers in float keys converted). Every problem is
collected, each naming the key path, the offending value and what is allowed, and all of them
are raised together as one :class:`SceneError` (one problem per line). A rule that involves
several keys is checked only when each of its keys is valid by itself, so one bad value is
reported once, not again by every rule that reads it.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from typing import Any

from ..simulation import IMPLICIT_STEPPERS
from .physics import check_physics
from .schema import (
    CURVED_KINDS,
    EFFECTS,
    FLAT_KINDS,
    PRESETS,
    SECTION_ORDER,
    SECTIONS,
    KeySpec,
    SceneError,
    format_value,
    key_specs,
)

__all__ = ["resolve", "suggest"]


def suggest(word: str, candidates: Any, prefix: str = "") -> str:
    """``"; did you mean 'prefix.x'?"`` for the nearest candidate x (difflib), or ``""``.

    A candidate that starts with or contains ``word`` (``band`` -> ``band_imperfection``)
    counts as near when difflib finds nothing.
    """
    word = str(word)
    candidates = [str(c) for c in candidates]
    match = difflib.get_close_matches(word, candidates, n=1, cutoff=0.6)
    if not match and len(word) >= 3:
        match = [c for c in candidates if c.startswith(word)] or [
            c for c in candidates if word in c
        ]
    return f"; did you mean {prefix + match[0]!r}?" if match else ""


class _Checker:
    def __init__(self, source: str):
        self.prefix = f"{source}: " if source else ""
        self.problems: list[tuple[str, Any, str]] = []

    def fail(self, path: str, value: Any, problem: str, allowed: str = "") -> SceneError:
        msg = f"{path} = {format_value(value)}: {problem}"
        if allowed:
            msg += f"; allowed: {allowed}"
        return SceneError(msg, path, value)

    def report(self, err: SceneError) -> None:
        """Record a problem (and go on checking)."""
        self.problems.extend(err.problems)

    def ok(self, *paths: str) -> bool:
        """True if no problem was recorded at or under any of ``paths``."""
        return not any(p == q or p.startswith(q + ".") for p, _, _ in self.problems for q in paths)

    def raise_problems(self) -> None:
        if self.problems:
            raise SceneError.combine(self.problems, self.prefix)

    def value(self, path: str, value: Any, spec: KeySpec) -> Any:
        allowed = f"{spec.allowed()} ({spec.description})"
        if value is None:
            if spec.nullable:
                return None
            raise self.fail(path, value, "must not be null", allowed)
        kind = spec.type
        if kind == "float":
            value = self._number(path, value, allowed)
        elif kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                raise self.fail(
                    path, value, f"wrong type ({_type_name(value)}), expected an integer", allowed
                )
        elif kind == "bool":
            if not isinstance(value, bool):
                raise self.fail(
                    path,
                    value,
                    f"wrong type ({_type_name(value)}), expected true or false",
                    allowed,
                )
        elif kind == "str":
            if not isinstance(value, str):
                raise self.fail(
                    path, value, f"wrong type ({_type_name(value)}), expected a string", allowed
                )
            if spec.choices is not None and value not in spec.choices:
                raise self.fail(
                    path, value, "not a valid choice" + suggest(value, spec.choices), allowed
                )
        elif kind == "floats":
            if not isinstance(value, (list, tuple)):
                raise self.fail(
                    path,
                    value,
                    f"wrong type ({_type_name(value)}), expected an array of numbers",
                    allowed,
                )
            value = tuple(self._number(f"{path}.{i}", v, allowed) for i, v in enumerate(value))
        self._range(path, value, spec, allowed)
        return value

    def _number(self, path: str, value: Any, allowed: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(
                path, value, f"wrong type ({_type_name(value)}), expected a number", allowed
            )
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(path, value, "must be finite", allowed)
        return value

    def _range(self, path: str, value: Any, spec: KeySpec, allowed: str) -> None:
        values = value if isinstance(value, tuple) else (value,)
        for v in values:
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                continue
            if (
                (spec.gt is not None and not v > spec.gt)
                or (spec.ge is not None and not v >= spec.ge)
                or (spec.lt is not None and not v < spec.lt)
                or (spec.le is not None and not v <= spec.le)
            ):
                raise self.fail(path, value, "out of range", allowed)

    def table(
        self, path: str, raw: Any, cls: type, skip: tuple[str, ...] = (), label: str = ""
    ) -> dict:
        """Check one table against the keys of ``cls``; return it resolved with defaults (the
        default, or None, stands in for a key with a problem)."""
        specs = key_specs(cls)
        if not isinstance(raw, Mapping):
            self.report(
                self.fail(
                    path,
                    raw,
                    f"wrong type ({_type_name(raw)}), expected a table",
                    f"a table with keys {', '.join(specs)}",
                )
            )
            raw = {}
        for key in raw:
            if key in skip:
                continue
            if key not in specs:
                hint = _removed(path, key) or suggest(key, specs, prefix=f"{path}.")
                if not hint:
                    hint = _elsewhere(key, path)
                self.report(
                    self.fail(
                        f"{path}.{key}",
                        raw[key],
                        "unknown key" + hint,
                        "keys of " + (label or f"[{path}]") + ": " + ", ".join(specs),
                    )
                )
        out = {}
        for name, spec in specs.items():
            key_path = f"{path}.{name}"
            out[name] = spec.default
            if name not in raw:
                if spec.required:
                    self.report(
                        SceneError(
                            f"missing required key {key_path} ({spec.description}); "
                            f"allowed: {spec.allowed()}",
                            key_path,
                            None,
                        )
                    )
                continue
            try:
                out[name] = self.value(key_path, raw[name], spec)
            except SceneError as err:
                self.report(err)
        return out


#: Keys that were removed from the schema, and why (an old scene naming one is told so).
REMOVED_KEYS = {
    "output.fields": "fields.h5 is always written: the summary, the figures, ParaView and "
    "--resume read it",
}


def _removed(path: str, key: str) -> str:
    why = REMOVED_KEYS.get(f"{path}.{key}")
    return f" (removed: {why}); leave it out" if why else ""


def _type_name(value: Any) -> str:
    return {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "an array",
        tuple: "an array",
        dict: "a table",
    }.get(type(value), "a " + type(value).__name__)


def _elsewhere(key: str, here: str) -> str:
    """A hint naming the section(s) where ``key`` (or a close match) is a valid key."""
    homes = [s for s in SECTIONS if key in key_specs(SECTIONS[s]) and s != here]
    if homes:
        return f"; did you mean {homes[0] + '.' + key!r}?"
    everything = {f"{s}.{k}": k for s in SECTIONS for k in key_specs(SECTIONS[s])}
    match = difflib.get_close_matches(key, list(everything.values()), n=1, cutoff=0.75)
    if match:
        full = next(p for p, k in everything.items() if k == match[0])
        return f"; did you mean {full!r}?"
    return ""


def resolve(data: Any, source: str = "", notes: list[str] | None = None) -> dict[str, Any]:
    """Validate raw scene data (TOML tables or :meth:`Scene.to_dict` output) and resolve it.

    Raises one :class:`SceneError` listing every problem found. ``notes``, if given, receives
    the remarks about a valid scene that a run should show (a preset value that an explicit
    key overrides, :func:`gridfold.scene.physics.check_physics`'s warnings).
    """
    check = _Checker(source)
    if not isinstance(data, Mapping):
        check.report(
            check.fail("", data, "a scene must be a table of sections", "[meta], [geometry], …")
        )
        check.raise_problems()
    for name in data:
        if name not in SECTION_ORDER:
            hint = suggest(name, SECTION_ORDER) or _elsewhere(str(name), "")
            check.report(
                check.fail(
                    str(name),
                    data[name],
                    "unknown section" + hint,
                    "sections " + ", ".join(SECTION_ORDER),
                )
            )
    out: dict[str, Any] = {}
    for name in SECTION_ORDER:
        if name == "effects":
            continue
        out[name] = check.table(name, data.get(name, {}), SECTIONS[name])
        if name in PRESETS:  # explicit keys win; the preset fills the others
            raw = data.get(name, {})
            for key, value in PRESETS[name][out[name]["preset"]].items():
                if out[name][key] is None:
                    out[name][key] = value
                elif notes is not None and isinstance(raw, Mapping) and "preset" in raw:
                    if out[name][key] != value:
                        notes.append(
                            f"{name}.{key} = {format_value(out[name][key])} is set by the "
                            "scene, and an explicit key wins over its section's preset: "
                            f"{name}.preset = {format_value(raw['preset'])} would give "
                            f"{format_value(value)} ({name}.{key} = null uses the preset)"
                        )
    out["effects"] = _effects(check, data.get("effects", []))
    _fit(check, data, out)
    check.raise_problems()
    check_physics(check, out, notes)
    check.raise_problems()
    return {name: out[name] for name in SECTION_ORDER}


def _effects(check: _Checker, raw: Any) -> list[dict[str, Any]]:
    """The effects, resolved; an entry with a problem in its ``type`` is left out (its
    problem is recorded)."""
    valid = ", ".join(EFFECTS)
    if not isinstance(raw, (list, tuple)):
        check.report(
            check.fail(
                "effects",
                raw,
                f"wrong type ({_type_name(raw)}), expected an array of tables ([[effects]])",
                f"tables with type = one of {valid}",
            )
        )
        return []
    out = []
    seen: dict[str, int] = {}
    for i, entry in enumerate(raw):
        path = f"effects.{i}"
        if not isinstance(entry, Mapping):
            check.report(
                check.fail(
                    path,
                    entry,
                    f"wrong type ({_type_name(entry)}), expected a table",
                    f"a table with type = one of {valid}",
                )
            )
            continue
        if "type" not in entry:
            check.report(
                SceneError(
                    f"missing required key {path}.type (the effect type); allowed: one of {valid}",
                    f"{path}.type",
                    None,
                )
            )
            continue
        kind = entry["type"]
        if not isinstance(kind, str) or kind not in EFFECTS:
            problem = "unknown effect type" + (
                suggest(kind, EFFECTS) if isinstance(kind, str) else ""
            )
            check.report(check.fail(f"{path}.type", kind, problem, f"one of {valid}"))
            continue
        if kind in seen:
            check.report(
                check.fail(
                    f"{path}.type",
                    kind,
                    f"duplicate effect (already given as effects.{seen[kind]})",
                    "each effect type at most once",
                )
            )
            continue
        seen[kind] = i
        resolved = check.table(path, entry, EFFECTS[kind], skip=("type",), label=kind)
        out.append({"type": kind, "index": i, **resolved})
    return out


def _fit(check: _Checker, raw: Mapping, out: dict[str, Any]) -> None:
    """Rules that involve more than one key: geometry, solver steps, snapshots, effects.

    Each rule is checked only if the keys it reads have no problem of their own.
    """
    geo = out["geometry"]
    kind = geo["kind"]
    raw_geo = raw.get("geometry", {})
    raw_geo = raw_geo if isinstance(raw_geo, Mapping) else {}
    if check.ok("geometry"):
        _fit_geometry(check, geo, raw_geo)

    solver = out["solver"]
    if check.ok("solver.dt_initial", "solver.dt_max") and solver["dt_initial"] > solver["dt_max"]:
        check.report(
            check.fail(
                "solver.dt_initial",
                solver["dt_initial"],
                "larger than solver.dt_max",
                f"<= solver.dt_max = {solver['dt_max']:g}",
            )
        )
    if check.ok("solver.dt_min", "solver.dt_initial") and solver["dt_min"] > solver["dt_initial"]:
        check.report(
            check.fail(
                "solver.dt_min",
                solver["dt_min"],
                "larger than solver.dt_initial",
                f"<= solver.dt_initial = {solver['dt_initial']:g}",
            )
        )

    run = out["run"]
    if check.ok("run.snapshots", "run.tau_end"):
        for i, tau in enumerate(run["snapshots"]):
            if not 0.0 <= tau <= run["tau_end"]:
                check.report(
                    check.fail(
                        f"run.snapshots.{i}",
                        tau,
                        "snapshot outside the run",
                        f"τ in [0, run.tau_end = {run['tau_end']:g}]",
                    )
                )
        run["snapshots"] = tuple(sorted(set(run["snapshots"])))

    elastic = out["growth"]["core"] == "elastic"
    if check.ok("run.onset_spectrum", "growth.core") and run["onset_spectrum"] and elastic:
        check.report(
            check.fail(
                "run.onset_spectrum",
                True,
                "the growth-rate spectrum of eq 10 needs the stress-dependent core, but "
                'growth.core = "elastic"',
                'false, or growth.core = "stress" (for an elastic core: run.stability_every)',
            )
        )
    if (
        check.ok("run.onset_spectrum", "solver.stepper")
        and run["onset_spectrum"]
        and solver["stepper"] not in IMPLICIT_STEPPERS
    ):
        check.report(
            check.fail(
                "run.onset_spectrum",
                True,
                "the spectrum is computed at an accepted step of the implicit stepper, but "
                f"solver.stepper = {solver['stepper']!r}",
                'false, or solver.stepper = "implicit-bdf2" or "implicit-growth"',
            )
        )
    _fit_dimension(check, raw, out)
    for effect in out["effects"]:
        i = effect.pop("index")
        cls = EFFECTS[effect["type"]]
        if elastic and cls.core_growth and check.ok("growth.core"):
            check.report(
                check.fail(
                    f"effects.{i}.type",
                    effect["type"],
                    f"acts on the stress-dependent core growth ({cls.equation}), which does "
                    'not apply with growth.core = "elastic"',
                    'growth.core = "stress", or only cortex_growth_pattern or '
                    "cortex_growth_noise with an elastic core",
                )
            )
        if "half_width" in effect and check.ok("geometry", f"effects.{i}.half_width"):
            hw = effect["half_width"]
            if kind in FLAT_KINDS and not hw < geo["length"] / 2:
                check.report(
                    check.fail(
                        f"effects.{i}.half_width",
                        hw,
                        f"band wider than the {kind} (|x| < half_width)",
                        f"< geometry.length / 2 = {geo['length'] / 2:g}",
                    )
                )
            if kind in CURVED_KINDS and not hw < math.pi:
                check.report(
                    check.fail(
                        f"effects.{i}.half_width",
                        hw,
                        f"band wider than the {kind} (half_width is in radians)",
                        "< π",
                    )
                )


#: What the slab (3D) does not have, as (path, the value that asks for it, why, allowed).
_NOT_IN_3D = (
    ("run.stability_every", lambda v: v > 0, "the eigenvalue monitor is 2D only", "0"),
    ("run.onset_spectrum", lambda v: v, "the growth-rate spectrum is 2D only", "false"),
    ("output.animation", lambda v: v, "the animation draws 2D sections only", "false"),
    (
        "solver.snap",
        lambda v: v == "viscous",
        "the viscous snap is 2D only",
        '"minimize" or "off"',
    ),
)


def _fit_dimension(check: _Checker, raw: Mapping, out: dict[str, Any]) -> None:
    """What exists only in 2D or only on the slab is refused where it is asked for."""
    kind = out["geometry"]["kind"]
    quadrature = out["grid"]["quadrature"]
    refused = {"slab": ("2x2", "1x2"), "ellipsoid": ("1x2",)}.get(kind, ())
    if check.ok("grid.quadrature") and quadrature in refused:
        check.report(
            check.fail(
                "grid.quadrature",
                quadrature,
                "1x2 is for the plane-strain grids (rectangle, ellipse) and the slab's "
                f"hexahedra have their own 2x2x2 rule, but geometry.kind = {kind!r}",
                '"auto"' if kind == "slab" else '"auto" or "2x2"',
            )
        )
    if kind != "slab":
        if check.ok("growth.cortex_growth") and out["growth"]["cortex_growth"] != "isotropic":
            check.report(
                check.fail(
                    "growth.cortex_growth",
                    out["growth"]["cortex_growth"],
                    f"applies to the slab only (the cortex of the {kind} grows along its "
                    "surface, eq 9)",
                    '"isotropic", or geometry.kind = "slab"',
                )
            )
        for i, effect in enumerate(out["effects"]):
            for name, plain in (("shape", "line"), ("mode_y", 0)):
                if name in effect and effect[name] != plain:
                    check.report(
                        check.fail(
                            f"effects.{i}.{name}",
                            effect[name],
                            f"applies to the slab only, but geometry.kind = {kind!r}",
                            f"{format_value(plain)} (or leave it out)",
                        )
                    )
        return
    for path, asks, why, allowed in _NOT_IN_3D:
        section, name = path.split(".")
        if check.ok(path) and asks(out[section][name]):
            check.report(check.fail(path, out[section][name], f"{why} (slab: 3D)", allowed))
    raw_contact = raw.get("contact", {})
    explicit = isinstance(raw_contact, Mapping) and raw_contact.get("enabled") is True
    if explicit:
        check.report(
            check.fail(
                "contact.enabled",
                True,
                "the self-contact barrier is 2D only (slab: 3D)",
                "false (or leave [contact] out: the slab has no contact term)",
            )
        )
    out["contact"]["enabled"] = False


def _fit_geometry(check: _Checker, geo: dict[str, Any], raw_geo: Mapping) -> None:
    kind = geo["kind"]
    for name, spec in key_specs(SECTIONS["geometry"]).items():
        if (
            spec.applies_to is not None
            and kind not in spec.applies_to
            and name in raw_geo
            and geo[name] != spec.default
        ):
            check.report(
                check.fail(
                    f"geometry.{name}",
                    geo[name],
                    f"applies only to kind {' or '.join(map(repr, spec.applies_to))}, "
                    f"but geometry.kind = {kind!r}",
                    "leave it out for this kind",
                )
            )
    h = geo["cortex_thickness"]
    if kind in FLAT_KINDS:
        if not h < geo["core_depth"]:
            check.report(
                check.fail(
                    "geometry.cortex_thickness",
                    h,
                    "cortex thicker than the domain",
                    f"< geometry.core_depth = {geo['core_depth']:g}",
                )
            )
    else:
        room = (1.0 - geo["inner_radius"]) * min(geo["a"], geo["b"])
        if not h < room:
            check.report(
                check.fail(
                    "geometry.cortex_thickness",
                    h,
                    "cortex thicker than the domain",
                    f"< (1 - inner_radius)·min(a, b) = {room:g} (the shell between the inner "
                    "boundary and the surface)",
                )
            )
